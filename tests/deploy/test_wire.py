"""The wire: walk-these-ways' fingerprints, generated code up to date, joint order and signs."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest

from tiangou.deploy import lcm_types as T
from tiangou.deploy.wire import (
    JointMap,
    RobotState,
    apply_leg_control,
    apply_state_estimator,
    decode_pd,
    pd_message,
)

ROOT = Path(__file__).resolve().parents[2]

#: base hashes in go1_gym_deploy/lcm_types/*.py of walk-these-ways (Improbable-AI), what its bridge decodes
WALK_THESE_WAYS = {"leg_control_data_lcmt": 0xA9A928B534BFC487, "state_estimator_lcmt": 0xEA87C8282EFFE5B6,
                   "rc_command_lcmt": 0xC7726B02EC3E7DE2, "pd_tau_targets_lcmt": 0x6D88128EF1291CC1}


@pytest.mark.parametrize("name", sorted(WALK_THESE_WAYS))
def test_fingerprints_match_walk_these_ways(name):
    base = WALK_THESE_WAYS[name]
    rotated = ((base << 1) & 0xFFFFFFFFFFFFFFFF) + (base >> 63)
    assert getattr(T, name)._get_hash_recursive([]) == rotated


def test_generated_code_is_up_to_date(tmp_path):
    spec = importlib.util.spec_from_file_location("gen_lcm_types", ROOT / "tools" / "gen_lcm_types.py")
    gen = importlib.util.module_from_spec(spec)
    sys.modules["gen_lcm_types"] = gen
    spec.loader.exec_module(gen)
    for path in gen.generate(tmp_path):
        committed = ROOT / "tiangou" / "deploy" / "lcm_types" / path.name
        assert committed.read_text() == path.read_text(), f"{committed} is stale: run `make lcm-types`"


def test_messages_round_trip():
    msg = pd_message(np.arange(12) * 0.1, np.full(12, 300.0), np.full(12, 10.0), JointMap(), 7)
    back = T.pd_tau_targets_lcmt.decode(msg.encode())
    assert back.id == 7 and np.allclose(back.q_des, np.arange(12) * 0.1) and back.kp[0] == 300.0


def test_joint_map_order_and_signs():
    rng = np.random.default_rng(0)
    order = tuple(int(i) for i in rng.permutation(12))
    sign = tuple(float(s) for s in rng.choice([-1.0, 1.0], 12))
    jm = JointMap(order, sign)
    x = rng.normal(size=12)
    wire = jm.to_wire(x)
    assert np.allclose(wire, np.asarray(sign) * x[list(order)])
    assert np.allclose(jm.to_platform(wire), x)
    # a command encoded for a bridge in this order decodes to the same platform targets and gains
    kp = np.linspace(1, 12, 12)
    out = decode_pd(T.pd_tau_targets_lcmt.decode(pd_message(x, kp, kp, jm).encode()), jm)
    assert np.allclose(out["q_des"], x) and np.allclose(out["kp"], kp)
    with pytest.raises(ValueError):
        JointMap((0,) * 12)


def test_state_messages_become_the_env_state_row():
    jm = JointMap()
    leg = T.leg_control_data_lcmt()
    leg.q, leg.qd = list(np.linspace(-1, 1, 12)), list(np.linspace(2, -2, 12))
    se = T.state_estimator_lcmt()
    yaw = 0.3
    se.quat = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]  # (w, x, y, z)
    se.omegaBody = [0.0, 0.0, 0.5]
    se.p = [1.0, 2.0, 0.5]
    st = RobotState()
    apply_leg_control(st, leg, jm, 1.0)
    apply_state_estimator(st, se, 1.5)
    row = st.as_row()
    assert row.shape == (37,) and np.allclose(row[:12], np.linspace(-1, 1, 12), atol=1e-6)
    assert np.allclose(st.quat, [0, 0, np.sin(yaw / 2), np.cos(yaw / 2)], atol=1e-6)
    assert np.allclose(st.ang_vel, [0, 0, 0.5], atol=1e-6)  # a yaw rate is the same in both frames
    assert st.last_arrival() == 1.0
