"""What the stage tasks return: the keys the flows read, one ``TypedDict`` per kind of result.

The results are plain JSON-able dicts (the stage store keeps them as JSON, and a cache hit gives them back
as they were stored), so these types describe that data rather than wrap it: a flow reads a stored result
through :func:`typing.cast` to its type, where it comes back from the store. A result may hold more keys
than its type names (a task spreads a summary into it); those are kept and stored as they are.
"""

from __future__ import annotations

from typing import Any, Literal, TypedDict

from typing_extensions import NotRequired


class RobotCard(TypedDict):
    """:func:`tasks.robots.robot_card`: the model card (``tiangou.robots.model_card``) and its stand check."""

    name: str
    mass_kg: float
    body_leg_ratio: float
    standing_height_m: float
    stand_check: dict[str, float]
    mlflow_run_id: str


class IngestResult(TypedDict):
    """:func:`tasks.ingest.ingest`: the ingested clip's path and its summary."""

    clip: str
    summary: dict[str, Any]


class RetargetRow(TypedDict):
    """:func:`tasks.retarget.retarget_cell`: one (gait, variant) cell's table row, its physical checks
    (``passed`` and the figures they judge), the retargeted clip's path and its run."""

    gait: str
    variant: str
    checks: dict[str, Any]
    clip: str
    mlflow_run_id: str
    ee_pos_l2_raw: float
    foot_slip: float
    joint_vel_l2: float
    video: NotRequired[str]


class TrainResult(TypedDict):
    """:func:`tasks.train.train_task`: the training summary (checkpoints, steps, time), curve and run."""

    checkpoint: str
    initial_checkpoint: NotRequired[str | None]
    env_steps: int
    seconds: float
    curve: Any
    log_dir: str
    mlflow_run_id: str


class PickResult(TypedDict):
    """:func:`tasks.pick.pick_task`: the checkpoint kept (its iteration and row), every walked row and the run."""

    checkpoint: str
    iteration: int
    rule: str
    best: dict[str, Any]
    rows: list[dict[str, Any]]
    seconds: float
    mlflow_run_id: str


class PolicyEvaluation(TypedDict):
    """:func:`tasks.train.evaluate_task`: the average return, per-clip figures (``clip.<name>.<figure>``) and run."""

    average_return: float
    mlflow_run_id: str


class RegisterResult(TypedDict):
    """:func:`tasks.train.export_task`: the exported files, the registered model version and the bundle."""

    registered_name: str
    version: str | int
    alias: str
    bundle: str
    bundle_sha256: str
    mlflow_run_id: str


class DeployResult(TypedDict):
    """:func:`tasks.deploy.deploy_task`: the push's record (``PushResult.to_dict`` and where it went)."""

    policy_id: str
    status: str
    seconds: float
    target: str
    sha256: str
    time: str
    mlflow_run_id: str
    alias_moved: str


class TrialResult(TypedDict):
    """:func:`tasks.train.train_and_evaluate`: a BO trial's objective, or why it failed."""

    average_return: float | None
    status: Literal["ok", "failed"]
    reason: str | None
    mlflow_run_id: str | None
    checkpoint: str | None
    env_steps: int
    learn_seconds: float
    metrics: dict[str, Any]
    untrained_return: NotRequired[float]


class BundleEvaluation(TypedDict):
    """:func:`tasks.evaluate.bundle_evaluation_task`: the key figures and summary of a policy's evaluation."""

    key: dict[str, float]
    summary: list[dict[str, Any]]
    mlflow_run_id: str
    version: str
    bundle_sha256: str
    figures: list[str]
    videos: list[str]
    video_wall_s: float
