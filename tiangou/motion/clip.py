"""MotionClip: the one object that carries motion between every stage.

A clip holds T frames of one robot's motion at a fixed rate:

- ``t``: time [s], shape (T,), strictly increasing
- ``root_pos``: base position in the world [m], shape (T, 3)
- ``root_quat``: base orientation, (x, y, z, w), shape (T, 4)
- ``q``: joint angles [rad], shape (T, 12), platform order (FR, FL, RR, RL × abduction, thigh, calf)
- ``foot_pos``: foot positions in the world [m], shape (T, 4, 3)
- ``contacts``: foot contact flags, shape (T, 4), bool
- ``gait``: gait label per frame, shape (T,), str
- ``robot``: name of the robot the clip is for (``go1``, ``tiangou``, …)
- ``meta``: free-form metadata (source file, estimations made, retarget variant, …)

Clips are written as parquet (one row per frame, flat columns, metadata in the schema) and read
back exactly (:meth:`save`, :meth:`load`).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from tiangou.errors import DataError
from tiangou.paths import atomic_write

LEGS = ("FR", "FL", "RR", "RL")
JOINT_COLUMNS = [f"q_{leg}_{k}" for leg in LEGS for k in ("abduction", "thigh", "calf")]
FOOT_COLUMNS = [f"foot_{leg}_{a}" for leg in LEGS for a in "xyz"]
CONTACT_COLUMNS = [f"contact_{leg}" for leg in LEGS]
ROOT_COLUMNS = ["root_x", "root_y", "root_z", "root_qx", "root_qy", "root_qz", "root_qw"]


@dataclass
class MotionClip:
    t: np.ndarray
    root_pos: np.ndarray
    root_quat: np.ndarray
    q: np.ndarray
    foot_pos: np.ndarray
    contacts: np.ndarray
    gait: np.ndarray
    robot: str
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.t = np.asarray(self.t, dtype=float)
        n = self.t.shape[0]
        self.root_pos = np.asarray(self.root_pos, dtype=float).reshape(n, 3)
        self.root_quat = np.asarray(self.root_quat, dtype=float).reshape(n, 4)
        self.q = np.asarray(self.q, dtype=float).reshape(n, 12)
        self.foot_pos = np.asarray(self.foot_pos, dtype=float).reshape(n, 4, 3)
        self.contacts = np.asarray(self.contacts, dtype=bool).reshape(n, 4)
        self.gait = np.asarray(self.gait, dtype=object).reshape(n)

    # -- properties ------------------------------------------------------------------------------
    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def dt(self) -> float:
        """Median frame interval [s]."""
        return float(np.median(np.diff(self.t))) if len(self) > 1 else 0.0

    @property
    def fps(self) -> float:
        return 1.0 / self.dt if self.dt > 0 else 0.0

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self) else 0.0

    @property
    def gaits(self) -> list[str]:
        """Gait labels in order of first appearance."""
        seen: dict[str, None] = {}
        for g in self.gait:
            seen.setdefault(str(g), None)
        return list(seen)

    def slice(self, start: int, stop: int) -> MotionClip:
        """Frames [start, stop) as a new clip (metadata copied)."""
        s = slice(start, stop)
        return MotionClip(self.t[s], self.root_pos[s], self.root_quat[s], self.q[s], self.foot_pos[s],
                          self.contacts[s], self.gait[s], self.robot, dict(self.meta))

    def select_gait(self, gait: str) -> MotionClip:
        """The frames labelled ``gait`` as a new clip: its longest contiguous run (the first of equals), so a
        programme's short settling Stand before its first gait is not taken for its Stand segment."""
        idx = np.flatnonzero(self.gait == gait)
        if idx.size == 0:
            raise DataError(f"clip of {self.robot}: no frames with gait {gait!r} (gaits: {', '.join(self.gaits)})")
        breaks = np.flatnonzero(np.diff(idx) > 1)
        starts = np.concatenate([[idx[0]], idx[breaks + 1]])
        stops = np.concatenate([idx[breaks] + 1, [idx[-1] + 1]])
        best = int(np.argmax(stops - starts))
        clip = self.slice(int(starts[best]), int(stops[best]))
        clip.meta["gait"] = gait
        return clip

    # -- I/O -------------------------------------------------------------------------------------
    def to_frame(self) -> pd.DataFrame:
        cols: dict[str, Any] = {"t": self.t}
        for i, c in enumerate(ROOT_COLUMNS):
            cols[c] = self.root_pos[:, i] if i < 3 else self.root_quat[:, i - 3]
        for i, c in enumerate(JOINT_COLUMNS):
            cols[c] = self.q[:, i]
        flat_feet = self.foot_pos.reshape(len(self), 12)
        for i, c in enumerate(FOOT_COLUMNS):
            cols[c] = flat_feet[:, i]
        for i, c in enumerate(CONTACT_COLUMNS):
            cols[c] = self.contacts[:, i]
        cols["gait"] = self.gait.astype(str)
        return pd.DataFrame(cols)

    def save(self, path: str | Path) -> Path:
        """Write the clip as parquet (atomically: a temporary file then a rename)."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        table = pa.Table.from_pandas(self.to_frame(), preserve_index=False)
        meta = {b"tiangou.clip": json.dumps({"robot": self.robot, "meta": self.meta}, default=str).encode()}
        table = table.replace_schema_metadata({**(table.schema.metadata or {}), **meta})
        with atomic_write(path) as tmp:
            pq.write_table(table, tmp)
        return path

    @classmethod
    def from_frame(cls, df: pd.DataFrame, robot: str, meta: dict[str, Any] | None = None, source: str = "<frame>") -> MotionClip:
        missing = [c for c in ["t", *ROOT_COLUMNS, *JOINT_COLUMNS, *FOOT_COLUMNS, *CONTACT_COLUMNS, "gait"] if c not in df.columns]
        if missing:
            raise DataError(f"{source}: missing column(s) {', '.join(missing)}")
        n = len(df)
        return cls(
            t=df["t"].to_numpy(float),
            root_pos=df[ROOT_COLUMNS[:3]].to_numpy(float),
            root_quat=df[ROOT_COLUMNS[3:]].to_numpy(float),
            q=df[JOINT_COLUMNS].to_numpy(float),
            foot_pos=df[FOOT_COLUMNS].to_numpy(float).reshape(n, 4, 3),
            contacts=df[CONTACT_COLUMNS].to_numpy(bool),
            gait=df["gait"].astype(str).to_numpy(object),
            robot=robot,
            meta=meta or {},
        )

    @classmethod
    def load(cls, path: str | Path) -> MotionClip:
        """Read a clip written by :meth:`save`; errors name the file."""
        path = Path(path)
        try:
            table = pq.read_table(path)
        except FileNotFoundError:
            raise DataError(f"{path}: file not found") from None
        except (pa.ArrowInvalid, OSError) as exc:
            raise DataError(f"{path}: not a readable parquet file ({exc})") from None
        raw = (table.schema.metadata or {}).get(b"tiangou.clip")
        if raw is None:
            raise DataError(f"{path}: not a MotionClip file (no 'tiangou.clip' metadata)")
        info = json.loads(raw)
        return cls.from_frame(table.to_pandas(), info["robot"], info.get("meta", {}), source=str(path))
