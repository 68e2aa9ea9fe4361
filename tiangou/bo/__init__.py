"""Bayesian optimisation of PPO: a GP over the discrete search grid with exact Thompson sampling (over the
whole grid as in the paper, or in a trust region around the incumbent; :mod:`tiangou.bo.acquisition`).

Flat API::

    from tiangou.bo import SearchSpace, Study
    study = Study(SearchSpace.from_yaml(), path="study.json")
    for config in study.suggest(q=2): ...; study.observe(config, value)   # or study.fail(config)
    study.best()
"""

from tiangou.bo.config import BOConfig, GPConfig, HierarchicalConfig, SyntheticConfig
from tiangou.bo.gp import GridGP
from tiangou.bo.kernel import KernelParams, ProductRBF
from tiangou.bo.space import Factor, SearchSpace
from tiangou.bo.study import Study, Trial
from tiangou.bo.synthetic import SyntheticObjective

__all__ = ["BOConfig", "Factor", "GPConfig", "GridGP", "HierarchicalConfig", "KernelParams", "ProductRBF",
           "SearchSpace", "Study", "SyntheticConfig", "SyntheticObjective", "Trial"]
