"""The ``evaluate`` section (``conf/evaluate.yaml``): the paper's real-world tests, in simulation (§IV-C).

- ``sequence``: the joystick sequence of Figs. 12–15, "forward–backward–turn–stand" (forward 0.9 m/s,
  backward −0.8 m/s, turning 1.0 rad/s), each segment a velocity command held for ``seconds``.
- ``mobility``: Fig. 16, full forward command without load and with ``payload_kg``; Fig. 17, the
  load put on mid-walk (height dip and recovery) and a long turn (yaw over time).
- ``robustness``: survival of a walk under lateral pushes, ground friction and trunk mass changes.
- ``paper``: the paper's figures each measured number is set beside, with ``tolerance``.
- ``video``: which walks are filmed, at what frame rate and size (:class:`EvaluationVideos`).
- ``backend`` / ``cross_check``: the simulator of the walks, and the others the joystick sequence is walked
  again in (sim-to-sim: the ``sim_to_sim`` table and summary rows).

Units: seconds, metres, radians, kilograms, newtons.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field, model_validator

from tiangou.config import Section
from tiangou.render.settings import VideoSettings

#: the simulators an evaluation walks in (``evaluate.backend``, ``evaluate.cross_check``)
EvalBackend = Literal["pybullet", "mujoco"]
EVAL_BACKENDS: tuple[EvalBackend, ...] = ("pybullet", "mujoco")
#: the walks the evaluation can film (``evaluate.video.walks``)
FilmedWalk = Literal["sequence", "load_mid_walk", "push", "cross_check"]
FILMED_WALKS: tuple[FilmedWalk, ...] = ("sequence", "load_mid_walk", "push", "cross_check")


class CommandSegment(Section):
    """One joystick command held for ``seconds``: forward speed ``vx`` [m/s], yaw rate ``yaw_rate`` [rad/s]
    (positive: to the left)."""

    name: str
    seconds: float = Field(gt=0)
    vx: float = 0.0
    yaw_rate: float = 0.0

    @model_validator(mode="after")
    def _one_axis(self) -> CommandSegment:
        if self.vx != 0 and self.yaw_rate != 0:
            raise ValueError(f"segment {self.name!r}: a joystick command is forward/backward or a turn, not both "
                             f"(vx={self.vx}, yaw_rate={self.yaw_rate})")
        return self

    @property
    def kind(self) -> str:
        """forward, backward, left, right or stand."""
        if self.vx > 0:
            return "forward"
        if self.vx < 0:
            return "backward"
        if self.yaw_rate > 0:
            return "left"
        if self.yaw_rate < 0:
            return "right"
        return "stand"


def _paper_sequence() -> list[CommandSegment]:
    return [CommandSegment(name="forward", seconds=5.0, vx=0.9), CommandSegment(name="backward", seconds=5.0, vx=-0.8),
            CommandSegment(name="turn", seconds=5.0, yaw_rate=1.0), CommandSegment(name="stand", seconds=3.0)]


class MobilityConfig(Section):
    """Fig. 16 (speed without and with load) and Fig. 17 (loading mid-walk, a long turn)."""

    enabled: bool = True
    seconds: float = Field(8.0, gt=0, description="Length of each mobility walk at full forward command [s].")
    payload_kg: float = Field(40.0, ge=0, description="The load [kg] (paper: 40).")
    load_at_s: float = Field(3.0, ge=0, description="Fig. 17: the load goes on this long into the walk [s].")
    turn_seconds: float = Field(8.0, gt=0, description="Fig. 17: length of the turn at full yaw command [s].")
    speed_window_s: float = Field(0.5, gt=0, description="Speeds are averaged over this window before the maximum is taken [s].")


class RobustnessConfig(Section):
    """Survival of a forward walk under disturbances, one condition at a time."""

    enabled: bool = True
    seconds: float = Field(6.0, gt=0, description="Length of each walk [s].")
    push_newtons: list[float] = Field(default_factory=lambda: [100.0, 200.0, 400.0],
                                      description="Lateral pushes at the trunk (each a separate walk) [N].")
    push_at_s: float = Field(2.0, ge=0, description="When the push starts [s].")
    push_duration_s: float = Field(0.2, gt=0, description="How long it lasts [s].")
    friction: list[float] = Field(default_factory=lambda: [0.5, 0.75, 1.0, 1.25], description="Ground friction values.")
    mass_scale: list[float] = Field(default_factory=lambda: [0.9, 1.1], description="Trunk mass multipliers (±10 %).")


#: the joystick commands a switch walk goes between (``evaluate.switches.pairs``)
SwitchAction = Literal["forward", "backward", "left", "right"]


def _default_switches() -> list[tuple[SwitchAction, SwitchAction]]:
    return [("forward", "backward"), ("backward", "forward"), ("forward", "left")]


class SwitchesConfig(Section):
    """Command switches at points spread over the gait cycle (beyond the paper). The sequence switches at one
    point of the cycle; a joystick at any. Each pair ``(first, second)`` is walked ``count`` times. Each walk
    plays the first command for ``first_s``, ``first_s + step_s``, ... seconds, then the second for ``after_s``.
    A switch **held** when the robot did not fall, its base stayed at ``min_height_m`` or above from the switch
    on, and after the second command's first ``settle_s`` it moved in the commanded direction at ``min_fraction``
    of the command or more (forward speed for forward/backward, yaw rate for a turn). Full stick:
    ``deploy.agent.joystick``'s speeds."""

    enabled: bool = True
    pairs: list[tuple[SwitchAction, SwitchAction]] = Field(
        default_factory=_default_switches,
        description="(first, second) joystick commands; each pair is walked count times.")
    count: int = Field(6, ge=1, description="Switch times per pair.")
    first_s: float = Field(2.0, gt=0, description="The first command's shortest length [s]: the earliest switch.")
    step_s: float = Field(0.08, gt=0, description="Between switch times [s] (the agent ticks every 0.02 s).")
    after_s: float = Field(5.0, gt=0, description="How long the second command plays [s].")
    settle_s: float = Field(2.0, ge=0, description="The second command's speed is averaged after this long [s].")
    min_height_m: float = Field(0.35, gt=0, description="The base height a held switch stays at or above [m].")
    min_fraction: float = Field(0.5, gt=0, le=1, description="The share of the commanded speed a held switch reaches.")

    @model_validator(mode="after")
    def _pairs(self) -> SwitchesConfig:
        for n, (a, b) in enumerate(self.pairs):
            if a == b:
                raise ValueError(f"pairs[{n}]: a switch goes between two different commands, got ({a}, {b})")
        if self.settle_s >= self.after_s:
            raise ValueError(f"settle_s ({self.settle_s}) must be under after_s ({self.after_s})")
        return self

    def times(self) -> list[float]:
        """The first command's lengths [s], one per switch walk of a pair."""
        return [round(self.first_s + k * self.step_s, 6) for k in range(self.count)]


