"""Arms that differ from their model and sensors as a lab has them (coopmanip.plant.realism):
the profiles, the draws, each effect on the MuJoCo plant against its definition, the
controller's independence from the plant's truth, both loops alike, and the sensed
allocation's calibration and fault test on `lab` arms."""

from __future__ import annotations

import math
from dataclasses import fields

import mujoco
import numpy as np
import pytest

from coopmanip.control.allocation import _sensor_views, compiled_layer
from coopmanip.errors import ConfigError
from coopmanip.experiments.job import run_scenario
from coopmanip.plant.realism import LAB, PROFILES, REALISM_FIELDS, draw_model_error, resolve
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop

ONLY = {f: [f"plant.{g}=0" for g in REALISM_FIELDS if g != f] for f in REALISM_FIELDS}


def test_profiles_exact_is_zero_harsh_is_twice_lab_and_a_field_overrides():
    exact = PROFILES["exact"]
    assert all(getattr(exact, f.name) == 0 for f in fields(exact))
    for f in fields(LAB):
        assert getattr(PROFILES["harsh"], f.name) == pytest.approx(2 * getattr(LAB, f.name))
        assert getattr(LAB, f.name) > 0, f.name  # lab has every effect
    r = resolve("lab", {"torque_noise_nm": 0.3, "mass_error": None})
    assert r.torque_noise_nm == 0.3 and r.mass_error == LAB.mass_error
    sc = load_scenario("paper", ["plant.realism=lab", "plant.actuator_lag_s=0.002"])
    v = sc.plant.realism_values()
    assert v.actuator_lag_s == 0.002 and v.friction_viscous_nms == LAB.friction_viscous_nms


@pytest.mark.parametrize(
    "setting, what",
    [
        ("plant.realism=field", "plant.realism"),
        ("plant.mass_error=-0.1", "plant.mass_error"),
        ("plant.loop_delay_periods=1.5", "plant.loop_delay_periods"),
        ("plant.model_error_seed=-1", "plant.model_error_seed"),
        ("plant.torque_scale_error=nan", "plant.torque_scale_error"),
    ],
)
def test_bad_realism_settings_name_the_field(setting, what):
    with pytest.raises(ConfigError, match=what.replace(".", r"\.")):
        load_scenario("paper", [setting])


@pytest.mark.parametrize("mode", ["sensed", "observed"])
def test_a_fault_inside_the_sensors_calibration_is_refused(mode):
    """Both modes that learn their measurements first (the torque sensors; the fault
    estimator's noise) refuse a joint fault inside that time, by field."""
    fault = "disturbances.0.t_start_s=0.2"
    with pytest.raises(ConfigError, match="allocation_calibration_s"):
        load_scenario(
            "paper", [fault, "controller.kind=rigid_chain", f"controller.allocation={mode}"]
        )
    load_scenario(  # (with the calibration off, or shorter than the onset, it runs)
        "paper",
        [fault, "controller.kind=rigid_chain", f"controller.allocation={mode}",
         "controller.allocation_calibration_s=0.1"],
    )  # fmt: skip


def test_model_error_draws_are_seeded_bounded_and_independent_per_quantity():
    a = draw_model_error(LAB, 3, 12, 12)
    b = draw_model_error(LAB, 3, 12, 12)
    c = draw_model_error(LAB, 4, 12, 12)
    np.testing.assert_array_equal(a.mass_factor, b.mass_factor)
    assert not np.allclose(a.mass_factor, c.mass_factor)
    assert np.all(np.abs(a.mass_factor - 1) <= LAB.mass_error)
    assert np.all(np.abs(a.inertia_factor - 1) <= LAB.inertia_error)
    assert np.all(np.linalg.norm(a.com_shift_m, axis=1) <= LAB.com_error_m + 1e-15)
    assert np.all(np.abs(a.torque_offset_nm) <= LAB.torque_offset_nm)
    assert np.all(np.abs(a.torque_scale - 1) <= LAB.torque_scale_error)
    # one bound changed: the other quantities' draws stay as they were
    other = draw_model_error(resolve("lab", {"mass_error": 0.2}), 3, 12, 12)
    np.testing.assert_array_equal(other.torque_offset_nm, a.torque_offset_nm)
    np.testing.assert_allclose(other.mass_factor - 1, 2 * (a.mass_factor - 1))
    assert a.summary()["torque_scale"] == a.torque_scale.round(6).tolist()


