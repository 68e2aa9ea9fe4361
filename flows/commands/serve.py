"""``tiangou serve FLOW --cron "…"``: serve a flow as a scheduled deployment (Prefect ``flow.serve``).

Schedules need a real Prefect server (the ephemeral API refuses them): start one with
``prefect server start --host 127.0.0.1`` and point ``PREFECT_API_URL`` at
``http://127.0.0.1:4200/api``. The command blocks, polling the server for scheduled or
triggered runs of the deployment, until interrupted.
"""

from __future__ import annotations

import importlib
import os
from typing import Annotated

import typer

from flows.commands._common import Overrides, Preset, console, overrides_of

#: flows that can be served, as "module:flow object"
SERVABLE = {
    "robots": "flows.robots:_robots_flow",
    "transfer": "flows.transfer:transfer_flow",
    "ablation": "flows.ablation:ablation_flow",
    "sweep": "flows.sweep:sweep_flow",
}


def load_flow(name: str):
    from tiangou.errors import ConfigError

    if name not in SERVABLE:
        raise ConfigError(f"unknown flow {name!r} (servable: {', '.join(SERVABLE)})")
    module, attr = SERVABLE[name].split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"flow {name!r} is not available in this version ({exc})") from None


def register(app: typer.Typer) -> None:
    @app.command("serve")
    def serve(
        flow: Annotated[str, typer.Argument(help=f"Flow to serve: {', '.join(SERVABLE)}.")],
        cron: Annotated[str | None, typer.Option(help='Cron schedule, e.g. "0 3 * * *" (03:00 every day).')] = None,
        name: Annotated[str | None, typer.Option(help="Deployment name (default: FLOW-scheduled).")] = None,
        preset: Preset = "quick",
        set_: Overrides = None,
    ) -> None:
        """Serve FLOW as a deployment on a real Prefect server, on a cron schedule if given."""
        from tiangou.config import load_config
        from tiangou.errors import ConfigError

        if not os.environ.get("PREFECT_API_URL"):
            raise ConfigError("schedules need a real Prefect server: start `prefect server start --host 127.0.0.1` "
                              "and set PREFECT_API_URL=http://127.0.0.1:4200/api (the ephemeral API refuses schedules)")
        overrides = overrides_of(set_)
        load_config(preset, overrides)  # fail now, not at 3 a.m.
        f = load_flow(flow)
        deployment = name or f"{flow}-scheduled"
        console.print(f"serving {f.name}/{deployment}" + (f" on cron {cron!r}" if cron else "") + f" at {os.environ['PREFECT_API_URL']}")
        f.serve(name=deployment, cron=cron, parameters={"preset": preset, "overrides": overrides},
                print_starting_message=False)

