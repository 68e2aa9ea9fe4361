"""Figures from the evaluation's traces (:mod:`tiangou.evaluate.simulate`): tracking, mobility, load, robustness.

- **Tracking** (Figs. 12–13), per segment: the commanded value (forward speed, or yaw rate for a
  turn), the mean achieved after the segment's first ``settle_s``, the relative error
  |achieved − commanded| / |commanded| and whether it is within ``tolerance``. A stand segment is
  tracked when the mean speed and yaw rate stay under ``stand_tolerance``. A segment the robot did
  not reach (it fell before) has no achieved value and counts as relative error 1.
- **Survival** over a walk: the fraction of its time before a fall (1 without one).
- **Tracking error** of a walk: the mean relative error over its moving segments (the champion
  comparison's second key, after survival).
- **Mobility** (Fig. 16): the peak of the speed averaged over ``speed_window_s``, and the mean speed
  after ``settle_s``. **Loading** (Fig. 17): height over the second before the load, its minimum in
  the two seconds after, and its mean over the last second.
- **Switches** (``evaluate.switches``, beyond the paper): a switch walk held when the robot did not fall,
  its base stayed at ``min_height_m`` or above from the switch on, and over the second command after its
  first ``settle_s`` it moved in the commanded direction at ``min_fraction`` of the command or more.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pandas as pd

from tiangou.evaluate.config import CommandSegment


def survival(trace: pd.DataFrame, seconds: float) -> float:
    """Fraction of ``seconds`` (the walk's length from t = 0) before the fall."""
    fell = trace.attrs.get("fell_at")
    if fell is None:
        return 1.0
    return float(np.clip(fell / seconds, 0.0, 1.0)) if seconds > 0 else 0.0


def tracking_table(trace: pd.DataFrame, segments: list[CommandSegment], settle_s: float, tolerance: float,
                   stand_tolerance: float) -> pd.DataFrame:
    """One row per segment (module docstring)."""
    rows = []
    t0 = 0.0
    for seg in segments:
        own = trace[trace["segment"] == seg.name]["t"] if "segment" in trace else pd.Series(dtype=float)
        # a robot whose programme keeps its own clock (Go1's gaits run whole cycles) is read on its own segment times
        start, end = (float(own.min()), float(own.max()) + 1e-9) if len(own) else (t0, t0 + seg.seconds)
        part = trace[(trace["t"] >= start + min(settle_s, seg.seconds / 2)) & (trace["t"] < end)]
        part = part[~part["fallen"].astype(bool)]
        turn = seg.kind in ("left", "right")
        quantity = "yaw_rate" if turn else "vx"
        commanded = seg.yaw_rate if turn else seg.vx
        reached = len(part) > 0
        achieved = float(part[quantity].mean()) if reached else float("nan")
        if seg.kind == "stand":
            speed = float(np.hypot(part["vx"], part["vy"]).mean()) if reached else float("nan")
            yaw_rate = float(part["yaw_rate"].abs().mean()) if reached else float("nan")
            err, achieved, quantity = float("nan"), speed, "speed"
            ok = bool(reached and speed < stand_tolerance and yaw_rate < stand_tolerance)
        else:
            err = abs(achieved - commanded) / abs(commanded) if reached else 1.0
            ok = bool(reached and err <= tolerance)
        rows.append({"segment": seg.name, "kind": seg.kind, "quantity": quantity, "unit": "rad/s" if turn else "m/s",
                     "commanded": commanded, "achieved": achieved, "relative_error": err, "tracked": ok,
                     "reached": reached, "start_s": t0, "seconds": seg.seconds,
                     "lateral_mps": float(part["vy"].mean()) if reached else float("nan"),
                     "mean_height_m": float(part["height"].mean()) if reached else float("nan")})
        t0 += seg.seconds
    return pd.DataFrame(rows)


def tracking_error(table: pd.DataFrame) -> float:
    """Mean relative error over the moving segments (1 for each not reached); 0 when all are stand."""
    moving = table[table["kind"] != "stand"]
    return float(moving["relative_error"].fillna(1.0).mean()) if len(moving) else 0.0


def rolling_peak(trace: pd.DataFrame, column: str, window_s: float, t_from: float = 0.0, dt: float = 0.02) -> float:
    part = trace[(trace["t"] >= t_from) & ~trace["fallen"].astype(bool)]
    if part.empty:
        return float("nan")
    n = max(1, int(round(window_s / dt)))
    return float(part[column].rolling(n, min_periods=n).mean().max()) if len(part) >= n else float(part[column].mean())


def speed_figures(trace: pd.DataFrame, settle_s: float, window_s: float) -> dict[str, float]:
    """Peak (window-averaged) and mean forward speed [m/s] after ``settle_s``."""
    part = trace[(trace["t"] >= settle_s) & ~trace["fallen"].astype(bool)]
    return {"peak_mps": rolling_peak(trace, "vx", window_s, 0.0), "mean_mps": float(part["vx"].mean()) if len(part) else float("nan")}


def load_figures(trace: pd.DataFrame, load_at_s: float) -> dict[str, float]:
    """Height before the load, its dip in the 2 s after, its mean over the walk's last second [m]."""
    t = trace["t"]
    ok = ~trace["fallen"].astype(bool)
    before = trace[(t >= load_at_s - 1.0) & (t < load_at_s) & ok]["height"]
    after = trace[(t >= load_at_s) & (t < load_at_s + 2.0) & ok]["height"]
    end = float(t.max()) if len(t) else 0.0
    last = trace[(t >= end - 1.0) & (t > load_at_s) & ok]["height"]
    return {"height_before_m": float(before.mean()) if len(before) else float("nan"),
            "height_dip_m": float(after.min()) if len(after) else float("nan"),
            "height_recovered_m": float(last.mean()) if len(last) else float("nan")}


def turn_figures(trace: pd.DataFrame, settle_s: float) -> dict[str, float]:
    """Yaw turned [rad], mean yaw rate after ``settle_s`` [rad/s] and the height's spread [m] over a turn."""
    part = trace[(trace["t"] >= 0) & ~trace["fallen"].astype(bool)]
    if part.empty:
        return {"yaw_turned_rad": float("nan"), "mean_yaw_rate_radps": float("nan"), "height_std_m": float("nan")}
    late = part[part["t"] >= settle_s]
    return {"yaw_turned_rad": float(part["yaw"].iloc[-1] - part["yaw"].iloc[0]),
            "mean_yaw_rate_radps": float(late["yaw_rate"].mean()) if len(late) else float("nan"),
            "height_std_m": float(part["height"].std()) if len(part) > 1 else 0.0}


def switch_figures(trace: pd.DataFrame, first: CommandSegment, second: CommandSegment, settle_s: float,
                   min_height_m: float, min_fraction: float) -> dict[str, Any]:
    """A switch walk (``evaluate.switches``): ``first`` from t = 0, then ``second`` from ``first.seconds``. The
    lowest base height from the switch on, the mean of the second command's quantity after its first
    ``settle_s``, and whether the switch held (module docstring)."""
    t_switch = first.seconds
    turn = second.kind in ("left", "right")
    quantity, commanded = ("yaw_rate", second.yaw_rate) if turn else ("vx", second.vx)
    fell = bool(trace["fallen"].astype(bool).any())
    after = trace[trace["t"] >= t_switch]
    late = after[(after["t"] >= t_switch + settle_s) & ~after["fallen"].astype(bool)]
    low = float(after["height"].min()) if len(after) else float("nan")
    achieved = float(late[quantity].mean()) if len(late) else float("nan")
    held = bool(not fell and len(late) and low >= min_height_m
                and achieved * np.sign(commanded) >= min_fraction * abs(commanded))
    return {"switch_s": t_switch, "quantity": quantity, "commanded": commanded, "achieved": achieved,
            "lowest_height_m": low, "fallen": fell, "held": held}


def switch_table(walks: pd.DataFrame) -> pd.DataFrame:
    """One row per pair of the switch walks (``first``, ``second`` and :func:`switch_figures`' columns): walks,
    held, held_fraction, the lowest base height of any, the median achieved and the commanded."""
    rows = []
    for (a, b), g in walks.groupby(["first", "second"], sort=False):
        rows.append({"first": a, "second": b, "walks": len(g), "held": int(g["held"].sum()),
                     "held_fraction": float(g["held"].mean()), "lowest_height_m": float(g["lowest_height_m"].min()),
                     "median_achieved": float(g["achieved"].median()), "commanded": float(g["commanded"].iloc[0]),
                     "quantity": g["quantity"].iloc[0],
                     "not_held_at_s": " ".join(f"{t:g}" for t in g.loc[~g["held"].astype(bool), "switch_s"])})
    return pd.DataFrame(rows)


def better(candidate: dict[str, float], incumbent: dict[str, float], margin: float = 1e-6) -> tuple[bool, str]:
    """Whether ``candidate`` beats ``incumbent`` on the key figures: survival, then tracking error."""
    cs, is_ = candidate["survival"], incumbent["survival"]
    if cs > is_ + margin:
        return True, f"survival {cs:.3f} > {is_:.3f}"
    if cs < is_ - margin:
        return False, f"survival {cs:.3f} < {is_:.3f}"
    ce, ie = candidate["tracking_error"], incumbent["tracking_error"]
    if ce < ie - margin:
        return True, f"same survival {cs:.3f}, tracking error {ce:.3f} < {ie:.3f}"
    return False, f"same survival {cs:.3f}, tracking error {ce:.3f} >= {ie:.3f}"
