"""Typed configuration of retargeting (``conf/retarget.yaml``) and the ablation's variants.

The five CAR components (paper §III-C) are switched by ``components``; a *variant* is a named
switch setting: ``ik`` (the baseline: all off), ``car`` (the ``components`` block as configured,
all on by default) and ``car-<c>`` (``car`` with component ``<c>`` off: ws, cc, hz, rs, jl).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field

from tiangou.config import Section
from tiangou.errors import ConfigError

#: short name of each component -> field of :class:`Components`
COMPONENT_KEYS: dict[str, str] = {
    "ws": "warm_start", "cc": "contact_consistency", "hz": "hybrid_z", "rs": "root_smoothing", "jl": "joint_lowpass",
}
#: the ablation's variants in the paper's order (Fig. 3–6)
VARIANTS: tuple[str, ...] = ("ik", "car", "car-ws", "car-cc", "car-hz", "car-rs", "car-jl")
#: the paper's six gaits
GAITS: tuple[str, ...] = ("Pace", "Trot", "Bound", "Canter", "Turn Left", "Turn Right")


class Components(Section):
    """The five CAR components (paper §III-C), each on or off."""

    warm_start: bool = Field(True, description="IK rest pose and start = previous frame's solution (§III-C-1).")
    contact_consistency: bool = Field(True, description="Lock stance feet's XY (Eq. 7).")
    hybrid_z: bool = Field(True, description="Hybrid Z-mapping of foot targets (Eq. 8).")
    root_smoothing: bool = Field(True, description="EMA of root position, slerp of orientation (Eq. 9).")
    joint_lowpass: bool = Field(True, description="EMA low-pass of joints (Eq. 10) and soft clipping to limits.")


class IKConfig(Section):
    """PyBullet IK settings (``backend``: which solver; the rest: its settings).

    ``exact``: the platform's solver (per-foot null-space IK, then an all-feet polish; residual < 1e-6 m on a
    reachable pose). ``genloco``: the paper's baseline "inspired by GenLoco's retargeting", as GenLoco and
    motion_imitation call PyBullet: one ``calculateInverseKinematics2`` call for the four feet with per-DoF
    damping ``genloco_damping``, joint limits and rest poses, at PyBullet's default iterations (20) and threshold
    (1e-4). See docs/retarget_readings.md.
    """

    backend: Literal["exact", "genloco"] = Field("exact", description="IK solver: exact (platform) | genloco (paper's baseline).")
    max_iterations: int = Field(200, ge=1, description="exact: maxNumIterations per PyBullet IK call.")
    residual_threshold: float = Field(1e-6, gt=0, description="exact: residualThreshold [m].")
    joint_damping: float = Field(0.1, ge=0, description="exact: jointDamping of every DoF.")
    refine: bool = Field(True, description="exact: polish the per-foot null-space solution with calculateInverseKinematics2.")
    genloco_damping: tuple[Annotated[float, Field(ge=0)], Annotated[float, Field(ge=0)], Annotated[float, Field(ge=0)]] = Field(
        (0.1, 0.05, 0.01), description="genloco: jointDamping per leg joint (abduction, hip, knee), GenLoco's values.")
    seed: Literal["rest", "previous"] = Field("rest", description=(
        "Where the solver starts: 'rest' (the rest pose: the default pose, or q_t-1 under warm start) or "
        "'previous' (always the previous frame's solution, as GenLoco's loop leaves its robot)."))
    zero_abduction: bool = Field(False, description="Set the abduction joints to 0 after the IK (as GenLoco does).")


class RSReading(Section):
    """How Eq. 9's constants are read."""

    weight: Literal["new", "previous"] = Field("new", description=(
        "'new': alpha/beta weight the new raw pose, as Eq. 9 is printed (p = (1-a) p_t-1 + a p_raw); "
        "'previous': they weight the previous smoothed value (p = a p_t-1 + (1-a) p_raw), the reading under which "
        "'smaller values ensure a quick response' holds."))


