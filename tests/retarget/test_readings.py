"""Each reading of the paper's open equations pinned on constructed motions, the GenLoco IK backend, the
paper-unit metrics, the named readings and the reproduction table."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tiangou.errors import ConfigError
from tiangou.retarget import RetargetConfig, retarget
from tiangou.retarget.config import IKConfig
from tiangou.retarget.contact_consistency import ContactConsistency
from tiangou.retarget.hybrid_z import HybridZ
from tiangou.retarget.ik import BulletIK
from tiangou.retarget.joint_filter import JointLowPass
from tiangou.retarget.metrics import paper_foot_slip, retarget_metrics, slip_contact_set
from tiangou.retarget.readings import apply_reading, known_readings, reading_options
from tiangou.retarget.reproduction import CLAIMS, NOT_IN_RUN, reproduction_markdown, reproduction_table
from tiangou.retarget.root_smoothing import RootSmoothing
from tiangou.robots import Kinematics

# -- Eq. 10 / Eq. 9: which value the constant weights ------------------------------------------------------


@pytest.mark.parametrize(("weight", "expected"), [("new", lambda n: 1 - 0.88 ** n), ("previous", lambda n: 1 - 0.12 ** n)])
def test_joint_filter_step_response_under_each_weight(weight, expected):
    jl = JointLowPass(0.12, weight)
    jl.step(np.zeros(12))
    out = [jl.step(np.ones(12))[0] for _ in range(5)]
    np.testing.assert_allclose(out, [expected(n) for n in range(1, 6)], rtol=1e-12)


@pytest.mark.parametrize(("weight", "kept"), [("new", 0.82), ("previous", 0.18)])
def test_root_smoothing_step_response_under_each_weight(weight, kept):
    rs = RootSmoothing(0.18, 0.2, weight)
    quat = np.array([0.0, 0.0, 0.0, 1.0])
    rs.step(np.zeros(3), quat)
    yaw = 0.5
    turned = np.array([0.0, 0.0, np.sin(yaw / 2), np.cos(yaw / 2)])
    pos, q = rs.step(np.array([1.0, 0.0, 0.0]), turned)
    assert pos[0] == pytest.approx(1 - kept)  # the step decays by `kept` per frame
    beta_new = 0.2 if weight == "new" else 0.8
    assert 2 * np.arctan2(q[2], q[3]) == pytest.approx(beta_new * yaw)


def test_bad_weight_is_refused():
    with pytest.raises(ValueError, match="jl.weight"):
        JointLowPass(0.12, "newest")
    with pytest.raises(ConfigError, match=r"retarget.jl.weight"):
        from tiangou.config import load_config

        load_config(None, ["retarget.jl.weight=newest"]).section("retarget")


# -- Eq. 7: the reference a planted foot is held to ---------------------------------------------------------


def _planted_targets():
    """Foot 0 touches down at frame 1 and its (drifting) target moves 1 cm per frame; FK lags 5 mm behind."""
    targets = np.zeros((4, 4, 3))
    targets[:, 0, 0] = [0.00, 0.10, 0.11, 0.12]
    stance = np.array([[0, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0], [1, 0, 0, 0]], dtype=bool)
    fk = targets.copy()
    fk[:, 0, 0] -= 0.005
    return targets, stance, fk


def test_contact_consistency_previous_target_holds_the_touchdown_target():
    targets, stance, _ = _planted_targets()
    cc = ContactConsistency("previous_target")
    xs = [cc.step(targets[t], stance[t])[0, 0] for t in range(4)]
    assert xs == pytest.approx([0.0, 0.10, 0.10, 0.10])  # locked where the foot touched down


def test_contact_consistency_previous_fk_holds_the_last_fk_foot():
    targets, stance, fk = _planted_targets()
    cc = ContactConsistency("previous_fk")
    xs = [cc.step(targets[t], stance[t], fk[t - 1] if t else None)[0, 0] for t in range(4)]
    # each stance frame takes last frame's FK foot (0.105, 0.095, ...), never the drifting target
    assert xs == pytest.approx([0.0, 0.10, 0.095, 0.105])
    assert cc.step(targets[3], np.zeros(4, bool), fk[3])[0, 0] == pytest.approx(0.12)  # lift-off releases it


# -- Eq. 8: a stance foot under a body that rises -----------------------------------------------------------


@pytest.mark.parametrize(("mode", "drop"), [("touchdown_height", 0.0), ("hip_increment", 0.02)])
def test_hybrid_z_step_under_each_mode(mode, drop):
    hz = HybridZ(0.02, 0.03, mode)
    targets = np.zeros((4, 3))
    toe = np.full(4, 0.02)  # planted source feet
    stance = np.ones(4, bool)
    z0 = hz.step(targets, toe, stance, np.full(4, 0.30))[:, 2]
    z1 = hz.step(targets, toe, stance, np.full(4, 0.32))[:, 2]  # the source's hips rise 2 cm
    np.testing.assert_allclose(z0, 0.03)  # touchdown: the ground-referenced height (radius shift 0.01)
    np.testing.assert_allclose(z1, 0.03 - drop)
    swing = hz.step(targets, np.full(4, 0.08), np.zeros(4, bool), np.full(4, 0.32))[:, 2]
    np.testing.assert_allclose(swing, 0.09)  # swing follows the source in both modes


# -- the GenLoco backend -------------------------------------------------------------------------------------


def _reachable(spec):
    base, quat = np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 0.0, 1.0])
    q_true = spec.default_q + np.tile([0.1, 0.3, -0.4], 4)
    return base, quat, Kinematics(spec).foot_positions(q_true, base, quat)[0]


def _residual(spec, base, quat, q, targets):
    return float(np.linalg.norm(Kinematics(spec).foot_positions(q, base, quat)[0] - targets, axis=1).max())


def test_genloco_backend_residual_on_a_reachable_target(tiangou_spec):
    base, quat, targets = _reachable(tiangou_spec)
    with BulletIK(tiangou_spec, IKConfig()) as ik:
        exact = _residual(tiangou_spec, base, quat, ik.solve(base, quat, targets, tiangou_spec.default_q), targets)
    with BulletIK(tiangou_spec, IKConfig(backend="genloco")) as ik:
        runs = [_residual(tiangou_spec, base, quat, ik.solve(base, quat, targets, tiangou_spec.default_q), targets)
                for _ in range(2)]
    assert exact < 1e-6
    # one IK2 call at PyBullet's default 20 iterations: close (< 0.1 mm here) but not exact
    assert exact < runs[0] < 1e-4
    assert runs[1] == runs[0]  # seed "rest": every frame starts from the rest pose again
    with BulletIK(tiangou_spec, IKConfig(backend="genloco", seed="previous")) as ik:
        seeded = [_residual(tiangou_spec, base, quat, ik.solve(base, quat, targets, tiangou_spec.default_q), targets)
                  for _ in range(3)]
    assert seeded[0] == pytest.approx(runs[0]) and seeded[2] < seeded[1] < seeded[0]  # it carries on from there


def test_zero_abduction_after_the_ik(tiangou_spec):
    base, quat, targets = _reachable(tiangou_spec)
    with BulletIK(tiangou_spec, IKConfig(backend="genloco", zero_abduction=True)) as ik:
        q = ik.solve(base, quat, targets, tiangou_spec.default_q)
    assert np.all(q[0::3] == 0.0) and np.any(q[1::3] != 0.0)


def test_pybullet_fk_agrees_with_numpy_fk(tiangou_spec):
    base, quat = np.array([0.1, -0.2, 0.55]), np.array([0.05, 0.02, 0.3, 1.0]) / np.linalg.norm([0.05, 0.02, 0.3, 1.0])
    q = tiangou_spec.default_q + np.tile([0.05, -0.2, 0.3], 4)
    with BulletIK(tiangou_spec) as ik:
        fk = ik.foot_positions(base, quat, q)
    np.testing.assert_allclose(fk, Kinematics(tiangou_spec).foot_positions(q, base, quat)[0], atol=1e-6)


def test_every_reading_retargets_a_trot(trot, go1, tiangou_spec):
    base = RetargetConfig()
    cars = {}
    for name in ("platform", "paper_printed", "paper_reading"):
        cfg = apply_reading(base, name)
        res = retarget(trot, go1, tiangou_spec, cfg, "car")
        assert np.isfinite(res.clip.q).all() and len(res.clip) == len(trot)
        cars[name] = res
    assert apply_reading(base, "paper_printed").ik.backend == "genloco"
    assert not np.allclose(cars["platform"].clip.q, cars["paper_reading"].clip.q)
    # paper_printed zeroes abduction after the IK; JL, the soft and the hard clip keep the clip's at 0
    assert np.all(cars["paper_printed"].clip.q[:, 0::3] == 0.0)
    assert not np.allclose(cars["platform"].clip.q[:, 0::3], 0.0)
    # the exact IK reaches its own targets, GenLoco's one call with abduction zeroed does not
    exact, genloco = (retarget(trot, go1, tiangou_spec, apply_reading(base, n), "ik") for n in ("platform", "paper_printed"))
    assert exact.metrics["paper_ee_pos_l2_mm"] < 1e-2 < genloco.metrics["paper_ee_pos_l2_mm"]


def test_warm_start_matters_under_the_genloco_rest_seed(trot, go1, tiangou_spec):
    cfg = RetargetConfig(ik={"backend": "genloco"})
    car, ws = (retarget(trot, go1, tiangou_spec, cfg, v) for v in ("car", "car-ws"))
    assert not np.allclose(car.q_ik, ws.q_ik)


# -- the metrics in the paper's units ------------------------------------------------------------------------


def test_paper_slip_per_frame_and_cumulative():
    fk = np.zeros((4, 4, 3))
    fk[1:, 0, 0] = [0.003, 0.006, 0.006]  # foot 0 slides 3 mm per frame for two frames
    fk[1:, 1, 0] = [0.1, 0.2, 0.3]  # foot 1 moves, but it is in swing
    contacts = np.zeros((4, 4), bool)
    contacts[:, 0] = True
    mean, total = paper_foot_slip(fk, contacts)
    assert total == pytest.approx(0.006) and mean == pytest.approx(0.002)
    m = retarget_metrics(fk, fk, fk, np.zeros((4, 12)), np.zeros((4, 4)), 0.01, 0.1, contacts)
    assert m["paper_foot_slip_cum_mm"] == pytest.approx(6.0) and m["paper_foot_slip_mm"] == pytest.approx(2.0)
    assert m["foot_slip"] == 0.0  # the source-flag slip uses the (empty) flags


def test_slip_contact_sets_and_joint_velocity_rms():
    src = np.array([[True, False, False, False]] * 2)
    fk = np.zeros((2, 4, 3))
    fk[..., 2] = [0.03, 0.2, 0.03, 0.2]  # feet 0 and 2 touch the ground (radius 0.03)
    flags = np.array([[0, 1, 0, 0]] * 2)
    assert slip_contact_set("source_height", src, fk, 0.03, 0.03, flags).tolist() == src.tolist()
    assert slip_contact_set("target_height", src, fk, 0.03, 0.03, flags)[0].tolist() == [True, False, True, False]
    assert slip_contact_set("source_flags", src, fk, 0.03, 0.03, flags)[0].tolist() == [False, True, False, False]
    q = np.zeros((3, 12))
    q[1, 0], q[2, 0] = 0.03, 0.03 + 0.04  # 3 then 4 rad/s
    m = retarget_metrics(np.zeros((3, 4, 3)), np.zeros((3, 4, 3)), np.zeros((3, 4, 3)), q, np.zeros((3, 4)), 0.01, 0.1)
    assert m["joint_vel_l2_rms"] == pytest.approx(np.sqrt((9 + 16) / 2))


def test_eq4_columns_say_which_targets(trot, go1, tiangou_spec):
    res = retarget(trot, go1, tiangou_spec, RetargetConfig(), "car")
    m = res.metrics
    assert m["paper_ee_pos_l2_mm"] == pytest.approx(1000 * m["ee_pos_l2"])
    assert m["paper_ee_pos_l2_raw_mm"] == pytest.approx(1000 * m["ee_pos_l2_raw"])
    assert m["paper_ee_pos_l2_raw_mm"] != pytest.approx(m["paper_ee_pos_l2_mm"])  # HZ/CC moved the targets


# -- readings -------------------------------------------------------------------------------------------------


def test_readings_resolve_and_bad_names_fail():
    assert {"platform", "paper_reading", "paper_printed"} <= set(known_readings())
    assert "quick" not in known_readings()  # a preset that only sizes the ablation is no reading
    assert reading_options("platform") == {}
    opts = reading_options("paper_reading")
    assert opts["jl"]["weight"] == "previous" and "ablation" not in opts
    with pytest.raises(ConfigError, match="unknown reading 'paper_typo'.*known: platform"):
        reading_options("paper_typo")
    with pytest.raises(ConfigError, match="sets no retarget option"):
        reading_options("quick")


def test_paper_reading_is_also_a_preset():
    from tiangou.config import load_config

    rc = load_config("paper_reading").retarget
    assert rc.ik.backend == "genloco" and rc.cc.reference == "previous_fk" and rc.hz.mode == "hip_increment"
    assert rc.model_dump() == apply_reading(RetargetConfig.model_validate(load_config().retarget.model_dump()),
                                            "paper_reading").model_dump()


# -- the reproduction table -----------------------------------------------------------------------------------


def _table(scale_error: float, reading: str):
    """A tiny ablation table: CAR lowers IK's error by 40 % * scale, CC removal raises it by 140 %."""
    from tiangou.retarget.ablation import ablation_table

    rows = []
    for gait in ("Trot", "Pace"):
        for variant, err, vel, slip in (("ik", 10.0, 10.0, 5.0), ("car", 10.0 * (1 - 0.4 * scale_error), 5.0, 4.0),
                                        ("car-cc", 10.0 * (1 - 0.4 * scale_error) * 2.4, 5.0, 8.0),
                                        ("car-jl", 6.0, 11.0, 4.0), ("car-rs", 6.0, 5.0, 4.6),
                                        ("car-ws", 6.0, 5.2, 4.0), ("car-hz", 6.0, 5.3, 4.0)):
            rows.append({"reading": reading, "rate_hz": 100.0, "gait": gait, "variant": variant,
                         "paper_ee_pos_l2_mm": err, "joint_vel_l2": vel, "paper_foot_slip_cum_mm": slip,
                         "checks_passed": True})
    return ablation_table(rows)


