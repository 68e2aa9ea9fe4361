"""Write a simulated Go1 log as parquet: the frame plus its run summary in the file's metadata."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from tiangou.paths import atomic_write


def run_summary(df: pd.DataFrame) -> dict:
    """Real-time factor, MPC solve time percentiles [ms] and the programme of a simulated log."""
    solves = np.asarray(df.attrs.get("mpc_solve_s", []), float)
    wall = float(df.attrs.get("wall_s", 0.0))
    sim = float(df.attrs.get("sim_s", 0.0))
    return {"sim_s": round(sim, 3), "wall_s": round(wall, 3), "rtf": round(sim / wall, 3) if wall > 0 else None,
            "mpc_solves": int(solves.size),
            "mpc_solve_ms_p50": round(float(np.percentile(solves, 50)) * 1e3, 3) if solves.size else None,
            "mpc_solve_ms_p99": round(float(np.percentile(solves, 99)) * 1e3, 3) if solves.size else None,
            "mpc_failures": int(df.attrs.get("mpc_failures", 0)), "fell_at": df.attrs.get("fell_at"),
            "physics_hz": df.attrs.get("physics_hz"), "log_hz": df.attrs.get("log_hz"),
            "segments": df.attrs.get("segments", [])}


def write_go1_log(df: pd.DataFrame, path: str | Path) -> Path:
    """Write ``df`` as parquet (atomically); the run summary goes under the ``tiangou.go1_log`` key."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pandas(df.reset_index(drop=True), preserve_index=False)
    meta = {b"tiangou.go1_log": json.dumps(run_summary(df), default=str).encode()}
    table = table.replace_schema_metadata({k: v for k, v in (table.schema.metadata or {}).items() if k != b"pandas"} | meta)
    with atomic_write(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")
    return path
