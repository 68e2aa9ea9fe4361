"""The ablation table: one row per (gait, variant), each metric and its change relative to IK and CAR.

Columns: ``reading`` and ``rate_hz`` (when the ablation runs several), ``gait``, ``variant``, the metrics of :mod:`tiangou.retarget.metrics`, the physical check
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

METRICS: tuple[str, ...] = ("ee_pos_l2", "ee_pos_l2_raw", "joint_vel_l2", "joint_vel_l2_peak", "joint_vel_l2_rms",
                            "foot_slip", "ms_per_frame", "paper_ee_pos_l2_mm", "paper_ee_pos_l2_raw_mm",
                            "paper_foot_slip_mm", "paper_foot_slip_cum_mm")


#: the dynamic figures a row carries when they were measured (:mod:`tiangou.retarget.dynamics`): CAR and IK are
#: compared on feasibility too
DYNAMIC_COLUMNS: tuple[str, ...] = (
    "torque_ratio_p95_abduction", "torque_ratio_p95_thigh", "torque_ratio_p95_calf", "torque_ratio_max_abduction",
    "torque_ratio_max_thigh", "torque_ratio_max_calf", "frames_over_limit", "two_feet_or_fewer",
    "zero_action_speed_ratio", "zero_action_yaw_ratio", "zero_action_survival_s")


#: the columns that, with ``gait``, identify a group of cells compared with each other (when present)
GROUP_KEYS: tuple[str, ...] = ("reading", "rate_hz")


def cell_row(gait: str, result: RetargetResult, **keys: Any) -> dict[str, Any]:
    """The table row of one retargeted gait; ``keys``: e.g. ``reading`` and ``rate_hz`` of the cell."""
    from tiangou.retarget.checks import dynamic_passed

    row = {**keys, "gait": gait, "variant": result.variant, **result.metrics,
           "checks_passed": bool(result.checks["passed"])}
    row.update({c: float(result.checks[c]) for c in DYNAMIC_COLUMNS if c in result.checks})
    dyn = dynamic_passed(result.checks)
    if dyn is not None:
        row["dynamic_checks_passed"] = dyn
    return row


def _relative(values: pd.Series, reference: pd.Series) -> pd.Series:
    ref = reference.where(reference.abs() > 1e-12)
    return 100.0 * (values - ref) / ref


def _order(df: pd.DataFrame, column: str) -> None:
    df[column] = pd.Categorical(df[column], list(dict.fromkeys(df[column])), ordered=True)


def ablation_table(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """The table of module docstring from rows of :func:`cell_row` (any order; sorted by reading, rate, gait
    then variant, each in order of first appearance). Changes are relative within the same reading, rate and
    gait."""
    df = pd.DataFrame(list(rows))
    keys = [k for k in GROUP_KEYS if k in df] + ["gait"]
    for ref, tag in (("ik", "ik"), ("car", "car")):
        base = df[df["variant"] == ref]
        for m in METRICS:
            if m not in df:
                continue
            if base.empty:
                reference = pd.Series(np.nan, index=df.index)
            else:
                lookup = base.drop_duplicates(keys).set_index(keys)[m]
                reference = pd.Series(lookup.reindex(pd.MultiIndex.from_frame(df[keys])).to_numpy(), index=df.index)
            df[f"{m}_vs_{tag}_pct"] = _relative(df[m], reference.astype(float))
    sort = [*keys, "variant"]
    kinds = {c: df[c].dtype for c in sort}
    for c in sort:
        _order(df, c)
    df = df.sort_values(sort).reset_index(drop=True)
    for c in sort:
        df[c] = df[c].astype(kinds[c])
    return df


def groups(table: pd.DataFrame) -> list[tuple[dict[str, Any], pd.DataFrame]]:
    """The table's (reading, rate) groups in order of appearance: (their :data:`GROUP_KEYS` values, rows); one
    group with no values when the table has no such columns."""
    keys = [k for k in GROUP_KEYS if k in table]
    if not keys:
        return [({}, table)]
    out = []
    for idx, sub in table.groupby(keys, sort=False):
        idx = idx if isinstance(idx, tuple) else (idx,)
        out.append((dict(zip(keys, idx, strict=True)), sub))
    return out


def group_label(values: Mapping[str, Any], sep: str = " @ ", hz: str = " Hz") -> str:
    """A group's name, e.g. ``paper_reading @ 60 Hz`` (``sep``, ``hz``: how parts and the rate's unit are written)."""
    return sep.join(f"{float(v):g}{hz}" if k == "rate_hz" else str(v) for k, v in values.items())


def summary(table: pd.DataFrame) -> pd.DataFrame:
    """Per variant (and reading and rate, when the table has them): the mean over gaits of every ``*_pct``
    column (the paper's "on average")."""
    pct = [c for c in table.columns if c.endswith("_pct")]
    keys = [k for k in GROUP_KEYS if k in table]
    if not keys:
        order = list(dict.fromkeys(table["variant"]))
        return table.groupby("variant", sort=False)[pct].mean().reindex(order)
    out = table.groupby([*keys, "variant"], sort=False)[pct].mean()
    out.index = [group_label(dict(zip([*keys, "variant"], idx, strict=True)), "/", "Hz") for idx in out.index]
    out.index.name = "variant"
    return out