def test_reproduction_verdicts_and_status():
    table = pd.concat([_table(1.0, "a"), _table(-1.0, "b")], ignore_index=True)
    repro = reproduction_table(table).set_index("claim")
    assert list(repro.index) == [c.name for c in CLAIMS]
    assert repro.loc["car_vs_ik_error", "a @ 100 Hz [%]"] == pytest.approx(-40.0)
    assert repro.loc["car_vs_ik_error", "a @ 100 Hz verdict"] == "holds"
    assert repro.loc["car_vs_ik_error", "b @ 100 Hz verdict"] == "no"  # CAR raised the error there
    assert repro.loc["car_vs_ik_error", "status"] == "reproduced only under a (100 Hz)"
    assert repro.loc["car_vs_ik_joint_vel", "status"] == "reproduced"  # -50 % against the paper's -45 %
    assert repro.loc["car_vs_ik_slip", "a @ 100 Hz verdict"] == "holds (2/2 gaits down)"
    assert repro.loc["cc_error", "a @ 100 Hz [%]"] == pytest.approx(140.0)
    assert repro.loc["jl_joint_vel", "a @ 100 Hz [%]"] == pytest.approx(120.0)  # 11 against 5 rad/s
    assert repro.loc["jl_joint_vel", "a @ 100 Hz verdict"] == "holds"  # within 3x of the paper's +131 %
    assert repro.loc["rs_slip_turns", "status"] == NOT_IN_RUN  # no turn gait was run: measurable nowhere
    assert repro.loc["rs_slip_turns", "a @ 100 Hz verdict"] == NOT_IN_RUN
    assert repro.loc["ws_hz_joint_vel", "a @ 100 Hz [%]"] == pytest.approx(6.0)
    assert repro.loc["rs_error", "a @ 100 Hz verdict"] == "holds"  # 0 %: under the paper's 1 %
    assert repro.loc["cc_slip", "a @ 100 Hz verdict"] == "holds"  # +100 % against +101 %
    md = reproduction_markdown(reproduction_table(table))
    assert md.startswith("| claim | a @ 100 Hz | b @ 100 Hz | status |") and "−37 %" in md


