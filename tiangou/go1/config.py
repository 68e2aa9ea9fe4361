"""The ``gaits`` section (``conf/gaits.yaml``): physics, MPC, swing and the gait programme of the simulated Go1.

A gait is a periodic contact schedule: leg ``i`` (FR, FL, RR, RL) is in stance while
``(phase - offsets[i]) mod 1 < duty``, with ``phase = t / period mod 1``. ``offsets`` are therefore
each leg's touchdown phase. The programme (``sequence``) runs the named gaits in order, each for
``seconds`` (rounded up to whole gait cycles) at its body-frame command.
"""

from __future__ import annotations

from pydantic import Field, field_validator, model_validator

from tiangou.config import Section


class GaitSpec(Section):
    """One gait: contact schedule and the command it is run at."""

    period: float = Field(0.36, gt=0.05, description="Gait cycle [s].")
    duty: float = Field(0.5, gt=0, le=1, description="Stance fraction of the cycle per leg (1 = stand).")
    offsets: tuple[float, float, float, float] = Field((0.0, 0.5, 0.5, 0.0), description="Touchdown phase per leg FR, FL, RR, RL [cycles].")
    vx: float = Field(0.0, description="Forward speed command in the body frame [m/s].")
    vy: float = Field(0.0, description="Lateral speed command in the body frame [m/s].")
    yaw_rate: float = Field(0.0, description="Yaw-rate command [rad/s] (positive turns left).")
    seconds: float = Field(8.0, gt=0, description="Duration in the programme [s] (rounded up to whole cycles).")
    swing_height: float | None = Field(None, gt=0, description="Foot clearance [m]; default swing.height.")
    body_height: float | None = Field(None, gt=0.1, description="Base height reference [m]; default mpc.body_height.")

    @field_validator("offsets")
    @classmethod
    def _in_cycle(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if any(not 0.0 <= o < 1.0 for o in v):
            raise ValueError("offsets must lie in [0, 1)")
        return v


class PhysicsConfig(Section):
    """PyBullet stepping and logging."""

    hz: float = Field(500.0, ge=200, le=2000, description="Physics and leg-control rate [Hz].")
    log_hz: float = Field(100.0, gt=0, description="Rate of the written log [Hz] (divides hz).")
    friction: float = Field(0.8, gt=0, description="Ground/foot lateral friction coefficient.")
    contact_threshold: float = Field(5.0, ge=0, description="Normal force [N] above which a foot counts as in contact.")
    ramp_s: float = Field(0.6, ge=0, description="Commands blend linearly to a new gait's over this time [s].")


class MPCConfig(Section):
    """Convex MPC on the single-rigid-body model (Di Carlo et al. 2018)."""

    horizon: int = Field(10, ge=2, le=30, description="Prediction steps.")
    dt: float = Field(0.03, gt=0.005, le=0.06, description="Prediction step [s].")
    solve_every: float = Field(0.01, gt=0, description="Re-solve period [s] (forces held in between).")
    body_height: float = Field(0.28, gt=0.1, description="Base height reference [m].")
    mu: float = Field(0.6, gt=0, description="Friction coefficient used in the cone constraints.")
    fz_max: float = Field(160.0, gt=0, description="Normal-force upper bound per stance foot [N].")
    fz_min: float = Field(0.0, ge=0, description="Normal-force lower bound per stance foot [N].")
    weights: tuple[float, ...] = Field((1.0, 1.0, 10.0, 2.0, 2.0, 50.0, 0.0, 0.0, 0.3, 0.2, 0.2, 0.1, 0.0),
                                       description="State weights: roll pitch yaw, x y z, wx wy wz, vx vy vz, g.")
    force_weight: float = Field(4e-5, gt=0, description="Weight on squared foot forces [1/N²].")
    integral_gain: tuple[float, float, float] = Field(
        (2.0, 2.0, 2.0), description="Integral reference correction on roll, pitch, height [1/s] (0 = off).")
    integral_limit: tuple[float, float, float] = Field(
        (0.1, 0.1, 0.06), description="Clamp of the roll [rad], pitch [rad], height [m] reference corrections.")

    @field_validator("weights")
    @classmethod
    def _thirteen(cls, v: tuple[float, ...]) -> tuple[float, ...]:
        if len(v) != 13:
            raise ValueError(f"expected 13 state weights, got {len(v)}")
        return v


class SwingConfig(Section):
    """Raibert foot placement, clearance trajectory and joint PD of swing legs."""

    height: float = Field(0.08, gt=0, description="Default foot clearance at mid-swing [m].")
    k_velocity: float = Field(0.03, ge=0, description="Raibert velocity-error gain [s].")
    kp: float = Field(60.0, gt=0, description="Swing joint stiffness [N·m/rad].")
    kd: float = Field(1.5, ge=0, description="Swing joint damping [N·m·s/rad].")
    stance_kd: float = Field(0.5, ge=0, description="Joint damping added in stance [N·m·s/rad].")
    hold_kp: float = Field(300.0, ge=0, description="Stance foot horizontal hold stiffness about its touchdown point [N/m].")
    hold_kd: float = Field(4.0, ge=0, description="Stance foot horizontal damping of its sliding velocity [N·s/m].")
    early_contact: float = Field(0.75, gt=0, le=1, description="Swing fraction after which a touching foot switches to stance.")


class GaitsConfig(Section):
    """Everything the simulated Go1 needs: gaits, programme, physics, MPC and swing settings."""

    gaits: dict[str, GaitSpec]
    sequence: list[str] = Field(description="Gait names in the order they are run.")
    physics: PhysicsConfig = Field(default_factory=PhysicsConfig)
    mpc: MPCConfig = Field(default_factory=MPCConfig)
    swing: SwingConfig = Field(default_factory=SwingConfig)
    seconds: float | None = Field(None, gt=0, description="If set, every gait runs this long [s] instead of its own.")
    start_stand_s: float = Field(0.5, ge=0, description="Settling stand before the programme [s] (labelled Stand).")

    @model_validator(mode="after")
    def _known(self) -> GaitsConfig:
        unknown = [g for g in self.sequence if g not in self.gaits]
        if unknown:
            raise ValueError(f"sequence names unknown gait(s) {unknown} (known: {sorted(self.gaits)})")
        return self
