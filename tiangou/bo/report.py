"""Figures and tables of a study: Fig. 7 (convergence), Fig. 8 (sampling frequency), posterior table."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a display (flows run headless and on Dask workers)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from tiangou.bo.study import Study  # noqa: E402
from tiangou.paths import atomic_write  # noqa: E402


def convergence_plot(study: Study, path: str | Path) -> Path:
    """Fig. 7: per-trial score (blue) and the best-so-far (red dashed) against the trial number.

    Failed trials are marked with a grey × at the bottom of the axis."""
    path = Path(path)
    done = [t for t in study.trials if t.status != "pending"]
    x = np.array([t.id + 1 for t in done if t.status == "complete"])
    y = np.array([t.value for t in done if t.status == "complete"])
    fig, ax = plt.subplots(figsize=(7, 4))
    if len(y):
        ax.plot(x, y, "o-", color="tab:blue", lw=1.2, ms=4, label="per-trial score")
        ax.plot(x, np.maximum.accumulate(y), "--", color="tab:red", lw=1.8, label="best so far")
        k = int(np.argmax(y))
        ax.annotate(f"{y[k]:.3f} (trial {x[k]})", (x[k], y[k]), textcoords="offset points", xytext=(5, 8))
    failed = [t.id + 1 for t in done if t.status == "failed"]
    if failed:
        lo = ax.get_ylim()[0]
        ax.plot(failed, [lo] * len(failed), "x", color="grey", label="failed")
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.margins(y=0.15)  # room for the annotation of the best trial
    ax.set_xlabel("trial")
    ax.set_ylabel("average return")
    ax.set_title(f"BO convergence ({study.mode}, {len(x)} trials complete)")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right")
    fig.tight_layout()
    _save_png(fig, path)
    return path


def _save_png(fig, path: Path) -> None:
    """Write ``fig`` to ``path`` whole or not at all (the format is named: the temp file's suffix is not .png)."""
    try:
        with atomic_write(path) as tmp:
            fig.savefig(tmp, format="png", dpi=120)
    finally:
        plt.close(fig)


def _triplet(cfg: dict) -> str:
    return f"lr={cfg.get('learning_rate'):g} clip={cfg.get('clip'):g} bs={cfg.get('batch_size')}"


def sampling_heatmap(study: Study, path: str | Path) -> Path:
    """Fig. 8: how often each (learning rate, clip, batch size) triplet (rows) was sampled with each
    activation (columns), over the trials that ran."""
    path = Path(path)
    ran = [t for t in study.trials if t.status != "pending"]
    acts = list(study.space.factor("activation").values) if any(f.name == "activation" for f in study.space.factors) \
        else ["-"]
    counts = Counter((_triplet(t.config), t.config.get("activation", "-")) for t in ran)
    rows = sorted({r for r, _ in counts}, key=lambda s: [float(p.split("=")[1]) for p in s.split()])
    M = np.array([[counts.get((r, a), 0) for a in acts] for r in rows]) if rows else np.zeros((1, len(acts)))
    fig, ax = plt.subplots(figsize=(5.5, max(3.0, 0.28 * len(rows) + 1.5)))
    im = ax.imshow(M, aspect="auto", cmap="YlOrRd")
    ax.set_xticks(range(len(acts)), [str(a) for a in acts])
    ax.set_yticks(range(len(rows)), rows, fontsize=7)
    for (i, j), v in np.ndenumerate(M):
        if v:
            ax.text(j, i, str(v), ha="center", va="center", fontsize=7)
    ax.set_xlabel("activation")
    ax.set_title("sampling frequency")
    fig.colorbar(im, ax=ax, label="trials", ticks=MaxNLocator(integer=True))
    fig.tight_layout()
    _save_png(fig, path)
    return path


def write_posterior_table(study: Study, path: str | Path, top: int = 28) -> Path:
    """The ``top`` configurations by posterior mean as CSV (rank, config, mean, sd, visits)."""
    path = Path(path)
    rows = study.posterior_table(top)
    with atomic_write(path) as tmp, tmp.open("w", newline="") as fh:
        if rows:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
    return path
