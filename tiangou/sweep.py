"""CAR parameter sweeps: one-at-a-time grids around the configured retargeting, and their table.

A sweep varies each named parameter of the ``retarget`` section over its grid while the others
keep their configured values (so a grid of k values over p parameters costs Σk cells per gait, not
Πk), retargets every gait with the chosen variant, and compares the metrics against the
unchanged configuration.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import pandas as pd
from pydantic import Field, field_validator

from tiangou.config import Section

#: retarget-section keys a sweep may vary (numbers the paper sets empirically)
SWEEPABLE = ("contact_eps", "alpha", "beta", "eta", "soft_clip_margin", "leg_scale")
METRICS = ("ee_pos_l2", "ee_pos_l2_raw", "joint_vel_l2", "joint_vel_l2_peak", "foot_slip", "paper_ee_pos_l2_mm",
           "paper_foot_slip_cum_mm")


class SweepConfig(Section):
    """The ``sweep`` section (conf/sweep.yaml)."""

    gaits: list[str] = Field(default_factory=lambda: ["Trot", "Pace"], description="Gaits retargeted at every grid point.")
    variant: str = Field("car", description="Retargeting variant swept.")
    grids: dict[str, list[float]] = Field(default_factory=dict, description="retarget key -> values to try.")

    @field_validator("grids")
    @classmethod
    def _known(cls, grids: dict[str, list[float]]) -> dict[str, list[float]]:
        for key, values in grids.items():
            if key not in SWEEPABLE:
                raise ValueError(f"{key}: not a sweepable retarget parameter (sweepable: {', '.join(SWEEPABLE)})")
            if not values:
                raise ValueError(f"{key}: empty grid")
        return grids


def grid_points(cfg: SweepConfig) -> list[tuple[str, float | None]]:
    """(parameter, value) pairs, the baseline first as (``"baseline"``, None)."""
    return [("baseline", None)] + [(k, float(v)) for k, vals in cfg.grids.items() for v in vals]


def sweep_table(rows: Iterable[Mapping[str, Any]]) -> pd.DataFrame:
    """Rows (parameter, value, gait, metrics...) with each metric's change [%] against the baseline."""
    df = pd.DataFrame(list(rows))
    base = df[df["parameter"] == "baseline"].set_index("gait")
    for m in METRICS:
        if m in df.columns:
            ref = df["gait"].map(base[m])
            df[f"{m}_vs_baseline_pct"] = 100.0 * (df[m] - ref) / ref.where(ref.abs() > 1e-12)
    return df.sort_values(["parameter", "value", "gait"], na_position="first").reset_index(drop=True)
