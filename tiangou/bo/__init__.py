"""Bayesian optimisation of PPO: a GP over the discrete search grid with exact Thompson sampling (over the
whole grid as in the paper, or in a trust region around the incumbent; :mod:`tiangou.bo.acquisition`).

Flat API::

    from tiangou.bo import SearchSpace, Study
    study = Study(SearchSpace.from_yaml(), path="study.json")
    for config in study.suggest(q=2): ...; study.observe(config, value)   # or study.fail(config)
    study.best()
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from tiangou.bo.config import BOConfig, GPConfig, HierarchicalConfig, SyntheticConfig

if TYPE_CHECKING:  # also what tasks.caching's static import scan follows into the lazy names' modules
    from tiangou.bo.gp import GridGP
    from tiangou.bo.kernel import KernelParams, ProductRBF
    from tiangou.bo.space import Factor, SearchSpace
    from tiangou.bo.study import Study, Trial
    from tiangou.bo.synthetic import SyntheticObjective

#: name -> module: imported on first use, so reading a config section imports no simulator or solver
_LAZY = {"GridGP": "tiangou.bo.gp", "KernelParams": "tiangou.bo.kernel", "ProductRBF": "tiangou.bo.kernel", "Factor": "tiangou.bo.space", "SearchSpace": "tiangou.bo.space", "Study": "tiangou.bo.study", "Trial": "tiangou.bo.study", "SyntheticObjective": "tiangou.bo.synthetic"}

__all__ = ["BOConfig", "Factor", "GPConfig", "GridGP", "HierarchicalConfig", "KernelParams", "ProductRBF",
           "SearchSpace", "Study", "SyntheticConfig", "SyntheticObjective", "Trial"]


def __getattr__(name: str) -> Any:
    from tiangou.lazy import lazy_attribute

    return lazy_attribute("tiangou.bo", _LAZY, globals(), name)
