"""N MuJoCo worlds of one robot on a plane: the same seam as :class:`tiangou.sim.worlds.BulletWorlds`.

The robot's URDF is compiled through ``mujoco.MjSpec`` as it is (:func:`build_model`): a free joint
on the base link, a ground plane, and one actuator per leg joint. With a PD (``kp`` or ``kd`` > 0)
the actuators are position actuators, force = Kp (ctrl − q) − Kd q̇ clamped to ±torque_limit, the
PyBullet env's PD moved into C, so a control step is one ``mj_step(..., nstep=substeps)`` per
world and no Python runs per physics step. With ``kp = kd = 0`` (the simulated robot of the deploy
path, which computes its own torques) they are motors, ctrl = torque.

Every world is one ``MjModel`` copy and one ``MjData``: friction and base mass are per-world model
parameters (domain randomisation, payload). ``threads > 1`` steps slices of the batch on a thread
pool (MuJoCo releases the GIL while it steps).

Modelling choices, so that both backends simulate the same robot (``docs/simulators.md`` has the
measured differences):

- no self-collision (PyBullet loads URDFs without it; MuJoCo would let the hips touch the wheels);
- stiffer contacts than MuJoCo's default (``solref`` 0.005 s): the stand's height and the walk's foot
  contacts then match PyBullet's best;
- the ground's friction is the foot–ground coefficient, ``friction²`` for a world whose ground and
  feet are both set to ``friction``, as Bullet multiplies the two bodies' coefficients (the plane
  has contact priority, so its friction is the contact's); sliding friction only (``condim`` 3);
- the base link's inertial frame is its link frame in the platform's URDFs, so the free joint's
  position and velocity are PyBullet's base (centre-of-mass) pose and velocity; the state's angular
  velocity is turned into the world frame (MuJoCo keeps a free body's in the body frame).

State semantics are the PyBullet worlds': after :meth:`read_state`, ``q``, ``dq``, ``pos``, ``quat``
(x, y, z, w), ``lin_vel`` and ``ang_vel`` (world frame) are the state after the last physics step;
``foot_contact`` / ``other_contact`` and ``tau`` are those of the last physics step's contact
solve and actuator forces.
"""

from __future__ import annotations

import copy
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import mujoco
import numpy as np

from tiangou.errors import RobotSpecError
from tiangou.robots.spec import RobotSpec
from tiangou.sim.worlds import WorldArrays
from tiangou.transforms import quat_to_matrix

_INTEGRATORS = {"implicitfast": "mjINT_IMPLICITFAST", "euler": "mjINT_EULER", "rk4": "mjINT_RK4"}
_CONES = {"pyramidal": "mjCONE_PYRAMIDAL", "elliptic": "mjCONE_ELLIPTIC"}
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1  # robot geoms collide with the floor only
FLOOR = "floor"


