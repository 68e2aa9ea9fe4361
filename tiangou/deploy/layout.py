"""The policy layout: the observation/action contract a deploy bundle carries (``deploy.json``'s ``layout``).

The bundle (:mod:`tiangou.deploy.bundle`) writes it as plain JSON, the push's manifest carries the same
JSON, and the robot agent (:mod:`tiangou.deploy.agent`) reads it through :class:`PolicyLayout`, so a
malformed one is refused with the field that is wrong. Fields that later bundles added have defaults
that read the bundles from before them as they were meant:

- ``history`` (the Transformer's observation window): absent means 1;
- ``safety`` (the command limits the policy was trained under, :class:`~tiangou.robots.safety.SafetyLimits`):
  absent means the bundle predates it; the agent then compares the old ``torque_limit`` field (the
  training env's PD torque clamp, which was the torque window too) with its own torque window and
  refuses the bundle if they differ; the rate limit was not recorded and is not checked.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from tiangou.errors import BundleLayoutError
from tiangou.robots.safety import SafetyLimits


class PolicyLayout(BaseModel):
    """What a policy reads and writes, and the conditions it was trained under (see module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    robot: str = Field(description="The robot it was trained for (conf/robots/<name>.yaml).")
    joints: list[str] = Field(description="The robot's 12 joint names, platform order.")
    obs_dim: int = Field(gt=0, description="One policy observation's size.")
    obs_layout: list[tuple[str, int]] = Field(description="The observation's blocks: (name, size) each.")
    ref_horizon: list[int] = Field(description="Future reference frames observed [control steps].")
    history: int = Field(1, description="Policy observations per input, oldest first (1: none before the Transformer).")
    num_actions: int = Field(description="Actions per step.")
    action_mode: Literal["offset", "absolute"] = Field(description="offset: reference + scale · a; absolute: a [rad].")
    action_scale: float = Field(description="Offset mode: radians per unit action.")
    action_clip: float = Field(gt=0, description="Actions are clipped to ±this.")
    gravity_offset: bool = Field(description="τ_static / Kp added to every target.")
    control_dt: float = Field(gt=0, description="Policy step [s].")
    kp: float = Field(gt=0, description="Training PD Kp [N·m/rad].")
    kd: float = Field(ge=0, description="Training PD Kd [N·m·s/rad].")
    torque_limit: float = Field(gt=0, description="The training env's PD torque clamp [N·m] (its largest joint's).")
    safety: SafetyLimits | None = Field(None, description="The command limits it was trained under (absent: "
                                                          "a bundle from before they were recorded).")

    @classmethod
    def parse(cls, data: Any, where: str = "layout") -> PolicyLayout:
        """Validate a layout's JSON; a malformed one raises :class:`BundleLayoutError` naming the field."""
        if isinstance(data, PolicyLayout):
            return data
        if not isinstance(data, dict):
            raise BundleLayoutError(f"{where}: expected a JSON object, got {type(data).__name__}")
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            problems = []
            for err in exc.errors():
                field = ".".join(str(p) for p in err["loc"]) or "(layout)"
                if err["type"] == "missing":
                    problems.append(f"incomplete layout: {field}: required field is missing")
                elif err["type"] == "extra_forbidden":
                    problems.append(f"malformed layout: {field}: unknown field")
                else:
                    problems.append(f"malformed layout: {field}: {err['msg']} (got {err.get('input')!r})")
            raise BundleLayoutError(f"{where}: " + "; ".join(problems)) from None

    def to_json(self) -> dict[str, Any]:
        """Plain JSON data, as ``deploy.json`` and the manifest carry it (an absent ``safety`` stays absent)."""
        return self.model_dump(mode="json", exclude_none=True)
