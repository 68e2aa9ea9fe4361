"""The ``env`` section: the Tiangou imitation environment (``conf/env.yaml``).

Rates, PD and action parametrisation, observation horizon, the Eq. 13 reward (weights and
GenLoco-style kernel scales), early termination, payload and domain randomisation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Literal

from pydantic import Field, SerializerFunctionWrapHandler, model_serializer, model_validator

from tiangou.config import Section
from tiangou.robots.safety import SafetyLimits, resolve_limits

if TYPE_CHECKING:
    from tiangou.robots.spec import RobotSpec


class CommandRewardConfig(Section):
    """A command-tracking task term (beyond the paper; legged_gym-style kernels), blended with Eq. 13.

    r = (1 − λ) r_imitation + λ r_command, with
    r_command = (1 − yaw_share) exp(−|v_cmd − v|² / sigma_lin) + yaw_share exp(−(ω_cmd − ω)² / sigma_yaw),
    v the base's (forward, lateral) velocity in its heading frame [m/s], ω its yaw rate [rad/s] and the
    command the clip's mean command over its loop (what the robot agent selects the clip by). It is 1 at
    the command and falls off it; λ = 0 (the default) is the paper's Eq. 13 alone. Style + task, as
    AMP-based controllers blend them: the imitation terms keep the gait, this one pays for moving at the
    commanded speed, which Eq. 13's root terms barely do once size-normalised (docs/training.md).
    """

    weight: float = Field(0.0, ge=0, le=1, description="λ: share of the command-tracking term in the reward (0: Eq. 13 only).")
    sigma_lin: float = Field(0.25, gt=0, description="Kernel width of the planar velocity error [(m/s)²].")
    sigma_yaw: float = Field(0.25, gt=0, description="Kernel width of the yaw-rate error [(rad/s)²].")
    yaw_share: float = Field(0.5, ge=0, le=1, description="Share of the yaw-rate kernel within the term.")


class RewardConfig(Section):
    """Eq. 13: r = w_p r_p + w_v r_v + w_bp r_bp + w_bv r_bv, each r = exp(-scale · error).

    Errors are sums of squares: joint angles [rad²], joint velocities [(rad/s)²], root position
    [m²] + ``root_rot_ratio`` · root orientation angle [rad²], root linear velocity [(m/s)²] +
    ``root_ang_vel_ratio`` · root angular velocity [(rad/s)²]. Length-dimensioned errors (root
    position, root linear velocity) are multiplied by (size_reference / body length)², as GenLoco
    normalises by robot size, so a 1.1 m Tiangou is not punished 8.5× harder than a 0.38 m Go1.
    """

    w_pose: float = Field(0.6, ge=0, description="w_p: joint-angle term weight.")
    w_velocity: float = Field(0.1, ge=0, description="w_v: joint-velocity term weight.")
    w_root_pose: float = Field(0.15, ge=0, description="w_bp: root position + orientation term weight.")
    w_root_velocity: float = Field(0.15, ge=0, description="w_bv: root linear + angular velocity term weight.")
    pose_scale: float = Field(5.0, gt=0, description="Kernel scale of the joint-angle error [1/rad²].")
    velocity_scale: float = Field(0.1, gt=0, description="Kernel scale of the joint-velocity error [s²/rad²].")
    root_pose_scale: float = Field(20.0, gt=0, description="Kernel scale of the root pose error.")
    root_rot_ratio: float = Field(0.5, ge=0, description="Weight of orientation² inside the root pose error.")
    root_velocity_scale: float = Field(2.0, gt=0, description="Kernel scale of the root velocity error.")
    root_ang_vel_ratio: float = Field(0.1, ge=0, description="Weight of angular velocity² inside the root velocity error.")
    normalize_size: bool = Field(True, description="Scale length errors by (size_reference / body length)².")
    size_reference: float = Field(0.3762, gt=0, description="S₀ [m]: body length errors are normalised to (Go1 hip distance).")
    command: CommandRewardConfig = Field(default_factory=CommandRewardConfig, description=(
        "Beyond the paper: a command-tracking term blended with Eq. 13 by weight λ (0: the paper's reward)."))


class TerminationConfig(Section):
    """Early termination (a terminal state, not a time out)."""

    max_root_distance: float = Field(0.6, gt=0, description="Base farther than this from the reference root [m].")
    max_tilt: float = Field(0.8, gt=0, description="Angle between base z and world z above this [rad].")
    non_foot_contact: bool = Field(True, description="Any link other than a foot touching the ground.")
    max_heading_error: float | None = Field(None, gt=0, description=(
        "Heading of the base farther than this from the reference root's [rad] (null: off). Without it nothing "
        "ends an episode that does not turn: the root-distance test barely sees a turn in place."))


class LeashConfig(Section):
    """The robot agent's leash in training (:class:`tiangou.deploy.reference.ReferencePlayer`).

    On the robot the reference root is pulled back onto a leash around the robot (0.3 m, 0.5 rad by
    default, ``deploy.agent``), so a policy never sees a larger lag, however long it lags. With this
    on, the training reference is pulled the same way every control step, so training sees what the
    agent shows. The root-distance and heading terminations then fire only beyond the leash, i.e. never
    when their thresholds exceed it; the command-tracking term (``reward.command``) is what then pays
    for keeping up.
    """

    enabled: bool = Field(False, description="Pull the training reference onto the agent's leash every control step.")
    distance: float = Field(0.3, gt=0, description="Leash length [m] (the agent's deploy.agent.leash).")
    yaw: float = Field(0.5, gt=0, description="Yaw leash [rad] (the agent's deploy.agent.yaw_leash).")


class SwitchConfig(Section):
    """Clip (and so command) switches within an episode, as the joystick makes them.

    At a switch the env moves to another clip at the frame of its loop whose joint angles are nearest
    to the robot's (the agent's phase-consistent switch), and the new clip's reference root continues
    from the old one's position and heading, so the reference is continuous and only its gait and
    command change. Switch times are drawn per episode, uniformly in ``interval_s``.
    """

    enabled: bool = Field(False, description="Switch clips within an episode.")
    interval_s: tuple[float, float] = Field((2.0, 5.0), description="Time between switches [s], drawn uniformly.")
    via_stand_s: float = Field(0.0, ge=0, description=(
        "A switch that reverses the base velocity (forward to backward and back: "
        "tiangou.sim.motion_table.reverses) first plays the Stand clip for this long [s], then switches on, as "
        "the robot agent does (deploy.agent.reverse_via_stand_s, 0.5 there); 0: every switch direct. Needs a "
        "Stand clip among the clips. Beyond the paper. Left out of the dump at 0, so cache keys and BO study "
        "files made before it stand."))

    @model_validator(mode="after")
    def _ordered(self) -> SwitchConfig:
        lo, hi = self.interval_s
        if not 0 < lo <= hi:
            raise ValueError(f"interval_s: expected 0 < low <= high, got ({lo}, {hi})")
        return self

    @model_serializer(mode="wrap")
    def _omit_direct(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """The dump without ``via_stand_s`` at 0: the env section's hash is what it was before the key."""
        data = handler(self)
        if isinstance(data, dict) and data.get("via_stand_s") == 0:
            del data["via_stand_s"]
        return data


