"""The per-joint momentum residual from wrist force/torque sensors
(coopmanip.control.allocation.joint_residual, theory §13) and the allocation's fused mode that
reads it: the fast form against the readable one, the residual against the plant's own fault
(MuJoCo: model against plant), and the fused layer on the plant (a dead joint bounded, a bias
cancelled, no alarm under load-space disturbances), and its refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coopmanip.control.allocation import (
    FRICTION_LEARN_MARGIN,
    FRICTION_LEARN_S,
    RESIDUAL_TRACK_S,
    STICK_RAD_S,
    friction_allowance,
    learn_friction,
    struck_arms,
)
from coopmanip.control.allocation.capacity import contradicts
from coopmanip.control.allocation.joint_residual import (
    advance_joint_residual,
    joint_residual_sample,
    joint_residual_state_size,
)
from coopmanip.errors import ConfigError
from coopmanip.experiments.job import run_scenario
from coopmanip.model.team import TeamState
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build

FUSED = "controller={kind: rigid_chain, allocation: fused, allocation_calibration_s: 0.1}"
SENSORS = "plant.wrist_force_torque=true"
LAB = ["controller={kind: rigid_chain, allocation: fused}", SENSORS, "plant.realism=lab"]


def test_the_fast_residual_equals_the_readable_one_through_its_filter():
    """Three steps of random terms: the kernel's filtered residual is the readable sample
    through r^ <- r^ + a (r - r^), a = 1 - exp(-K T_c), to 1e-12, and delivered = sent + r^
    (the unfiltered sample too);
    the first step only keeps its terms (no period yet)."""
    rng = np.random.default_rng(7)
    N, m, dt, gain = 12, 12, 1e-3, 300.0
    st = np.zeros(joint_residual_state_size(N, m))
    a = 1.0 - math.exp(-gain * dt)
    r_ref = np.zeros(N)
    prev = None
    for step in range(4):
        X = rng.standard_normal((N, N))
        B = X @ X.T + N * np.eye(N)
        b, dq, sent = rng.standard_normal(N), rng.standard_normal(N), rng.standard_normal(N)
        J, h = rng.standard_normal((m, N)), rng.standard_normal(m)
        out, raw = np.full(N, np.nan), np.full(N, np.nan)
        ok = advance_joint_residual(st, B, b, J, dq, h, sent, dt, gain, out, raw)
        assert ok == (step > 0)
        if prev is None:
            assert np.isnan(out).all()
        else:
            Bp, bp, Jp, dqp = prev
            sample = joint_residual_sample(Bp, bp, Jp, dqp, dq, h, sent, dt)
            assert np.abs(raw - sample).max() <= 1e-12 * max(1.0, np.abs(sample).max())
            r_ref += a * (sample - r_ref)
            assert np.abs(out - (sent + r_ref)).max() <= 1e-12 * max(1.0, np.abs(r_ref).max())
        prev = (B, b, J, dq)


def test_the_residual_is_the_plants_fault():
    """MuJoCo, the paper's team, joint 3 of arm 1 dead from 0.25 s (no allocation): the
    readable residual from the logged joint state, the logged weld wrenches and the torque
    sent, with the controller's model, equals the fault the plant applied (delivered - sent)
    within 0.01 N m at every step, while the fault reaches several N m; with J^T h's sign
    flipped or B left out it does not."""
    sc = load_scenario(
        "paper",
        ["duration_s=0.4", "windows={}", "controller={kind: rigid_chain}",
         "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 0.25, "
         "t_end_s: 0.4}]"],
    )  # fmt: skip
    log, _ = run_scenario(sc, None, figure=False)
    team = build(sc).team
    t, q, dq, x = log["t"], log["q"], log["dq"], log["x_L"]
    h, sent, fault = log["h_meas"], log["tau_sent"], log["tau_applied"] - log["tau_sent"]
    dt = float(t[1] - t[0])
    errs, flipped, no_b = [], [], []
    for k in range(1, len(t) - 1, 3):
        Q = team.update(TeamState(q[k], dq[k], x[k, :3], x[k, 3:], np.zeros(6)))
        r = joint_residual_sample(Q.B, Q.b_R, Q.J, dq[k], dq[k + 1], h[k], sent[k], dt)
        errs.append(np.abs(r - fault[k]).max())
        rf = joint_residual_sample(Q.B, Q.b_R, -Q.J, dq[k], dq[k + 1], h[k], sent[k], dt)
        flipped.append(np.abs(rf - fault[k]).max())
        r0 = joint_residual_sample(0 * Q.B, Q.b_R, Q.J, dq[k], dq[k + 1], h[k], sent[k], dt)
        no_b.append(np.abs(r0 - fault[k]).max())
    assert np.abs(fault[:, 2]).max() > 3.0
    assert max(errs) <= 0.01
    assert min(flipped) > 1.0 and max(no_b) > 0.1


def _run(sets):
    sc = load_scenario("paper", sets)
    log, metrics = run_scenario(sc, None, figure=False)
    assert not log.meta["diverged"]
    return log, metrics


def _fused_fault(fault, *more):
    """The paper's team on exact arms, fused, 0.45 s, the fault (a flow mapping without its
    window) from 0.3 s to the end; ``more``: further overrides."""
    window = "t_start_s: 0.3, t_end_s: 0.45}"
    return _run([FUSED, SENSORS, "duration_s=0.45", "windows={}", *more,
                 f"disturbances=[{fault[:-1]}, {window}]"])  # fmt: skip


def test_a_dead_joint_is_bounded_by_what_it_delivers():
    """MuJoCo, fused: joint 3 of arm 1 dead from 0.3 s. Detected within 4 ms (the estimator's
    window sees the grasp's compliance first; the residual's test would confirm it by then), on
    that joint only; its bound then follows what it delivers (zero) down: within 5 % of the
    torque it lost from 25 ms on, within 0.05 N m at the end."""
    log, m = _fused_fault("{kind: joint_failure, mode: free, arm: 0, joint: 2}")
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2]
    assert det[0]["t_s"] <= 0.3 + 0.0041  # (within CONFIRM + 1 periods)
    t = log["t"]
    k = int(np.searchsorted(t, det[0]["t_s"] - 1e-9))
    removed = abs(log["tau_applied"][k - 1, 2] - log["tau_sent"][k - 1, 2])
    assert removed > 1.0
    # the bound follows the residual's delivered torque down (its filter: 1/K = 5 ms)
    assert np.abs(log["tau_hi"][k + 25 :, 2]).max() <= 0.05 * removed
    assert np.abs(log["tau_hi"][-50:, 2]).max() <= 0.05
    assert m["fault_diagnosis"]["isolated_joint"] == 2
    assert m["fault_diagnosis"]["false_alarm"] is False


@pytest.mark.parametrize("bias_nm", [4.0, -4.0])
def test_a_bias_either_way_is_cancelled_from_the_command(bias_nm):
    """MuJoCo, fused: a 4 N m bias on joint 3 of arm 1 from 0.3 s, either sign (one opposes the
    command there, the other adds to it). Found on that joint only (against the command by the
    load-space estimator within 4 ms; along it by the estimator's surplus test, W periods
    running, or the residual, which sees the joint deliver more than expected for 5/K = 25
    periods, whichever is first) and cancelled; once the residual's filter has settled (25
    periods) the torque sent is the command less the bias within 1 % (the joint delivers its
    command), the bound at its limit."""
    log, m = _run(
        [FUSED, SENSORS, "duration_s=0.4", "windows={}",
         f"disturbances=[{{kind: torque_bias, arm: 0, joint: 2, bias_nm: {bias_nm}, "
         "t_start_s: 0.3, t_end_s: 0.4}]"],
    )  # fmt: skip
    t = log["t"]
    k0 = int(np.searchsorted(t, 0.3 - 1e-9))
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2]
    along = bias_nm * log["tau_cmd"][k0, 2] > 0
    assert det[0]["t_s"] <= 0.3 + (0.0261 if along else 0.0041)
    late = slice(k0 + (55 if along else 30), len(t))
    cancel = log["tau_sent"][late, 2] - log["tau_cmd"][late, 2]
    assert np.abs(cancel + bias_nm).max() <= 0.01 * abs(bias_nm)
    delivered = log["tau_applied"][late, 2]
    assert np.abs(delivered - log["tau_cmd"][late, 2]).max() <= 0.01 * abs(bias_nm)
    limit = float(log.meta["torque_limits"][2])
    assert np.abs(log["tau_hi"][late, 2] - limit).max() == 0.0
    assert np.abs(np.delete(log["fault_estimate"], 2, axis=1)).max() == 0.0


def test_the_residual_alone_finds_a_bias_along_the_command():
    """MuJoCo, fused, the load-space estimator unable to isolate anything (isolation margin
    1e9): the 4 N m bias of the test above on joint 3 of arm 1, of the sign that adds to its
    command, is found by the joint residual alone (the joint delivers more than expected for
    5/K = 25 periods), on that joint only, and cancelled to 1 % once the filter has settled.
    The residual's own test of a torque added, which the estimator's surplus test otherwise
    forestalls on exact arms."""
    along = 0
    for bias_nm in (4.0, -4.0):
        log, m = _run(
            [FUSED, SENSORS, "duration_s=0.4", "windows={}",
             "controller.allocation_isolation_margin=1e9",
             f"disturbances=[{{kind: torque_bias, arm: 0, joint: 2, bias_nm: {bias_nm}, "
             "t_start_s: 0.3, t_end_s: 0.4}]"],
        )  # fmt: skip
        t = log["t"]
        k0 = int(np.searchsorted(t, 0.3 - 1e-9))
        if bias_nm * log["tau_cmd"][k0, 2] <= 0:
            continue
        along += 1
        det = m["fault_detections"]
        assert [d["joint"] for d in det] == [2]
        assert 0.3 + 0.02 <= det[0]["t_s"] <= 0.3 + 0.0261
        late = slice(k0 + 55, len(t))
        cancel = log["tau_sent"][late, 2] - log["tau_cmd"][late, 2]
        assert np.abs(cancel + bias_nm).max() <= 0.01 * abs(bias_nm)
    assert along == 1


@pytest.mark.parametrize("margin", [3.0, 1e9])
def test_a_bias_larger_than_the_command_is_cancelled_too(margin):
    """MuJoCo, fused: a -20 N m bias on joint 3 of arm 1 (commanded about +8 N m there) from
    0.3 s: the joint delivers the other sign than it is sent. The load-space estimator's
    surplus test takes it after W periods, or (its isolation off: margin 1e9) the residual
    sees the other sign for 25 periods (5/K); either way the bias is cancelled: from 60 ms on
    the joint delivers its command within 2 % of the bias."""
    log, m = _fused_fault("{kind: torque_bias, arm: 0, joint: 2, bias_nm: -20.0}",
                          f"controller.allocation_isolation_margin={margin}")  # fmt: skip
    t = log["t"]
    k0 = int(np.searchsorted(t, 0.3 - 1e-9))
    assert log["tau_cmd"][k0, 2] > 5.0  # (the scene this test is about)
    assert {d["joint"] for d in m["fault_detections"]} == {2}
    late = slice(k0 + 60, len(t))
    delivered = log["tau_applied"][late, 2]
    assert np.abs(delivered - log["tau_cmd"][late, 2]).max() <= 0.02 * 20.0


@pytest.mark.parametrize(
    "dist",
    [
        "[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0.5, 0], t_start_s: 1.0, t_end_s: 1.8}]",
        "[{kind: payload_mismatch, mass_scale: 1.5}]",
        "[]",
    ],
    ids=["load-wrench", "payload+50%", "undisturbed"],
)
def test_a_load_space_disturbance_is_no_joint_fault(dist):
    """MuJoCo, fused, 2 s: a wrench on the load or a heavier load than the model's raises no
    detection (the wrist sensors measure what the load takes; every joint delivers what it is
    sent)."""
    log, m = _run([FUSED, SENSORS, "duration_s=2.0", "windows={}", f"disturbances={dist}"])
    assert m["fault_detections"] == []
    assert np.abs(log["fault_estimate"]).max() == 0.0


def test_on_lab_arms_a_dead_joint_is_found_by_the_residual():
    """Lab arms (model errors, friction, lag, delay, noisy sensors), fused, the load-space
    estimator's isolation refused (a margin of 1e9: what it cannot isolate, two hypotheses
    alike): joint 3 of arm 1 dead from 0.8 s. One detection, of that joint, within 10 ms, and
    the load within 0.5 mm RMS over the fault: the residual's own test bounds it (before the
    estimator judged its margin on the summed residual, it found nothing there, 7 mm
    measured; now it finds it itself, so it is kept out here)."""
    log, m = _run(
        [*LAB, "controller.allocation_isolation_margin=1e9", "duration_s=1.2",
         "windows={during: {t0: 0.8, t1: 1.2}}",
         "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 0.8, "
         "t_end_s: 1.2}]"],
    )  # fmt: skip
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2]
    assert det[0]["t_s"] <= 0.8 + 0.010
    assert m["windows"]["during"]["rms_pos_error_m"] <= 5e-4


def test_on_lab_arms_the_residual_raises_no_false_alarm():
    """Lab arms, fused (its default calibration, 0.5 s), undisturbed, 2 s: no detection (the
    residual carries the model's error at each joint, which moves with the configuration: its
    offset is tracked in 0.2 s; with the sensed mode's 5 s, wrist joints fired at 1.4 s,
    measured)."""
    log, m = _run([*LAB, "duration_s=2.0", "windows={}", "disturbances=[]"])
    assert m["fault_detections"] == []


def test_the_friction_allowance_is_twice_the_coulomb_bound_while_stuck_then_decays():
    """friction_allowance before anything is learned: 2 frac limit while |dq| < STICK_RAD_S
    (Coulomb friction anywhere in +-F), then 2 F exp(-s / RESIDUAL_TRACK_S) after s of sliding
    (as the offset's tracking follows the step), to 1e-12; back to 2 F the period a joint sticks
    again; 0 with frac 0."""
    limits = np.array([40.0, 80.0, 20.0])
    fric, allow, dt = np.zeros(9), np.full(3, np.nan), 1e-3
    fric[6:] = -1.0  # nothing learned
    stuck = np.array([0.0, 0.5 * STICK_RAD_S, -0.5 * STICK_RAD_S])
    friction_allowance(fric, limits, stuck, 0.02, dt, allow)
    np.testing.assert_allclose(allow, 2 * 0.02 * limits, rtol=1e-12)
    moving = np.array([0.3, -2.0 * STICK_RAD_S, 0.0])
    for _ in range(100):
        friction_allowance(fric, limits, moving, 0.02, dt, allow)
    decay = math.exp(-100 * dt / RESIDUAL_TRACK_S)
    np.testing.assert_allclose(allow, 2 * 0.02 * limits * [decay, decay, 1.0], rtol=1e-12)
    friction_allowance(fric, limits, stuck, 0.02, dt, allow)
    np.testing.assert_allclose(allow, 2 * 0.02 * limits, rtol=1e-12)
    friction_allowance(fric, limits, moving, 0.0, dt, allow)
    assert np.abs(allow).max() == 0.0


def test_the_friction_allowance_learns_each_joints_friction_from_a_healthy_cycle():
    """learn_friction over one stick's cycle (stuck, then FRICTION_LEARN_S of sliding): the
    allowance becomes FRICTION_LEARN_MARGIN x the largest deviation seen (joint 0: 0.05 N m,
    an exact arm's), capped by the prior (joint 1: 9 N m seen, the prior 2 x 0.02 x 80); a
    joint that was not healthy during its cycle (joint 2) learns nothing and keeps the prior."""
    limits = np.array([40.0, 80.0, 20.0])
    fric, allow, dt = np.zeros(9), np.zeros(3), 1e-3
    fric[3:6] = -1.0  # no cycle watched before the first stick
    fric[6:] = -1.0
    dq_stuck, dq_moving = np.zeros(3), np.full(3, 0.3)
    friction_allowance(fric, limits, dq_moving, 0.02, dt, allow)
    friction_allowance(fric, limits, dq_stuck, 0.02, dt, allow)  # a stick: its cycle starts
    healthy = np.array([True, True, False])
    learn_friction(fric, np.array([0.05, 9.0, 0.01]), healthy)
    steps = int(round(FRICTION_LEARN_S / dt)) + 1
    for _ in range(steps):
        friction_allowance(fric, limits, dq_moving, 0.02, dt, allow)
        learn_friction(fric, np.array([0.01, 0.01, 0.01]), np.ones(3, bool))
    friction_allowance(fric, limits, dq_stuck, 0.02, dt, allow)
    np.testing.assert_allclose(
        allow, [FRICTION_LEARN_MARGIN * 0.05, 2 * 0.02 * 80.0, 2 * 0.02 * 20.0], rtol=1e-12
    )


def test_on_exact_arms_the_learned_allowance_keeps_a_bias_at_a_reversal_on_its_joint():
    """The paper's team on exact arms, fused: a -3.41 N m bias on arm 1's shoulder from 3.570 s
    (the campaign's draw 91), where that joint sticks. The allowance learned over the earlier
    cycles is ~0 (no friction), so the residual finds the bias on its joint within 30 ms and
    nothing else is reported; the load within 0.15 mm RMS from the onset (0.09, measured).
    With the prior's 2 x 0.02 x 80 N m kept (nothing learned) the residual missed it and the
    load-space estimator named joints 5, 1 and 3 instead, 0.2 mm, measured."""
    log, m = _run(
        ["controller={kind: rigid_chain, allocation: fused}", SENSORS, "duration_s=4.2",
         "windows={during: {t0: 3.570, t1: 4.2}}",
         "disturbances=[{kind: torque_bias, arm: 0, joint: 1, bias_nm: -3.4064918, "
         "t_start_s: 3.5703947, t_end_s: 4.2}]"],
    )  # fmt: skip
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [1]
    assert det[0]["t_s"] <= 3.5703947 + 0.030
    assert m["windows"]["during"]["rms_pos_error_m"] <= 1.5e-4


def test_an_arm_is_struck_when_two_of_its_joints_leave_their_bands_unexplained():
    """struck_arms on two 6-DoF arms (margin 3): one joint outside its band is a joint's (not
    struck), and so are two when one of them explains the arm's deviations (a dead joint's
    neighbours, moved by the model's error); two that no one joint explains strike that arm
    only (all six of its joints flagged), unless a joint of it is busy (already found); it
    stays struck while any of its joints is outside, and is cleared when none is."""
    thr = np.full(12, 0.5)
    struck = np.zeros(12)
    busy = np.zeros(12, bool)
    dev = np.zeros(12)
    dev[2] = 10.0
    struck_arms(struck, dev, thr, 3.0, busy)
    assert np.abs(struck).max() == 0.0
    dev[4] = -0.6  # explained by joint 3: (100 + 1.44 - 1.44) / 1.44 >= 3
    struck_arms(struck, dev, thr, 3.0, busy)
    assert np.abs(struck).max() == 0.0
    dev[4] = -8.0  # two alike: the second best leaves (100 + 64 - 64) / 64 < 3 x
    struck_arms(struck, dev, thr, 3.0, busy)
    assert struck.tolist() == [1.0] * 6 + [0.0] * 6
    dev[4] = 0.4  # one joint outside, explaining the arm now: still struck
    struck_arms(struck, dev, thr, 3.0, busy)
    assert struck.tolist() == [1.0] * 6 + [0.0] * 6
    dev[2] = 0.49
    struck_arms(struck, dev, thr, 3.0, busy)
    assert np.abs(struck).max() == 0.0
    dev[7], dev[11] = 0.6, 0.6
    busy[9] = True  # a joint of that arm already found faulty: its neighbours are its doing
    struck_arms(struck, dev, thr, 3.0, busy)
    assert np.abs(struck).max() == 0.0
    busy[9] = False
    struck_arms(struck, dev, thr, 3.0, busy)
    assert struck.tolist() == [0.0] * 6 + [1.0] * 6
    busy[9] = True  # (struck before: it stays)
    struck_arms(struck, dev, thr, 3.0, busy)
    assert struck.tolist() == [0.0] * 6 + [1.0] * 6


TRIO_LAB = ["controller={kind: rigid_chain, allocation: fused}", SENSORS, "plant.realism=lab",
            "duration_s=4.2", "windows={}", "disturbances=[]"]  # fmt: skip


def _trio(sets):
    log, metrics = run_scenario(load_scenario("trio", sets), None, figure=False)
    assert not log.meta["diverged"]
    return log, metrics


def test_on_lab_arms_a_rate_reversal_is_no_fault():
    """The trio on lab arms (seed 0), fused, to 4.2 s: arm 2's shoulder reverses near 3.8 s, its
    Coulomb friction (1.2 N m) moving the residual by 2.5 N m. With the friction allowance no
    detection; without it (allocation_friction_frac 0) that joint is reported (measured:
    3.862 s) — the allowance is what removes the false alarm."""
    _, m = _trio(TRIO_LAB)
    assert m["fault_detections"] == []
    _, m0 = _trio([*TRIO_LAB, "controller.allocation_friction_frac=0"])
    assert 7 in [d["joint"] for d in m0["fault_detections"]]


def test_on_lab_arms_a_joint_dead_while_it_sticks_is_still_found():
    """The trio on lab arms, fused: arm 2's shoulder dies at 3.80 s, while it sticks at its rate
    reversal (the allowance at its largest, 2 x 1.6 N m): found on that joint within 10 ms
    (the torque it loses, ~15 N m, is far outside the allowance), no other joint reported, the
    load within 1.2 mm RMS over the fault (measured 1.03 mm; on exact arms 0.08 mm: the
    residual's noise on lab arms, 6 x 0.3 N m at that joint, is what its bound can follow the
    dead joint down to; with the arm taken as struck after each bound, 12 mm, measured)."""
    log, m = _trio(
        [*TRIO_LAB[:-1],
         "windows={during: {t0: 3.8, t1: 4.2}}",
         "disturbances=[{kind: joint_failure, mode: free, arm: 1, joint: 1, t_start_s: 3.8, "
         "t_end_s: 4.2}]"],
    )  # fmt: skip
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [7]
    assert det[0]["t_s"] <= 3.8 + 0.010
    assert m["windows"]["during"]["rms_pos_error_m"] <= 1.2e-3


def test_the_collision_is_no_joint_fault():
    """The paper's collision (a box strikes arm 1 near joint 4 over [4, 4.3) s, 3.6 kN), fused:
    the residual shows it on joints 1-3 of that arm at once (-130, -90, +29 N m), so that arm
    is struck: nothing is detected while the box is in contact (before the rule: ten
    detections on that arm within 0.3 s, measured)."""
    log, m = _run(
        ["controller={kind: rigid_chain, allocation: fused}", SENSORS, "duration_s=4.3",
         "windows={}",
         "disturbances=[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 4.3}]"],
    )  # fmt: skip
    assert np.asarray(log["contact_force"]).max() > 1000.0
    assert m["fault_detections"] == []


def test_the_fused_mode_needs_the_wrist_sensors():
    """Refused at validation, naming the field to set."""
    with pytest.raises(ConfigError, match="wrist_force_torque"):
        load_scenario("paper", [FUSED])


def test_two_alike_columns_of_an_arm_give_one_detection_on_the_right_joint():
    """MuJoCo, fused, the trio (a held-out scene of ``targets fused-heldout``): arm 3's shoulder
    dead from 4 s, with a command of 0.1 N m. Its column of A and the fourth joint's are within
    1.4 % there. One detection, the shoulder, within 6 ms: the estimator's margin, judged on
    the window's summed residual, isolates the shoulder itself (4.005 s; judged on the
    samples' energies its first isolation was the fourth joint's, which the unfiltered
    residual then overruled, capacity.contradicts), and the residual's own test does not
    confirm the fourth joint in the transient of the shoulder's bound (it did, 2 periods after
    it, before that rule)."""
    log, m = _fault_on("trio", "{kind: joint_failure, mode: free, arm: 2, joint: 0}", 4.0, 4.1)
    found = [(d["joint"], d["t_s"]) for d in m["fault_detections"]]
    assert len(found) == 1 and found[0][0] == 12 and found[0][1] <= 4.006 + 1e-9, found


def _fault_on(scenario, fault, t0, t1):
    window = f"t_start_s: {t0}, t_end_s: {t1}}}"
    sc = load_scenario(scenario, [FUSED, SENSORS, f"duration_s={t1}", "windows={}",
                                  f"disturbances=[{fault[:-1]}, {window}]"])  # fmt: skip
    log, metrics = run_scenario(sc, None, figure=False)
    assert not log.meta["diverged"]
    return log, metrics


def test_contradicts_by_hand():
    """capacity.contradicts on two arms of six joints: joint k inside its band and another
    joint of its arm short beyond its band contradicts a fault of k; a short joint of the other
    arm, a joint that delivers more than expected, or k itself outside its band does not."""
    N = 12
    band = np.full(N, 0.1)
    off = np.zeros(N)
    expected = np.full(N, 1.0)
    sent = np.full(N, 1.0)
    raw = np.zeros(N)  # every joint delivers what it is sent and expected to

    def case(**devs):
        r = raw.copy()
        for name, v in devs.items():
            r[int(name[1:])] = v
        return contradicts(2, sent, r, off, expected, band)

    assert not case()
    assert case(j4=-0.5)  # joint 4 (arm 1) short: not joint 2
    assert not case(j4=-0.05)  # within its band
    assert not case(j8=-0.5)  # short on the other arm
    assert not case(j4=+0.5)  # more than expected is no shortfall
    assert not case(j4=-0.5, j2=-0.5)  # joint 2 itself short: no contradiction
    assert case(j4=-0.5, j2=-0.05)  # joint 2 within its band
