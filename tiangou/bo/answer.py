"""What a study answers: h* (Algorithm 2, step 8, or among the configurations trials ran) and the posterior
table. Functions of a :class:`~tiangou.bo.study.Study`, which exposes them as its methods."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, cast, get_args

import numpy as np

from tiangou.bo.config import HStarAmong
from tiangou.errors import DataError

if TYPE_CHECKING:
    from tiangou.bo.study import Study

#: where h* is looked for (:func:`best_index`): every candidate (the paper) or the configurations trials ran
HSTAR_AMONG: tuple[str, ...] = get_args(HStarAmong)


def best_index(study: Study, among: str = "grid") -> int:
    """Grid index of h*: the highest posterior mean in the study's region (:meth:`Study.region`), never a
    configuration whose trial failed (the GP knows nothing of failures, so its mean can peak on a diverging corner).

    among: ``grid`` (Algorithm 2, step 8: every candidate, so h* may be a configuration no trial ran) or
    ``trials`` (beyond the paper: only configurations a completed trial ran, so h* is never the surrogate's
    extrapolation into a corner nothing measured).
    """
    if among not in HSTAR_AMONG:
        raise ValueError(f"best_index: among={among!r}, expected one of {', '.join(HSTAR_AMONG)}")
    if not study.completed():
        raise DataError("bo study: no completed trial yet, so there is no best configuration")
    mean = study.gp.mean()
    ran = {t.index for t in study.completed()}
    region = study.region()
    if among == "trials":
        inside = ran if region is None else ran & set(region.tolist())
        pool = np.array(sorted(inside or ran), dtype=int)  # a region without a completed trial in it: all that ran
        return int(pool[np.argmax(mean[pool])])
    failed = [t.index for t in study.failed() if t.index not in ran]
    if failed:
        mean = mean.copy()
        mean[failed] = -np.inf
    pool = np.arange(study.space.size) if region is None else region
    return int(pool[np.argmax(mean[pool])])


def posterior_at(study: Study, index: int) -> tuple[float, float]:
    """The GP's posterior mean and standard deviation at grid ``index``."""
    return float(study.gp.mean()[index]), float(np.sqrt(study.gp.variance(np.array([index]))[0]))


def posterior_table(study: Study, top: int = 28) -> list[dict[str, Any]]:
    """The ``top`` configurations by posterior mean (in the study's region): mean, sd, visits."""
    mean = study.gp.mean()
    region = study.region()
    idx = np.arange(study.space.size) if region is None else region
    order = idx[np.argsort(-mean[idx], kind="stable")[:top]]
    sd = np.sqrt(study.gp.variance(order))
    visits: dict[int, list[float]] = {}
    for t in study.completed():
        visits.setdefault(t.index, []).append(cast(float, t.value))  # a complete trial has a value
    return [{"rank": r + 1, "index": int(i), **study.space.config(int(i)), "posterior_mean": float(mean[i]),
             "posterior_sd": float(s), "visits": len(visits.get(int(i), [])),
             "observed_mean": float(np.mean(visits[int(i)])) if int(i) in visits else None}
            for r, (i, s) in enumerate(zip(order, sd, strict=True))]
