"""``lcm-logger`` files of a robot's LCM bridge (walk-these-ways' ``lcm_position``) as Go1 log frames.

A log recorded on a robot running the bridge, under its MPC or any controller, carries
``leg_control_data`` (``leg_control_data_lcmt``: q, qd, tau_est in Unitree order FR, FL, RR, RL) and
``state_estimator_data`` (``state_estimator_lcmt``: quat (w, x, y, z), omegaBody, aBody, contact
estimates, and the base position ``p`` where the bridge estimates it). One row per joint-state event;
the base columns are the latest estimator event at or before it (zero-order hold, logger timestamps).

Columns written (``tiangou.motion.go1_log``): t, tick, IMU quaternion, gyro, acc, q, dq, tau, contacts
(``contact_estimate > 0.5``), and ``base_*`` position/velocity only when ``p`` is not identically zero
(otherwise the clip's root comes from leg odometry on ingest). A joint map (``deploy.wire``) turns a
bridge with another order or signs into the platform's.
"""

from __future__ import annotations

from pathlib import Path

import lcm
import numpy as np
import pandas as pd

from tiangou.errors import DataError
from tiangou.motion import go1_log as S

LEG_CONTROL = "leg_control_data"
STATE_ESTIMATOR = "state_estimator_data"


def log_channels(path: str | Path, limit: int = 2000) -> set[str]:
    """Channels among the first ``limit`` events of an LCM log (empty if unreadable)."""
    try:
        log = lcm.EventLog(str(path), "r")
    except OSError:
        return set()
    seen: set[str] = set()
    try:
        for _ in range(limit):
            try:
                ev = log.read_next_event()
            except (OSError, ValueError, RuntimeError):
                break
            if ev is None:
                break
            seen.add(ev.channel)
    finally:
        log.close()
    return seen


def read_bridge_log(path: str | Path, joints=None) -> pd.DataFrame:
    """The Go1 log frame of a bridge log (module docstring); errors name the file and the event."""
    from tiangou.deploy.lcm_types import leg_control_data_lcmt, state_estimator_lcmt
    from tiangou.motion.lcm_log import iter_events

    path = Path(path)
    rows, base = [], None
    for index, ev in iter_events(path):
        try:
            if ev.channel == STATE_ESTIMATOR:
                base = state_estimator_lcmt.decode(ev.data)
            elif ev.channel == LEG_CONTROL and base is not None:
                leg = leg_control_data_lcmt.decode(ev.data)
                q, dq, tau = (np.asarray(v, float) for v in (leg.q, leg.qd, leg.tau_est))
                if joints is not None:
                    q, dq, tau = joints.to_platform(q), joints.to_platform(dq), joints.to_platform(tau)
                rows.append([ev.timestamp * 1e-6, leg.id, *base.quat, *base.omegaBody, *base.aBody, *q, *dq, *tau,
                             *(np.asarray(base.contact_estimate) > 0.5), *base.p, *base.vWorld])
        except ValueError as exc:
            raise DataError(f"{path}: event {index} on channel {ev.channel!r}: does not decode as the bridge's "
                            f"type ({exc})") from None
    if not rows:
        raise DataError(f"{path}: no {LEG_CONTROL!r} events after a {STATE_ESTIMATOR!r} event: not a bridge log")
    cols = ["t", "tick", *S.IMU_QUAT, *S.GYRO, *S.ACC, *S.Q, *S.DQ, *S.TAU, *S.CONTACT, *S.BASE_POS, *S.BASE_VEL]
    df = pd.DataFrame(rows, columns=cols)
    df["tick"] = df["tick"].astype("int64")
    if not np.any(df[S.BASE_POS].to_numpy()):
        df = df.drop(columns=[*S.BASE_POS, *S.BASE_VEL])  # the bridge does not estimate position
    return df


def write_bridge_log(df: pd.DataFrame, path: str | Path, with_position: bool = True) -> Path:
    """Write a Go1 log frame as the bridge would have published it (both channels per row)."""
    from tiangou.deploy.lcm_types import leg_control_data_lcmt, state_estimator_lcmt
    from tiangou.transforms import quat_to_matrix, wxyz_to_xyzw

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    log = lcm.EventLog(str(path), "w", overwrite=True)
    c = {k: df[k].to_numpy() for k in df.columns}
    n = len(df)
    for i in range(n):
        t_us = int(round(c["t"][i] * 1e6))
        se = state_estimator_lcmt()
        quat = [float(c[k][i]) for k in S.IMU_QUAT]
        se.quat = quat
        rot = quat_to_matrix(wxyz_to_xyzw(np.array(quat)))
        se.rpy = [0.0, 0.0, 0.0]
        se.omegaBody = [float(c[k][i]) for k in S.GYRO] if S.GYRO[0] in c else [0.0] * 3
        se.omegaWorld = (rot @ np.array(se.omegaBody)).tolist()
        se.aBody = [float(c[k][i]) for k in S.ACC] if S.ACC[0] in c else [0.0, 0.0, 9.81]
        se.aWorld = (rot @ np.array(se.aBody)).tolist()
        if S.CONTACT[0] in c:
            se.contact_estimate = [float(bool(c[k][i])) for k in S.CONTACT]
        else:
            se.contact_estimate = [float(c[k][i] > 5.0) for k in S.FOOT_FORCE] if S.FOOT_FORCE[0] in c else [1.0] * 4
        has_pos = with_position and S.BASE_POS[0] in c
        se.p = [float(c[k][i]) for k in S.BASE_POS] if has_pos else [0.0] * 3
        se.vWorld = [float(c[k][i]) for k in S.BASE_VEL] if has_pos and S.BASE_VEL[0] in c else [0.0] * 3
        se.vBody = (rot.T @ np.array(se.vWorld)).tolist()
        se.timestamp_us, se.id, se.robot_id = t_us, i, 0
        leg = leg_control_data_lcmt()
        leg.q = [float(c[k][i]) for k in S.Q]
        leg.qd = [float(c[k][i]) for k in S.DQ] if S.DQ[0] in c else [0.0] * 12
        leg.tau_est = [float(c[k][i]) for k in S.TAU] if S.TAU[0] in c else [0.0] * 12
        leg.p, leg.v = [0.0] * 12, [0.0] * 12
        leg.timestamp_us, leg.id, leg.robot_id = t_us, i, 0
        log.write_event(t_us, STATE_ESTIMATOR, se.encode())
        log.write_event(t_us, LEG_CONTROL, leg.encode())
    log.close()
    return path
