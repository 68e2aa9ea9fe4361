"""Bar charts of the ablation table, the analogues of the paper's Fig. 3–6 (PNG, matplotlib).

Each chart groups bars by gait, one bar per variant: Fig. 3 foot position error (Eq. 4), Fig. 4
joint velocity L2 (Eq. 5, mean with the peak as a thin marker), Fig. 5 foot slip (Eq. 6), Fig. 6
processing time per frame.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

FIGURES: dict[str, tuple[str, str, float]] = {
    # file stem: (column, y label, scale)
    "fig3_ee_pos_l2": ("ee_pos_l2", "EE_Pos_L2 [m]", 1.0),
    "fig4_joint_vel_l2": ("joint_vel_l2", "Joint_Vel_L2 [rad/s] (bar: mean, tick: peak)", 1.0),
    "fig5_foot_slip": ("foot_slip", "Foot_Slip [mm]", 1000.0),
    "fig6_processing_time": ("ms_per_frame", "processing time [ms/frame]", 1.0),
}


def bar_chart(table: pd.DataFrame, column: str, ylabel: str, path: Path, scale: float = 1.0,
              peak_column: str | None = None) -> Path:
    """One grouped bar chart of ``column`` (gaits × variants) written to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    gaits = list(dict.fromkeys(table["gait"]))
    variants = list(dict.fromkeys(table["variant"]))
    width = 0.8 / len(variants)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(gaits)), 3.6))
    x = np.arange(len(gaits))
    for k, v in enumerate(variants):
        sub = table[table["variant"] == v].set_index("gait").reindex(gaits)
        pos = x - 0.4 + width * (k + 0.5)
        ax.bar(pos, sub[column].to_numpy(float) * scale, width, label=v.upper().replace("CAR-", "CAR−"))
        if peak_column is not None and peak_column in sub:
            ax.plot(pos, sub[peak_column].to_numpy(float) * scale, "k_", markersize=6)
    ax.set_xticks(x, gaits)
    ax.set_ylabel(ylabel)
    ax.legend(fontsize=7, ncol=min(len(variants), 7), loc="upper center", bbox_to_anchor=(0.5, 1.18), frameon=False)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    from tiangou.paths import atomic_write

    try:
        with atomic_write(path) as tmp:  # whole or not at all; the temp name has no .png, so name the format
            fig.savefig(tmp, format="png", dpi=120)
    finally:
        plt.close(fig)
    return path


def ablation_figures(table: pd.DataFrame, out_dir: str | Path) -> list[Path]:
    """Fig. 3–6 analogues as PNG files under ``out_dir``; returns their paths. A table of several readings or
    rates gets one set per (reading, rate), named ``<fig>__<reading>_<rate>Hz.png``."""
    from tiangou.retarget.ablation import group_label, groups

    out = Path(out_dir)
    paths = []
    for values, sub in groups(table):
        suffix = f"__{group_label(values, '_', 'Hz')}" if values else ""
        for stem, (column, label, scale) in FIGURES.items():
            peak = "joint_vel_l2_peak" if column == "joint_vel_l2" else None
            paths.append(bar_chart(sub, column, label, out / f"{stem}{suffix}.png", scale, peak))
    return paths
