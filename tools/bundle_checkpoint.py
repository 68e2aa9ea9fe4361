"""Export a training checkpoint and write its deploy bundle (what `tiangou train` registers), without MLflow.

Usage::

    python tools/bundle_checkpoint.py CHECKPOINT --clip a.parquet --clip b.parquet --out DIR \
        [--preset command] [--ppo-file conf/ppo/command_hstar.yaml] [--set k=v ...]

Writes ``DIR/policy.pt``, ``DIR/policy.onnx``, ``DIR/policy.json`` and ``DIR/deploy_bundle.zip``, for the
``ppo`` and ``env`` sections the checkpoint was trained with (pass the same preset, ppo file and ``--set``
overrides as the training).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from tiangou.config import load_config
from tiangou.deploy.bundle import bundle_checkpoint


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("--clip", action="append", default=[])
    ap.add_argument("--out", required=True)
    ap.add_argument("--preset", default=None)
    ap.add_argument("--ppo-file", default=None, help="a ppo section YAML, as `tiangou train --ppo-file`")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    args = ap.parse_args()
    overrides = list(args.overrides)
    if args.ppo_file:
        from flows.commands.train import ppo_file_overrides

        overrides = ppo_file_overrides(Path(args.ppo_file)) + overrides
    cfg = load_config(args.preset, overrides)
    _, bundle = bundle_checkpoint(args.checkpoint, cfg.ppo, cfg.env, args.clip, args.out)
    print(json.dumps({k: v for k, v in bundle.items() if k != "layout"}, indent=1))


if __name__ == "__main__":
    main()
