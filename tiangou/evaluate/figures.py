"""The evaluation's figures as PNG files, numbered after the paper's (Figs. 9–10, 12–17) plus robustness.

Each function draws one figure from an :class:`~tiangou.evaluate.suite.Evaluation`; :func:`write_figures`
writes those whose data exist and returns name → path.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from tiangou.evaluate.config import EvaluateConfig
    from tiangou.evaluate.suite import Evaluation

COLORS = {"tiangou": "#c0392b", "go1": "#2471a3", "command": "#555555"}


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _tracking(ev: Evaluation, quantity: str, command: str, ylabel: str, title: str):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.2))
    seq = ev.traces["sequence"]
    s = seq[seq["t"] >= 0]
    ax.plot(s["t"], s[command], color=COLORS["command"], ls="--", label="command")
    ax.plot(s["t"], s[quantity], color=COLORS["tiangou"], label="Tiangou (policy)")
    if "go1_sequence" in ev.traces:
        g = ev.traces["go1_sequence"]
        g = g[g["t"] >= 0]
        ax.plot(g["t"], g[quantity], color=COLORS["go1"], alpha=0.8, label="Go1 (MPC)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


def fig12(ev: Evaluation):
    return _tracking(ev, "vx", "cmd_vx", "forward speed [m/s]", "Fig. 12: forward/backward command tracking")


def fig13(ev: Evaluation):
    return _tracking(ev, "yaw_rate", "cmd_yaw_rate", "yaw rate [rad/s]", "Fig. 13: turning command tracking")


def _both(ev: Evaluation, columns: list[tuple[str, str]], title: str):
    plt = _plt()
    fig, axes = plt.subplots(len(columns), 1, figsize=(8, 2.2 * len(columns)), sharex=True)
    for ax, (col, label) in zip(np.atleast_1d(axes), columns, strict=True):
        for robot, name in (("tiangou", "sequence"), ("go1", "go1_sequence")):
            if name in ev.traces:
                tr = ev.traces[name]
                tr = tr[tr["t"] >= 0]
                ax.plot(tr["t"], tr[col], color=COLORS[robot], label=f"{robot} ({tr.attrs.get('joint', '')})"
                        if col.startswith("joint") else robot)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_title(title)
    np.atleast_1d(axes)[0].legend(loc="best", fontsize=8)
    np.atleast_1d(axes)[-1].set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def fig14(ev: Evaluation):
    return _both(ev, [("joint_tau", "torque [N·m]"), ("joint_q", "angle [rad]"), ("joint_dq", "velocity [rad/s]")],
                 "Fig. 14: FR-hip joint during the sequence")


def fig15(ev: Evaluation):
    return _both(ev, [("roll", "roll [rad]"), ("pitch", "pitch [rad]"), ("yaw", "yaw [rad]")],
                 "Fig. 15: body orientation during the sequence")


def fig16(ev: Evaluation):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 3.2))
    for name, label, color in (("mobility_no_load", "no load", "#1e8449"), ("mobility_load", "with load", "#b9770e")):
        if name in ev.traces:
            tr = ev.traces[name]
            tr = tr[tr["t"] >= 0]
            ax.plot(tr["t"], tr["vx"], color=color, label=f"{label} ({tr['payload_kg'].max():g} kg)")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("forward speed [m/s]")
    ax.set_title("Fig. 16: mobility at full forward command")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def fig17(ev: Evaluation, load_at_s: float):
    plt = _plt()
    fig, (a, b) = plt.subplots(2, 1, figsize=(8, 5))
    if "load_mid_walk" in ev.traces:
        tr = ev.traces["load_mid_walk"]
        tr = tr[tr["t"] >= 0]
        a.plot(tr["t"], tr["height"], color=COLORS["tiangou"])
        a.axvline(load_at_s, color="#555555", ls=":", label="load on")
        a.legend(fontsize=8)
    a.set_ylabel("body height [m]")
    a.set_title("Fig. 17: height as the load goes on mid-walk; yaw in a long turn")
    a.grid(alpha=0.3)
    if "turn" in ev.traces:
        tr = ev.traces["turn"]
        tr = tr[tr["t"] >= 0]
        b.plot(tr["t"], tr["yaw"] - tr["yaw"].iloc[0], color=COLORS["tiangou"], label="yaw")
        b2 = b.twinx()
        b2.plot(tr["t"], tr["height"], color="#7d3c98", alpha=0.6, label="height")
        b2.set_ylabel("height [m]")
    b.set_xlabel("time [s]")
    b.set_ylabel("yaw turned [rad]")
    b.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def fig_robustness(ev: Evaluation):
    plt = _plt()
    rob = ev.tables["robustness"]
    fig, ax = plt.subplots(figsize=(8, 3.2))
    ax.bar(rob["condition"], rob["survival"], color=["#1e8449" if s >= 1 else "#c0392b" for s in rob["survival"]])
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("survival [fraction of the walk]")
    ax.set_title("Robustness: forward walk under pushes, friction and trunk mass")
    ax.tick_params(axis="x", rotation=30, labelsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return fig


def fig9_10(learning: dict[str, pd.DataFrame]):
    """Episodic reward (Fig. 9) and total loss (Fig. 10) per configuration; ``learning[name]`` has
    columns ``step``, ``metric`` (``reward``, ``loss``), ``value``."""
    plt = _plt()
    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.4))
    for name, df in learning.items():
        for ax, metric in ((a, "reward"), (b, "loss")):
            d = df[df["metric"] == metric]
            if len(d):
                ax.plot(d["step"], d["value"], label=name)
    a.set_title("Fig. 9: mean episodic reward")
    b.set_title("Fig. 10: total loss")
    for ax in (a, b):
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
        if ax.get_lines():
            ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_figures(ev: Evaluation, cfg: EvaluateConfig, out: Path) -> dict[str, Path]:
    """Every figure whose data exist, as ``<name>.png`` in ``out``; returns name → path."""
    from tiangou.paths import atomic_write

    plt = _plt()
    makers: list[tuple[str, Any]] = [("fig12_forward_tracking", lambda: fig12(ev)), ("fig13_turn_tracking", lambda: fig13(ev)),
                                     ("fig14_fr_hip", lambda: fig14(ev)), ("fig15_body", lambda: fig15(ev))]
    if "mobility_no_load" in ev.traces:
        makers += [("fig16_mobility", lambda: fig16(ev)), ("fig17_load_and_turn", lambda: fig17(ev, cfg.mobility.load_at_s))]
    if "robustness" in ev.tables:
        makers.append(("fig_robustness", lambda: fig_robustness(ev)))
    if ev.learning:
        makers.append(("fig9_10_learning", lambda: fig9_10(ev.learning)))
    files = {}
    for name, make in makers:
        fig = make()
        path = out / f"{name}.png"
        with atomic_write(path) as tmp:
            fig.savefig(tmp, format="png", dpi=90)
        plt.close(fig)
        files[name] = path
    return files
