"""Policy architectures side by side (paper §IV-B, Figs. 9–10, §IV-D): variants, the table, the figures.

A *variant* is a named set of ``ppo`` overrides on top of the resolved ``ppo`` section (section
``compare``, ``conf/compare.yaml``):

- ``baseline``: nothing changed (the paper's Tables I/II baseline MLP under the default config);
- ``bo``: the knobs Bayesian optimisation changed in the paper's Table III (actor and critic
  [512, 256], clip 0.1, batch 128; its rate, epochs, γ and λ equal the baseline's), or, with
  ``compare.bo_config``, the best configuration of a study of this platform (``best_config.json``
  of a ``tiangou bo`` run) or any ``ppo`` YAML;
- ``ddpm``: ``arch: ddpm``; ``transformer``: ``arch: transformer`` (:mod:`tiangou.learn.models`).

Every variant trains on the same clips with the same ``train`` section (budget, envs, seeds); the
comparison (:func:`comparison_rows`) then reads, per variant, the learning curve (mean episode
return, the Fig. 9 analogue; the total PPO loss ``surrogate + value_loss_coef·value −
entropy_coef·entropy``, the Fig. 10 analogue) and the deterministic evaluation.

Figures of the table (per seed, then mean over seeds):

- ``us_per_env_step``: training wall time per env step [µs] over the PPO iterations (rollouts and
  updates; the env's set-up and checkpoint writes are in ``train_seconds`` only), with its rollout part
  (``collect_us_per_env_step``: simulation + actor inference) and update part (``update_us_per_env_step``);
- ``cost_ratio``: ``us_per_env_step`` over the reference variant's (``compare.reference``), and
  ``update_cost_ratio`` the same for the update alone (the network's share: the paper's GPU
  simulator makes the networks most of the cost, this machine's CPU simulator does not);
- ``final_return``: mean episode return over the last ``tail`` fraction of iterations;
  ``return_fluctuation``: the RMS of iteration-to-iteration changes of the episode return over that
  tail (the paper's "frequent fluctuations"); ``final_total_loss`` and ``loss_fluctuation`` the same
  for the total loss;
- the evaluation's ``average_return``, ``survival_rate`` and ``joint_rmse_rad``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, ValidationError, field_validator

from tiangou.config import Section, read_yaml
from tiangou.errors import ConfigError
from tiangou.learn.config import PPOConfig

#: the paper's four (§IV-B); Table III's changes from the Tables I/II baseline for ``bo``
DEFAULT_VARIANTS: dict[str, dict[str, Any]] = {
    "baseline": {},
    "bo": {"actor_hidden_dims": [512, 256], "critic_hidden_dims": [512, 256], "clip_param": 0.1, "batch_size": 128},
    "ddpm": {"arch": "ddpm"},
    "transformer": {"arch": "transformer"},
}


class CompareConfig(Section):
    """Which variants ``tiangou compare`` trains, on what budget, and how the table is read."""

    archs: list[str] = Field(list(DEFAULT_VARIANTS), description="Variants to train, in order (keys of variants).")
    variants: dict[str, dict[str, Any]] = Field(
        DEFAULT_VARIANTS, description="name -> ppo overrides on top of the resolved ppo section.")
    bo_config: str | None = Field(None, description=(
        "File replacing the bo variant's overrides: a study's best_config.json (search-space factor names) "
        "or a ppo YAML (ppo field names). None: Table III's changes."))
    total_env_steps: int | None = Field(None, ge=1, description="Budget per variant (None: train.total_env_steps).")
    seeds: list[int] = Field([0], description="Each variant trains once per seed (train.seed); same seeds for all.")
    reference: str = Field("baseline", description="The variant cost ratios are relative to.")
    tail: float = Field(0.25, gt=0, le=1, description="Fraction of the last iterations read as 'final'.")
    export: bool = Field(True, description="Export each policy (TorchScript, ONNX, deploy bundle) and register it "
                                           "as <train.register_name>-<variant>.")

    @field_validator("seeds")
    @classmethod
    def _some_seed(cls, v: list[int]) -> list[int]:
        if not v or len(set(v)) != len(v):
            raise ValueError("seeds must be a non-empty list of distinct integers")
        return v


def bo_overrides(path: str | Path) -> dict[str, Any]:
    """The ``ppo`` overrides in a study's ``best_config.json`` (factor names) or a ``ppo`` YAML (field names)."""
    import json

    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"compare.bo_config: {p}: no such file (a best_config.json of a bo run, or a ppo YAML)")
    try:
        data = json.loads(p.read_text()) if p.suffix == ".json" else read_yaml(p)
    except ValueError as exc:
        raise ConfigError(f"compare.bo_config: {p}: not JSON ({exc})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"compare.bo_config: {p}: expected a mapping of ppo settings")
    fields = set(PPOConfig.model_fields)
    if set(data) <= fields:
        return data
    from tiangou.bo.space import PPO_FIELDS  # a study's factor names -> ppo fields

    unknown = set(data) - fields - set(PPO_FIELDS)
    if unknown:
        raise ConfigError(f"compare.bo_config: {p}: {', '.join(sorted(unknown))} set no ppo field "
                          f"(known: {', '.join(sorted(fields))})")
    return {PPO_FIELDS.get(k, k): v for k, v in data.items()}


def variant_ppo(base: PPOConfig, cfg: CompareConfig, name: str) -> PPOConfig:
    """The ``ppo`` section of variant ``name``: ``base`` with the variant's overrides, validated."""
    if name not in cfg.variants:
        raise ConfigError(f"compare: unknown variant {name!r} (known: {', '.join(cfg.variants)}; "
                          f"add one under compare.variants)")
    overrides = dict(cfg.variants[name])
    if name == "bo" and cfg.bo_config:
        overrides = bo_overrides(cfg.bo_config)
    data = base.model_dump(mode="json")
    for key, value in overrides.items():
        if isinstance(value, Mapping) and isinstance(data.get(key), dict):
            data[key] = {**data[key], **value}  # ddpm / transformer sub-sections merge
        else:
            data[key] = value
    try:
        return PPOConfig.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise ConfigError(f"compare.variants.{name}: ppo.{where}: {first['msg']} (got {first.get('input')!r})") from None


def total_loss(losses: Mapping[str, float], ppo: PPOConfig) -> float:
    """PPO's optimised loss: surrogate + value_loss_coef·value − entropy_coef·entropy (rsl-rl's ``loss``)."""
    return (float(losses.get("surrogate", 0.0)) + ppo.value_loss_coef * float(losses.get("value", 0.0))
            - ppo.entropy_coef * float(losses.get("entropy", 0.0)))


def with_total_loss(curve: Sequence[Mapping[str, Any]], ppo: PPOConfig) -> list[dict[str, Any]]:
    """The learning curve's rows with ``loss_total`` (:func:`total_loss` of their ``loss_*`` columns)."""
    out = []
    for row in curve:
        losses = {k[5:]: v for k, v in row.items() if k.startswith("loss_") and v is not None}
        out.append({**row, "loss_total": total_loss(losses, ppo)} if losses else dict(row))
    return out


def _tail(values: Sequence[float | None], tail: float) -> np.ndarray:
    v = np.array([np.nan if x is None else float(x) for x in values], dtype=float)
    if v.size == 0:
        return v
    return v[-max(1, int(np.ceil(tail * v.size))):]


def _fluctuation(values: np.ndarray) -> float | None:
    v = values[np.isfinite(values)]
    return float(np.sqrt(np.mean(np.square(np.diff(v))))) if v.size >= 2 else None


def _mean(values: np.ndarray) -> float | None:
    v = values[np.isfinite(values)]
    return float(v.mean()) if v.size else None


def run_figures(curve: Sequence[Mapping[str, Any]], ppo: PPOConfig, train_seconds: float, env_steps: int,
                evaluation: Mapping[str, Any], tail: float, parameters: int | None = None) -> dict[str, Any]:
    """The table's figures of one training run (one variant, one seed); see the module docstring."""
    curve = with_total_loss(curve, ppo)
    collect = sum(float(r.get("collect_s", 0.0)) for r in curve)
    update = sum(float(r.get("learn_s", 0.0)) for r in curve)
    steps = max(int(env_steps), 1)
    loop = collect + update if collect + update > 0 else float(train_seconds)  # rollouts + updates, not set-up
    returns = _tail([r.get("mean_return") for r in curve], tail)
    losses = _tail([r.get("loss_total") for r in curve], tail)
    out = {
        "arch": ppo.arch, "actor_parameters": parameters, "env_steps": int(env_steps),
        "train_seconds": float(train_seconds), "us_per_env_step": 1e6 * loop / steps,
        "collect_us_per_env_step": 1e6 * collect / steps, "update_us_per_env_step": 1e6 * update / steps,
        "final_return": _mean(returns), "return_fluctuation": _fluctuation(returns),
        "final_total_loss": _mean(losses), "loss_fluctuation": _fluctuation(losses),
    }
    for key in ("average_return", "survival_rate", "joint_rmse_rad"):
        if key in evaluation:
            out[key] = float(evaluation[key])
    return out


#: the columns of the table, in order
COLUMNS = ("variant", "arch", "seeds", "status", "diverged", "actor_parameters", "us_per_env_step", "collect_us_per_env_step",
           "update_us_per_env_step", "cost_ratio", "update_cost_ratio", "final_return", "return_fluctuation",
           "final_total_loss", "loss_fluctuation", "average_return", "survival_rate", "joint_rmse_rad")


def comparison_rows(runs: Mapping[str, Sequence[Mapping[str, Any]]], reference: str,
                    archs: Mapping[str, str] | None = None,
                    failed: Mapping[str, Sequence[str]] | None = None) -> list[dict[str, Any]]:
    """One row per variant (mean over its seeds' :func:`run_figures`), with cost ratios to ``reference``.

    ``failed``: per variant, why each diverged seed failed; a variant without a finished seed gets a row
    with ``status: diverged`` and no figures. ``archs`` names the arch of such a variant.
    """
    failed = failed or {}
    rows = []
    for name, per_seed in runs.items():
        arch = per_seed[0]["arch"] if per_seed else (archs or {}).get(name)
        row: dict[str, Any] = {"variant": name, "arch": arch, "seeds": len(per_seed),
                               "status": "ok" if per_seed else "diverged",
                               "actor_parameters": per_seed[0].get("actor_parameters") if per_seed else None}
        if failed.get(name):
            row["diverged"] = len(failed[name])
            row["reason"] = failed[name][0]
        for key in COLUMNS[6:]:
            vals = [r[key] for r in per_seed if r.get(key) is not None]
            if vals:
                row[key] = float(np.mean(vals))
                if len(vals) > 1:
                    row[f"{key}_sd"] = float(np.std(vals, ddof=1))
        rows.append(row)
    ref = next((r for r in rows if r["variant"] == reference and "us_per_env_step" in r), None)
    for row in rows:
        if ref is not None and "us_per_env_step" in row:
            row["cost_ratio"] = row["us_per_env_step"] / ref["us_per_env_step"]
            if ref.get("update_us_per_env_step"):
                row["update_cost_ratio"] = row["update_us_per_env_step"] / ref["update_us_per_env_step"]
    return rows


def curve_figure(curves: Mapping[str, Sequence[Sequence[Mapping[str, Any]]]], key: str, ylabel: str, title: str,
                 path: str | Path, log: bool = False) -> Path:
    """One line per variant and seed of ``key`` against env steps (Fig. 9: mean_return; Fig. 10: loss_total).

    log: a symmetric-log y axis (linear below 0.1), so a loss's first updates do not flatten its tail.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    from tiangou.paths import atomic_write

    fig, ax = plt.subplots(figsize=(7, 4))
    for i, (name, per_seed) in enumerate(curves.items()):
        for j, curve in enumerate(per_seed):
            x = [r["env_steps"] for r in curve if r.get(key) is not None]
            y = [r[key] for r in curve if r.get(key) is not None]
            ax.plot(x, y, color=f"C{i}", alpha=1.0 if j == 0 else 0.5, label=name if j == 0 else None)
    if log:
        ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("env steps")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    path = Path(path)
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
    return path