class JLReading(Section):
    """How Eq. 10's constant is read."""

    weight: Literal["new", "previous"] = Field("new", description=(
        "'new': eta weights the new IK solution, as Eq. 10 is printed; 'previous': it weights the previous "
        "filtered value (q = eta q_t-1 + (1-eta) q_IK)."))


class CCReading(Section):
    """Which previous position Eq. 7 locks a stance foot to."""

    reference: Literal["previous_target", "previous_fk"] = Field("previous_target", description=(
        "'previous_target': last frame's foot target (the lock holds the target exactly); 'previous_fk': last "
        "frame's forward-kinematics foot, Algorithm 1's prev_toe_fk."))


class HZReading(Section):
    """How Eq. 8 builds a stance foot's height."""

    mode: Literal["touchdown_height", "hip_increment"] = Field("touchdown_height", description=(
        "'touchdown_height': the ground-referenced height at touchdown, held; 'hip_increment': that height plus "
        "the change since touchdown of the paper's dz = z_src - z_src,hip (Eq. 8 as printed)."))


class MetricsConfig(Section):
    """How the paper's metrics (Eq. 4-6 in the paper's units) are measured."""

    slip_contact: Literal["source_height", "target_height", "source_flags"] = Field("source_height", description=(
        "Contact set of the paper's Eq. 6: 'source_height' (the source foot below contact_eps, CAR's stance), "
        "'target_height' (the retargeted foot sphere within contact_eps of the ground) or 'source_flags' (the "
        "source clip's contact flags), at t-1 and t."))


class ChecksConfig(Section):
    """Physical plausibility checks of a retargeted clip."""

    max_penetration: float = Field(0.01, ge=0, description="Deepest allowed foot-sphere penetration of the ground [m].")
    max_stance_gap: float = Field(0.03, ge=0, description=(
        "Largest allowed median gap between a stance foot's sphere and the ground [m] (stance: the source's "
        "flags); catches feet that never come down. 0.03 m is CAR's contact epsilon."))
    max_stance_slip_speed: float | None = Field(None, gt=0, description=(
        "Largest allowed mean horizontal speed of the feet in stance [m/s] (stance: the clip's contact flags, a "
        "foot counted between two stance frames); null: no such check (the measurement, stance_slip_speed_mps, "
        "is reported either way). Beyond the paper: CAR as printed fails it (its joint low-pass lags the stance "
        "feet, about 0.5 m/s on the forward trot), so it is off by default; set it where a body raised past the "
        "knee's reach may drag the stance feet (docs/feasibility.md)."))
    joint_tolerance: float = Field(1e-6, ge=0, description="Slack on joint limits [rad].")
    root_height_range: tuple[float, float] = Field((0.6, 1.3), description="Root height / standing height bounds.")


class ClosedLoopConfig(Section):
    """The closed-loop check: hold the clip under PD with zero action in the env (:mod:`tiangou.sim.hold_check`)."""

    enabled: bool = Field(True, description="Run it in the retarget stage (the env section's PD, limits, gravity offset).")
    starts: int = Field(8, ge=1, description="RSI starts (episodes run side by side).")
    seconds: float = Field(3.0, gt=0, description="Episode length [s].")
    min_ratio: float = Field(0.5, ge=0, description="Check: achieved / reference forward speed and yaw rate at least this.")
    max_drift: float = Field(0.15, ge=0, description="Check, for a clip that neither moves nor turns: drift below this [m/s].")
    min_survival_s: float = Field(1.0, ge=0, description="Check: episodes live this long on average [s] (or to their end).")


