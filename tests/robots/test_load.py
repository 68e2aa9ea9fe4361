"""Load capacity: the stance QP against hand-computed cases, and Go1's and Tiangou's figures against the lever rule
and the legs' geometry computed here."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.robots.contact_forces import stance_forces
from tiangou.robots.load import STANCES, G, leg_shares, load_capacity, mass_model, max_payload, stance_torques
from tiangou.robots.stand import static_stand_torque
from tiangou.robots.urdf_model import parse_urdf

W = 100.0 * G  # a 100 kg body
RECT = np.array([[0.5, -0.2, -0.4], [0.5, 0.2, -0.4], [-0.5, -0.2, -0.4], [-0.5, 0.2, -0.4]])  # FR FL RR RL


def test_qp_four_feet_share_equally_around_the_centre():
    sol = stance_forces(RECT, np.array([0.0, 0.0, W]))
    np.testing.assert_allclose(sol.forces[:, 2], W / 4, rtol=1e-6)
    np.testing.assert_allclose(sol.forces[:, :2], 0.0, atol=1e-6)
    assert np.linalg.norm(sol.moment_residual) < 1e-6 and np.linalg.norm(sol.force_residual) < 1e-6


def test_qp_four_feet_lever_rule_with_the_centre_of_mass_behind():
    feet = RECT - np.array([-0.1, 0.0, 0.0])  # centre of mass 0.1 m behind the middle
    f = stance_forces(feet, np.array([0.0, 0.0, W])).forces[:, 2]
    rear = W * (0.5 + 0.1) / 1.0 / 2  # per rear foot: the lever rule along x, halves left/right
    np.testing.assert_allclose(f, [W / 2 - rear, W / 2 - rear, rear, rear], rtol=1e-5)


def test_qp_three_feet_statically_determinate():
    legs = [0, 1, 2]  # FR, FL, RR; the centre of mass at the middle of the rectangle
    sol = stance_forces(RECT[legs], np.array([0.0, 0.0, W]))
    # by hand: fz_FR + fz_FL + fz_RR = W; about y: 0.5 (FR + FL) - 0.5 RR = 0; about x: -0.2 FR + 0.2 FL - 0.2 RR = 0
    a = np.array([[1, 1, 1], [0.5, 0.5, -0.5], [-0.2, 0.2, -0.2]])
    expected = np.linalg.solve(a, [W, 0, 0])
    np.testing.assert_allclose(sol.forces[:, 2], expected, rtol=1e-4, atol=0.01)
    assert np.linalg.norm(sol.moment_residual) < 0.01


def test_qp_two_diagonal_feet_halves_and_no_tipping_on_the_line():
    sol = stance_forces(RECT[[0, 3]], np.array([0.0, 0.0, W]))
    np.testing.assert_allclose(sol.forces[:, 2], W / 2, rtol=1e-6)
    assert np.linalg.norm(sol.moment_residual) < 1e-6
    off = stance_forces(RECT[[0, 3]] - np.array([-0.1, 0.0, 0.0]), np.array([0.0, 0.0, W]))
    assert np.linalg.norm(off.moment_residual) > 1.0  # a CoM off the diagonal cannot be balanced: reported


def test_qp_friction_cone_holds_when_the_push_is_sideways():
    sol = stance_forces(RECT, np.array([300.0, 0.0, W]), mu=0.5)
    f = sol.forces
    assert np.all(f[:, 2] >= -1e-6) and np.all(np.abs(f[:, 0]) <= 0.5 * f[:, 2] + 1e-4)
    np.testing.assert_allclose(f.sum(axis=0), [300.0, 0.0, W], rtol=1e-3, atol=1e-3)


def _hand_leg(spec) -> tuple[float, float]:
    """Knee lever (horizontal knee-to-foot distance) and abduction lever (thigh offset) by hand, at the
    default pose: thigh and calf of equal length l, thigh angle θ, the foot under the thigh joint."""
    kind = {"tiangou": (0.30, 0.08), "go1": (0.213, 0.08)}[spec.name]
    theta = spec.default_q[1]
    return kind[0] * np.sin(theta), kind[1]


@pytest.mark.parametrize("name", ["go1", "tiangou"])
def test_capacity_against_hand_figures(name, request):
    spec = request.getfixturevalue("go1" if name == "go1" else "tiangou_spec")
    model = mass_model(spec)
    assert model.mass == pytest.approx(parse_urdf(spec.urdf_path).total_mass, rel=1e-6)
    hips_x = {"go1": 0.1881, "tiangou": 0.55}[name]
    rear = (hips_x - model.com[0]) / (2 * hips_x)  # the lever rule, feet under the hips
    shares = leg_shares(spec, model)
    np.testing.assert_allclose(shares, [(1 - rear) / 2, (1 - rear) / 2, rear / 2, rear / 2], rtol=2e-3)
    knee_lever, abd_lever = _hand_leg(spec)
    card = load_capacity(spec, margin=0.2, payload_kg=40.0)
    four = card["stances"][0]
    f_rear = model.mass * G * rear / 2
    assert four["peak_calf_nm"] == pytest.approx(f_rear * knee_lever, rel=0.02)
    assert four["peak_abduction_nm"] == pytest.approx(f_rear * abd_lever, rel=0.02)
    limit = spec.torque_limits[2]
    assert four["max_torque_ratio"] == pytest.approx(f_rear * knee_lever / limit, rel=0.02)
    assert four["max_weight_kg"] == pytest.approx(model.mass * limit / (f_rear * knee_lever), rel=0.02)
    # the payload with margin leaves exactly that margin at the worst joint
    p = max_payload(spec, STANCES["4 legs"], 0.2, model=model)
    mass = model.mass + p
    tau = stance_torques(spec, STANCES["4 legs"], mass, model.mass * model.com / mass)["torques"]
    assert np.max(np.abs(tau) / spec.torque_limits) == pytest.approx(0.8, abs=1e-3)
    assert [s["stance"] for s in card["stances"]] == list(STANCES)


def test_tiangou_cannot_carry_40kg_at_57_5_but_a_geared_knee_can(tiangou_spec):
    card = load_capacity(tiangou_spec, payload_kg=40.0)
    four = card["stances"][0]
    assert card["actuator_reading"] == "direct drive (ratio 1.0)"
    assert four["payload_kg"] < 40.0 and four["transmission_needed_with_payload"]["calf"] > 1.0
    geared = load_capacity(tiangou_spec.with_transmission((1.0, 1.0, 1.5)), payload_kg=40.0)
    assert "1.5" in geared["actuator_reading"] and geared["stances"][0]["payload_kg"] > 40.0


def test_gravity_offset_from_the_centre_of_mass(tiangou_spec):
    equal = static_stand_torque(tiangou_spec, 80.0)
    com = static_stand_torque(tiangou_spec, 80.0, "com")
    assert abs(com[8]) > abs(equal[8]) > abs(com[2])  # rear knee above the equal share, front knee below
    with pytest.raises(ValueError, match="equal, com"):
        static_stand_torque(tiangou_spec, 80.0, "even")


def test_transmission_is_validated(tiangou_spec):
    from tiangou.errors import RobotSpecError

    with pytest.raises(RobotSpecError, match="transmission"):
        tiangou_spec.with_transmission((1.0, 0.0, 1.0))
    np.testing.assert_allclose(tiangou_spec.with_transmission((1, 1, 2)).torque_limits[2::3], 115.0)


def test_robots_cli_prints_the_load_capacity_side_by_side():
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "flows.cli", "robots", "--no-log"], capture_output=True, text=True,
                         env={**__import__("os").environ, "COLUMNS": "200"})
    assert res.returncode == 0, res.stderr
    out = res.stdout
    assert "Load capacity" in out and "go1: stances" in out and "tiangou: stances" in out
    assert "direct drive (ratio 1.0)" in out and "weight on the rear legs" in out
