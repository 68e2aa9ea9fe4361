"""The transfer flow's state: what each stage gave, read by the stages after it, top to bottom.

Each stage of :mod:`flows.transfer` takes the :class:`TransferState` and its :class:`StageMode`, and sets its
own field (``state.retarget``, ``state.train`` ...) to its result: the stored JSON of its tasks, typed by
:mod:`tasks.results`, or what the stage built from them (:class:`SourceResult`, :class:`RetargetResult` ...).
A stage that did not run leaves its field None; a later stage that needs it asks :meth:`TransferState.need`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, TypedDict, TypeVar

from typing_extensions import NotRequired

from tasks.results import (
    DeployResult,
    PickResult,
    PolicyEvaluation,
    RegisterResult,
    RetargetRow,
    RobotCard,
    TrainResult,
)
from tiangou.errors import ConfigError
from tiangou.learn.config import PPOConfig, TrainConfig
from tiangou.sim.config import EnvConfig

T = TypeVar("T")


class StageMode(TypedDict):
    """How a stage runs its tasks (:func:`flows.stage_runner.run_stage`'s keywords)."""

    refresh: bool  #: rerun regardless of the cache
    require_cached: bool  #: an upstream stage of ``tiangou stage``: it must come from the cache


class SourceResult(TypedDict):
    """The source stage: the Go1 clip (simulated or ingested) and the gaits it holds."""

    clip: str
    gaits: list[str]


class RetargetResult(TypedDict):
    """The retarget stage: the training clips (one per ``transfer.train_gaits``) and their cells' rows."""

    clips: list[str]
    rows: list[RetargetRow]


class StudyBest(TypedDict):
    """h* of a study (:func:`flows.bo.study_best`): the trial that observed it, its posterior mean, the counts."""

    study: str
    file: str
    config: dict[str, Any]
    ppo: dict[str, Any]
    trial: int | None
    value: float | None
    average_return: float | None
    posterior_mean: float
    complete: int
    failed: int
    trials: int


class BoResult(TypedDict):
    """The bo stage: the ``--set`` overrides of the final training (none for the baseline) and their source."""

    overrides: list[str]
    source: str
    summary: NotRequired[dict[str, Any] | None]
    best: NotRequired[StudyBest]


class EvaluateResult(TypedDict):
    """The evaluate stage: the trained (and untrained) policy in the env; the registered one through the agent."""

    trained: PolicyEvaluation
    untrained: PolicyEvaluation | None
    policy: NotRequired[dict[str, Any]]


@dataclass(frozen=True)
class TrainSections:
    """The sections and clips of the final training (h* of the bo stage when it ran), as the tasks take them."""

    ppo: PPOConfig
    train: TrainConfig
    env: EnvConfig
    clips: list[str]


@dataclass
class TransferState:
    """What the flow knows (its run, preset and overrides) and what each stage gave, in pipeline order."""

    experiment: str
    parent_run_id: str
    preset: str | None
    overrides: list[str]
    robots: list[RobotCard] | None = None
    source: SourceResult | None = None
    retarget: RetargetResult | None = None
    ablation: dict[str, Any] | None = None
    bo: BoResult | None = None
    train: TrainResult | None = None
    pick: PickResult | None = None
    register: RegisterResult | None = None
    evaluate: EvaluateResult | None = None
    deploy: DeployResult | None = None
    #: the ``ppo.source*`` / ``hstar.*`` tags the bo stage chose (None: it has not run)
    ppo_source: dict[str, Any] | None = None
    #: resolved once, by the first stage that trains or reads the training (flows.transfer._train_sections)
    train_sections: TrainSections | None = field(default=None, repr=False)

    def need(self, value: T | None, stage: str) -> T:
        """``value`` (a stage's field), or :class:`ConfigError` naming ``stage`` when it has not run."""
        if value is None:
            raise ConfigError(f"stage {stage!r} has no result in this run (it comes before the one asking)")
        return value