class StartConfig(Section):
    """How episodes start besides reference state initialisation (RSI copies the reference's velocity).

    ``rest``: the share of episodes that start at the reference pose with zero joint and base velocity
    (the robot agent hands over from a standing ramp, not at speed). ``stand``: the share that start on
    the Stand clip (the trained clip whose mean command is nearest zero, which must be ~0) and switch
    to the drawn clip after ``stand_s`` [s] (a joystick push from standing; needs a Stand clip).
    """

    rest: float = Field(0.0, ge=0, le=1, description="Share of episodes that start with zero velocities.")
    stand: float = Field(0.0, ge=0, le=1, description="Share of episodes that start on the Stand clip, then switch.")
    stand_s: tuple[float, float] = Field((0.5, 2.0), description="Time on the Stand clip before the switch [s].")

    @model_validator(mode="after")
    def _ordered(self) -> StartConfig:
        lo, hi = self.stand_s
        if not 0 <= lo <= hi:
            raise ValueError(f"stand_s: expected 0 <= low <= high, got ({lo}, {hi})")
        return self


class PushConfig(Section):
    """Random pushes: every ``interval_s`` (drawn per push) the base velocity gets a kick (legged_gym's
    push_robots), planar, each axis uniform in ±``max_velocity``."""

    enabled: bool = Field(False, description="Kick the base now and then (within randomization.enabled).")
    interval_s: tuple[float, float] = Field((3.0, 6.0), description="Time between pushes [s].")
    max_velocity: float = Field(0.3, ge=0, description="Largest kick per planar axis [m/s].")


