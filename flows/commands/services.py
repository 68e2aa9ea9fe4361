"""``tiangou services up|down|status|env``: the lab's service stack on this machine (:mod:`tasks.services`)."""

from __future__ import annotations

import json
from typing import Annotated

import typer

from flows.commands._common import console

Only = Annotated[list[str] | None, typer.Option("--only", help="Just these services (repeatable).")]


def register(app: typer.Typer) -> None:
    services = typer.Typer(help="MLflow and Prefect servers on PostgreSQL, a Prefect worker, Dask (127.0.0.1).",
                           no_args_is_help=True)
    app.add_typer(services, name="services")

    @services.command("up")
    def up(
        postgres: Annotated[str, typer.Option(help="PostgreSQL server URL (no database).")] =
            "postgresql://postgres@127.0.0.1:5432",
        mlflow_port: Annotated[int, typer.Option(help="MLflow server port.")] = 5000,
        prefect_port: Annotated[int, typer.Option(help="Prefect server port.")] = 4200,
        dask_port: Annotated[int, typer.Option(help="Dask scheduler port (dashboard: +1).")] = 8786,
        dask_workers: Annotated[int, typer.Option(help="Dask worker processes (one thread each).")] = 2,
        mlflow_db: Annotated[str, typer.Option(help="MLflow's database.")] = "tiangou_mlflow",
        prefect_db: Annotated[str, typer.Option(help="Prefect's database.")] = "tiangou_prefect",
        only: Only = None,
    ) -> None:
        """Start the stack (what is already running is left as it is) and print how to use it."""
        from tasks.services import StackConfig
        from tasks.services import up as start

        cfg = StackConfig(postgres=postgres, mlflow_port=mlflow_port, prefect_port=prefect_port, dask_port=dask_port,
                          dask_dashboard_port=dask_port + 1, dask_workers=dask_workers, mlflow_db=mlflow_db,
                          prefect_db=prefect_db)
        stack = start(cfg, only, echo=lambda m: console.print(m, highlight=False))
        console.print("use it with:  eval \"$(tiangou services env)\"", highlight=False)
        for k, v in stack.config.env().items():
            console.print(f"  {k}={v}", highlight=False)

    @services.command("down")
    def down(only: Only = None) -> None:
        """Stop the services `tiangou services up` started."""
        from tasks.services import Stack, StackConfig
        from tasks.services import down as stop

        stop(Stack.load(StackConfig()).config, only, echo=lambda m: console.print(m, highlight=False))

    @services.command("status")
    def status(as_json: Annotated[bool, typer.Option("--json", help="Machine-readable.")] = False) -> None:
        """Which services run, with their PIDs."""
        from tasks.services import StackConfig
        from tasks.services import status as stack_status

        info = stack_status(StackConfig())
        if as_json:
            print(json.dumps(info))
            return
        for name, s in info.items():
            if name != "env":
                console.print(f"{name:15s} {'running' if s['running'] else 'stopped'}  pid {s['pid']}", highlight=False)

    @services.command("env")
    def env() -> None:
        """`export` lines pointing flows at the stack: eval "$(tiangou services env)"."""
        from tasks.services import Stack, StackConfig

        for k, v in Stack.load(StackConfig()).config.env().items():
            print(f"export {k}={v}")