def test_a_change_against_a_vanishing_reference_is_not_a_verdict():
    table = _table(1.0, "a")
    table.loc[table.variant == "ik", "paper_ee_pos_l2_mm"] = 1e-7  # the exact IK hits its own targets
    from tiangou.retarget.ablation import ablation_table

    repro = reproduction_table(ablation_table(table[["reading", "rate_hz", "gait", "variant", "paper_ee_pos_l2_mm",
                                                     "joint_vel_l2", "paper_foot_slip_cum_mm", "checks_passed"]]
                                            .to_dict("records")))
    row = repro.set_index("claim").loc["car_vs_ik_error"]
    assert row["a @ 100 Hz verdict"] == "n/a (reference ≈ 0)" and row["status"] == "n/a (reference ≈ 0)"
    # an absolute floor: 5e-4 mm of IK error against 2 mm of CAR's is still "zero", not +400,000 %
    table.loc[table.variant == "ik", "paper_ee_pos_l2_mm"] = 5e-4
    table.loc[table.variant == "car", "paper_ee_pos_l2_mm"] = 2.0
    repro = reproduction_table(ablation_table(table[["reading", "rate_hz", "gait", "variant", "paper_ee_pos_l2_mm",
                                                     "joint_vel_l2", "paper_foot_slip_cum_mm", "checks_passed"]]
                                            .to_dict("records")))
    assert repro.set_index("claim").loc["car_vs_ik_error", "a @ 100 Hz verdict"] == "n/a (reference ≈ 0)"