class EvaluationVideos(VideoSettings):
    """Videos of the evaluation's walks (:mod:`tiangou.render`): ``sequence`` (Tiangou beside Go1 under the
    MPC), ``load_mid_walk`` (the load put on), ``push`` (the strongest push of ``robustness``),
    ``cross_check`` (the sequence again, filmed in each cross-check simulator)."""

    walks: list[FilmedWalk] = Field(
        default_factory=lambda: list(FILMED_WALKS), description="Which walks are filmed ([]: none).")


class PaperFigures(Section):
    """The paper's numbers (§IV-C) the report sets beside each measurement."""

    forward_mps: float = Field(1.1, description="Tiangou's forward speed under a 0.9 m/s command (Fig. 12).")
    backward_mps: float = Field(-0.8, description="Tiangou's backward speed under a -0.8 m/s command (Fig. 12).")
    turn_radps: tuple[float, float] = Field((0.6, 0.7), description="Tiangou's yaw rate under 1.0 rad/s (Fig. 13).")
    go1_forward_mps: float = Field(0.8, description="Go1's forward speed (Fig. 12).")
    go1_turn_radps: float = Field(0.8, description="Go1's yaw rate (Fig. 13).")
    no_load_peak_mps: float = Field(1.233, description="Peak speed without load (Fig. 16).")
    load_peak_mps: float = Field(0.719, description="Peak speed with 40 kg (Fig. 16).")
    height_m: tuple[float, float, float] = Field((0.50, 0.39, 0.42), description="Height before, at the dip, recovered (Fig. 17).")
    fr_hip_peak_torque_nm: tuple[float, float] = Field((5.0, 2.0), description="FR-hip peak torque, Tiangou and Go1 (Fig. 14).")


