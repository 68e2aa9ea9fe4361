"""The IK backbone: PyBullet inverse kinematics of the four feet of any target RobotSpec.

As GenLoco and motion_imitation do it: the target robot is loaded (fixed base, DIRECT client, no
ground) and put at the frame's base pose, then PyBullet solves for the foot-link positions with
joint damping, joint limits and ``restPoses`` (its null-space IK). Joints and feet are looked up
by name, so extra movable joints (Tiangou's wheels and caster arms) are carried along and ignored.

Two details measured on Tiangou (``bench/bench_retarget.py`` reproduces them):

- ``calculateInverseKinematics2`` (all feet at once) with limits and rest poses does not converge
  (≈11 cm residual on a reachable pose), so the null-space solve is done foot by foot with
  ``calculateInverseKinematics``, which stops ≈1 mm short because the rest-pose pull competes
  with the target; PyBullet's default 20 iterations / 1e-4 threshold leave ≈1 cm.
- ``refine`` then polishes all feet together with ``calculateInverseKinematics2`` (damping only,
  started from that solution, so it stays in the same branch): residual < 1e-6 m when reachable.

``rest`` is both the null-space rest pose and the state the solver starts from: the baseline
passes the default pose every frame, warm start passes the previous frame's solution.

That is ``ik.backend = exact``. ``genloco`` is the baseline the paper compares against ("inspired by
GenLoco's retargeting"), called as GenLoco and motion_imitation call it: one
``calculateInverseKinematics2`` for the four feet with per-DoF ``jointDamping`` (GenLoco's 0.1, 0.05, 0.01
per leg), ``lowerLimits``/``upperLimits`` and ``restPoses``, at PyBullet's default iterations and
threshold. Without ``jointRanges`` PyBullet's IK2 ignores the limits and the rest poses (with them it
returns the rest poses unchanged), so the solution is the damped least-squares step from the starting
state, 20 iterations; the pipeline's hard clip then enforces the limits. ``ik.seed = previous`` starts
every frame from the previous frame's solution (GenLoco's robot keeps its last pose between frames);
``rest`` starts from the rest pose. ``ik.zero_abduction`` sets the abduction joints to 0 afterwards, as
GenLoco does for its robots.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from tiangou.errors import RobotSpecError
from tiangou.retarget.config import IKConfig
from tiangou.robots.spec import RobotSpec


class BulletIK:
    """Foot IK of ``spec`` in its own PyBullet client; call :meth:`close` (or use ``with``) when done."""

    def __init__(self, spec: RobotSpec, cfg: IKConfig | None = None):
        self.spec = spec
        self.cfg = cfg or IKConfig()
        self.client = pb.connect(pb.DIRECT)
        self.body = pb.loadURDF(str(spec.urdf_path), [0, 0, 1], useFixedBase=True, physicsClientId=self.client)
        movable, names, links, lower, upper = [], [], {}, [], []
        for j in range(pb.getNumJoints(self.body, physicsClientId=self.client)):
            info = pb.getJointInfo(self.body, j, physicsClientId=self.client)
            links[info[12].decode()] = j
            if info[3] > -1:  # has a position DoF
                movable.append(j)
                names.append(info[1].decode())
                lo, hi = float(info[8]), float(info[9])
                if lo >= hi:  # continuous joint: PyBullet reports (0, -1); give it a finite range
                    lo, hi = -np.pi, np.pi
                lower.append(lo)
                upper.append(hi)
        try:
            self.leg_dofs = np.array([names.index(n) for n in spec.joint_names])
            self.feet = [links[f] for f in spec.foot_links]
        except (ValueError, KeyError) as exc:
            raise RobotSpecError(f"{spec.source}: {exc} — joint or foot not in {spec.urdf_path}") from None
        self.movable = movable
        self.leg_joints = [movable[i] for i in self.leg_dofs]
        self.lower = np.array(lower)
        self.upper = np.array(upper)
        self.lower[self.leg_dofs] = spec.q_lower
        self.upper[self.leg_dofs] = spec.q_upper
        self.damping = [self.cfg.joint_damping] * len(movable)
        genloco = np.full(len(movable), max(self.cfg.genloco_damping))  # other DoFs (wheels): the stiffest
        genloco[self.leg_dofs] = np.tile(self.cfg.genloco_damping, 4)
        self.genloco_damping = genloco.tolist()
        self.last: np.ndarray | None = None  # the previous frame's solution (12,) [rad]

    def _set(self, dofs: np.ndarray) -> None:
        pb.resetJointStatesMultiDof(self.body, self.movable, [[float(v)] for v in dofs],
                                    physicsClientId=self.client)

    def solve(self, base_pos: np.ndarray, base_quat: np.ndarray, targets: np.ndarray, rest: np.ndarray) -> np.ndarray:
        """Joint angles [rad] (12,) putting the feet on ``targets`` (4, 3) [m, world].

        base_pos (3,) [m], base_quat (4,) (x, y, z, w): the frame's base pose; rest (12,) [rad]:
        the rest pose and starting state.
        """
        c = self.cfg
        pb.resetBasePositionAndOrientation(self.body, list(map(float, base_pos)), list(map(float, base_quat)),
                                           physicsClientId=self.client)
        start = self.last if (c.seed == "previous" and self.last is not None) else rest
        q = self._genloco(targets, rest, start) if c.backend == "genloco" else self._exact(targets, rest, start)
        if c.zero_abduction:
            q[0::3] = 0.0
        self.last = q.copy()
        return q

    def _start(self, rest: np.ndarray, start: np.ndarray) -> tuple[list[float], np.ndarray]:
        """Put the body at ``start`` (12,); the rest pose of every DoF as PyBullet takes it, and the DoFs set."""
        dofs = np.zeros(len(self.movable))
        dofs[self.leg_dofs] = rest
        rest_list = dofs.tolist()
        dofs[self.leg_dofs] = start
        self._set(dofs)
        return rest_list, dofs

    def _genloco(self, targets: np.ndarray, rest: np.ndarray, start: np.ndarray) -> np.ndarray:
        """One calculateInverseKinematics2 call, GenLoco's (see module docstring)."""
        rest_list, _ = self._start(rest, start)
        sol = pb.calculateInverseKinematics2(
            self.body, self.feet, [list(map(float, p)) for p in targets], jointDamping=self.genloco_damping,
            lowerLimits=self.lower.tolist(), upperLimits=self.upper.tolist(), restPoses=rest_list,
            physicsClientId=self.client)
        return np.asarray(sol)[self.leg_dofs].copy()

    def _exact(self, targets: np.ndarray, rest: np.ndarray, start: np.ndarray) -> np.ndarray:
        """Per-foot null-space IK from ``start`` towards ``rest``, then the all-feet polish."""
        c = self.cfg
        rest_list, dofs = self._start(rest, start)
        lower, upper = self.lower.tolist(), self.upper.tolist()
        ranges = (self.upper - self.lower).tolist()
        for leg, foot in enumerate(self.feet):
            sol = pb.calculateInverseKinematics(
                self.body, foot, list(map(float, targets[leg])), lowerLimits=lower, upperLimits=upper,
                jointRanges=ranges, restPoses=rest_list, jointDamping=self.damping,
                maxNumIterations=c.max_iterations, residualThreshold=c.residual_threshold,
                physicsClientId=self.client)
            idx = self.leg_dofs[3 * leg:3 * leg + 3]
            dofs[idx] = np.asarray(sol)[idx]
        if c.refine:
            self._set(dofs)
            sol = pb.calculateInverseKinematics2(
                self.body, self.feet, [list(map(float, p)) for p in targets], jointDamping=self.damping,
                maxNumIterations=c.max_iterations, residualThreshold=c.residual_threshold,
                physicsClientId=self.client)
            dofs[self.leg_dofs] = np.asarray(sol)[self.leg_dofs]
        return dofs[self.leg_dofs].copy()

    def foot_positions(self, base_pos: np.ndarray, base_quat: np.ndarray, q: np.ndarray) -> np.ndarray:
        """Forward kinematics of the feet [m] (4, 3) (link-frame origins, world) at base pose and joints ``q``
        (12,) [rad], computed by PyBullet on the solver's body (much cheaper per frame than numpy's batched FK;
        the same to rounding)."""
        pb.resetBasePositionAndOrientation(self.body, list(map(float, base_pos)), list(map(float, base_quat)),
                                           physicsClientId=self.client)
        pb.resetJointStatesMultiDof(self.body, self.leg_joints, [[float(v)] for v in q], physicsClientId=self.client)
        states = pb.getLinkStates(self.body, self.feet, computeForwardKinematics=True, physicsClientId=self.client)
        return np.array([s[4] for s in states], dtype=float)

    def close(self) -> None:
        if self.client is not None and pb.isConnected(self.client):
            pb.disconnect(self.client)
        self.client = None

    def __enter__(self) -> BulletIK:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
