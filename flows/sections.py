"""The flow-level configuration sections: ``run`` (every flow run), ``transfer`` (the end-to-end flow), and
the registration of those and of ``sweep`` and ``compare`` (models in the library, read by the flows only).

The library's loader (:mod:`tiangou.config`) knows only the stage sections; :func:`register_flow_sections`
adds these, and ``flows/__init__.py`` calls it, so any import of :mod:`flows` (the CLI, a flow) can load them.
"""

from __future__ import annotations

from pydantic import Field, field_validator, model_validator

from tiangou.config import Config, Section, register_section
from tiangou.evaluate.pick import PickConfig
from tiangou.render.settings import VideoSettings


class RunConfig(Section):
    """Settings shared by every stage of a flow run."""

    seed: int | None = Field(
        None, description="When set, the seed of every stage that has one (train.seed, bo.seed), unless that "
                          "section's own seed is given with --set; null: each section's seed as configured.")
    experiment_prefix: str = Field("tiangou", description="MLflow experiments are named '<prefix>-<flow>'.")
    log_artifacts: bool = Field(True, description="Log every artifact (clips, tables, plots, URDFs) to MLflow.")


class TransferConfig(Section):
    """Choices of the end-to-end transfer flow (source → retarget → ablation → BO → train → pick → register → evaluate → deploy)."""

    source: str = Field("mpc", description="'mpc': simulate the Go1 under MPC; else a Go1 log file to ingest.")
    train_gaits: list[str] = Field(default_factory=lambda: ["Trot"], description="Gaits whose retargeted clips train the policy.")
    variant: str = Field("car-jl", description="Retargeting variant of the training clips (car, car-jl, ik, ...).")
    ablation: bool = Field(True, description="Run the retargeting ablation (gaits x variants of retarget.ablation).")
    ppo_from: str = Field("baseline", description=(
        "The PPO configuration of the final training. baseline: the ppo section as it is; bo: the bo stage runs "
        "(or resumes: same configuration, same study file) the study of the bo section on the training clips, then "
        "the final training takes its best configuration h* (highest posterior mean); study:<name-or-path>: h* of a "
        "study already run, read from its file (<state>/bo/<name>-<hash>.json by study name, or a path), no trial "
        "run. The source is recorded on the train stage's run and the flow's run (ppo.source* and hstar.* tags)."))
    bo_gaits: list[str] | None = Field(None, description=(
        "Gaits whose retargeted clips the bo stage's trials train and are evaluated on, a subset of train_gaits "
        "(null: all of them, as the paper's BO on its training data). Beyond the paper: a study on a clip that a "
        "trial's short budget can learn (e.g. [Trot]) tells configurations apart where one over every clip at "
        "the same budget cannot (docs/training.md). The final training always takes every train_gaits clip. "
        "Recorded as the bo.gaits tag."))
    ppo_keep: list[str] = Field(default_factory=list, description=(
        "PPO fields (of the ppo section) that the final training keeps as the ppo section has them instead of "
        "taking h*'s value, with ppo_from bo or study:<ref>. Beyond the paper, whose final training takes h* "
        "whole. Example: [gamma] with ppo.gamma=0.99 keeps a 2 s horizon where a study at 1e5 env steps per "
        "trial prefers a short one (docs/training.md). Recorded as the ppo.kept tag."))
    optimise: bool = Field(False, description="The older switch for ppo_from: bo (true with ppo_from: baseline runs the bo stage).")
    register_policy: bool = Field(True, description="Export the final policy and register it (train.register_name, alias).")
    evaluate_policy: bool = Field(True, description="Evaluate the registered policy through the robot agent on the paper's "
                                                    "tests (section evaluate) and move 'champion' to it when it is better.")
    deploy: bool = Field(False, description="Push the registered policy to the robot agent at deploy.lcm_url "
                                            "(`tiangou robot-agent` must be running there) and alias it 'deployed'.")
    pick: PickConfig = Field(default_factory=PickConfig, description=(
        "The pick stage (beyond the paper): walk the final training's checkpoints through the robot agent and "
        "register the best instead of the last (tiangou.evaluate.pick)."))
    retarget_video: VideoSettings = Field(
        default_factory=VideoSettings,
        description="Videos of the retarget stage: per training gait, Go1 (source) beside Tiangou (retargeted) with "
                    "feet contacts (MLflow: the cell's videos/); enabled: false for none.")

    @field_validator("ppo_from")
    @classmethod
    def _known_source(cls, v: str) -> str:
        if v in ("baseline", "bo") or (v.startswith("study:") and v[len("study:"):].strip()):
            return v
        raise ValueError("expected baseline, bo or study:<name-or-path>")

    @model_validator(mode="after")
    def _bo_gaits_are_training_gaits(self) -> TransferConfig:
        if self.bo_gaits is not None:
            if not self.bo_gaits:
                raise ValueError("bo_gaits: expected null (every train_gaits clip) or at least one gait")
            stray = [g for g in self.bo_gaits if g not in self.train_gaits]
            if stray:
                raise ValueError(f"bo_gaits: {', '.join(stray)} not in train_gaits ({', '.join(self.train_gaits)}); "
                                 "the study's clips are a subset of the training clips")
            if len(set(self.bo_gaits)) != len(self.bo_gaits):
                raise ValueError(f"bo_gaits: a gait named twice in {self.bo_gaits}")
        return self

    @field_validator("ppo_keep")
    @classmethod
    def _known_ppo_fields(cls, v: list[str]) -> list[str]:
        from tiangou.learn import PPOConfig

        unknown = [k for k in v if k not in PPOConfig.model_fields]
        if unknown:
            raise ValueError(f"unknown PPO field(s) {', '.join(unknown)}; expected fields of the ppo section "
                             f"({', '.join(sorted(PPOConfig.model_fields))})")
        return v

    @property
    def ppo_source(self) -> str:
        """``baseline``, ``bo`` or ``study`` (``optimise: true`` reads as ``bo`` when ``ppo_from`` is the baseline)."""
        if self.ppo_from.startswith("study:"):
            return "study"
        return "bo" if self.ppo_from == "bo" or self.optimise else "baseline"

    @property
    def study_ref(self) -> str | None:
        """The study name or path of ``ppo_from: study:<ref>`` (None otherwise)."""
        return self.ppo_from[len("study:"):].strip() if self.ppo_from.startswith("study:") else None