class RandomizationConfig(Section):
    """Domain randomisation, sampled per episode; off by default."""

    enabled: bool = False
    friction: tuple[float, float] = Field((0.5, 1.25), description="Ground and foot lateral friction range.")
    mass_scale: tuple[float, float] = Field((0.9, 1.1), description="Base (trunk) mass multiplier range.")
    latency: tuple[float, float] = Field((0.0, 0.01), description="Action latency range [s] (≤ control_dt).")
    payload_kg: tuple[float, float] = Field((0.0, 0.0), description="Extra base mass range [kg], added to env.payload_kg.")
    payload_cap: Literal["none", "feasible"] = Field("none", description=(
        "feasible: the payload range's top is capped at what the joints carry on 4 legs standing, with "
        "payload_margin (tiangou.robots.load.max_payload; docs/feasibility.md); none: as given."))
    payload_margin: float = Field(0.2, ge=0, lt=1, description="payload_cap feasible: the torque margin kept (as robots.load_margin).")
    payload_from_env_steps: int = Field(0, ge=0, description=(
        "A payload curriculum (beyond the paper): in training, episodes carry no payload until this many env "
        "steps (summed over every env, as train.total_env_steps counts them, a resume included), then the "
        "payload range opens over payload_ramp_env_steps. 0 with no ramp: the payload from the first step. "
        "An episode keeps the payload it started with. A new env starts at the curriculum's first step; the "
        "evaluation's (nominal) episodes draw the whole range."))
    payload_ramp_env_steps: int = Field(0, ge=0, description=(
        "Env steps over which the payload range's top grows linearly from its low end to its high end, "
        "after payload_from_env_steps (0: all at once)."))
    push: PushConfig = Field(default_factory=PushConfig)

    @model_validator(mode="after")
    def _ordered(self) -> RandomizationConfig:
        for name in ("friction", "mass_scale", "latency", "payload_kg"):
            lo, hi = getattr(self, name)
            if lo > hi or lo < 0:
                raise ValueError(f"{name}: expected 0 <= low <= high, got ({lo}, {hi})")
        return self

    @property
    def payload_curriculum(self) -> bool:
        """Whether training opens the payload by its env-step count (either curriculum key set)."""
        return bool(self.payload_from_env_steps or self.payload_ramp_env_steps)

    def payload_fraction(self, env_steps: int) -> float:
        """How much of the payload range is open after ``env_steps`` of training (1: all of it)."""
        start, ramp = self.payload_from_env_steps, self.payload_ramp_env_steps
        if env_steps < start:
            return 0.0
        return 1.0 if ramp == 0 else min(1.0, (env_steps - start) / ramp)

    @model_serializer(mode="wrap")
    def _omit_no_curriculum(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """The dump without the curriculum's keys at 0: the env section's hash is what it was before them."""
        data = handler(self)
        if isinstance(data, dict):
            for key in ("payload_from_env_steps", "payload_ramp_env_steps"):
                if data.get(key) == 0:
                    del data[key]
        return data


class SafetyClampConfig(Section):
    """The robot-side agent's target limits, applied in training too (off by default).

    A policy trained without them leans on torque saturation (PD targets far beyond the torque
    window / Kp from the joint); the agent's safety layer then cuts those targets and the gait
    changes. With this on, every PD target is clipped into :func:`tiangou.sim.actions.safe_target_window`
    at each control step, as the agent does. The limits are the robot's (``safety`` in
    ``conf/robots/<robot>.yaml``, :class:`tiangou.robots.safety.SafetyLimits`) unless set here; the
    deploy bundle records them and the agent refuses a bundle trained under limits other than its own.
    """

    enabled: bool = False
    torque_limit: float | None = Field(None, gt=0, description="Kp · |target − q| within this [N·m] (null: the robot's).")
    max_target_rate: float | None = Field(None, gt=0, description="Target change rate limit [rad/s] (null: the robot's).")

    def limits(self, spec: RobotSpec) -> SafetyLimits:
        """The window this clamp applies on robot ``spec``: the robot's limits with this section's in place."""
        return resolve_limits(spec, self.torque_limit, self.max_target_rate)


class LoopConfig(Section):
    """How a clip continues past its end (:mod:`tiangou.sim.motion_table`).

    ``wrap`` (default; motion_imitation's ``LoopMode: Wrap``): a cyclic gait repeats from frame 0
    after its loop frame, root displacement and heading carried over, so an episode lasts
    ``episode_seconds`` and starts anywhere in the loop; the phase runs over the loop. ``none``:
    the clip's end truncates the episode and the phase runs over the whole clip (the platform's
    behaviour before looping, and that of policies trained then).
    """

    mode: Literal["wrap", "none"] = Field("wrap", description="wrap: clips repeat with the root carried over; none: the clip's end truncates.")
    min_fraction: float = Field(0.5, gt=0, lt=1, description="The loop frame is searched in the clip's last (1 - this) part.")
    trim_start_s: float = Field(0.0, ge=0, description="Drop each clip's first seconds (a gait's start-up transient) [s].")


class MujocoConfig(Section):
    """The MuJoCo backend's physics options (``env.backend: mujoco`` or ``mujoco_warp``).

    The model is the robot's URDF compiled through ``mujoco.MjSpec`` as is, with a free base, a
    ground plane and one position actuator per leg joint (the PD τ = Kp (q* − q) − Kd q̇ inside the
    actuator, clamped to ±torque_limit), so the 10 physics steps of a control step run in C.
    Contact choices that make a standing and a walking Tiangou behave as under PyBullet
    (``docs/simulators.md`` has the measured differences): no self-collision (PyBullet's URDF
    default), a ground plane whose friction is the product of the ground's and the foot's
    coefficients (Bullet's combination rule, so ``friction`` and its randomisation mean the same in
    both), sliding friction only (``condim`` 3: Bullet's rolling and spinning friction are 0).
    """

    integrator: Literal["implicitfast", "euler", "rk4"] = Field(
        "implicitfast", description="implicitfast: the actuators' Kd and the joint damping integrated implicitly (stable at 500 Hz).")
    cone: Literal["pyramidal", "elliptic"] = Field("pyramidal", description="Friction cone approximation.")
    solref: tuple[float, float] = Field((0.005, 1.0), description="Contact softness: time constant [s] (>= 2 sim_dt) and damping ratio; 0.005 s, stiffer than MuJoCo's 0.02, stands and walks as PyBullet does (docs/simulators.md).")
    solimp: tuple[float, float, float, float, float] = Field((0.9, 0.95, 0.001, 0.5, 2.0), description="Contact impedance: dmin, dmax, width [m], midpoint, power (MuJoCo's default).")
    iterations: int = Field(50, ge=1, description="Constraint solver iterations per physics step (Newton converges in a few).")
    threads: int = Field(1, ge=1, description="Threads stepping a batch's worlds in parallel (each world is one MjData, stepped in C).")
    warp_device: str = Field("cuda", description="mujoco_warp only: the Warp device the worlds live on.")


class EnvConfig(Section):
    """The imitation environment (paper §III-A/§III-D); defaults in ``conf/env.yaml``."""

    robot: str = Field("tiangou", description="Robot name (conf/robots/<name>.yaml).")
    backend: Literal["pybullet", "mujoco", "mujoco_warp"] = Field(
        "pybullet", description="Physics: pybullet (the reference), mujoco (CPU, faster), mujoco_warp (GPU).")
    mujoco: MujocoConfig = Field(default_factory=MujocoConfig)
    sim_dt: float = Field(0.002, gt=0, description="Physics step [s] (500 Hz).")
    control_dt: float = Field(0.02, gt=0, description="Policy step [s] (50 Hz); a multiple of sim_dt.")
    kp: float | None = Field(None, gt=0, description="PD Kp [N·m/rad] (null: the robot's pd.kp).")
    kd: float | None = Field(None, ge=0, description="PD Kd [N·m·s/rad] (null: the robot's pd.kd).")
    torque_limit: float | None = Field(None, gt=0, description="PD torque clamp [N·m] (null: the robot's peak joint "
                                                               "torques, torque_limits × transmission).")
    action_mode: Literal["offset", "absolute"] = Field(
        "offset", description="offset: target = reference pose + action_scale·a; absolute: target = a [rad].")
    action_scale: float = Field(0.25, gt=0, description="Offset mode: radians per unit action.")
    action_clip: float = Field(4.0, gt=0, description="Actions are clipped to ±this (the action space bound).")
    gravity_offset: bool = Field(
        True, description="Add τ_static/Kp to every target (τ_static = Jᵀ(0,0,-m g/4) at the default pose, m incl. payload).")
    gravity_offset_share: Literal["equal", "com"] = Field(
        "equal", description="How the gravity offset shares the weight among the feet: equal (m g/4 each, the "
                             "first reading) or com (the lever rule of the robot's true centre of mass; "
                             "tiangou.robots.load). The bundle carries the offset, so the robot agent applies the same.")
    ref_horizon: list[int] = Field(default_factory=lambda: [1, 2], description="Future reference frames observed [control steps].")
    episode_seconds: float = Field(10.0, gt=0, description="Time limit [s]; the clip's end also truncates.")
    rsi: bool = Field(True, description="Reference state initialisation: start at a random clip frame (in the first lap when looping).")
    loop: LoopConfig = Field(default_factory=LoopConfig)
    switch: SwitchConfig = Field(default_factory=SwitchConfig)
    start: StartConfig = Field(default_factory=StartConfig)
    leash: LeashConfig = Field(default_factory=LeashConfig)
    min_start_steps: int = Field(10, ge=1, description="RSI leaves at least this many control steps before the clip's end.")
    clip_sampling: Literal["uniform", "duration"] = Field("duration", description="How a clip is drawn per episode.")
    friction: float = Field(1.0, gt=0, description="Nominal ground/foot lateral friction.")
    payload_kg: float = Field(0.0, ge=0, le=40, description="Extra base mass [kg] (paper's load test: 0-40).")
    reward: RewardConfig = Field(default_factory=RewardConfig)
    termination: TerminationConfig = Field(default_factory=TerminationConfig)
    randomization: RandomizationConfig = Field(default_factory=RandomizationConfig)
    safety_clamp: SafetyClampConfig = Field(default_factory=SafetyClampConfig)

    @model_validator(mode="after")
    def _rates(self) -> EnvConfig:
        ratio = self.control_dt / self.sim_dt
        if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
            raise ValueError(f"control_dt ({self.control_dt}) must be a whole multiple of sim_dt ({self.sim_dt})")
        if self.randomization.latency[1] > self.control_dt:
            raise ValueError(f"randomization.latency high ({self.randomization.latency[1]}) exceeds control_dt")
        if self.mujoco.solref[0] < 2 * self.sim_dt - 1e-12:
            raise ValueError(f"mujoco.solref: the contact time constant {self.mujoco.solref[0]} s is below 2 x sim_dt "
                             f"({2 * self.sim_dt:g} s), which MuJoCo would silently raise to it")
        if self.payload_kg + self.randomization.payload_kg[1] > 40:
            raise ValueError(f"payload_kg ({self.payload_kg}) + randomization.payload_kg high "
                             f"({self.randomization.payload_kg[1]}) exceeds the 40 kg load test")
        if any(h < 1 for h in self.ref_horizon):
            raise ValueError(f"ref_horizon entries must be >= 1, got {self.ref_horizon}")
        return self

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.control_dt / self.sim_dt))

    @property
    def max_episode_length(self) -> int:
        """Time limit in control steps."""
        return int(round(self.episode_seconds / self.control_dt))

    def nominal_episodes(self) -> EnvConfig:
        """This section with the training-only episode shaping off: no clip switches, no rest or Stand starts,
        no pushes (what the evaluation and the zero-action hold run: one clip per episode, from RSI), and no
        payload curriculum: the whole payload range, as training ends with it."""
        dr = self.randomization
        if not (self.switch.enabled or self.start.rest or self.start.stand or dr.push.enabled
                or dr.payload_curriculum):
            return self
        return self.model_copy(update={
            "switch": self.switch.model_copy(update={"enabled": False}),
            "start": self.start.model_copy(update={"rest": 0.0, "stand": 0.0}),
            "randomization": dr.model_copy(update={"push": dr.push.model_copy(update={"enabled": False}),
                                                   "payload_from_env_steps": 0, "payload_ramp_env_steps": 0})})

    def to_dict(self) -> dict[str, Any]:
        """Plain data (rsl-rl's log writers store ``env_cfg.to_dict()``)."""
        return self.model_dump(mode="json")