def _built(*sets):
    return build(load_scenario("paper", ["disturbances=[]", "controller.kind=rigid_chain",
                                         "controller.allocation=sensed", *sets]))  # fmt: skip


def test_the_plant_carries_the_drawn_errors_and_the_controller_never_sees_them():
    exact, lab = _built(), _built("plant.realism=lab", "plant.model_error_seed=3")
    err = lab.plant.model_error
    pm, m0, m1 = exact.team.model, exact.plant.model, lab.plant.model
    for k in range(exact.team.N):
        name = pm.names[k + 1]
        b0, b1 = m0.body(name).id, m1.body(name).id
        assert m1.body_mass[b1] == pytest.approx(m0.body_mass[b0] * err.mass_factor[k], rel=1e-12)
        assert m1.body_inertia[b1].sum() == pytest.approx(
            m0.body_inertia[b0].sum() * err.inertia_factor[k], rel=1e-9
        )
        j1 = m1.joint(f"j{k}").id
        assert m1.dof_frictionloss[j1] == pytest.approx(
            LAB.friction_coulomb_frac * exact.team.effort_limit[k]
        )
        assert m1.dof_damping[j1] == LAB.friction_viscous_nms
        assert m1.dof_armature[j1] == LAB.armature_kgm2
    assert (m0.dof_frictionloss == 0).all() and (m0.dof_armature == 0).all()
    assert (m0.actuator_dyntype == mujoco.mjtDyn.mjDYN_NONE).all()
    assert (m1.actuator_dyntype == mujoco.mjtDyn.mjDYN_FILTEREXACT).all()
    # the controller: built from the nominal URDF and its configuration only
    a, b = exact.controller, lab.controller
    la, lb = a.compiled_law(), b.compiled_law()
    assert type(la.params) is type(lb.params) and la.kernel is lb.kernel
    for x, y in zip(la.params, lb.params, strict=True):
        np.testing.assert_array_equal(x, y)
    assert [float(Y.mass) for Y in a.team.model.inertias] == [
        float(Y.mass) for Y in b.team.model.inertias
    ]
    np.testing.assert_array_equal(compiled_layer(a)[0], compiled_layer(b)[0])


def test_the_motor_lags_its_command_by_the_first_order_filter():
    b = _built("plant.realism=lab", *ONLY["actuator_lag_s"])
    plant, lag = b.plant, LAB.actuator_lag_s
    plant.data.ctrl[:] = 0.0
    plant.data.act[:] = 0.0
    plant.data.ctrl[0] = 2.0
    mujoco.mj_step(plant.model, plant.data)  # actuator_force: from the act before this step
    mujoco.mj_step(plant.model, plant.data)
    expected = 2.0 * (1.0 - math.exp(-plant.timestep_s / lag))
    assert plant.data.actuator_force[0] == pytest.approx(expected, rel=1e-9)


def test_the_loop_delays_each_command_by_whole_periods_and_the_encoders_quantise():
    sets = ["plant.realism=lab", "plant.loop_delay_periods=2", "plant.encoder_resolution_rad=1e-4"]
    zero = [s for s in ONLY["loop_delay_periods"] if "encoder" not in s]
    sc = load_scenario("paper", ["disturbances=[]", "duration_s=0.2", "windows={}", *sets, *zero])
    log, m = run_scenario(sc, None, figure=False)
    sent, applied = log["tau_sent"], log["tau_applied"]
    np.testing.assert_allclose(applied[2:], sent[:-2], atol=1e-12)  # two periods late
    np.testing.assert_allclose(applied[:2], sent[[0, 0]], atol=1e-12)  # the first stands in
    q = log["q"] / 1e-4
    np.testing.assert_allclose(q, np.round(q), atol=1e-6)
    assert m["realism"] == "lab" and m["fault_detections"] == []


def test_the_torque_sensors_read_gain_times_delivered_plus_offset_drift_and_noise():
    sc = load_scenario("paper", ["disturbances=[]", "duration_s=1.0", "windows={}",
                                 "plant.realism=lab", "plant.model_error_seed=5"])  # fmt: skip
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, 1.0, 1e-3, [])
    err = b.plant.model_error
    # row k's reading is of the torque delivered during period k-1 (tau_applied of row k-1)
    t = log["t"][1:]
    resid = log["tau_sensed"][1:] - err.torque_scale * log["tau_applied"][:-1]
    resid -= err.torque_offset_nm + t[:, None] * err.torque_drift_nm_per_s
    assert abs(resid.mean()) < 5 * LAB.torque_noise_nm / math.sqrt(resid.size)
    assert resid.std() == pytest.approx(LAB.torque_noise_nm, rel=0.03)


