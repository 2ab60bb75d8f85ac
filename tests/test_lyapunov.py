"""The Lyapunov property on the ideal plant (theory §6), 10 s of the paper's sinusoid.

The closed loop (plant + e_I + u^_d) is integrated by RK4 at 2 ms with the law evaluated in
every stage (coopmanip.sim.continuous); the integrator's accuracy is what bounds the tests
below (measured: V_A's largest single-step change is -3.5e-6 V_A(0), i.e. never positive, and
dV/dt agrees with -|e_I|^2_G1 - |z1|^2_G2 - |z2|^2_G3 to 2e-5 of its peak).

Case A runs with null-space damping (see coopmanip.control.framework.case_a): without it the ideal
plant's uncontrolled null-space joint speeds grow until the run diverges (~2.4 s), although
V_A keeps decreasing; the damping leaves V_A and its derivative exactly as in the paper.
"""

import dataclasses

import numpy as np
import pytest

from coopmanip.control.framework.controller import AdaptiveController
from coopmanip.control.reference import Sinusoid
from coopmanip.model.team import TeamState
from coopmanip.sim.continuous import simulate_ideal_continuous

DT = 0.002
T_END = 10.0


def _setup(team, case, sigma_zero=True, adaptive=True, **kw):
    x0 = np.r_[team.spec.load_position0_m, 0.0, 0.0, 0.0]
    ref = Sinusoid.create(x0, [0.05] * 3 + [0.1] * 3, 5.0, 0.0, blend_s=1.0)
    if case == "a":
        kw.setdefault("null_space_damping", 20.0)
    c = AdaptiveController(team.model, case, ref, adaptive=adaptive, **kw)
    if sigma_zero:
        g = dataclasses.replace(c.gains, sigma=np.zeros_like(c.gains.sigma))
        c = AdaptiveController(team.model, case, ref, g, adaptive=adaptive, **kw)
    return c


def _off_reference(team):
    return TeamState(
        team.q0.copy(),
        np.zeros(team.model.N),
        np.asarray(team.spec.load_position0_m) + [0.01, -0.01, 0.02],
        np.array([0.03, -0.02, 0.05]),
        np.zeros(6),
    )


U_D = np.random.default_rng(0).normal(size=24) * 0.3  # constant unknown disturbance


def _dv_mismatch(log):
    fd = np.gradient(log.V, log.t)
    m = log.t > 0.5  # past the first fast transient, where central differences are accurate
    return np.abs(fd - log.dV_pred)[m].max() / np.abs(log.dV_pred[m]).max()


@pytest.fixture(scope="module")
def runs(paper):
    s0 = _off_reference(paper)
    out = {}
    for name, case, kw in [
        ("a", "a", {}),
        ("a_paper", "a", {"feedforward": "paper"}),
        ("b", "b", {}),
    ]:
        out[name] = simulate_ideal_continuous(_setup(paper, case, **kw), s0, T_END, DT, U_D)
    return out


@pytest.mark.parametrize("name", ["a", "b"])
def test_V_A_never_increases(runs, name):
    log = runs[name]
    assert log.t[-1] == pytest.approx(T_END)
    assert np.diff(log.V).max() <= 1e-9 * log.V[0]


@pytest.mark.parametrize("name", ["a", "b"])
def test_dV_A_matches_the_proof(runs, name):
    assert _dv_mismatch(runs[name]) < 1e-4


@pytest.mark.parametrize("name", ["a", "b"])
def test_tracking_error_tends_to_zero(runs, name):
    log = runs[name]
    assert log.V_err[-1] < 1e-3 * log.V_err[0]
    late = np.abs(log.e_P[log.t > 9.0]).max()
    mid = np.abs(log.e_P[(log.t > 4.0) & (log.t < 5.0)]).max()
    assert late < 0.15 * np.abs(log.e_P[0]).max() and late < mid


def test_paper_feedforward_is_measurably_inexact(runs):
    """With the printed phi and Gamma (case A) the identity is off by dJ_p (I - J_p^+ J_p) dq:
    measured mismatch 7.4e-3 of the peak of dV/dt, vs 2e-5 for 'exact'."""
    exact, printed = _dv_mismatch(runs["a"]), _dv_mismatch(runs["a_paper"])
    assert printed > 50 * exact
    assert printed < 0.05  # a small deviation on this scene: a bound, not a pass/fail claim


