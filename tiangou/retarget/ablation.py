"""The ablation table: one row per (gait, variant), each metric and its change relative to IK and CAR.

Columns: ``gait``, ``variant``, the metrics of :mod:`tiangou.retarget.metrics`, the physical check
verdict ``checks_passed``, and for each metric m in :data:`METRICS` ``m_vs_ik_pct`` =
100·(m − m_IK)/m_IK and ``m_vs_car_pct`` = 100·(m − m_CAR)/m_CAR within the same gait (NaN when
the reference is missing or zero). :func:`summary` averages those percentages over the gaits, the
way the paper quotes "−37 % on average".
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

from tiangou.retarget.pipeline import RetargetResult

METRICS: tuple[str, ...] = ("ee_pos_l2", "ee_pos_l2_raw", "joint_vel_l2", "joint_vel_l2_peak", "foot_slip",
                            "ms_per_frame")


def cell_row(gait: str, result: RetargetResult) -> dict[str, Any]:
    """The table row of one retargeted gait."""
    return {"gait": gait, "variant": result.variant, **result.metrics, "checks_passed": bool(result.checks["passed"])}


def _relative(values: pd.Series, reference: pd.Series) -> pd.Series:
    ref = reference.where(reference.abs() > 1e-12)
    return 100.0 * (values - ref) / ref


def ablation_table(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The table of module docstring from rows of :func:`cell_row` (any order; sorted by gait then variant)."""
    df = pd.DataFrame(list(rows))
    gait_order = list(dict.fromkeys(df["gait"]))
    variant_order = list(dict.fromkeys(df["variant"]))
    for ref, tag in (("ik", "ik"), ("car", "car")):
        base = df[df["variant"] == ref].set_index("gait")
        for m in METRICS:
            if m not in df:
                continue
            reference = df["gait"].map(base[m]) if m in base else pd.Series(np.nan, index=df.index)
            df[f"{m}_vs_{tag}_pct"] = _relative(df[m], reference.astype(float))
    df["gait"] = pd.Categorical(df["gait"], gait_order, ordered=True)
    df["variant"] = pd.Categorical(df["variant"], variant_order, ordered=True)
    df = df.sort_values(["gait", "variant"]).reset_index(drop=True)
    df["gait"] = df["gait"].astype(str)
    df["variant"] = df["variant"].astype(str)
    return df


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per variant: the mean over gaits of every ``*_pct`` column (the paper's "on average")."""
    pct = [c for c in table.columns if c.endswith("_pct")]
    order = list(dict.fromkeys(table["variant"]))
    return table.groupby("variant", sort=False)[pct].mean().reindex(order)