def test_both_loops_take_the_same_draws_on_lab_arms():
    sets = ["disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 2, t_start_s: 0.6, "
            "t_end_s: 0.8}]", "duration_s=0.8", "windows={}", "plant.realism=lab",
            "controller.kind=rigid_chain", "controller.allocation=sensed"]  # fmt: skip
    logs = {}
    for loop in ("python", "compiled"):
        logs[loop], m = run_scenario(load_scenario("paper", [*sets, f"loop={loop}"]), figure=False)
        assert m["loop"] == loop
    a, b = logs["python"], logs["compiled"]
    for name in ("x_L", "q", "dq", "tau_sent", "tau_sensed", "tau_applied", "tau_hi", "u_hat"):
        scale = max(1.0, float(np.nanmax(np.abs(a[name]))))
        np.testing.assert_allclose(b[name], a[name], atol=1e-8 * scale, rtol=0, err_msg=name)
    assert np.nanmin(a["tau_hi"][:, 8]) < 1.0  # (the fault was found, in both)


@pytest.fixture(scope="module")
def lab_sensed_runs():
    """rigid-chain + sensed on lab arms: undisturbed, and joint 1 of arm 0 dead in [2, 3) s."""
    out = {}
    for name, dist in [
        ("undisturbed", "disturbances=[]"),
        ("dead", "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, "
                 "t_start_s: 2.0, t_end_s: 3.0}]"),
    ]:  # fmt: skip
        sc = load_scenario("paper", [dist, "duration_s=4.0", "windows={w: {t0: 2.0, t1: 4.0}}",
                                     "plant.realism=lab", "controller.kind=rigid_chain",
                                     "controller.allocation=sensed"])  # fmt: skip
        b = build(sc)
        log = run_closed_loop(b.plant, b.controller, sc.duration_s, 1e-3, b.disturbances)
        from coopmanip.experiments.job import metrics_from_log

        log.meta.update(torque_limits=b.team.torque_limits.tolist(), r_b=b.team.r_b.tolist(),
                        arm_starts=[sl.start for sl in b.team.arm_slices])  # fmt: skip
        out[name] = (b, log, metrics_from_log(log, sc))
    return out


def test_the_sensed_layer_learns_its_sensors_offsets_at_rest(lab_sensed_runs):
    b, _, _ = lab_sensed_runs["undisturbed"]
    N = b.team.N
    off, sig = _sensor_views.py_func(b.controller.sensors, N)[:2]
    truth = b.plant.model_error.torque_offset_nm  # (the test may read it; the layer did not)
    # learned within the noise's reach plus what 4 s of drift and the lag leave
    assert np.max(np.abs(off - truth)) < 0.25, (off - truth).round(3)
    assert np.median(np.abs(off - truth)) < 0.06
    assert np.all(sig > 0.5 * LAB.torque_noise_nm) and np.median(sig) < 2 * LAB.torque_noise_nm


def test_no_false_detection_undisturbed_and_the_dead_joint_found_at_once(lab_sensed_runs):
    _, _, m0 = lab_sensed_runs["undisturbed"]
    assert m0["fault_detections"] == []
    _, _, m1 = lab_sensed_runs["dead"]
    ev = m1["fault_detections"]
    assert ev and ev[0]["joint"] == 1 and ev[0]["arm"] == 0 and ev[0]["arm_joint"] == 1
    assert 2.0 <= ev[0]["t_s"] < 2.005  # (two periods of loop delay and the motor's lag)
    assert {e["joint"] for e in ev} == {1}  # and no healthy joint taken for faulty
    # the dead shoulder costs little: within 1.5x of the undisturbed run over [2, 4) s
    r0 = m0["windows"]["w"]["rms_pos_error_m"]
    r1 = m1["windows"]["w"]["rms_pos_error_m"]
    assert r1 <= 1.5 * r0, (r1, r0)


