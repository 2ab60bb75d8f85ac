"""The LP of coopmanip.analysis.feasibility: the load factor against a second solver, the
required wrench against what the MuJoCo plant's joints deliver while the load tracks, and the
LP's verdict against the allocation QP of the closed loop (a fault it calls impossible makes
the QP infeasible; one it allows does not)."""

import numpy as np
import pytest
import qpsolvers

from coopmanip.analysis.feasibility import (
    fault_feasibility,
    load_factor,
    reference_state,
    required_wrench,
)
from coopmanip.geometry import rpy_rate_matrix, rpy_rate_matrix_dot
from coopmanip.model.rigid_chain import rigid_chain
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build, reference_of
from coopmanip.sim.runner import run_closed_loop


def _residual(A, w, limits, s, dead):
    """min |A tau - w| over |tau_j| <= s limit_j, tau_dead = 0 (ProxQP through qpsolvers)."""
    N = A.shape[1]
    lb, ub = -s * limits, s * limits
    if dead is not None:
        lb[dead] = ub[dead] = 0.0
    x = qpsolvers.solve_ls(A, w, lb=lb, ub=ub, solver="proxqp", eps_abs=1e-12, eps_rel=0)
    assert x is not None and x.shape == (N,)
    return float(np.linalg.norm(A @ x - w))


def test_the_load_factor_is_the_least_fraction_of_the_limits():
    """s* from HiGHS: a second solver reaches A tau = w inside s* (1 + 1e-3) of the limits and
    not inside s* (1 - 1e-2); it scales as 1 / limits; a dead joint never lowers it."""
    rng = np.random.default_rng(90)
    for _ in range(8):
        A = rng.normal(size=(6, 12))
        w = rng.normal(scale=20.0, size=6)
        limits = rng.uniform(5.0, 40.0, size=12)
        healthy = load_factor(A, w, limits, None)
        for dead in (None, int(rng.integers(12))):
            s = load_factor(A, w, limits, dead)
            assert s >= healthy - 1e-9
            scale = np.linalg.norm(w)
            assert _residual(A, w, limits, s * (1 + 1e-3), dead) < 1e-6 * scale
            assert _residual(A, w, limits, s * (1 - 1e-2), dead) > 1e-5 * scale
            assert load_factor(A, w, 2.0 * limits, dead) == pytest.approx(s / 2, rel=1e-6)


@pytest.mark.parametrize("scene", ["paper", "panda"])
def test_the_required_wrench_is_what_the_plant_delivers(scene):
    """On MuJoCo, the rigid-chain law tracking at ~0.01 mm: A tau_applied equals the LP's
    w_r = M_t dv_r + b_t at the reference within 5 % of the acceleration's part M_t dv_r (so
    dropping the dynamics or the bias fails), and the reference state's joint rates are the
    plant's within 0.03 rad/s (a redundant arm's self-motion is what it leaves out)."""
    sc = load_scenario(
        scene,
        ["duration_s=1.5", "windows={}", "disturbances=[]", "controller={kind: rigid_chain}"],
    )
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, sc.control_period_s, [])
    ref, tm = reference_of(sc, b.team), b.team
    for k in (300, 700, 1100, 1400):
        x, dx, ddx = (np.asarray(a, float) for a in ref(log["t"][k]))
        s = reference_state(tm, log["q"][k], x, dx)
        A, w = required_wrench(tm, s, x, dx, ddx)
        eta, deta = x[3:], dx[3:]
        dv = np.r_[ddx[:3], rpy_rate_matrix(eta) @ ddx[3:] + rpy_rate_matrix_dot(eta, deta) @ deta]
        dyn = np.abs(rigid_chain(tm.update(s), s, tm.arm_slices).M_t @ dv).max()
        assert dyn > 0.3  # (the test needs a moving load)
        assert np.abs(A @ log["tau_applied"][k] - w).max() < 0.05 * dyn
        assert np.abs(s.dq - log["dq"][k]).max() < 0.03


def test_the_lp_verdict_is_the_allocation_qps():
    """A 26 kg load on the paper's team: the LP calls arm 1's shoulder (joint 1) dead over
    [0.6, 1.0) s impossible and its joint 3 possible; with the sensed allocation the loop's QP
    then goes least-violation (status 2) for the first and stays feasible for the second."""
    base = ["duration_s=1.1", "windows={}", "load.mass_kg=26", "disturbances=[]"]
    rows = fault_feasibility(load_scenario("paper", base), 0.6, 1.0, sample_s=0.05)
    by_joint = {r.joint: r for r in rows}
    assert by_joint[None].allowed
    assert not by_joint[1].allowed and by_joint[1].peak_load_factor > 1.02
    assert by_joint[3].allowed and by_joint[3].peak_load_factor < 0.98
    for joint, possible in ((1, False), (3, True)):
        sc = load_scenario(
            "paper",
            [
                *base[:3],
                "controller={kind: rigid_chain, allocation: sensed, allocation_calibration_s: 0.3}",
                f"disturbances=[{{kind: joint_failure, arm: 0, joint: {joint}, mode: free, "
                "t_start_s: 0.6, t_end_s: 1.0}]",
            ],
        )
        b = build(sc)
        log = run_closed_loop(b.plant, b.controller, sc.duration_s, sc.control_period_s,
                              b.disturbances, stop_on_divergence=False)  # fmt: skip
        t = log["t"]
        status = log["alloc_status"].ravel()[(t >= 0.65) & (t < 1.0)]
        if possible:
            assert (status < 2).all()
        else:
            assert (status == 2).mean() > 0.5
