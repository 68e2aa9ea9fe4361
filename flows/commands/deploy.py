"""``tiangou deploy``, ``robot-agent``, ``sim-robot``, ``joystick`` and ``keygen``: the robot link over LCM."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from flows.commands._common import Overrides, Preset, console, overrides_of
from tiangou.deploy.wire import open_lcm
from tiangou.errors import ConfigError

LcmUrl = Annotated[str | None, typer.Option("--lcm-url", help="LCM URL (default: deploy.lcm_url, UDP multicast with ttl=0).")]
KeyFile = Annotated[Path | None, typer.Option("--key-file", help="Shared key file (default: $TIANGOU_DEPLOY_KEY, "
                                                                  "else deploy.agent.key_file).")]


def _stop_on_signals() -> dict[str, bool]:
    """A flag that SIGINT and SIGTERM set, so a program ends its loop and writes its report (a supervisor
    or a test stops it with either; a background job may have SIGINT ignored)."""
    import signal

    flag = {"stop": False}

    def handler(_sig, _frame) -> None:
        flag["stop"] = True

    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, handler)
    return flag


def _write_report(path: Path | None, data: dict) -> None:
    from tiangou.paths import atomic_write

    if path is not None:
        with atomic_write(path) as tmp:
            tmp.write_text(json.dumps(data, indent=1))


def _newton_metres(limits) -> str:
    """A torque clamp per joint as text: one figure when all joints share it."""
    values = sorted({float(v) for v in limits})
    return f"{values[0]:g} N·m" if len(values) == 1 else f"{'/'.join(f'{v:g}' for v in values)} N·m"


def register(app: typer.Typer) -> None:
    @app.command("deploy")
    def deploy_cmd(
        alias: Annotated[str | None, typer.Option("--alias", help="Registry alias (default: deploy.alias, 'champion': the best policy `tiangou evaluate` measured).")] = None,
        version: Annotated[int | None, typer.Option("--version", help="Registry version number.")] = None,
        run: Annotated[str | None, typer.Option("--run", help="The MLflow run that registered the policy.")] = None,
        lcm_url: LcmUrl = None,
        rollback: Annotated[bool, typer.Option("--rollback", help="Allow a version older than the running one.")] = False,
        key_file: KeyFile = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Push a registered policy to the robot agent over LCM, wait for its acknowledgement, record the
        deployment in MLflow and move the alias 'deployed' to it."""
        from tasks import timings

        with timings.phase("imports"):
            from flows.deploy import deploy_flow

        overrides = overrides_of(set_) + ([f"deploy.agent.key_file={key_file}"] if key_file else [])
        with timings.phase("flow"):
            out = deploy_flow(preset, overrides, alias, version, run, lcm_url, rollback)
        t = Table("policy", "target", "acknowledgement", "attempts", "resent", "bytes", "seconds")
        t.add_row(out["policy_id"], out["target"], out["status"], str(out["attempts"]), str(out["resent_chunks"]),
                  str(out["bytes"]), f"{out['seconds']:.2f}")
        console.print(t)
        console.print(f"alias '{out['alias_moved']}' → {out['policy_id']}; MLflow run {out['mlflow_run_id']}")

    @app.command("robot-agent")
    def robot_agent_cmd(
        lcm_url: LcmUrl = None,
        key_file: KeyFile = None,
        seconds: Annotated[float | None, typer.Option("--seconds", help="Stop after this long (default: until Ctrl-C).")] = None,
        state_dir: Annotated[Path | None, typer.Option("--state-dir", help="Where the last good policy is kept "
                                                       "(default: deploy.agent.state_dir, else <state>/agent).")] = None,
        payload: Annotated[float | None, typer.Option("--payload", help="Load carried [kg] (gravity offset).")] = None,
        report: Annotated[Path | None, typer.Option("--report", help="Write a JSON summary here on exit.")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """The program on the robot's computer: accepts verified policy pushes and runs the 50 Hz control
        loop with its safety layer against the robot's LCM bridge."""
        from tiangou.config import load_config
        from tiangou.deploy.agent import RobotAgent
        from tiangou.deploy.signing import load_key
        from tiangou.paths import state_dir as home

        cfg = load_config(preset, overrides_of(set_)).deploy
        key = load_key(cfg.agent.key_env, key_file or cfg.agent.key_file)
        if payload is not None:
            cfg.agent.payload_kg = payload
        url = lcm_url or cfg.lcm_url
        folder = state_dir or Path(cfg.agent.state_dir or home() / "agent")
        agent = RobotAgent(open_lcm(url), cfg, key, state_dir=folder)
        running = agent.running()
        console.print(f"robot agent on {url}; policy: {running[0] or 'none yet'}; state in {folder}")
        lim = agent.limits
        console.print(f"limits ({agent.spec.name}): torque {lim.torque_limit:g} N·m, target rate {lim.max_target_rate:g} rad/s")
        modes: dict[str, int] = {}
        clips: list[str] = []  # the reference clips the policy played, in order (a pass through Stand included)
        last: dict[str, str | None] = {"mode": None, "clip": None}

        def watch(cmd, _now) -> None:
            modes[agent.mode] = modes.get(agent.mode, 0) + 1
            if agent.mode != last["mode"]:
                console.print(f"mode {agent.mode}" + (f" ({agent.reason})" if agent.mode == "damping" else ""))
                last["mode"] = agent.mode
            clip = agent.player.current.name if agent.mode == "policy" and agent.player is not None else None
            if clip is not None and clip != last["clip"]:
                clips.append(clip)
            last["clip"] = clip

        agent.on_command = watch
        flag = _stop_on_signals()
        try:
            agent.run(seconds, should_stop=lambda: flag["stop"])
        finally:
            _write_report(report, {"commands": agent.sent, "modes": modes, "clips": clips, "policy": agent.running()[0],
                                   "version": agent.running()[1], "final_mode": agent.mode, "reason": agent.reason,
                                   "started_monotonic_s": agent.started_at, "link": agent.link.to_dict(agent.started_at)})

    def _cpu_backend(backend: str) -> str:
        if backend == "mujoco_warp":
            raise ConfigError("the simulated robot steps one world at a time at 500 Hz: use env.backend=pybullet or "
                              "mujoco (mujoco_warp is for batched training)")
        return backend

    @app.command("sim-robot")
    def sim_robot_cmd(
        lcm_url: LcmUrl = None,
        payload: Annotated[float, typer.Option("--payload", help="Extra trunk mass [kg] (paper's load test: 0-40).")] = 0.0,
        seconds: Annotated[float, typer.Option("--seconds", help="Simulated (= wall-clock) seconds to run.")] = 3600.0,
        report: Annotated[Path | None, typer.Option("--report", help="Write the base trajectory (JSON) here on exit.")] = None,
        log: Annotated[Path | None, typer.Option("--log", help="Also record the published state as an lcm-logger "
                                                 "file (a source for `tiangou ingest`).")] = None,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Simulated Tiangou at 500 Hz behind the bridge's wire (PyBullet, or env.backend=mujoco): publishes
        leg_control_data and state_estimator_data, applies pd_plustau_targets (clamped at the robot's peak joint
        torques, conf/robots/<robot>.yaml, or env.torque_limit)."""
        from tiangou.config import load_config
        from tiangou.deploy.sim_robot import SimRobot, SimRobotConfig
        from tiangou.deploy.wire import JointMap
        from tiangou.robots import load_robot

        cfg = load_config(preset, overrides_of(set_))
        url = lcm_url or cfg.deploy.lcm_url
        env = cfg.env
        robot = load_robot(cfg.deploy.agent.robot)
        sim = SimRobot(open_lcm(url), robot,
                       SimRobotConfig(sim_dt=env.sim_dt, torque_limit=env.torque_limit, friction=env.friction,
                                      payload_kg=payload, backend=_cpu_backend(env.backend)),
                       JointMap.from_config(cfg.deploy.wire))
        if log is not None:
            sim.record(str(log))
        console.print(f"simulated {robot.name} ({env.backend}) on {url}, payload {payload:g} kg, {seconds:g} s, "
                      f"torque clamp {_newton_metres(sim.torque_limit)}")
        flag = _stop_on_signals()
        try:
            sim.run(seconds, should_stop=lambda: flag["stop"])
        finally:
            out = sim.report()
            _write_report(report, out)
            console.print(f"moved {out.get('displacement')} m in {out['seconds']:.1f} s; commands {out['commands']}; "
                          f"fallen: {out['fallen']}")
            sim.close()

    @app.command("joystick")
    def joystick_cmd(
        script: Annotated[str | None, typer.Option("--script", help="Timed commands, e.g. "
                                                   "'3:forward,3:backward,2:left,2:right,2:stand' (default: the keyboard).")] = None,
        lcm_url: LcmUrl = None,
        rate: Annotated[float, typer.Option("--rate", help="Messages per second.")] = 20.0,
        preset: Preset = None,
        set_: Overrides = None,
    ) -> None:
        """Send rc_command from a script of timed commands or from the keyboard (w/s/a/d, space, x stop, q quit)."""
        from tiangou.config import load_config
        from tiangou.deploy import joystick

        cfg = load_config(preset, overrides_of(set_)).deploy
        lc = open_lcm(lcm_url or cfg.lcm_url)
        switch = cfg.agent.joystick.stop_switch
        if script:
            joystick.play(lc, joystick.parse_script(script), rate, stop_switch=switch)
        else:
            joystick.keyboard(lc, rate, stop_switch=switch)

    @app.command("keygen")
    def keygen_cmd(out: Annotated[Path, typer.Option("--out", "-o", help="Key file to write (mode 0600).")]) -> None:
        """Make the shared deploy key (32 random bytes, hex) for the robot agent and the deploying machine."""
        from tiangou.deploy.signing import write_key

        path = write_key(out)
        console.print(f"wrote {path}; use it as --key-file {path} or TIANGOU_DEPLOY_KEY=$(cat {path})")