def _frozen_drive(paper, case):
    """A controller with Table I's Sigma and the drive w = Lambda_d^T Gamma_a e of (6) at a
    state held off the reference, from the readable form's dense terms (not from du^)."""
    c = _setup(paper, case, sigma_zero=False)
    s = _off_reference(paper)
    q = paper.model.update(s)
    e_I = np.zeros(c.case.integral_size)
    terms = c.case.terms(q, s, e_I, c.reference(0.3))
    return c, s, terms.Lambda_d.T @ (terms.Gamma_a @ terms.e)


@pytest.mark.parametrize("case", ["a", "b"])
@pytest.mark.parametrize("implementation", ["fast", "reference"])
def test_the_update_law_leaks_by_sigma(paper, case, implementation):
    """(6) with the sigma-modification is du^/dt = -Gamma_d (w + Sigma u^): at any u^ the law's
    rate is that, to rounding, in both forms (Sigma dropped or its sign flipped fails here)."""
    from coopmanip.control.base import ControllerInternal

    c, s, w = _frozen_drive(paper, case)
    c.implementation = implementation
    rng = np.random.default_rng(5)
    for _ in range(3):
        u = rng.normal(size=len(w)) * 3.0
        internal = ControllerInternal(np.zeros(c.case.integral_size), u)
        _, _, du = c.evaluate(s, 0.3, internal)
        want = -c.gamma_d_eff * (w + c.sigma * u)
        assert np.abs(du - want).max() <= 1e-9 * np.abs(want).max()


def test_sigma_modification_keeps_estimate_bounded(paper):
    """With an error that does not go away (the state held off the reference, as on a joint
    stop or under an unmodelled force), the estimate of (6) stays within max(|u_i(0)|,
    |w_i| / sigma_i) and settles at -w_i / sigma_i, where without Sigma it would grow as
    Gamma_d w t (past that bound by the factor gamma_i sigma_i t >= 1.8 here at 300 s)."""
    from coopmanip.control.base import ControllerInternal

    c, s, w = _frozen_drive(paper, "a")
    u = np.zeros(len(w))
    bound = np.abs(w) / c.sigma
    dt, T = 0.1, 300.0  # Euler: dt gamma_i sigma_i <= 0.017 for every row
    peak = np.zeros(len(w))
    for _ in range(int(T / dt)):
        _, _, du = c.evaluate(s, 0.3, ControllerInternal(np.zeros(c.case.integral_size), u))
        u = u + dt * du
        peak = np.maximum(peak, np.abs(u))
    assert (peak <= bound * (1 + 1e-9)).all()
    settled = c.gamma_d_eff * c.sigma * T > 5.0  # rows past five time constants
    assert settled.sum() >= 6
    np.testing.assert_allclose(u[settled], -w[settled] / c.sigma[settled], rtol=0.01)
    assert (c.gamma_d_eff * c.sigma * T > 1.5).all()  # (the factor above)


def test_sigma_modification_in_the_closed_loop(paper):
    """On the ideal plant under a large constant disturbance the estimate adapts and does not
    grow: its peak over the second half is near the first half's."""
    c = _setup(paper, "a", sigma_zero=False)
    log = simulate_ideal_continuous(c, _off_reference(paper), T_END, DT, U_D * 10)
    assert np.abs(log.u_hat).max() > 0.1  # it did adapt
    n = np.linalg.norm(log.u_hat, axis=1)
    assert n[log.t > 5].max() < 1.2 * n[log.t <= 5].max()


@pytest.mark.parametrize("case,att_ratio", [("a", 0.5), ("b", 0.3)])
def test_adaptive_beats_base_under_constant_disturbance(paper, case, att_ratio):
    """Measured (literal Gamma_d): attitude RMS ratio adaptive/base 0.29 (A), 0.098 (B);
    position ratio 0.995 (A), 0.98 (B): Table I's Gamma_d adapts the force rows slowly."""
    s0 = TeamState(
        paper.q0.copy(),
        np.zeros(12),
        np.asarray(paper.spec.load_position0_m),
        np.zeros(3),
        np.zeros(6),
    )
    u_d = np.zeros(24)
    u_d[:12] = np.tile([2.0, -1.0, 3.0, 0.3, -0.2, 0.4], 2)
    u_d[14], u_d[19] = 2.0, -1.5
    rms = {}
    for adaptive in (False, True):
        log = simulate_ideal_continuous(
            _setup(paper, case, sigma_zero=False, adaptive=adaptive), s0, T_END, DT, u_d
        )
        e = log.e_P[:, :6]
        rms[adaptive] = (
            np.sqrt((e[:, :3] ** 2).sum(1).mean()),
            np.sqrt((e[:, 3:] ** 2).sum(1).mean()),
        )
    assert rms[True][1] < att_ratio * rms[False][1]
    assert rms[True][0] <= rms[False][0]
