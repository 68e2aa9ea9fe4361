"""``tiangou ui`` and ``tiangou config``: the MLflow UI on 127.0.0.1, and the resolved configuration."""

from __future__ import annotations

import os
import sys
from typing import Annotated

import typer

from flows.commands._common import Overrides, Preset, console, overrides_of


def register(app: typer.Typer) -> None:
    @app.command("ui")
    def ui(port: Annotated[int, typer.Option(help="Port on 127.0.0.1.")] = 5000) -> None:
        """Open the MLflow UI on 127.0.0.1 against the platform's tracking store."""
        from tasks.settings import artifact_root
        from tasks.tracking import client, mark_experiment, tracking_uri, ui_link

        uri = tracking_uri()
        c = client()
        experiments = c.search_experiments(filter_string="name LIKE 'tiangou-%'")
        for exp in experiments:  # model-training experiments: the runs table, not the GenAI trace onboarding
            mark_experiment(exp, c)
        base = f"http://127.0.0.1:{port}"
        console.print(f"MLflow UI on {base} (store {uri}). MLflow 3 keeps a 'GenAI | Model training' switch per "
                      "browser in its sidebar: choose 'Model training' once, or open these links:")
        for exp in experiments:
            console.print(f"  {exp.name}: {ui_link(exp.experiment_id, base=base)}", highlight=False)
        env = dict(os.environ, MLFLOW_SERVER_ENABLE_JOB_EXECUTION="false")
        cmd = [sys.executable, "-m", "mlflow", "server", "--host", "127.0.0.1", "--port", str(port), "--workers", "1",
               "--backend-store-uri", uri, "--default-artifact-root", artifact_root().as_uri()]
        sys.stdout.flush()
        # the server replaces this process: a SIGTERM to `tiangou ui` (a supervisor, a test) stops the server
        # itself instead of leaving it running without its parent
        os.execve(cmd[0], cmd, env)

    @app.command("config")
    def config(
        sections: Annotated[list[str] | None, typer.Argument(help="Sections to show (default: all).")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Print the resolved configuration and the stable hash of each section."""
        import yaml

        from tiangou.config import SECTIONS, load_config

        cfg = load_config(preset, overrides_of(set_))
        for name in sections or sorted(SECTIONS):
            console.rule(f"{name}  [dim]hash {cfg.hash(name)}[/]")
            console.print(yaml.safe_dump(cfg.section(name).model_dump(mode="json"), sort_keys=False).rstrip(), highlight=False)
