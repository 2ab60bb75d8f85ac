"""The per-joint momentum residual from wrist force/torque sensors
(coopmanip.control.joint_residual, theory §13) and the allocation's fused mode that reads it:
the fast form against the readable one, the residual against the plant's own fault (MuJoCo:
model against plant), and the fused layer on the plant (a dead joint bounded, a bias cancelled,
no alarm under load-space disturbances), and its refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from coopmanip.control.joint_residual import (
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


def _fused_fault(fault):
    """The paper's team on exact arms, fused, 0.45 s, the fault (a flow mapping without its
    window) from 0.3 s to the end."""
    window = "t_start_s: 0.3, t_end_s: 0.45}"
    return _run([FUSED, SENSORS, "duration_s=0.45", "windows={}",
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
    load-space estimator within 4 ms; along it by the residual, which sees the joint deliver
    more than expected for 5/K = 25 periods: the observed mode does not test that) and
    cancelled; once the
    residual's filter has settled (25 periods) the torque sent is the command less the bias
    within 1 % (the joint delivers its command), the bound at its limit."""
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


def test_a_bias_larger_than_the_command_is_cancelled_too():
    """MuJoCo, fused: a -20 N m bias on joint 3 of arm 1 (commanded about +8 N m there) from
    0.3 s: the joint delivers the other sign than it is sent. The load-space estimator holds
    it to a bound (a bias it does not tell from a shortfall: measured, the bound then settles
    where the joint delivers the opposite of what it is sent); the residual sees the other
    sign for 25 periods (5/K) and cancels the bias: from 60 ms on the joint delivers its
    command within 2 % of the bias."""
    log, m = _fused_fault("{kind: torque_bias, arm: 0, joint: 2, bias_nm: -20.0}")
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
    """Lab arms (model errors, friction, lag, delay, noisy sensors), fused: joint 3 of arm 1
    dead from 0.8 s. One detection, of that joint, within 10 ms, and the load within 0.5 mm RMS
    over the fault (the load-space estimator alone, the observed mode, finds nothing there:
    7 mm, measured)."""
    log, m = _run(
        [*LAB, "duration_s=1.2",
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


def test_the_fused_mode_needs_the_wrist_sensors():
    """Refused at validation, naming the field to set."""
    with pytest.raises(ConfigError, match="wrist_force_torque"):
        load_scenario("paper", [FUSED])
