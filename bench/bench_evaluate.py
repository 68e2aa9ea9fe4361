"""The full evaluation of a policy bundle (defaults of conf/evaluate.yaml), with wall times: prints the summary.

Through the robot agent and the simulated Tiangou in lockstep (``evaluate.transport``), Go1 under the MPC
beside it; writes the tables, figures and report to ``--out``.

    .venv/bin/python bench/bench_evaluate.py                                   # the committed policy, ~1-2 min
    .venv/bin/python bench/bench_evaluate.py --bundle other.zip --out /tmp/eval --set evaluate.go1=false
    .venv/bin/python bench/bench_evaluate.py --out /tmp/eval     # also the outputs, and what the videos added
"""

from __future__ import annotations

import argparse
import time

import pandas as pd

from tiangou.config import load_config
from tiangou.evaluate.suite import evaluate_bundle, write_outputs
from tiangou.paths import data_dir


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bundle", default=str(data_dir() / "policies" / "command" / "deploy_bundle.zip"))
    ap.add_argument("--out", default=None, help="Write tables, figures and report.html here.")
    ap.add_argument("--set", action="append", default=[], dest="overrides")
    args = ap.parse_args()
    cfg = load_config(overrides=args.overrides)
    data = open(args.bundle, "rb").read()
    marks: list[tuple[str, float]] = []
    t0 = time.perf_counter()
    ev = evaluate_bundle(data, cfg, progress=lambda msg: marks.append((msg, time.perf_counter())))
    end = time.perf_counter()
    pd.set_option("display.width", 200)
    pd.set_option("display.max_colwidth", 60)
    print(ev.tables["summary"].to_string(index=False))
    print()
    print(ev.tables["tracking"][["robot", "segment", "quantity", "commanded", "achieved", "relative_error", "tracked"]]
          .to_string(index=False))
    print()
    if "sim_to_sim" in ev.tables:
        print("sim-to-sim (the joystick sequence in each simulator):")
        print(ev.tables["sim_to_sim"].to_string(index=False))
        print()
    print("key:", {k: round(v, 4) for k, v in ev.key.items()})
    print(f"wall {end - t0:.1f} s; per walk:")
    for (msg, start), (_, stop) in zip(marks, [*marks[1:], ("end", end)], strict=True):
        print(f"  {msg:<40} {stop - start:6.1f} s")
    if args.out:
        t1 = time.perf_counter()
        files = write_outputs(ev, cfg.evaluate, args.out)
        print(f"outputs {time.perf_counter() - t1:.1f} s, of which the videos (evaluate.video) "
              f"{ev.meta.get('video_wall_s', 0.0):.1f} s: "
              + ", ".join(p.name for k, p in files.items() if k.startswith("video:") and p.suffix == ".webm"))
        print("report:", files["report"])


if __name__ == "__main__":
    main()
