"""Walk a training run's checkpoints through the robot agent on the joystick sequence and pick the best.

The env's evaluation (nominal episodes from reference state initialisation) does not see what the agent
does: a start from the stand pose, the leash, the joystick's switches. This tool bundles each checkpoint
(as ``tools/bundle_checkpoint.py`` does), walks the paper's sequence only (PyBullet, lockstep; Go1, mobility,
robustness, cross-check and videos off unless ``--set`` turns them on), and prints one row per checkpoint:
survival, tracking error, the achieved speed or yaw rate of every segment, and how many segments are tracked
(within ``evaluate.tolerance``). With ``--eval-set "evaluate.cross_check=[mujoco]"`` the sequence is walked
in MuJoCo too, and its survival and tracking error are columns beside PyBullet's.

The pick follows the champion rule of ``tiangou evaluate`` (survival over the sequence first, then tracking
error: :func:`tiangou.evaluate.metrics.better`), unless ``--rule tracked`` puts the number of tracked segments
first (then survival, then tracking error). The table is written to ``--out`` as ``checkpoints.csv``, and the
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
import re
import shutil
import sys
import tempfile
import time
from pathlib import Path

import pandas as pd

#: the evaluation reduced to the joystick sequence walked through the agent
SEQUENCE_ONLY = ["evaluate.go1=false", "evaluate.mobility.enabled=false", "evaluate.robustness.enabled=false",
                 "evaluate.cross_check=[]", "evaluate.video.enabled=false"]


def checkpoints(run_dir: Path, every: int, start: int, only: list[int]) -> list[tuple[int, Path]]:
    """``model_<it>.pt`` in ``run_dir``, by iteration: those in ``only``, else every ``every``-th from ``start``
    (the last one always)."""
    found = sorted((int(m.group(1)), p) for p in run_dir.glob("model_*.pt")
                   if (m := re.fullmatch(r"model_(\d+)\.pt", p.name)))
    if not found:
        raise SystemExit(f"error: {run_dir}: no model_<iteration>.pt checkpoints")
    if only:
        have = dict(found)
        missing = [i for i in only if i not in have]
        if missing:
            raise SystemExit(f"error: {run_dir}: no checkpoint for iteration(s) {missing}; "
                             f"found {[i for i, _ in found]}")
        return [(i, have[i]) for i in only]
    picked = [(i, p) for i, p in found if i >= start and (every <= 1 or i % every == 0)]
    if found[-1] not in picked:
        picked.append(found[-1])
    return picked


def row_of(it: int, ev) -> dict:
    """One table row from an :class:`~tiangou.evaluate.suite.Evaluation` of the sequence."""
    tab = ev.tables["tracking"]
    tab = tab[tab["robot"] == "tiangou"]
    row: dict = {"iteration": it, "survival": ev.key["survival"], "tracking_error": ev.key["tracking_error"],
                 "tracked": int(tab["tracked"].astype(bool).sum()), "segments": len(tab)}
    for _, r in tab.iterrows():
        row[f"{r['segment']}"] = float(r["achieved"]) if pd.notna(r["achieved"]) else float("nan")
    s2s = ev.tables.get("sim_to_sim")
    if s2s is not None:  # --eval-set "evaluate.cross_check=[mujoco]": the sequence walked in the others too
        for _, r in s2s[s2s["role"] != "evaluation"].iterrows():
            row[f"{r['simulator']}.survival"] = float(r["survival"])
            row[f"{r['simulator']}.tracking_error"] = float(r["tracking_error"])
    mob = ev.tables.get("mobility")
    if mob is not None:  # --eval-set evaluate.mobility.enabled=true: the Fig. 16-17 walks (40 kg) too
        for _, r in mob.iterrows():
            row[f"{r['walk']}.survival"] = float(r["survival"])
            if "peak_mps" in r and pd.notna(r["peak_mps"]):
                row[f"{r['walk']}.peak_mps"] = float(r["peak_mps"])
    return row


def rank_key(rule: str):
    """Sort key (higher is better) for a row under ``rule``."""
    def key(r: dict) -> tuple:
        if "error" in r:
            return (-1, -1.0, float("-inf"))
        if rule == "tracked":
            return (r["tracked"], r["survival"], -r["tracking_error"])
        if rule == "load":
            return (r.get("load.survival", 0.0), r["survival"], r.get("load.peak_mps", 0.0), -r["tracking_error"])
        return (r["survival"], -r["tracking_error"], 0)
    return key


def main(argv: list[str] | None = None) -> int:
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
    ap.add_argument("--rule", choices=["champion", "tracked", "load"], default="champion",
                    help="champion: survival, then tracking error; tracked: segments tracked first; load: the "
                         "loaded walk's survival and peak speed first (needs evaluate.mobility.enabled=true)")
    args = ap.parse_args(argv)

    from tiangou.config import load_config
    from tiangou.deploy.bundle import bundle_checkpoint
    from tiangou.evaluate.suite import evaluate_bundle

    overrides = list(args.overrides)
    if args.ppo_file:
        from flows.commands.train import ppo_file_overrides

        overrides = ppo_file_overrides(Path(args.ppo_file)) + overrides
    cfg = load_config(args.preset, overrides)
    ecfg = load_config(overrides=SEQUENCE_ONLY + list(args.eval_overrides))
    args.out.mkdir(parents=True, exist_ok=True)
    rows: list[dict] = []
    bundles: dict[int, Path] = {}
    work = Path(tempfile.mkdtemp(prefix="pick_", dir=args.out))
    try:
        for it, path in checkpoints(args.run_dir, args.every, args.start, args.checkpoint):
            t0 = time.perf_counter()
            try:
                d = work / str(it)
                _, bundle = bundle_checkpoint(path, cfg.ppo, cfg.env, args.clip, d)
                zp = Path(bundle["path"])
                ev = evaluate_bundle(zp.read_bytes(), ecfg)
                row = row_of(it, ev)
                bundles[it] = zp
            except Exception as exc:  # a broken checkpoint is a row, not the end of the table
                row = {"iteration": it, "error": f"{type(exc).__name__}: {exc}"}
            row["wall_s"] = round(time.perf_counter() - t0, 1)
            rows.append(row)
            print(" ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}" for k, v in row.items()), flush=True)
        table = pd.DataFrame(rows)
        table.to_csv(args.out / "checkpoints.csv", index=False)
        ok = [r for r in rows if "error" not in r]
        if not ok:
            print("error: no checkpoint could be walked", file=sys.stderr)
            return 1
        best = max(ok, key=rank_key(args.rule))
        dest = args.out / "best"
        dest.mkdir(exist_ok=True)
        for f in bundles[best["iteration"]].parent.iterdir():
            shutil.copy2(f, dest / f.name)
        pd.set_option("display.width", 200)
        print(table.to_string(index=False))
        print(f"best ({args.rule} rule): iteration {best['iteration']}, survival {best['survival']:.3f}, "
              f"tracking error {best['tracking_error']:.3f}, {best['tracked']}/{best['segments']} segments tracked "
              f"-> {dest / 'deploy_bundle.zip'}")
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    raise SystemExit(main())