class EvaluateConfig(Section):
    """The evaluation of a registered policy (module docstring); defaults in ``conf/evaluate.yaml``."""

    sequence: list[CommandSegment] = Field(default_factory=_paper_sequence, description="Figs. 12-15: the joystick sequence.")
    start_s: float = Field(3.0, ge=0, description="Standing start before the sequence: the agent's ramp, then the policy [s].")
    settle_s: float = Field(1.0, ge=0, description="Speeds of a segment are averaged after its first settle_s [s].")
    tolerance: float = Field(0.25, gt=0, description="A command is tracked when |achieved - commanded| <= tolerance * |commanded|.")
    stand_tolerance: float = Field(0.15, gt=0, description="Stand: mean speed under this [m/s] (and yaw rate under it [rad/s]).")
    transport: Literal["lockstep", "lcm"] = Field(
        "lockstep", description="lockstep: agent and simulated robot in one process over memq:// (repeatable); "
                                "lcm: the same two programs over the deploy section's lcm_url, in real time.")
    backend: EvalBackend = Field(
        "pybullet", description="The simulator every walk runs in (tiangou.sim.backends): pybullet, the reference, or mujoco.")
    cross_check: list[EvalBackend] = Field(
        default_factory=lambda: list(EVAL_BACKENDS),
        description="Sim-to-sim: the joystick sequence is walked again in each of these simulators other than `backend`, "
                    "and the report sets them side by side (a policy that only walks in one simulator is caught "
                    "before a robot); [] for none.")
    go1: bool = Field(True, description="Run Go1 under the platform's MPC on the same sequence (Figs. 12-15).")
    joints: dict[str, str] = Field(
        default_factory=lambda: {"tiangou": "FR_extension_joint", "go1": "FR_hip_joint"},
        description="The paper's 'FR-Hip' joint per robot (Fig. 14), looked up by name. The paper's word is read as "
                    "the FR abduction joint (Go1's FR_hip_joint; Tiangou's FR_extension_joint); set FR_thigh_joint "
                    "to read it as the hip's pitch joint instead.")
    mobility: MobilityConfig = Field(default_factory=MobilityConfig)
    robustness: RobustnessConfig = Field(default_factory=RobustnessConfig)
    switches: SwitchesConfig = Field(default_factory=SwitchesConfig)
    paper: PaperFigures = Field(default_factory=PaperFigures)
    video: EvaluationVideos = Field(default_factory=EvaluationVideos)
    learning_runs: dict[str, str] = Field(
        default_factory=dict, description="Figs. 9-10: label -> MLflow run id of a training run whose reward and loss curves "
                                          "the report draws (e.g. {baseline: RUN, BO: RUN}); empty: the candidate's own "
                                          "training run (labelled BO-chosen when its flow ran the bo stage).")
    compare_with: str | None = Field("champion", description="Alias the candidate is compared with (null: no comparison).")
    promote_alias: str = Field("champion", description="Alias moved to the candidate when it is better.")

    @model_validator(mode="after")
    def _sequence(self) -> EvaluateConfig:
        if not self.sequence:
            raise ValueError("sequence: at least one segment")
        names = [s.name for s in self.sequence]
        if len(set(names)) != len(names):
            raise ValueError(f"sequence: segment names must be unique, got {names}")
        return self

    @property
    def sequence_seconds(self) -> float:
        return sum(s.seconds for s in self.sequence)
