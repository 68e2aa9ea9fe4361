"""The Go1 and Tiangou models carry their published figures."""

from __future__ import annotations

import numpy as np
import pytest

from tiangou.robots import Kinematics, body_leg_ratio, leg_length
from tiangou.robots.geometry import legged_length_extension
from tiangou.robots.urdf_model import parse_urdf


def test_go1_constants(go1):
    urdf = parse_urdf(go1.urdf_path)
    j = urdf.joints
    for leg, sx, sy in (("FR", 1, -1), ("FL", 1, 1), ("RR", -1, -1), ("RL", -1, 1)):
        np.testing.assert_allclose(j[f"{leg}_hip_joint"].xyz, [sx * 0.1881, sy * 0.04675, 0.0], atol=1e-9)
        np.testing.assert_allclose(j[f"{leg}_thigh_joint"].xyz, [0.0, sy * 0.08, 0.0], atol=1e-9)
        np.testing.assert_allclose(j[f"{leg}_calf_joint"].xyz, [0.0, 0.0, -0.213], atol=1e-9)
        np.testing.assert_allclose(j[f"{leg}_foot_fixed"].xyz, [0.0, 0.0, -0.213], atol=1e-9)
        assert (j[f"{leg}_hip_joint"].lower, j[f"{leg}_hip_joint"].upper) == (-0.863, 0.863)
        assert (j[f"{leg}_thigh_joint"].lower, j[f"{leg}_thigh_joint"].upper) == (-0.686, 4.501)
        assert (j[f"{leg}_calf_joint"].lower, j[f"{leg}_calf_joint"].upper) == (-2.818, -0.888)
        assert [j[f"{leg}_{k}_joint"].effort for k in ("hip", "thigh", "calf")] == [23.7, 23.7, 35.55]
        assert urdf.links[f"{leg}_hip"] == 0.591
        assert urdf.links[f"{leg}_thigh"] == 0.92
        assert urdf.links[f"{leg}_calf"] == 0.1359
        assert urdf.links[f"{leg}_foot"] == 0.06
        for k in ("hip", "thigh", "calf"):
            assert urdf.links[f"{leg}_{k}_rotor"] == 0.089
    assert urdf.links["trunk"] == 5.204
    assert go1.foot_radius == 0.02
    assert urdf.total_mass == pytest.approx(13.0996, abs=1e-6)
    assert leg_length(go1) == pytest.approx(0.426)
    assert body_leg_ratio(go1) == pytest.approx(0.883, abs=0.001)


def test_tiangou_figures(tiangou_spec):
    urdf = parse_urdf(tiangou_spec.urdf_path)
    assert urdf.total_mass == pytest.approx(80.0, abs=0.1)
    assert body_leg_ratio(tiangou_spec) == pytest.approx(1.83, abs=0.01)
    np.testing.assert_allclose(tiangou_spec.torque_limits, 57.5)
    for name in tiangou_spec.joint_names:
        assert urdf.joints[name].kind == "revolute"
        assert urdf.joints[name].effort == 57.5
    assert Kinematics(tiangou_spec).standing_height() == pytest.approx(0.50, abs=0.005)
    assert (tiangou_spec.kp, tiangou_spec.kd) == (300.0, 10.0)
    kinds = {n: j.kind for n, j in urdf.joints.items() if "wheel" in n or "caster" in n}
    assert sorted(n for n, k in kinds.items() if k == "continuous") == [
        "L_caster_wheel_joint", "L_hub_wheel_joint", "R_caster_wheel_joint", "R_hub_wheel_joint"]
    assert sorted(n for n, k in kinds.items() if k == "revolute") == ["L_caster_arm_joint", "R_caster_arm_joint"]
    assert legged_length_extension(tiangou_spec.model.build) >= 0.4


def test_wheels_clear_ground_when_standing(tiangou_spec):
    """In legged mode the wheels hang above the ground at the standing height."""
    import pybullet as pb

    from tiangou.robots.pybullet_model import BulletRobot, new_client

    client = new_client()
    try:
        robot = BulletRobot(tiangou_spec, client, base_pos=(0, 0, 0.5))
        robot.reset(tiangou_spec.default_q, (0, 0, 0.5))
        for name, idx in robot.link_index.items():
            if "wheel" in name:
                lo, _ = pb.getAABB(robot.id, idx, physicsClientId=client)
                assert lo[2] > 0.2, name
    finally:
        pb.disconnect(client)


@pytest.mark.parametrize("backend", ["pybullet", "mujoco"])
@pytest.mark.parametrize("name", ["go1", "tiangou"])
def test_stands_under_pd_for_five_seconds(name, backend):
    from tiangou.robots import load_robot
    from tiangou.robots.stand import stand

    spec = load_robot(name)
    result = stand(spec, seconds=5.0, backend=backend)
    assert result.max_deviation < 0.05
    # held at the standing height: the last second within 1 cm of it
    assert np.abs(result.height[-int(1.0 / result.dt):] - result.nominal_height).max() < 0.01
    assert result.height.min() > 0.8 * result.nominal_height
    assert result.peak_torque <= spec.torque_limits.max() + 1e-9
    # no chatter: the last second is still
    last = result.height[-int(1.0 / result.dt):]
    assert np.ptp(last) < 1e-3


def test_pure_pd_without_offset_sags_tiangou(tiangou_spec):
    """Why the stand uses offset targets: a plain PD on the default pose sags Tiangou far below 0.50 m."""
    from tiangou.robots.stand import stand

    result = stand(tiangou_spec, seconds=1.5, offset_targets=False)
    assert result.height[-1] < result.nominal_height - 0.05
