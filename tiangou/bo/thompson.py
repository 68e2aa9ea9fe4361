"""Thompson sampling: the argmax of exact joint posterior draws over the whole grid.

A batch for q parallel workers takes q independent draws and, in turn, the argmax of each among
the candidates still allowed: points already picked in this batch, pending trials and (unless
repeats are allowed) observed or failed points are excluded, so the q suggestions are distinct.
"""

from __future__ import annotations

import numpy as np

from tiangou.bo.gp import GridGP


def argmax_allowed(draw: np.ndarray, allowed: np.ndarray) -> int | None:
    """Index of the largest ``draw`` value (N,) where ``allowed`` (N, bool) holds; None if none is."""
    if not allowed.any():
        return None
    masked = np.where(allowed, draw, -np.inf)
    return int(np.argmax(masked))


def thompson_batch(gp: GridGP, q: int, rng: np.random.Generator, allowed: np.ndarray) -> list[int]:
    """Up to ``q`` distinct grid indices, each the argmax of its own posterior draw.

    ``allowed``: (N,) bool mask of the candidates (not modified). Returns fewer than ``q`` when
    fewer candidates are left.
    """
    allowed = allowed.copy()
    q = min(q, int(allowed.sum()))
    if q <= 0:
        return []
    draws = gp.draws(q, rng)
    out: list[int] = []
    for j in range(q):
        i = argmax_allowed(draws[:, j], allowed)
        if i is None:
            break
        out.append(i)
        allowed[i] = False
    return out
