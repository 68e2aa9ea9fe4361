"""The ``transfer`` section: what the end-to-end flow runs, and on what."""

from __future__ import annotations

from pydantic import Field

from tiangou.config import Section
from tiangou.render.settings import VideoSettings


class TransferConfig(Section):
    """Choices of the end-to-end transfer flow (source → retarget → ablation → BO → train → register → evaluate → deploy)."""

    source: str = Field("mpc", description="'mpc': simulate the Go1 under MPC; else a Go1 log file to ingest.")
    train_gaits: list[str] = Field(default_factory=lambda: ["Trot"], description="Gaits whose retargeted clips train the policy.")
    variant: str = Field("car-jl", description="Retargeting variant of the training clips (car, car-jl, ik, ...).")
    ablation: bool = Field(True, description="Run the retargeting ablation (gaits x variants of retarget.ablation).")
    optimise: bool = Field(False, description="Tune PPO by Bayesian optimisation (bo section) before the final training.")
    register_policy: bool = Field(True, description="Export the final policy and register it (train.register_name, alias).")
    evaluate_policy: bool = Field(True, description="Evaluate the registered policy through the robot agent on the paper's "
                                                    "tests (section evaluate) and move 'champion' to it when it is better.")
    deploy: bool = Field(False, description="Push the registered policy to the robot agent at deploy.lcm_url "
                                            "(`tiangou robot-agent` must be running there) and alias it 'deployed'.")
    retarget_video: VideoSettings = Field(
        default_factory=VideoSettings,
        description="Videos of the retarget stage: per training gait, Go1 (source) beside Tiangou (retargeted) with "
                    "feet contacts (MLflow: the cell's videos/); enabled: false for none.")
