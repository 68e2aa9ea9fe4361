"""The ``tiangou`` command line.

Each module in :mod:`flows.commands` adds its commands to the app through ``register(app)``, so a
new stage brings its CLI without touching this file. Errors the user can fix (bad config, bad
input files) print one clear message and exit with status 2, without a traceback.
"""

from __future__ import annotations

import importlib
import logging
import pkgutil
import sys

import typer

import flows.commands as commands
from tiangou.errors import TiangouError

app = typer.Typer(
    name="tiangou",
    help=(
        "Policy transfer from Unitree Go1 to the heavy wheel-legged robot Tiangou: robot models, "
        "Go1 source motion, CAR retargeting and its ablation, PPO imitation training, Bayesian "
        "optimisation and deployment. Every command takes --preset (conf/presets/NAME.yaml) and "
        "--set section.key=value overrides; runs appear in the MLflow UI (tiangou ui)."
    ),
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    add_completion=False,
)


def _register_all() -> None:
    for mod in sorted(pkgutil.iter_modules(commands.__path__), key=lambda m: m.name):
        if mod.name.startswith("_"):
            continue
        module = importlib.import_module(f"flows.commands.{mod.name}")
        module.register(app)


_register_all()


class _QuietUserErrors(logging.Filter):
    """Drop Prefect's logs of errors the user can fix (the CLI prints those in one line, no traceback)."""

    def filter(self, record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        if isinstance(exc, TiangouError):
            return False
        message = record.getMessage()
        return not any(f"{cls.__name__}(" in message or f"exception {cls.__name__}:" in message for cls in _USER_ERRORS)


_USER_ERRORS: tuple[type[TiangouError], ...] = (TiangouError, *TiangouError.__subclasses__(), *(c for sub in TiangouError.__subclasses__()
                                                                for c in sub.__subclasses__()))

#: commands that run flows (and so touch the embedded stores)
_FLOW_COMMANDS = {"run", "stage", "robots", "go1", "ingest", "retarget", "ablation", "sweep", "train", "bo", "deploy",
                  "evaluate", "compare", "render"}


def _quiet_prefect() -> None:
    for name in ("prefect.flow_runs", "prefect.task_runs", "prefect.flow_engine", "prefect.task_engine"):
        logging.getLogger(name).addFilter(_QuietUserErrors())


def _leave(code: int) -> None:
    """End the process as the interpreter would, without its final teardown.

    What a normal exit does first still runs, in its order: non-daemon threads are joined and the callbacks
    registered for that moment run (Prefect drains its event and log workers there), then the ``atexit``
    handlers (logging's flush, the local server's lease, the timings). What is skipped is freeing every
    loaded module and object one by one — about 2 s after MLflow, Prefect and pandas are loaded, on a loaded
    2-core machine — which writes nothing: every file the platform writes is closed when written.
    """
    import atexit
    import os
    import threading

    threading._shutdown()  # type: ignore[attr-defined]  # what Py_FinalizeEx calls first
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def main() -> None:
    """Console-script entry point."""
    from rich.console import Console

    from tasks import timings

    timings.mark("main")
    _quiet_prefect()
    code = 0
    try:
        if len(sys.argv) > 1 and sys.argv[1] in _FLOW_COMMANDS and "--help" not in sys.argv:
            from flows.local_server import use_local_server
            from tasks.settings import initialise_stores

            with timings.phase("prefect server"):
                use_local_server()  # before Prefect is imported: it reads PREFECT_API_URL once
            with timings.phase("stores"):
                initialise_stores()
        try:
            app()
        finally:
            timings.mark("command end")
    except SystemExit as exc:  # typer ends every command with one
        if isinstance(exc.code, str):
            print(exc.code, file=sys.stderr)
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except TiangouError as exc:
        Console(stderr=True).print(f"[bold red]error:[/] {exc}", highlight=False)
        code = 2
    except KeyboardInterrupt:
        Console(stderr=True).print("[yellow]interrupted[/]")
        code = 130
    _leave(code)

if __name__ == "__main__":
    main()
