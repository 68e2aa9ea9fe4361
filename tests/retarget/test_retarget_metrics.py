"""Eq. 4–6 on hand-computed examples, and the ablation table's relative columns."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.retarget.ablation import ablation_table, summary
from tiangou.retarget.figures import ablation_figures
from tiangou.retarget.metrics import ee_pos_l2, foot_slip, joint_velocity_norms, retarget_metrics


def test_ee_pos_l2_is_mean_over_frames_and_feet():
    fk = np.zeros((2, 4, 3))
    tar = np.zeros((2, 4, 3))
    tar[0, 0] = [3.0, 4.0, 0.0]  # 5 m off on one foot of one frame
    tar[1, 2] = [0.0, 0.0, 1.0]  # 1 m off on another
    assert ee_pos_l2(fk, tar) == pytest.approx(6.0 / 8)


def test_joint_velocity_norm_per_frame():
    q = np.zeros((3, 12))
    q[1, 0], q[1, 1] = 0.03, 0.04  # |Δq| = 0.05 rad over 0.01 s -> 5 rad/s
    q[2] = q[1]
    np.testing.assert_allclose(joint_velocity_norms(q, 0.01), [5.0, 0.0])


def test_foot_slip_counts_only_horizontal_motion_of_feet_in_contact_twice():
    fk = np.zeros((3, 4, 3))
    fk[1, 0] = [0.3, 0.4, 0.9]  # foot 0 moves 0.5 m horizontally (and 0.9 m up: ignored)
    fk[2, 0] = fk[1, 0]
    fk[1, 1] = [1.0, 0.0, 0.0]  # foot 1 moves but lifted at t=0 -> not counted at t=1
    fk[2, 1] = [2.0, 0.0, 0.0]  # ... counted at t=2 (contact at 1 and 2): 1 m
    contacts = np.array([[1, 0, 0, 0], [1, 1, 0, 0], [1, 1, 0, 0]], dtype=bool)
    slip, pairs = foot_slip(fk, contacts)
    assert slip == pytest.approx(1.5)
    assert pairs == 3


def test_retarget_metrics_bundle():
    fk = np.zeros((3, 4, 3))
    q = np.zeros((3, 12))
    q[2, 0] = 0.1
    m = retarget_metrics(fk, fk + [0, 0, 0.01], fk, q, np.ones((3, 4), bool), dt=0.1, seconds=0.3)
    assert m["ee_pos_l2"] == pytest.approx(0.01) and m["ee_pos_l2_raw"] == 0.0
    assert m["joint_vel_l2"] == pytest.approx(0.5) and m["joint_vel_l2_peak"] == pytest.approx(1.0)
    assert m["ms_per_frame"] == pytest.approx(100.0)


def _rows():
    rows = []
    for gait, scale in (("Trot", 1.0), ("Pace", 2.0)):
        for variant, f in (("ik", 1.0), ("car", 0.5), ("car-cc", 0.75)):
            rows.append({"gait": gait, "variant": variant, "ee_pos_l2": scale * f, "ee_pos_l2_raw": scale,
                         "joint_vel_l2": 4.0 * f, "joint_vel_l2_peak": 8.0, "foot_slip": 0.0 if variant == "ik" else f,
                         "ms_per_frame": 1.0, "checks_passed": True})
    return rows


def test_ablation_table_relative_changes():
    table = ablation_table(_rows()[::-1])  # order of rows does not matter
    assert list(table["gait"]) == ["Pace"] * 3 + ["Trot"] * 3  # gaits in order of first appearance
    row = table[(table.gait == "Trot") & (table.variant == "car")].iloc[0]
    assert row["ee_pos_l2_vs_ik_pct"] == pytest.approx(-50.0)
    assert row["ee_pos_l2_vs_car_pct"] == pytest.approx(0.0)
    cc = table[(table.gait == "Pace") & (table.variant == "car-cc")].iloc[0]
    assert cc["ee_pos_l2_vs_car_pct"] == pytest.approx(50.0)
    assert cc["joint_vel_l2_vs_ik_pct"] == pytest.approx(-25.0)
    assert np.isnan(cc["foot_slip_vs_ik_pct"])  # IK slip is zero: no relative change
    avg = summary(table)
    assert avg.loc["car", "ee_pos_l2_vs_ik_pct"] == pytest.approx(-50.0)


def test_ablation_figures_are_written(tmp_path):
    paths = ablation_figures(ablation_table(_rows()), tmp_path)
    assert [p.name for p in paths] == ["fig3_ee_pos_l2.png", "fig4_joint_vel_l2.png", "fig5_foot_slip.png",
                                       "fig6_processing_time.png"]
    for p in paths:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and p.stat().st_size > 5000