def run_of(cfg: Config) -> RunConfig:
    """The ``run`` section of ``cfg``, typed (``cfg.run`` is a plain :class:`Section` to the type checker)."""
    sec = cfg.section("run")
    if not isinstance(sec, RunConfig):
        raise TypeError(f"section 'run' is a {type(sec).__name__}, expected RunConfig (is it registered elsewhere?)")
    return sec


def transfer_of(cfg: Config) -> TransferConfig:
    """The ``transfer`` section of ``cfg``, typed (``cfg.transfer`` is a plain :class:`Section` to the type checker)."""
    sec = cfg.section("transfer")
    if not isinstance(sec, TransferConfig):
        raise TypeError(f"section 'transfer' is a {type(sec).__name__}, expected TransferConfig "
                        "(is it registered elsewhere?)")
    return sec


#: section name -> "module:Class" of its model (the YAML file is conf/<name>.yaml); ``run.seed`` seeds the others
FLOW_SECTIONS: dict[str, str] = {
    "run": "flows.sections:RunConfig",
    "transfer": "flows.sections:TransferConfig",
    "sweep": "tiangou.sweep:SweepConfig",
    "compare": "tiangou.learn.compare:CompareConfig",
}


def register_flow_sections() -> None:
    """Add the flow-level sections to the configuration loader (idempotent)."""
    for name, target in FLOW_SECTIONS.items():
        register_section(name, target, seeds_sections=name == "run")
