"""The discrete search space: a Cartesian product of factors (paper Tables I and II).

A configuration is addressed by its flat grid index ``i`` in ``[0, size)`` (row-major over the
factors in file order) or by its level vector (one level index per factor). Each factor has an
encoding matrix ``E_f`` (levels × d_f) with every axis normalised to [0, 1]; the GP kernel is a
product over factors of RBFs on these encodings, which is what makes the whole grid tractable.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from tiangou.config import read_yaml, stable_hash
from tiangou.errors import ConfigError
from tiangou.paths import conf_dir

KINDS = ("categorical", "ordinal", "log", "log2", "widths")

#: search-space key -> PPO config (``tiangou.learn.PPOConfig``) field
PPO_FIELDS = {"activation": "activation", "actor_hidden": "actor_hidden_dims", "critic_hidden": "critic_hidden_dims",
              "learning_rate": "learning_rate", "clip": "clip_param", "epochs": "num_learning_epochs",
              "batch_size": "batch_size", "gamma": "gamma", "lam": "lam"}


def _normalise(col: np.ndarray) -> np.ndarray:
    lo, hi = float(col.min()), float(col.max())
    return np.zeros_like(col) if hi == lo else (col - lo) / (hi - lo)


@dataclass
class Factor:
    """One axis of the grid: ``values`` (levels), how they are encoded, which config keys they set."""

    name: str
    kind: str
    values: list[Any]
    fields: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ConfigError(f"search space: factor {self.name!r}: unknown kind {self.kind!r} (known: {', '.join(KINDS)})")
        if len(self.values) < 1:
            raise ConfigError(f"search space: factor {self.name!r}: needs at least one value")
        if not self.fields:
            self.fields = [self.name]

    @property
    def size(self) -> int:
        return len(self.values)

    def encoding(self) -> np.ndarray:
        """Encoded levels, shape (size, d_f), every column in [0, 1]."""
        if self.kind == "categorical":
            return np.eye(self.size)
        if self.kind == "widths":
            logs = np.log2(np.asarray(self.values, dtype=float))  # (size, layers)
            lo, hi = logs.min(), logs.max()
            return np.zeros_like(logs) if hi == lo else (logs - lo) / (hi - lo)
        v = np.asarray(self.values, dtype=float)
        if self.kind == "log":
            v = np.log10(v)
        elif self.kind == "log2":
            v = np.log2(v)
        return _normalise(v)[:, None]

    def level_of(self, value: Any) -> int:
        for i, v in enumerate(self.values):
            if v == value or (isinstance(v, float | int) and isinstance(value, float | int)
                              and math.isclose(float(v), float(value), rel_tol=1e-9)):
                return i
            if isinstance(v, list) and isinstance(value, list | tuple) and list(value) == v:
                return i
        raise ConfigError(f"search space: factor {self.name!r}: value {value!r} is not one of {self.values}")


@dataclass
class SearchSpace:
    """A Cartesian product of :class:`Factor` s.

    ``baseline``: the paper's baseline level of each factor (name -> value); ``architecture``: the
    names of the network factors (searched first in the hierarchical mode).
    """

    factors: list[Factor]
    baseline: dict[str, Any] = field(default_factory=dict)
    architecture: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        names = [f.name for f in self.factors]
        if len(set(names)) != len(names):
            raise ConfigError(f"search space: duplicate factor names in {names}")
        for key in list(self.baseline) + list(self.architecture):
            if key not in names:
                raise ConfigError(f"search space: {key!r} (baseline/architecture) is not a factor ({names})")
        self.shape = tuple(f.size for f in self.factors)
        self.size = int(np.prod(self.shape))
        self.encodings = [f.encoding() for f in self.factors]

    # ---- construction -------------------------------------------------------------------------
    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "search space") -> SearchSpace:
        try:
            factors = [Factor(name=f["name"], kind=f.get("kind", "ordinal"), values=list(f["values"]),
                              fields=list(f.get("fields", []))) for f in data["factors"]]
        except (KeyError, TypeError) as exc:
            raise ConfigError(f"{source}: every factor needs a name and values ({exc})") from None
        return cls(factors, dict(data.get("baseline", {})), list(data.get("architecture", [])))

    @classmethod
    def from_yaml(cls, path: str | Path | None = None) -> SearchSpace:
        """Load ``path`` (default ``conf/search_space.yaml``; relative paths are under ``conf/``)."""
        p = Path(path) if path else conf_dir() / "search_space.yaml"
        if not p.is_absolute() and not p.exists():
            p = conf_dir() / p
        return cls.from_dict(read_yaml(p), str(p))

    def to_dict(self) -> dict[str, Any]:
        return {"factors": [{"name": f.name, "kind": f.kind, "values": f.values, "fields": f.fields}
                            for f in self.factors],
                "baseline": self.baseline, "architecture": self.architecture}

    def hash(self) -> str:
        return stable_hash(self.to_dict())

    # ---- addressing ---------------------------------------------------------------------------
    def levels(self, index: int | np.ndarray) -> np.ndarray:
        """Level vectors of flat indices: shape (F,) for a scalar, (n, F) for an array."""
        return np.stack(np.unravel_index(np.asarray(index), self.shape), axis=-1)

    def index(self, levels: np.ndarray) -> np.ndarray | int:
        """Flat indices of level vectors (…, F)."""
        levels = np.asarray(levels)
        out = np.ravel_multi_index(tuple(np.moveaxis(levels, -1, 0)), self.shape)
        return int(out) if np.ndim(out) == 0 else out

    def config(self, index: int) -> dict[str, Any]:
        """The training-config dict of grid point ``index`` (one key per factor field)."""
        out: dict[str, Any] = {}
        for f, lv in zip(self.factors, self.levels(int(index)), strict=True):
            for key in f.fields:
                v = f.values[int(lv)]
                out[key] = list(v) if isinstance(v, list) else v
        return out

    def index_of(self, config: dict[str, Any]) -> int:
        """Flat index of a config dict made by :meth:`config` (all fields of a factor must agree)."""
        levels = []
        for f in self.factors:
            missing = [k for k in f.fields if k not in config]
            if missing:
                raise ConfigError(f"search space: config lacks {missing} (factor {f.name!r})")
            lv = {f.level_of(config[k]) for k in f.fields}
            if len(lv) != 1:
                raise ConfigError(f"search space: fields {f.fields} of factor {f.name!r} disagree in {config}")
            levels.append(lv.pop())
        return int(self.index(np.asarray(levels)))

    def baseline_levels(self) -> dict[str, int]:
        return {name: self.factor(name).level_of(v) for name, v in self.baseline.items()}

    def factor(self, name: str) -> Factor:
        for f in self.factors:
            if f.name == name:
                return f
        raise ConfigError(f"search space: no factor {name!r}")

    def subgrid(self, fixed: Mapping[str, int | list[int]]) -> np.ndarray:
        """Flat indices of every grid point whose factor ``name`` has a level in ``fixed[name]``."""
        axes = []
        for f in self.factors:
            v = fixed.get(f.name)
            axes.append(np.arange(f.size) if v is None else np.atleast_1d(np.asarray(v, dtype=int)))
        mesh = np.meshgrid(*axes, indexing="ij")
        return np.ravel_multi_index(tuple(m.ravel() for m in mesh), self.shape)

    def encode(self, index: np.ndarray) -> np.ndarray:
        """Concatenated encodings of flat indices, shape (n, Σ d_f) (for dense reference checks)."""
        lv = self.levels(np.atleast_1d(index))
        return np.concatenate([E[lv[:, i]] for i, E in enumerate(self.encodings)], axis=1)