class DynamicsConfig(Section):
    """The dynamic checks of a retargeted clip: quasi-static joint torques (:mod:`tiangou.retarget.dynamics`)
    and the zero-action hold in the simulator."""

    enabled: bool = Field(True, description="Compute the torque check (and, with closed_loop.enabled, the hold).")
    stance: Literal["target_height", "source_flags"] = Field("target_height", description=(
        "Which feet carry the load: the target's foot sphere within contact_eps of the ground, or the source's flags."))
    contact_eps: float = Field(0.03, gt=0, description="target_height: a foot carries load within this of the ground [m].")
    mu: float = Field(0.8, gt=0, description="Friction coefficient of the stance QP's pyramid.")
    accel_window_s: float = Field(0.05, ge=0, description="Centre-of-mass acceleration averaged over this [s].")
    transmission: tuple[float, float, float] | None = Field(None, description=(
        "Servo-to-joint gear ratio per joint kind for these figures (null: the robot YAML's `transmission`)."))
    max_torque_ratio_p95: float = Field(1.0, gt=0, description="Check: every joint kind's p95 |torque| / limit within this.")
    gate: Literal["warn", "fail"] = Field("warn", description=(
        "What a failed dynamic check does in the transfer flow: warn (reported, training goes on) or fail (like the "
        "kinematic checks, the stage refuses the clip)."))
    closed_loop: ClosedLoopConfig = Field(default_factory=ClosedLoopConfig)


class TimingConfig(Section):
    """Feasibility: stretch each foot's stance within its gait cycle (:mod:`tiangou.retarget.feasibility`)."""

    enabled: bool = Field(False, description="Stretch stances (off: the source's timing, CAR as the paper has it).")
    duty: float = Field(0.7, gt=0, lt=1, description=(
        "Stance fraction of each foot's cycle after the warp (never shortened: a foot whose stance is longer keeps it)."))


class PostureConfig(Section):
    """Feasibility: raise the body within the kinematic range, so the knees' levers shorten."""

    enabled: bool = Field(False, description="Raise the body (off: the standing height of the default pose).")
    raise_m: float | Literal["auto"] = Field("auto", description=(
        "Height added to the target base [m], or auto: the smallest raise (steps of 0.01 m) that brings the "
        "2-leg static knee and hip torque within max_ratio, capped by max_raise_m."))
    max_ratio: float = Field(0.85, gt=0, description="auto: the 2-leg static torque ratio to reach.")
    max_raise_m: float = Field(0.10, ge=0, description="auto: never raise more than this [m].")
    inset_m: float = Field(0.0, ge=0, description=(
        "Feet this much closer to the body's midline [m] (Eq. 3's lateral offset reduced): Tiangou's feet stand "
        "0.08 m outside the abduction axes, so every newton they carry pulls on the abduction joints; 0.08 puts "
        "them under the axes."))


class SpeedConfig(Section):
    """Feasibility: play the source motion slower where no timing or posture fits."""

    mode: Literal["none", "scale", "cap", "froude"] = Field("none", description=(
        "none: the source's speed; scale: times `factor`; cap: at most `max_speed` [m/s]; froude: at most the speed "
        "at which the target's Froude number v²/(g L) (L: thigh + calf) reaches `max_froude`."))
    factor: float = Field(1.0, gt=0, le=1, description="scale: the speed factor (the clip plays 1/factor as long).")
    max_speed: float = Field(0.9, gt=0, description="cap: the largest mean speed [m/s].")
    max_froude: float = Field(0.15, gt=0, description="froude: the largest Froude number.")


class PivotConfig(Section):
    """Feasibility: a turn in place pivots about the body centre (with ``root_anchor: centre``)."""

    enabled: bool = Field(False, description="Remove a turn's mean heading-frame drift (off: the source's own).")
    min_yaw_rate: float = Field(0.3, ge=0, description="Only clips turning at least this fast on average [rad/s].")
    window_s: float = Field(1.0, gt=0, description="The drift removed is the centre's velocity averaged over this [s].")


class FeasibilityConfig(Section):
    """Feasibility-aware retargeting (beyond the paper; all off by default: CAR as printed). See docs/feasibility.md."""

    pivot: PivotConfig = Field(default_factory=PivotConfig)
    timing: TimingConfig = Field(default_factory=TimingConfig)
    posture: PostureConfig = Field(default_factory=PostureConfig)
    speed: SpeedConfig = Field(default_factory=SpeedConfig)


