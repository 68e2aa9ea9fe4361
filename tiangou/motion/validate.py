"""Validation of Go1 logs and motion arrays: every error names the file, the column or field and the row."""

from __future__ import annotations

import numpy as np
import pandas as pd

from tiangou.errors import DataError
from tiangou.motion import go1_log as S


def check_finite(values: np.ndarray, names: list[str], source: str) -> None:
    """values (T, C) with column names (C,): NaN or inf raises, naming the first bad column and row."""
    bad = ~np.isfinite(values)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise DataError(f"{source}: column {names[col]!r} row {row}: value {values[row, col]} is NaN or inf")


def check_time(t: np.ndarray, source: str, column: str = "t") -> None:
    """Timestamps [s] (T,): at least two, finite, strictly increasing."""
    if t.size < 2:
        raise DataError(f"{source}: {t.size} sample(s); a motion needs at least 2 (empty or truncated file?)")
    check_finite(t[:, None], [column], source)
    d = np.diff(t)
    if (d == 0).any():
        row = int(np.flatnonzero(d == 0)[0]) + 1
        raise DataError(f"{source}: column {column!r} row {row}: duplicated timestamp {t[row]}")
    if (d < 0).any():
        row = int(np.flatnonzero(d < 0)[0]) + 1
        raise DataError(f"{source}: column {column!r} row {row}: timestamp {t[row]} is not after {t[row - 1]} (non-monotonic)")


def check_quaternions(quat: np.ndarray, names: list[str], source: str, tol: float = 0.05) -> None:
    """Quaternions (T, 4) must be unit length within ``tol``."""
    norm = np.linalg.norm(quat, axis=1)
    bad = np.abs(norm - 1.0) > tol
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise DataError(f"{source}: columns {', '.join(names)} row {row}: quaternion norm {norm[row]:.4f} is not 1")


def check_joints(q: np.ndarray, lower: np.ndarray, upper: np.ndarray, names: list[str], source: str,
                 margin: float = 0.5) -> None:
    """Joint angles q (T, 12) [rad]; one more than ``margin`` [rad] outside the limits raises."""
    if q.ndim != 2 or q.shape[1] != 12:
        raise DataError(f"{source}: expected 12 joint angles per frame, got {q.shape[1] if q.ndim == 2 else q.shape}")
    out = (q < lower - margin) | (q > upper + margin)
    if out.any():
        row, col = np.argwhere(out)[0]
        hint = " (degrees instead of radians?)" if np.abs(q).max() > 2 * np.pi else ""
        raise DataError(f"{source}: column {names[col]!r} row {row}: joint angle {q[row, col]:.3f} rad is far outside "
                        f"[{lower[col]:.3f}, {upper[col]:.3f}]{hint}")


def validate_go1_log(df: pd.DataFrame, source: str, lower: np.ndarray | None = None,
                     upper: np.ndarray | None = None) -> None:
    """Check a Go1 log frame (schema :mod:`tiangou.motion.go1_log`); raises :class:`DataError`."""
    if len(df) == 0:
        raise DataError(f"{source}: no rows (empty or truncated file)")
    missing = [c for c in S.REQUIRED if c not in df.columns]
    if missing:
        raise DataError(f"{source}: missing column(s) {', '.join(missing)}")
    numeric = [c for c in S.ALL if c in df.columns and c not in ("gait", *S.CONTACT)]
    try:
        values = df[numeric].to_numpy(float)
    except (TypeError, ValueError):
        for c in numeric:
            conv = pd.to_numeric(df[c], errors="coerce")
            if conv.isna().any():
                row = int(np.flatnonzero(conv.isna().to_numpy())[0])
                raise DataError(f"{source}: column {c!r} row {row}: {df[c].iloc[row]!r} is not a number") from None
        raise
    check_finite(values, numeric, source)
    check_time(df["t"].to_numpy(float), source)
    check_quaternions(df[S.IMU_QUAT].to_numpy(float), S.IMU_QUAT, source)
    if lower is not None and upper is not None:
        check_joints(df[S.Q].to_numpy(float), lower, upper, S.Q, source)
