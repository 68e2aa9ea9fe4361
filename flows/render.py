"""``tiangou render``: a clip file, a registered policy or a bundle file filmed to a video file (no MLflow run).

A registered policy is chosen as ``tiangou deploy`` and ``tiangou evaluate`` choose it (``--alias``,
``--version`` or ``--run``) and its deploy bundle fetched from the registry; the walk and the film are
:mod:`tiangou.render.walks`.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from tiangou.config import load_config
from tiangou.errors import ConfigError


def render_policy(script: str, out: str | Path, settings: Any, bundle_path: str | Path | None = None,
                  alias: str | None = None, version: int | None = None, run_id: str | None = None,
                  preset: str | None = None, overrides: Sequence[str] = (), backend: str = "pybullet",
                  start_s: float = 2.0, poster: str | Path | None = None, gif: str | Path | None = None) -> dict[str, Any]:
    """Film a policy (a bundle file, or the registry entry chosen by exactly one of alias/version/run) walking
    ``script``; what was written and what it cost."""
    from tiangou.render.walks import film_policy

    cfg = load_config(preset, list(overrides))
    if bundle_path is not None:
        if any(x not in (None, "") for x in (alias, version, run_id)):
            raise ConfigError("choose the policy by a bundle file or by --alias/--version/--run, not both")
        path = Path(bundle_path)
        if not path.is_file():
            raise ConfigError(f"{path}: bundle file not found")
        data, which = path.read_bytes(), str(path)
    else:
        from tasks.deploy import fetch_bundle, resolve_version

        name = cfg.deploy.registry_name
        mv = resolve_version(name, alias, version, run_id)
        data, which = fetch_bundle(name, str(mv.version)), f"{name} v{mv.version}"
    film, trace = film_policy(data, cfg.deploy, script, settings, out, backend, start_s, poster, gif)
    return {"policy": which, "film": film, "fell_at": trace.attrs.get("fell_at"), "wall_s": trace.attrs.get("wall_s")}