def build_model(spec: RobotSpec, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                options: Any = None, gravity: float = -9.81):
    """The robot's URDF as an ``mujoco.MjModel`` (see the module docstring); ``options`` a
    :class:`tiangou.sim.config.MujocoConfig` (default: its defaults)."""
    from tiangou.sim.config import MujocoConfig

    o = options or MujocoConfig()
    try:
        ms = mujoco.MjSpec.from_file(str(spec.urdf_path))
    except Exception as exc:
        raise RobotSpecError(f"{spec.urdf_path}: MuJoCo could not read the URDF: {exc}") from None
    ms.compiler.fusestatic = False  # keep the foot links as bodies (contacts are told apart by body)
    ms.compiler.discardvisual = True
    ms.option.timestep = float(sim_dt)
    ms.option.gravity = [0.0, 0.0, float(gravity)]
    ms.option.integrator = getattr(mujoco.mjtIntegrator, _INTEGRATORS[o.integrator])
    ms.option.cone = getattr(mujoco.mjtCone, _CONES[o.cone])
    ms.option.iterations = int(o.iterations)
    base = ms.body(spec.model.base_link)
    if base is None:
        raise RobotSpecError(f"{spec.source}: base link {spec.model.base_link!r} not found in {spec.urdf_path}")
    base.add_freejoint(name="root")
    for g in ms.geoms:
        g.contype, g.conaffinity, g.condim = ROBOT_CONTYPE, ROBOT_CONAFFINITY, 3
        g.solref, g.solimp = list(o.solref), list(o.solimp)
    ms.worldbody.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0], priority=1,
                          contype=1, conaffinity=ROBOT_CONTYPE, condim=3, friction=[1.0, 0.005, 0.0001],
                          solref=list(o.solref), solimp=list(o.solimp))
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (12,))
    pd = kp > 0 or kd > 0
    joint_names = {j.name for j in ms.joints}
    for name, lim in zip(spec.joint_names, limit, strict=True):
        if name not in joint_names:
            raise RobotSpecError(f"{spec.source}: joint {name!r} not found in {spec.urdf_path}")
        act = ms.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        if pd:
            act.set_to_position(kp=float(kp), kv=float(kd))
            act.ctrllimited = False
        else:
            act.set_to_motor()
            act.ctrllimited, act.ctrlrange = True, [-float(lim), float(lim)]
        act.forcelimited, act.forcerange = True, [-float(lim), float(lim)]
    try:
        return ms.compile()
    except Exception as exc:
        raise RobotSpecError(f"{spec.urdf_path}: MuJoCo could not compile the model: {exc}") from None


def model_indices(model: Any, spec: RobotSpec) -> tuple[int, int, np.ndarray, np.ndarray, np.ndarray]:
    """Where the spec's names live in a :func:`build_model` model: the base body, the floor geom, the leg
    joints' qpos and dof addresses (12,), and each geom's contact class (0–3 a foot's, 4 any other robot
    geom, −1 the floor)."""
    obj = mujoco.mjtObj
    base = mujoco.mj_name2id(model, obj.mjOBJ_BODY, spec.model.base_link)
    floor = mujoco.mj_name2id(model, obj.mjOBJ_GEOM, FLOOR)
    jid = [mujoco.mj_name2id(model, obj.mjOBJ_JOINT, j) for j in spec.joint_names]
    classes = np.full(model.ngeom, 4, dtype=int)
    for k, f in enumerate(spec.foot_links):
        b = mujoco.mj_name2id(model, obj.mjOBJ_BODY, f)
        if b < 0:
            raise RobotSpecError(f"{spec.source}: foot link {f!r} not found in {spec.urdf_path}")
        classes[model.geom_bodyid == b] = k
    classes[floor] = -1
    return base, floor, model.jnt_qposadr[jid].copy(), model.jnt_dofadr[jid].copy(), classes


def fill_state(state: np.ndarray, qpos: np.ndarray, qvel: np.ndarray, qadr: np.ndarray, dadr: np.ndarray,
               rot: np.ndarray) -> None:
    """The state rows (:data:`~tiangou.sim.worlds.STATE_SLICES`) of MuJoCo's ``qpos`` (n, nq) and ``qvel``
    (n, nv) with a free base: the leg joints at ``qadr`` / ``dadr``, the quaternion reordered to (x, y, z, w),
    the base's angular velocity turned from its body frame into the world frame by ``rot`` (n, 3, 3)."""
    state[:, 0:12] = qpos[:, qadr]
    state[:, 12:24] = qvel[:, dadr]
    state[:, 24:27] = qpos[:, 0:3]
    state[:, 27:30] = qpos[:, 4:7]
    state[:, 30] = qpos[:, 3]
    state[:, 31:34] = qvel[:, 0:3]
    state[:, 34:37] = np.einsum("nij,nj->ni", rot, qvel[:, 3:6])


