"""Typed configuration of retargeting (``conf/retarget.yaml``) and the ablation's variants.

The five CAR components (paper §III-C) are switched by ``components``; a *variant* is a named
switch setting: ``ik`` (the baseline: all off), ``car`` (the ``components`` block as configured,
all on by default) and ``car-<c>`` (``car`` with component ``<c>`` off: ws, cc, hz, rs, jl).
"""

from __future__ import annotations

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
    """PyBullet IK settings. PyBullet's defaults (20 iterations, 1e-4) leave ~1 cm of residual."""

    max_iterations: int = Field(200, ge=1, description="maxNumIterations per PyBullet IK call.")
    residual_threshold: float = Field(1e-6, gt=0, description="residualThreshold [m].")
    joint_damping: float = Field(0.1, ge=0, description="jointDamping of every DoF.")
    refine: bool = Field(True, description="Polish the per-foot null-space solution with calculateInverseKinematics2.")


class ChecksConfig(Section):
    """Physical plausibility checks of a retargeted clip."""

    max_penetration: float = Field(0.01, ge=0, description="Deepest allowed foot-sphere penetration of the ground [m].")
    max_stance_gap: float = Field(0.03, ge=0, description=(
        "Largest allowed median gap between a stance foot's sphere and the ground [m] (stance: the source's "
        "flags); catches feet that never come down. 0.03 m is CAR's contact epsilon."))
    joint_tolerance: float = Field(1e-6, ge=0, description="Slack on joint limits [rad].")
    root_height_range: tuple[float, float] = Field((0.6, 1.3), description="Root height / standing height bounds.")


class AblationConfig(Section):
    """The ablation study: which gaits, which variants, how much source motion per gait."""

    gaits: list[str] = Field(default_factory=lambda: list(GAITS))
    variants: list[str] = Field(default_factory=lambda: list(VARIANTS))
    seconds: float = Field(4.0, gt=0, description="Seconds of source motion per gait.")
    source: str = Field("mpc", description="'mpc' (simulated Go1 under MPC) or a clip file with gait labels.")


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
    ik: IKConfig = Field(default_factory=IKConfig)
    checks: ChecksConfig = Field(default_factory=ChecksConfig)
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
