"""Typed configuration: YAML sections under ``conf/``, presets, ``--set`` overrides, stable hashes.

Every section is a pydantic model (``extra="forbid"``), registered in :data:`SECTIONS` by import
path so that loading one section never imports the others. A section's defaults come from its
YAML file (:data:`SECTION_FILES`, relative to ``conf/``); a preset (``conf/presets/<name>.yaml``)
maps section names to partial overrides (``extends: <preset>`` puts another preset under it, and
``--preset a+b`` merges ``b`` over ``a``); ``--set section.key=value`` overrides come last, and
their values are parsed as YAML (``0.5`` is a float, ``[1, 2]`` a list, ``true`` a bool).

The stable hash of a resolved section (:func:`section_hash`) is the SHA-256 of its canonical JSON;
it goes into every cache key, so two runs with the same resolved section share cached results.
"""

from __future__ import annotations

import copy
import hashlib
import importlib
import json
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

import yaml
from pydantic import BaseModel, ConfigDict, ValidationError

from tiangou.errors import ConfigError
from tiangou.paths import conf_dir


class Section(BaseModel):
    """Base of every configuration section: unknown keys are errors, values are validated."""

    model_config = ConfigDict(extra="forbid", validate_assignment=True, frozen=False)


S = TypeVar("S", bound=BaseModel)


def section_of(model: type[S], value: S | Mapping[str, Any]) -> S:
    """``value`` as a ``model``: a model (what the flows pass a task) is copied, so what the task changes
    stays its own; plain data (a stored trial's settings, a test's dict) is validated."""
    if isinstance(value, model):
        return value.model_copy(deep=True)
    return model.model_validate(value)


#: section name -> "module:Class" of its model; each stage of the library adds its own line, a layer above
#: (the flows' ``run``, ``transfer``, ``sweep`` and ``compare``: flows/sections.py) its own through
#: :func:`register_section`.
SECTIONS: dict[str, str] = {
    "robots": "tiangou.robots.config:RobotsConfig",
    "env": "tiangou.sim.config:EnvConfig",
    "bo": "tiangou.bo.config:BOConfig",
    "retarget": "tiangou.retarget.config:RetargetConfig",
    "gaits": "tiangou.go1.config:GaitsConfig",
    "ppo": "tiangou.learn.config:PPOConfig",
    "train": "tiangou.learn.config:TrainConfig",
    "deploy": "tiangou.deploy.config:DeployConfig",
    "evaluate": "tiangou.evaluate.config:EvaluateConfig",
}

#: section name -> its YAML file under conf/ (default: "<name>.yaml").
SECTION_FILES: dict[str, str] = {
    "ppo": "ppo/baseline.yaml",
}


#: the registered section whose ``seed``, when set, seeds every section with a top-level ``seed``
#: (:func:`register_section` with ``seeds_sections``; the flows' ``run``)
_SEED_SECTION: list[str] = []


def register_section(name: str, target: str, *, file: str | None = None, seeds_sections: bool = False) -> None:
    """Add section ``name`` (model ``"module:Class"``, YAML ``conf/<file>``, default ``<name>.yaml``) to the loader.

    Registering the same model again is a no-op; another model under a known name is an error.
    ``seeds_sections``: this section's ``seed`` seeds the others (see :meth:`Config._run_seed`).
    """
    known = SECTIONS.get(name)
    if known is not None and known != target:
        raise ConfigError(f"configuration section {name!r} is {known} already; cannot register {target}")
    SECTIONS[name] = target
    if file is not None:
        SECTION_FILES[name] = file
    if seeds_sections and name not in _SEED_SECTION:
        if _SEED_SECTION:
            raise ConfigError(f"section {_SEED_SECTION[0]!r} seeds the sections already; cannot make {name!r} do it")
        _SEED_SECTION.append(name)


def section_model(name: str) -> type[Section]:
    """The model class of section ``name``; unknown names raise :class:`ConfigError`."""
    if name not in SECTIONS:
        raise ConfigError(f"unknown configuration section {name!r} (known: {', '.join(sorted(SECTIONS))})")
    module, cls = SECTIONS[name].split(":")
    return getattr(importlib.import_module(module), cls)


def read_yaml(path: Path) -> dict[str, Any]:
    """Read a YAML mapping; an unreadable file or a non-mapping raises :class:`ConfigError`."""
    try:
        data = yaml.safe_load(path.read_text())
    except FileNotFoundError as exc:
        raise ConfigError(f"{path}: file not found") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"{path}: not valid YAML: {exc}") from exc
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping at the top level, got {type(data).__name__}")
    return data