def free_base(quat, ang_vel=None) -> tuple[list[float], np.ndarray | None]:
    """A free joint's quaternion (w, x, y, z) and body-frame angular velocity of a base at ``quat``
    (x, y, z, w) turning at ``ang_vel`` (world frame; None: not given)."""
    quat = np.asarray(quat, dtype=float)
    local = None if ang_vel is None else quat_to_matrix(quat).T @ np.asarray(ang_vel, dtype=float)
    return [quat[3], quat[0], quat[1], quat[2]], local


class MujocoModelWorlds(WorldArrays):
    """What the CPU and GPU MuJoCo worlds share: the :func:`build_model` model, its indices, the masses."""

    def _init_model(self, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                    options: Any) -> Any:
        from tiangou.sim.config import MujocoConfig

        self._init_arrays(spec, n, kp, kd, torque_limit)
        self.pd = self.kp > 0 or self.kd > 0
        self.options = options or MujocoConfig()
        model = build_model(spec, sim_dt, self.kp, self.kd, self.torque_limit, self.options)
        self._base, self._floor, self._qadr, self._dadr, self._geom_class = model_indices(model, spec)
        self.num_links = model.nbody - 1
        self._init_masses(model.body_mass[self._base], model.body_subtreemass[self._base])
        return model


class MujocoWorlds(MujocoModelWorlds):
    """``n`` MuJoCo worlds; the attributes and methods of :class:`tiangou.sim.worlds.BulletWorlds`."""

    backend = "mujoco"

    def __init__(self, spec: RobotSpec, n: int, sim_dt: float, kp: float, kd: float, torque_limit: np.ndarray,
                 options: Any = None):
        model = self._init_model(spec, n, sim_dt, kp, kd, torque_limit, options)
        self.models = [model] + [copy.copy(model) for _ in range(n - 1)]
        self.datas = [mujoco.MjData(m) for m in self.models]
        self._touched = np.zeros(5, dtype=bool)
        self._qpos = np.zeros((n, model.nq))
        self._qvel = np.zeros((n, model.nv))
        self._pushed: set[int] = set()
        threads = min(int(self.options.threads), n)
        self._pool = ThreadPoolExecutor(threads) if threads > 1 else None
        self._chunks = [c.tolist() for c in np.array_split(np.arange(n), max(threads, 1))]
        for m, d in zip(self.models, self.datas, strict=True):
            d.qpos[2] = 1.0
            mujoco.mj_forward(m, d)

    # -- configuration ---------------------------------------------------------------------------
    def set_dynamics(self, i: int, friction: float, base_mass: float) -> None:
        """Ground/foot friction (ground and feet both ``friction``: the contact's is friction²) and base
        mass [kg] of world ``i``."""
        m = self.models[i]
        m.geom_friction[self._floor, 0] = float(friction) * float(friction)
        m.body_mass[self._base] = float(base_mass)
        self.base_mass[i] = base_mass
        self.friction[i] = friction

    def ground_friction(self, i: int) -> float:
        """The foot–ground friction coefficient world ``i`` simulates (read from its model)."""
        return float(self.models[i].geom_friction[self._floor, 0])

    def simulated_base_mass(self, i: int) -> float:
        return float(self.models[i].body_mass[self._base])

    def reset(self, i: int, q, dq, pos, quat, lin_vel, ang_vel) -> None:
        """Teleport world ``i`` to a full state (joint angles/velocities (12,), base pose and velocity)."""
        d = self.datas[i]
        d.qpos[self._qadr] = q
        d.qvel[self._dadr] = dq
        d.qacc_warmstart[:] = 0.0
        self.set_base_state(i, pos, quat, lin_vel, ang_vel)

    def set_base_state(self, i: int, pos, quat, lin_vel=None, ang_vel=None) -> None:
        """Move world ``i``'s base to ``pos`` / ``quat`` (x, y, z, w), joints untouched; velocities are set
        where given (world frame)."""
        d = self.datas[i]
        d.qpos[0:3] = pos
        d.qpos[3:7], local = free_base(quat, ang_vel)
        if lin_vel is not None:
            d.qvel[0:3] = lin_vel
        if local is not None:
            d.qvel[3:6] = local
        mujoco.mj_forward(self.models[i], d)

    # -- stepping --------------------------------------------------------------------------------
    def _run(self, fn) -> None:
        if self._pool is None:
            fn(self._chunks[0])
        else:
            for f in [self._pool.submit(fn, c) for c in self._chunks]:
                f.result()

    def step(self, target: np.ndarray, substeps: int, previous: np.ndarray | None = None,
             delay: np.ndarray | None = None) -> None:
        """Run ``substeps`` physics steps of PD towards ``target`` (n, 12) [rad] (``delay``: world i aims at
        ``previous`` for its first delay[i] steps)."""
        if not self.pd:  # motors: the PD in Python at every physics step, as the PyBullet worlds do
            self._python_pd(target, substeps, previous, delay)
            return
        models, datas, step = self.models, self.datas, mujoco.mj_step
        target = np.asarray(target, dtype=float)
        assert delay is None or previous is not None, "a delay needs the previous target"

        def run(chunk: list[int]) -> None:
            for i in chunk:
                d, m = datas[i], models[i]
                k = 0 if delay is None else min(int(delay[i]), substeps)
                if k:
                    assert previous is not None
                    d.ctrl[:] = previous[i]
                    step(m, d, nstep=k)
                if k < substeps:
                    d.ctrl[:] = target[i]
                    step(m, d, nstep=substeps - k)

        self._run(run)
        self._clear_pushes()

    def step_torque(self, tau: np.ndarray) -> None:
        """One physics step with joint torques ``tau`` (n, 12) [N·m], clamped to ±torque_limit."""
        if self.pd:
            raise RuntimeError("step_torque needs worlds built with kp = kd = 0 (motor actuators)")
        np.clip(tau, -self.torque_limit, self.torque_limit, out=self.tau)
        models, datas, step, tau_ = self.models, self.datas, mujoco.mj_step, self.tau

        def run(chunk: list[int]) -> None:
            for i in chunk:
                datas[i].ctrl[:] = tau_[i]
                step(models[i], datas[i])

        self._run(run)
        self._clear_pushes()

    def push_base(self, i: int, force, point) -> None:
        """Apply ``force`` [N] (world frame) at ``point`` [m] (world) on world ``i``'s base during the next
        physics step."""
        d = self.datas[i]
        force = np.asarray(force, dtype=float)
        com = d.xipos[self._base]
        d.xfrc_applied[self._base, :3] = force
        d.xfrc_applied[self._base, 3:] = np.cross(np.asarray(point, dtype=float) - com, force)
        self._pushed.add(i)

    def _clear_pushes(self) -> None:
        for i in self._pushed:
            self.datas[i].xfrc_applied[self._base] = 0.0
        self._pushed.clear()

    def read_joints(self) -> None:
        """Refresh ``q`` and ``dq`` only."""
        for i, d in enumerate(self.datas):
            self.q[i] = d.qpos[self._qadr]
            self.dq[i] = d.qvel[self._dadr]

    def read_state(self) -> None:
        """Refresh every state array (see :class:`tiangou.sim.worlds.BulletWorlds`)."""
        qpos, qvel, cls, floor = self._qpos, self._qvel, self._geom_class, self._floor
        rot = self._rot_flat
        quat2mat = mujoco.mju_quat2Mat
        touched = self._touched
        for i, d in enumerate(self.datas):
            qpos[i] = d.qpos
            qvel[i] = d.qvel
            quat2mat(rot[i], d.qpos[3:7])
            if self.pd:
                self.tau[i] = d.actuator_force
            touched[:] = False
            if d.ncon:
                # every contact is robot-floor (no self-collision), so the robot's geom is the pair's sum less the floor
                touched[cls[d.contact.geom.sum(axis=1) - floor]] = True
            self.foot_contact[i] = touched[:4]
            self.other_contact[i] = touched[4]
        fill_state(self.state, qpos, qvel, self._qadr, self._dadr, self.rot)

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._pool = None
        self.datas = []
