"""Named readings of the paper's open equations (Eq. 6–10), for the ablation.

A *reading* is a set of ``retarget`` options applied on top of the resolved section: ``platform`` (nothing
applied: the configuration as it stands) or the name of a preset (``conf/presets/<name>.yaml``) whose
``retarget`` section holds the options (its ``ablation`` block is ignored). The presets shipped:

- ``paper_printed``: every equation read as printed: α, β, η weight the new value (Eq. 9, 10); Eq. 7 locks a
  stance foot to the previous forward-kinematics foot (Algorithm 1's ``prev_toe_fk``); Eq. 8 adds the
  hip-relative increment; the IK is GenLoco's one-call baseline seeded by the previous frame, abduction zeroed.
- ``paper_reading``: the same, but α, β, η weight the previous value, the reading under which the paper's
  "smaller values for pose and joint filtering ensure a quick response" holds, and the IK seeded by the rest
  pose (so warm start changes what the solver starts from).

The options themselves are documented in docs/retarget_readings.md and in :mod:`tiangou.retarget.config`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import ValidationError

from tiangou.config import conf_dir, deep_merge, describe_validation_error, read_yaml
from tiangou.errors import ConfigError
from tiangou.retarget.config import RetargetConfig

PLATFORM = "platform"


#: the ``retarget`` keys that say how a clip is measured, not how it is made: a preset setting only these is no reading
NOT_READING = frozenset({"ablation", "dynamics"})


def known_readings(conf: Path | None = None) -> list[str]:
    """``platform`` and every preset whose ``retarget`` section sets more than its ``ablation`` and ``dynamics``
    blocks (how the ablation and the dynamic checks run)."""
    folder = (conf or conf_dir()) / "presets"
    names = [p.stem for p in sorted(folder.glob("*.yaml"))
             if isinstance(sec := read_yaml(p).get("retarget"), dict) and set(sec) - NOT_READING]
    return [PLATFORM, *names]


def reading_options(name: str, conf: Path | None = None) -> dict[str, Any]:
    """The ``retarget`` options of reading ``name`` (without the preset's ``ablation`` block)."""
    if name == PLATFORM:
        return {}
    path = (conf or conf_dir()) / "presets" / f"{name}.yaml"
    if not path.exists():
        raise ConfigError(f"retarget.ablation.readings: unknown reading {name!r}: {path} does not exist "
                          f"(known: {', '.join(known_readings(conf))})")
    section = read_yaml(path).get("retarget")
    if not isinstance(section, dict) or not set(section) - NOT_READING:
        raise ConfigError(f"retarget.ablation.readings: {path} sets no retarget option, so it is no reading "
                          f"(known: {', '.join(known_readings(conf))})")
    return {k: v for k, v in section.items() if k not in NOT_READING}


def apply_reading(cfg: RetargetConfig, name: str, conf: Path | None = None) -> RetargetConfig:
    """``cfg`` with reading ``name``'s options applied; a bad option is a ConfigError naming the preset."""
    options = reading_options(name, conf)
    if not options:
        return cfg
    data = deep_merge(cfg.model_dump(mode="json"), options)
    try:
        return RetargetConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(describe_validation_error(exc, "retarget", f"reading {name}")) from None