def describe_validation_error(exc: ValidationError, prefix: str, source: str) -> str:
    """Turn a pydantic error into one line per problem, each naming the dotted key."""
    lines = []
    for err in exc.errors():
        loc = ".".join(str(p) for p in err["loc"])
        key = f"{prefix}.{loc}" if prefix and loc else (prefix or loc)
        if err["type"] == "extra_forbidden":
            lines.append(f"{source}: {key}: unknown key")
        elif err["type"] == "missing":
            lines.append(f"{source}: {key}: required key is missing")
        else:
            lines.append(f"{source}: {key}: {err['msg']} (got {err.get('input')!r})")
    return "\n".join(lines)


def deep_merge(base: dict[str, Any], update: Mapping[str, Any]) -> dict[str, Any]:
    """A copy of ``base`` with ``update`` merged in recursively (mappings merge, others replace)."""
    out = copy.deepcopy(base)
    for key, value in update.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def parse_override(text: str) -> tuple[str, list[str], Any]:
    """Split ``section.key.sub=value`` into (section, [key, sub], parsed value)."""
    if "=" not in text:
        raise ConfigError(f"override {text!r}: expected section.key=value")
    lhs, rhs = text.split("=", 1)
    parts = [p for p in lhs.strip().split(".") if p]
    if len(parts) < 2:
        raise ConfigError(f"override {text!r}: expected section.key=value (a section and a key)")
    try:
        value = yaml.safe_load(rhs) if rhs.strip() else ""
    except yaml.YAMLError as exc:
        raise ConfigError(f"override {text!r}: value is not valid YAML: {exc}") from exc
    return parts[0], parts[1:], value


def _nested(keys: list[str], value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {keys[-1]: value}
    for key in reversed(keys[:-1]):
        out = {key: out}
    return out


def plain_data(value: Any) -> Any:
    """``value`` as plain JSON-able data: config sections (pydantic models) as their JSON dump, paths as
    strings, mappings as dicts with string keys, tuples as lists (what a cache key hashes and a run logs)."""
    if isinstance(value, BaseModel):
        return plain_data(value.model_dump(mode="json"))
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Mapping):
        return {str(k): plain_data(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain_data(v) for v in value]
    return value


def canonical_json(data: Any) -> str:
    """``data`` as JSON with sorted keys and no spaces: the same data always gives the same text."""
    return json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)


def stable_hash(data: Any, length: int = 16) -> str:
    """SHA-256 (hex, ``length`` characters) of the canonical JSON of ``data``."""
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:length]


