"""One self-contained HTML report of an evaluation: the summary beside the paper, the tables, every figure.

Figures are embedded as ``data:image/png;base64`` URIs, so the file opens anywhere (an MLflow
artifact view, a mail attachment) with nothing beside it. Values are escaped; numbers are printed
to three significant figures.
"""

from __future__ import annotations

import base64
import html
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pandas as pd

if TYPE_CHECKING:
    from tiangou.evaluate.config import EvaluateConfig
    from tiangou.evaluate.suite import Evaluation
    from tiangou.render.film import Film

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,sans-serif;margin:2em auto;max-width:1100px;color:#222}
h1{font-size:1.5em} h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;font-size:.85em;margin:.5em 0} td,th{border:1px solid #ddd;padding:3px 8px;text-align:right}
th{background:#f4f4f4} td:first-child,th:first-child{text-align:left}
.pass{background:#e8f6ec;color:#1e8449;font-weight:600}.fail{background:#fdecea;color:#c0392b;font-weight:600}
.na{color:#888} figure{margin:1em 0} img,video{max-width:100%;border:1px solid #eee} .meta{color:#555;font-size:.9em}
"""


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        if math.isnan(v):
            return "—"
        return f"{v:.3g}"
    return html.escape(str(v))


def table_html(df: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in df.columns)
    body = []
    for _, row in df.iterrows():
        cells = []
        for c in df.columns:
            v = row[c]
            cls = ""
            if c == "verdict":
                cls = {"pass": "pass", "fail": "fail"}.get(str(v), "na")
            cells.append(f'<td class="{cls}">{_fmt(v)}</td>' if cls else f"<td>{_fmt(v)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(Path(path).read_bytes()).decode()
    return f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}"><figcaption>{html.escape(alt)}</figcaption></figure>'


def _video(name: str, title: str, film: Film) -> str:
    """A ``<video>`` with the file and its poster embedded (data URIs), so the report stays one file."""
    info = film.video
    mime = "video/webm" if info.path.suffix == ".webm" else "video/mp4"
    data = base64.b64encode(Path(info.path).read_bytes()).decode()
    poster = ""
    if film.poster is not None:
        poster = f' poster="data:image/png;base64,{base64.b64encode(Path(film.poster).read_bytes()).decode()}"'
    return (f'<figure class="video"><video controls muted loop playsinline preload="auto" data-walk="{html.escape(name)}" '
            f'data-seconds="{info.duration_s:.3f}" width="{info.width}" height="{info.height}"{poster}>'
            f'<source src="data:{mime};base64,{data}" type="{mime}"></video>'
            f"<figcaption>{html.escape(title)} ({info.duration_s:.1f} s, {info.frames} frames at {info.fps:g} fps)"
            "</figcaption></figure>")


def write_report(ev: Evaluation, cfg: EvaluateConfig, figures: dict[str, Path], out: Path, title: str,
                 comparison: dict[str, Any] | None = None, videos: dict[str, tuple[str, Film]] | None = None) -> Path:
    """Write the report to ``out`` (atomically) and return its path. ``videos``: name → (title,
    :class:`tiangou.render.film.Film`), shown after the summary."""
    from tiangou.paths import atomic_write

    summary = ev.tables["summary"]
    counts = summary["verdict"].value_counts().to_dict()
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}</title>",
             f"<style>{_CSS}</style></head><body>", f"<h1>{html.escape(title)}</h1>"]
    meta = {k: v for k, v in ev.meta.items() if not isinstance(v, (dict, list))}
    parts.append("<p class='meta'>" + " · ".join(f"{html.escape(str(k))}: {_fmt(v)}" for k, v in meta.items()) + "</p>")
    parts.append(f"<p>Survival over the sequence <b>{ev.key['survival']:.3g}</b>; tracking error "
                 f"<b>{ev.key['tracking_error']:.3g}</b> (mean relative error over the moving segments); "
                 f"{counts.get('pass', 0)} pass, {counts.get('fail', 0)} fail, {counts.get('n/a', 0)} without a goal.</p>")
    if comparison:
        parts.append("<h2>Champion comparison</h2>" + table_html(pd.DataFrame([comparison])))
    parts.append("<h2>Summary beside the paper</h2>" + table_html(summary))
    if videos:
        parts.append("<h2>Videos</h2><p class='meta'>Green discs: feet in contact; white rings: feet in swing; "
                     "orange: the command (one second of it); the pale robot beside it: the agent's reference (where its clip would put the robot).</p>")
        parts.extend(_video(name, t, film) for name, (t, film) in videos.items())
    order = [("fig12_forward_tracking", "Fig. 12: forward and backward command tracking"),
             ("fig13_turn_tracking", "Fig. 13: turning command tracking"),
             ("fig14_fr_hip", "Fig. 14: FR-hip torque, angle and velocity"),
             ("fig15_body", "Fig. 15: body roll, pitch and yaw"),
             ("fig16_mobility", "Fig. 16: speed without and with load"),
             ("fig17_load_and_turn", "Fig. 17: height under the load, yaw in a long turn"),
             ("fig_robustness", "Robustness: pushes, friction, trunk mass"),
             ("fig9_10_learning", "Figs. 9-10: learning curves, baseline against the BO-chosen configuration")]
    parts.append("<h2>Command tracking</h2>" + table_html(ev.tables["tracking"]))
    for name, caption in order[:4]:
        if name in figures:
            parts.append(_img(figures[name], caption))
    if "joint" in ev.tables:
        parts.append("<h2>FR-hip joint and body</h2>" + table_html(ev.tables["joint"]))
    if "mobility" in ev.tables:
        parts.append("<h2>Mobility and load</h2>" + table_html(ev.tables["mobility"]))
        for name, caption in order[4:6]:
            if name in figures:
                parts.append(_img(figures[name], caption))
    if "robustness" in ev.tables:
        parts.append("<h2>Robustness</h2>" + table_html(ev.tables["robustness"]))
        if "fig_robustness" in figures:
            parts.append(_img(figures["fig_robustness"], order[6][1]))
    if "switches" in ev.tables:
        parts.append("<h2>Command switches</h2><p>Each pair switched at points spread over the gait cycle "
                     "(the sequence switches at one). Held: no fall, the base never below the minimum height from the "
                     "switch on, and the commanded direction at the minimum share of the command after the settling "
                     "time (<code>evaluate.switches</code>).</p>" + table_html(ev.tables["switches"]))
    if "sim_to_sim" in ev.tables:
        parts.append("<h2>Sim-to-sim: the joystick sequence in each simulator</h2>"
                     "<p class='meta'>The same bundle, agent and commands; the first row is the simulator of every "
                     "other walk in this report. A policy that walks in one and falls in the other is not ready "
                     "for a robot.</p>" + table_html(ev.tables["sim_to_sim"]))
    parts.append("<h2>Learning</h2>")
    if "fig9_10_learning" in figures:
        parts.append(_img(figures["fig9_10_learning"], order[7][1]))
    else:
        parts.append("<p class='na'>No training curves were given (no baseline and BO-chosen training runs found).</p>")
    parts.append("</body></html>")
    with atomic_write(out) as tmp:
        tmp.write_text("\n".join(parts), encoding="utf-8")
    return out
