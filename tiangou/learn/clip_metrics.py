"""Per-clip figures of an evaluation as flat metric names and back (no torch: the CLI and the flows read them)."""

from __future__ import annotations


def metric_key(name: str) -> str:
    """A clip name as an MLflow metric-name part: lower case, spaces to underscores."""
    return "".join(ch if ch.isalnum() else "_" for ch in name.strip().lower())


def per_clip_from_metrics(metrics: dict[str, float]) -> dict[str, dict[str, float]]:
    """The ``clip.<name>.<figure>`` entries of :meth:`EvalResult.metrics`, back as {name: {figure: value}}."""
    out: dict[str, dict[str, float]] = {}
    for key, value in metrics.items():
        if key.startswith("clip.") and key.count(".") >= 2:
            name, figure = key[5:].rsplit(".", 1)
            out.setdefault(name, {})[figure] = value
    return out
