"""``tiangou prefect-server status|stop``: the local Prefect server the CLI starts and reuses (:mod:`flows.local_server`)."""

from __future__ import annotations

import typer

from flows.commands._common import console


def register(app: typer.Typer) -> None:
    group = typer.Typer(help="The local Prefect server that commands share on the embedded default (stops when idle).",
                        no_args_is_help=True)
    app.add_typer(group, name="prefect-server")

    @group.command("status")
    def status() -> None:
        """Whether it runs: its API URL, PIDs, when it started and its idle time."""
        from flows.local_server import IDLE_ENV, _alive, healthy, read_state

        state = read_state()
        if not state or not _alive(int(state.get("supervisor", 0) or 0)):
            console.print(f"no local Prefect server runs (the next flow command starts one; idle stop: ${IDLE_ENV})")
            return
        ok = "answers" if healthy(state["url"]) else "does not answer"
        console.print(f"{state['url']} {ok}: prefect {state['prefect']}, server pid {state['server']}, supervisor pid "
                      f"{state['supervisor']}, started {state['started']}, stops after {state['idle_s']:g} s idle",
                      highlight=False)

    @group.command("stop")
    def stop() -> None:
        """Stop it now (a later flow command starts a new one)."""
        from flows.local_server import stop_local_server

        console.print("stopped" if stop_local_server() else "no local Prefect server runs")
