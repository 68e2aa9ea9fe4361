"""Figures and tables of a study: Fig. 7 (convergence), Fig. 8 (sampling frequency), posterior table."""

from __future__ import annotations

import csv
from collections import Counter
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure  # files only, through Agg: no pyplot, no backend chosen for the process
from matplotlib.ticker import MaxNLocator

from tiangou.bo.study import Study
from tiangou.paths import atomic_write


def convergence_plot(study: Study, path: str | Path) -> Path:
    """Fig. 7: per-trial score (blue) and the best-so-far (red dashed) against the trial number.

    Failed trials are marked with a grey × at the bottom of the axis."""
    path = Path(path)
    done = [t for t in study.trials if t.status != "pending"]
    x = np.array([t.id + 1 for t in done if t.status == "complete"])
    y = np.array([t.value for t in done if t.status == "complete"])
    fig = Figure(figsize=(7, 4))
    ax = fig.subplots()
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


def _save_png(fig: Figure, path: Path) -> None:
    """Write ``fig`` to ``path`` whole or not at all (the format is named: the temp file's suffix is not .png)."""
    with atomic_write(path) as tmp:
        fig.savefig(tmp, format="png", dpi=120)


#: Fig. 8's axes in the paper's space: rows (learning rate, clip, batch size), columns (activation)
PAPER_ROWS, PAPER_COLUMN = ("learning_rate", "clip", "batch_size"), "activation"


def heatmap_axes(study: Study) -> tuple[str, list[str]]:
    """(column factor, row factors) of :func:`sampling_heatmap` for any search space: the paper's where the
    space has those factors; else the first architecture factor (first factor if none is marked) as columns
    and up to three of the other factors as rows."""
    names = [f.name for f in study.space.factors]
    column = PAPER_COLUMN if PAPER_COLUMN in names else (study.space.architecture or names)[0]
    rows = [n for n in PAPER_ROWS if n in names and n != column]
    if len(rows) < min(3, len(names) - 1):
        rows += [n for n in names if n != column and n not in rows][:3 - len(rows)]
    return column, rows


def _value(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, list):
        return "x".join(str(x) for x in v)
    return str(v)


def sampling_heatmap(study: Study, path: str | Path) -> Path:
    """Fig. 8: how often each combination of the row factors (the paper's: learning rate, clip, batch size)
    was sampled with each level of the column factor (the paper's: activation), over the trials that ran
    (:func:`heatmap_axes` for other spaces)."""
    path = Path(path)
    column, row_names = heatmap_axes(study)
    ran = [t for t in study.trials if t.status != "pending"]
    col_factor = study.space.factor(column)
    cols = [_value(v) for v in col_factor.values]
    levels = {n: study.space.factor(n) for n in row_names}

    def key(t) -> tuple[int, ...]:
        return tuple(levels[n].level_of(t.config[levels[n].fields[0]]) for n in row_names)

    counts = Counter((key(t), _value(t.config[col_factor.fields[0]])) for t in ran)
    def order(r: tuple[int, ...]) -> tuple:  # by value where the values are numbers (file order otherwise)
        vals = [levels[n].values[lv] for n, lv in zip(row_names, r, strict=True)]
        return tuple((0, float(v), 0) if isinstance(v, int | float) else (1, 0.0, lv) for v, lv in zip(vals, r, strict=True))

    row_keys = sorted({r for r, _ in counts}, key=order)
    labels = [" ".join(f"{n}={_value(levels[n].values[lv])}" for n, lv in zip(row_names, r, strict=True))
              for r in row_keys]
    M = np.array([[counts.get((r, c), 0) for c in cols] for r in row_keys]) if row_keys else np.zeros((1, len(cols)))
    fig = Figure(figsize=(5.5, max(3.0, 0.28 * len(row_keys) + 1.5)))
    ax = fig.subplots()
    im = ax.imshow(M, aspect="auto", cmap="YlOrRd")
    ax.set_xticks(range(len(cols)), cols, rotation=30 if len(cols) > 4 else 0)
    ax.set_yticks(range(len(labels)), labels, fontsize=7)
    for (i, j), v in np.ndenumerate(M):
        if v:
            ax.text(j, i, str(v), ha="center", va="center", fontsize=7)
    ax.set_xlabel(column)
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