def test_a_lagging_delayed_healthy_joint_is_not_taken_for_faulty_when_torque_jumps_onto_it():
    """Noise-free sensors (the tightest threshold, 0.02 N m) on motors that lag 1 ms, one
    period late: when the layer moves a dead shoulder's torque onto the other joints, their
    readings trail the commands just sent. Only the dead joint may be detected."""
    keep = {"actuator_lag_s", "loop_delay_periods"}
    zero = [f"plant.{g}=0" for g in REALISM_FIELDS if g not in keep]
    sc = load_scenario("paper", [
        "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 1.0, "
        "t_end_s: 1.4}]", "duration_s=1.4", "windows={}", "plant.realism=lab", *zero,
        "controller.kind=rigid_chain", "controller.allocation=sensed"])  # fmt: skip
    _, m = run_scenario(sc, None, figure=False)
    ev = m["fault_detections"]
    assert ev and {e["joint"] for e in ev} == {1}, ev
    assert ev[0]["t_s"] < 1.005


def test_friction_compensation_is_the_same_in_both_loops_and_checks_its_lists():
    sets = ["disturbances=[]", "duration_s=0.3", "windows={}", "plant.realism=lab",
            "controller={kind: traditional, friction_coulomb_nm: [0.6, 1.2, 0.6, 0.3, 0.3, 0.3, "
            "0.6, 1.2, 0.6, 0.3, 0.3, 0.3], friction_viscous_nms: 0.3}"]  # fmt: skip
    logs = {}
    for loop in ("python", "compiled"):
        logs[loop], m = run_scenario(load_scenario("paper", [*sets, f"loop={loop}"]), figure=False)
        assert m["loop"] == loop
    a, b = logs["python"], logs["compiled"]
    for name in ("x_L", "tau_cmd", "tau_sent", "tau_applied"):
        scale = max(1.0, float(np.nanmax(np.abs(a[name]))))
        np.testing.assert_allclose(b[name], a[name], atol=1e-8 * scale, rtol=0, err_msg=name)
    # the command sent is the law's plus c tanh(dq / eps) + v dq at the measured rates
    base = run_scenario(load_scenario("paper", [*sets[:4], "controller={kind: traditional}",
                                                "loop=python"]), figure=False)[0]  # fmt: skip
    c = np.array([0.6, 1.2, 0.6, 0.3, 0.3, 0.3] * 2)
    np.testing.assert_allclose(
        a["tau_cmd"][0], base["tau_cmd"][0] + c * np.tanh(a["dq"][0] / 0.05) + 0.3 * a["dq"][0]
    )
    with pytest.raises(ConfigError, match="friction_coulomb_nm"):
        build(load_scenario("paper", ["controller.friction_coulomb_nm=[1, 2]"]))


def test_friction_identified_from_a_run_cuts_the_error_on_lab_arms(tmp_path):
    """identify-friction on a run of the rigid-chain law on lab arms: the fit explains most of
    the law's estimate, and the compensation it gives cuts the RMS error of that law and of the
    traditional controller (measured: 0.39 -> 0.09 mm and 7.5 -> 0.45 mm over 10 s)."""
    from coopmanip.experiments.friction import identify_friction, set_lines

    common = ["disturbances=[]", "plant.realism=lab", "duration_s=6.0",
              "windows={w: {t0: 1.0, t1: 6.0}}"]  # fmt: skip
    sc = load_scenario("paper", [*common, "controller={kind: rigid_chain}"])
    _, m0 = run_scenario(sc, tmp_path / "rc", figure=False)
    res = identify_friction(tmp_path / "rc", stride=10)
    assert res["residual_rms"] < 0.25 * res["estimate_rms"], res
    assert min(res["coulomb_nm"]) >= 0 and min(res["viscous_nms"]) >= 0
    comp = set_lines(res)
    _, m1 = run_scenario(load_scenario("paper", [*common, "controller={kind: rigid_chain}",
                                                 *comp]), figure=False)  # fmt: skip
    r0, r1 = m0["windows"]["w"]["rms_pos_error_m"], m1["windows"]["w"]["rms_pos_error_m"]
    assert r1 < 0.5 * r0, (r1, r0)
    _, t0 = run_scenario(load_scenario("paper", [*common, "controller={kind: traditional}"]),
                         figure=False)  # fmt: skip
    _, t1 = run_scenario(load_scenario("paper", [*common, "controller={kind: traditional}",
                                                 *comp]), figure=False)  # fmt: skip
    assert t1["windows"]["w"]["rms_pos_error_m"] < 0.25 * t0["windows"]["w"]["rms_pos_error_m"]
    with pytest.raises(ConfigError, match="rigid-chain"):
        exact_tr = tmp_path / "tr"
        run_scenario(load_scenario("paper", [*common, "controller={kind: traditional}"]),
                     exact_tr, figure=False)  # fmt: skip
        identify_friction(exact_tr)
