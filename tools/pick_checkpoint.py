"""Walk a training run's checkpoints through the robot agent on the joystick sequence and pick the best.

The env's evaluation (nominal episodes from reference state initialisation) does not see what the agent
does: a start from the stand pose, the leash, the joystick's switches. This tool bundles each checkpoint
(as ``tools/bundle_checkpoint.py`` does), walks the paper's sequence only (PyBullet, lockstep; Go1, mobility,
robustness, cross-check and videos off unless ``--set`` turns them on), and prints one row per checkpoint:
survival, tracking error, the achieved speed or yaw rate of every segment, and how many segments are tracked
(within ``evaluate.tolerance``). With ``--eval-set "evaluate.cross_check=[mujoco]"`` the sequence is walked
in MuJoCo too, and its survival and tracking error are columns beside PyBullet's.

The pick follows ``--rule`` (:mod:`tiangou.evaluate.pick`, which the transfer flow's ``pick`` stage uses too):
by default the champion rule of ``tiangou evaluate`` (survival over the sequence first, then tracking error:
:func:`tiangou.evaluate.metrics.better`); ``tracked`` puts the number of tracked segments first; ``all_sims``
ranks by the worst simulator. The table is written to ``--out`` as ``checkpoints.csv``, and the
winner's bundle as ``best/deploy_bundle.zip``.

Usage::

    python tools/pick_checkpoint.py RUN_DIR --clip a.parquet --clip b.parquet --out DIR \
        [--preset command] [--ppo-file conf/ppo/command_hstar.yaml] [--set k=v ...] \
        [--every 100] [--from 400] [--checkpoint 620 --checkpoint 660] [--eval-set evaluate.key=value ...]

``--set`` are the training's overrides (as for ``bundle_checkpoint.py``); ``--eval-set`` override the
evaluation. A checkpoint that fails to bundle or walk is a row with its error, never the pick.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

import pandas as pd


def main(argv: list[str] | None = None) -> int:
    from tiangou.evaluate.pick import PICK_RULES

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, help="the training run's folder (its model_<iteration>.pt files)")
    ap.add_argument("--clip", action="append", default=[], required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--preset", default=None)
    ap.add_argument("--ppo-file", default=None)
    ap.add_argument("--set", action="append", default=[], dest="overrides", help="the training's overrides")
    ap.add_argument("--eval-set", action="append", default=[], dest="eval_overrides")
    ap.add_argument("--every", type=int, default=1, help="every N-th iteration (default: all)")
    ap.add_argument("--from", type=int, default=0, dest="start", help="first iteration to walk")
    ap.add_argument("--checkpoint", type=int, action="append", default=[], help="only these iterations")
    ap.add_argument("--switches", type=int, default=0,
                    help="also walk evaluate.switches' pairs at this many switch times each (the switches rule)")
    ap.add_argument("--rule", choices=PICK_RULES, default="champion",
                    help="champion: survival, then tracking error; tracked: segments tracked first; all_sims: the "
                         "worst simulator's survival, then its tracking error (needs a cross-check); load: the "
                         "loaded walk's survival and peak speed first (needs evaluate.mobility.enabled=true); switches: the "
                         "worst simulator's survival, then the switches held (needs --switches), then tracking")
    args = ap.parse_args(argv)

    from tiangou.config import load_config
    from tiangou.errors import ConfigError
    from tiangou.evaluate.pick import SEQUENCE_ONLY, checkpoints, describe, pick_checkpoint, walk_checkpoint

    overrides = list(args.overrides)
    if args.ppo_file:
        from flows.commands.train import ppo_file_overrides

        overrides = ppo_file_overrides(Path(args.ppo_file)) + overrides
    try:
        cfg = load_config(args.preset, overrides)
        switches = (["evaluate.switches.enabled=true", f"evaluate.switches.count={args.switches}"]
                    if args.switches > 0 else [])
        if args.rule == "switches" and not switches:
            raise ConfigError("--rule switches needs --switches N (the switch times walked per pair)")
        ecfg = load_config(overrides=SEQUENCE_ONLY + switches + list(args.eval_overrides))
        found = checkpoints(args.run_dir, args.every, args.start, args.checkpoint)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    args.out.mkdir(parents=True, exist_ok=True)
    work = Path(tempfile.mkdtemp(prefix="pick_", dir=args.out))

    seen: list[dict] = []

    def say(row: dict) -> None:
        seen.append(row)
        print(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)

    try:
        try:
            out = pick_checkpoint(found, lambda it, path, d: walk_checkpoint(path, cfg.ppo, cfg.env, args.clip, ecfg, d),
                                  work, args.rule, on_row=say)
        except ConfigError as exc:
            pd.DataFrame(seen).to_csv(args.out / "checkpoints.csv", index=False)
            print(f"error: {exc}", file=sys.stderr)
            return 1
        table = pd.DataFrame(out.rows)
        table.to_csv(args.out / "checkpoints.csv", index=False)
        dest = args.out / "best"
        dest.mkdir(exist_ok=True)
        for f in out.bundle.parent.iterdir():
            shutil.copy2(f, dest / f.name)
        pd.set_option("display.width", 200)
        print(table.to_string(index=False))
        print(f"best ({args.rule} rule): {describe(out.best)} -> {dest / 'deploy_bundle.zip'}")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