class AblationConfig(Section):
    """The ablation study: which gaits, which variants, how much source motion per gait."""

    gaits: list[str] = Field(default_factory=lambda: list(GAITS))
    variants: list[str] = Field(default_factory=lambda: list(VARIANTS))
    seconds: float = Field(4.0, gt=0, description="Seconds of source motion per gait.")
    source: str = Field("mpc", description="'mpc' (simulated Go1 under MPC) or a clip file with gait labels.")
    readings: list[str] = Field(default_factory=lambda: ["platform"], description=(
        "Readings of the paper's open equations to run: 'platform' (this configuration) or a preset name "
        "(conf/presets/<name>.yaml) whose retarget section is applied on top (e.g. paper_reading, paper_printed)."))
    rates: list[Annotated[float, Field(gt=0)]] = Field(default_factory=list, description=(
        "Source rates [Hz] the source is resampled to before retargeting (eta, alpha, beta are per-frame "
        "constants); empty: the source's own rate."))


class RetargetConfig(Section):
    """Retargeting settings (paper §III-B/C; constants as the paper states them)."""

    source: str = Field("go1", description="Source robot (name in conf/robots or a YAML path).")
    target: str = Field("tiangou", description="Target robot (name in conf/robots or a YAML path).")
    frame_stride: int = Field(1, ge=1, description="Use every k-th source frame (1: the source's own rate).")
    components: Components = Field(default_factory=Components)
    contact_eps: float = Field(0.03, gt=0, description="Stance when the source foot height z < eps [m] (Eq. 7, 8).")
    alpha: float = Field(0.18, gt=0, le=1, description="Root position EMA weight of the new frame (Eq. 9).")
    beta: float = Field(0.2, gt=0, le=1, description="Root orientation slerp fraction (Eq. 9).")
    eta: float = Field(0.12, gt=0, le=1, description="Joint EMA weight of the new IK solution (Eq. 10).")
    soft_clip_margin: float = Field(0.05, ge=0, description="Soft clipping starts this far inside a joint limit [rad].")
    leg_scale: float = Field(1.0, gt=0, description="Scale of the source leg vector in Eq. 3 (1: same step geometry).")
    root_anchor: Literal["root_point", "centre"] = Field("root_point", description=(
        "Which target point sits on the source's root: root_point (½(centre + head), Eq. 2 as printed: a turn in "
        "place pivots about a point ahead of the target's centre) or centre (the body centres coincide: turns "
        "pivot about the body)."))
    ik: IKConfig = Field(default_factory=IKConfig)
    rs: RSReading = Field(default_factory=RSReading)
    jl: JLReading = Field(default_factory=JLReading)
    cc: CCReading = Field(default_factory=CCReading)
    hz: HZReading = Field(default_factory=HZReading)
    metrics: MetricsConfig = Field(default_factory=MetricsConfig)
    checks: ChecksConfig = Field(default_factory=ChecksConfig)
    dynamics: DynamicsConfig = Field(default_factory=DynamicsConfig)
    feasibility: FeasibilityConfig = Field(default_factory=FeasibilityConfig)
    ablation: AblationConfig = Field(default_factory=AblationConfig)

    def components_of(self, variant: str) -> Components:
        """The component switches of ``variant`` (see module docstring); unknown names raise ConfigError."""
        if variant == "ik":
            return Components(**{f: False for f in COMPONENT_KEYS.values()})
        if variant == "car":
            return self.components.model_copy()
        if variant.startswith("car-") and variant[4:] in COMPONENT_KEYS:
            return self.components.model_copy(update={COMPONENT_KEYS[variant[4:]]: False})
        raise ConfigError(f"retarget: unknown variant {variant!r} (known: {', '.join(VARIANTS)})")