@dataclass
class Config:
    """A resolved configuration: one validated model per loaded section.

    Sections load lazily on first access with the same preset and overrides, so a stage that
    needs only ``retarget`` does not validate ``ppo``.
    """

    preset: str | None = None
    overrides: list[str] = field(default_factory=list)
    conf: Path = field(default_factory=conf_dir)
    _sections: dict[str, Section] = field(default_factory=dict, repr=False)

    def __post_init__(self) -> None:
        self._preset_data = self._read_preset()
        self._override_data: dict[str, dict[str, Any]] = {}
        for text in self.overrides:
            section, keys, value = parse_override(text)
            section_model(section)  # unknown section -> error naming it
            self._override_data[section] = deep_merge(self._override_data.get(section, {}), _nested(keys, value))
        # a preset's section that no loaded layer registered (the flows' ``transfer`` when only the library is
        # imported) is read when it is registered; every entry point of flows/ registers them before it loads
        preset_known = {name for name in self._preset_data if name in SECTIONS}
        # validate every section that the preset or the overrides touch, so typos fail early
        for name in set(self._override_data) | preset_known:
            self.section(name)

    def _read_preset(self) -> dict[str, dict[str, Any]]:
        """The preset's sections: ``a+b`` merges preset ``b`` over ``a``; a file's ``extends`` comes under it."""
        if not self.preset:
            return {}
        data: dict[str, dict[str, Any]] = {}
        for name in (part.strip() for part in self.preset.split("+")):
            if not name:
                raise ConfigError(f"preset {self.preset!r}: an empty name; expected NAME or NAME+NAME+...")
            data = deep_merge(data, self._preset_layers(name, ()))
        return data

    def _preset_layers(self, name: str, chain: tuple[str, ...]) -> dict[str, dict[str, Any]]:
        """Preset ``name`` with the presets it ``extends`` (a name or a list, merged in order) under it."""
        path = self.conf / "presets" / f"{name}.yaml"
        if not path.exists():
            known = sorted(p.stem for p in (self.conf / "presets").glob("*.yaml"))
            via = f" (extended by {chain[-1]})" if chain else ""
            raise ConfigError(f"unknown preset {name!r}{via}: {path} does not exist (known: {', '.join(known)})")
        if name in chain:
            raise ConfigError(f"{path}: extends: a cycle ({' -> '.join([*chain, name])})")
        data = read_yaml(path)
        bases = data.pop("extends", [])
        bases = [bases] if isinstance(bases, str) else bases
        if not isinstance(bases, list) or not all(isinstance(b, str) and b.strip() for b in bases):
            raise ConfigError(f"{path}: extends: expected a preset name or a list of them, got {bases!r}")
        for section, value in data.items():
            if not isinstance(value, dict):
                raise ConfigError(f"{path}: {section}: expected a mapping of overrides, got {type(value).__name__}")
        merged: dict[str, dict[str, Any]] = {}
        for base in bases:
            merged = deep_merge(merged, self._preset_layers(base.strip(), (*chain, name)))
        return deep_merge(merged, data)

    def section_file(self, name: str) -> Path:
        return self.conf / SECTION_FILES.get(name, f"{name}.yaml")

    def section(self, name: str) -> Section:
        """The validated model of section ``name`` (defaults ← file ← preset ← overrides)."""
        if name in self._sections:
            return self._sections[name]
        model = section_model(name)
        path = self.section_file(name)
        data = read_yaml(path) if path.exists() else {}
        source = str(path)
        if name in self._preset_data:
            data = deep_merge(data, self._preset_data[name])
            source += f" + preset {self.preset}"
        if name in self._override_data:
            data = deep_merge(data, self._override_data[name])
            source += " + --set"
        run_seed = self._run_seed(name, model)
        if run_seed is not None:
            data = deep_merge(data, {"seed": run_seed})
            source += " + run.seed"
        try:
            self._sections[name] = model.model_validate(data)
        except ValidationError as exc:
            raise ConfigError(describe_validation_error(exc, name, source)) from None
        return self._sections[name]

    def _run_seed(self, name: str, model: type[Section]) -> int | None:
        """``run.seed`` when set: the seed of every section with a top-level ``seed`` (train, bo).

        ``run`` is the section registered with ``seeds_sections`` (:func:`register_section`; none: no
        seeding). A section's own ``--set <section>.seed=…`` wins over it; ``run.seed: null`` leaves
        every section's seed as its file says.
        """
        if not _SEED_SECTION or name == _SEED_SECTION[0] or "seed" not in model.model_fields:
            return None
        if "seed" in self._override_data.get(name, {}):
            return None
        return getattr(self.section(_SEED_SECTION[0]), "seed", None)

    if TYPE_CHECKING:  # what ``cfg.<section>`` gives through __getattr__, one per library section (the flows'
        # run and transfer: flows.sections.run_of / transfer_of); the imports
        # are in the class so that tasks.caching's import scan leaves them out (a stage that reads one section
        # does not run the others' code)
        from tiangou.bo.config import BOConfig
        from tiangou.deploy.config import DeployConfig
        from tiangou.evaluate.config import EvaluateConfig
        from tiangou.go1.config import GaitsConfig
        from tiangou.learn.compare import CompareConfig
        from tiangou.learn.config import PPOConfig, TrainConfig
        from tiangou.retarget.config import RetargetConfig
        from tiangou.robots.config import RobotsConfig
        from tiangou.sim.config import EnvConfig
        from tiangou.sweep import SweepConfig

        @property
        def robots(self) -> RobotsConfig: ...

        @property
        def sweep(self) -> SweepConfig: ...

        @property
        def env(self) -> EnvConfig: ...

        @property
        def bo(self) -> BOConfig: ...

        @property
        def retarget(self) -> RetargetConfig: ...

        @property
        def gaits(self) -> GaitsConfig: ...

        @property
        def ppo(self) -> PPOConfig: ...

        @property
        def train(self) -> TrainConfig: ...

        @property
        def deploy(self) -> DeployConfig: ...

        @property
        def evaluate(self) -> EvaluateConfig: ...

        @property
        def compare(self) -> CompareConfig: ...

    def __getattr__(self, name: str) -> Section:
        if name.startswith("_") or name not in SECTIONS:
            raise AttributeError(name)
        return self.section(name)

    def hash(self, name: str) -> str:
        """Stable hash of the resolved section ``name``."""
        return stable_hash(self.section(name).model_dump(mode="json"))

    def to_dict(self, names: Iterable[str] | None = None) -> dict[str, Any]:
        """The resolved sections as plain data (for logging with every run)."""
        names = list(names) if names is not None else sorted(SECTIONS)
        return {n: self.section(n).model_dump(mode="json") for n in names}


def load_config(preset: str | None = None, overrides: Iterable[str] = ()) -> Config:
    """Resolve the configuration from ``conf/``, an optional preset and ``--set`` overrides."""
    return Config(preset=preset, overrides=list(overrides))
