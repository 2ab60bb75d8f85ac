"""The control framework: theory §5 identities, the closed-loop error dynamics, gains."""

import dataclasses

import numpy as np
import pytest

from coopmanip.control.framework.controller import AdaptiveController, ControllerInternal
from coopmanip.control.gains import TABLE_I_A, TABLE_I_B, GainsA, GainsB
from coopmanip.control.law import control_law, update_law
from coopmanip.control.reference import MinimumJerk, Sinusoid, grasp_point_reference
from coopmanip.errors import ConfigError
from coopmanip.geometry import rpy_to_matrix
from coopmanip.plant.base import PlantInput
from coopmanip.plant.ideal import IdealPlant

from .conftest import random_state

TOL = 1e-9  # identities; entries of B^-1 reach ~1e3 (light wrist links), so relative ~1e-12


def _controller(team, case, adaptive=True, **kw):
    x0 = np.r_[team.spec.load_position0_m, 0.0, 0.0, 0.0]
    ref = Sinusoid.create(x0, [0.05] * 3 + [0.1] * 3, 5.0, 0.3, blend_s=1.0)
    return AdaptiveController(team.model, case, ref, adaptive=adaptive, **kw)


def _W(q):
    N, n = q.N, q.n
    W = np.zeros((6 + 3 * n, 6 + N))
    W[:6, :6] = q.TT_inv
    W[6:, 6:] = q.J_p
    return W


def _random_internal(c, rng):
    return ControllerInternal(
        rng.normal(size=c.case.integral_size) * 0.01, rng.normal(size=6 * c.team.n + c.team.N)
    )


def test_case_a_identities(any_team):
    rng = np.random.default_rng(20)
    c = _controller(any_team, "a")
    for _ in range(10):
        s = random_state(any_team, rng)
        q = any_team.model.update(s)
        t = c.case.terms(q, s, rng.normal(size=c.case.S) * 0.01, c.reference(rng.uniform(0, 10)))
        S = c.case.S
        WBP = _W(q) @ np.linalg.solve(q.BB, q.P_c)
        assert np.abs(WBP @ t.Lambda - np.eye(S)).max() < TOL
        assert np.abs(t.Lambda_d - WBP).max() < TOL * max(1.0, np.abs(WBP).max())
        assert np.abs(t.Gamma_a @ t.e - t.z2).max() < TOL


def test_case_b_identities(any_team):
    rng = np.random.default_rng(21)
    c = _controller(any_team, "b")
    N = any_team.model.N
    for _ in range(10):
        s = random_state(any_team, rng)
        q = any_team.model.update(s)
        t = c.case.terms(q, s, rng.normal(size=6) * 0.01, c.reference(rng.uniform(0, 10)))
        D = np.zeros((6 + N, 6 + N))
        D[:6, :6] = np.linalg.inv(q.M @ q.TT)
        D[6:, 6:] = np.linalg.inv(q.B)
        DP = D @ q.P_c
        assert np.abs(DP @ t.Lambda - np.eye(6 + N)).max() < TOL
        assert np.abs(t.Lambda_d - DP).max() < TOL * max(1.0, np.abs(DP).max())
        assert np.abs(t.Gamma_a @ t.e - np.concatenate([t.z2, -s.dq])).max() < TOL


def _gamma_from_spec(G1, G2, G3):
    """Gamma and Gamma_a assembled literally from theory §4 with dense matrices."""
    I = np.eye(len(G1))
    G1, G2, G3 = np.diag(G1), np.diag(G2), np.diag(G3)
    Gamma = np.hstack([G1 + G3 @ G2 @ G1 + G3, G2 @ G1 + G3 @ G1 + G3 @ G2 + 2 * I, G1 + G2 + G3])
    Gamma_a = np.hstack([G2 @ G1 + I, G1 + G2, I])
    return Gamma, Gamma_a


def test_case_a_gamma_matches_spec_and_paper_term(paper):
    rng = np.random.default_rng(22)
    s = random_state(paper, rng)
    q = paper.model.update(s)
    exact = _controller(paper, "a")
    printed = _controller(paper, "a", feedforward="paper")
    g = exact.gains
    Gam, Gam_a = _gamma_from_spec(g.G1, g.G2, g.G3)
    ref = exact.reference(2.0)
    te = exact.case.terms(q, s, np.zeros(12), ref)
    tp = printed.case.terms(q, s, np.zeros(12), ref)
    assert np.abs(te.Gamma - Gam).max() < 1e-12 and np.abs(te.Gamma_a - Gam_a).max() == 0
    # "paper": Gamma gains dW W^+ on the e_D block, phi = ddx_r - dW W^+ dx_r
    J_p_pinv = np.linalg.pinv(q.J_p)
    dWW = np.zeros((12, 12))
    dWW[:6, :6] = -q.TT_inv @ q.dTT
    dWW[6:, 6:] = q.dJ_p @ J_p_pinv
    np.testing.assert_allclose(tp.Gamma[:, 24:] - te.Gamma[:, 24:], dWW, atol=1e-9)
    # Gamma e + phi differs between the two by dJ_p (I - J_p^+ J_p) dgamma in the EE rows only
    diff = (tp.Gamma @ tp.e + tp.phi) - (te.Gamma @ te.e + te.phi)
    null = s.dq - J_p_pinv @ (q.J_p @ s.dq)
    np.testing.assert_allclose(diff[:6], 0, atol=1e-9)
    np.testing.assert_allclose(diff[6:], q.dJ_p @ null, atol=1e-8)


def test_case_b_gamma_matches_spec(paper):
    s = random_state(paper, np.random.default_rng(23))
    q = paper.model.update(s)
    c = _controller(paper, "b")
    t = c.case.terms(q, s, np.zeros(6), c.reference(1.5))
    g = c.gains
    Gam, Gam_a = _gamma_from_spec(g.G4, g.G5, g.G6)
    np.testing.assert_allclose(
        t.Gamma[:6, :18], Gam - np.hstack([np.zeros((6, 12)), q.TT_inv @ q.dTT]), atol=1e-12
    )
    np.testing.assert_allclose(t.Gamma[6:, 18:], np.diag(g.G7), atol=0)
    assert np.abs(t.Gamma[:6, 18:]).max() == 0 and np.abs(t.Gamma[6:, :18]).max() == 0
    np.testing.assert_allclose(t.Gamma_a[:6, :18], Gam_a, atol=0)


@pytest.mark.parametrize("case", ["a", "b"])
def test_block_law_equals_dense_formula(trio, case):
    """control_law's block evaluation equals Lambda (Gamma e + phi) + P_c^+ b - P_d u^_d."""
    rng = np.random.default_rng(24)
    c = _controller(trio, case)
    s = random_state(trio, rng)
    q = trio.model.update(s)
    internal = _random_internal(c, rng)
    t = c.case.terms(q, s, internal.e_I, c.reference(3.0))
    dense = t.Lambda @ (t.Gamma @ t.e + t.phi) + q.P_c_pinv @ q.b - q.P_d @ internal.u_hat
    np.testing.assert_allclose(control_law(t, q, internal.u_hat), dense, atol=1e-9)
    du = update_law(t, c.gamma_d_eff, c.sigma, internal.u_hat)
    dense_du = -np.diag(c.gamma_d_eff) @ (
        t.Lambda_d.T @ t.Gamma_a @ t.e + np.diag(c.sigma) @ internal.u_hat
    )
    np.testing.assert_allclose(du, dense_du, atol=1e-9)


def _task_acceleration(case, q, s, dy, N):
    """ddx of the task from the ideal plant's derivative dy (exact kinematics)."""
    dv_L, ddq = dy[6:12], dy[12 + N :]
    deta = q.deta
    ddeta = np.linalg.solve(q.T, dv_L[3:] - q.dT @ deta)
    ddx_L = np.concatenate([dv_L[:3], ddeta])
    if case == "b":
        return ddx_L
    return np.concatenate([ddx_L, q.J_p @ ddq + q.dJ_p @ s.dq])


@pytest.mark.parametrize("team_name", ["paper", "trio", "mixed"])
@pytest.mark.parametrize("case", ["a", "b"])
def test_closed_loop_error_dynamics(request, team_name, case):
    """On the ideal plant with u = u_c + u_d: de_D/dt = -Gamma_exact e - Lambda_d (u_d - u^_d)
    exactly (case A 'exact'; case B), the identity the Lyapunov proof rests on."""
    team = request.getfixturevalue(team_name)
    rng = np.random.default_rng(25)
    c = _controller(team, case, null_space_damping=3.0 if case == "a" else 0.0)
    c_ref = _controller(
        team, case, null_space_damping=3.0 if case == "a" else 0.0, implementation="reference"
    )
    N, n6 = team.model.N, 6 * team.model.n
    for _ in range(5):
        s = random_state(team, rng)
        internal = _random_internal(c, rng)
        u_d = rng.normal(size=n6 + N)
        t_now = rng.uniform(0, 10)
        cmd, _, _ = c.evaluate(s, t_now, internal)  # the fast (production) path
        Lambda_d = c_ref.evaluate(s, t_now, internal)[0].terms.Lambda_d
        plant = IdealPlant(team.model, s)
        dy = plant.derivative(plant.y, PlantInput(tau=cmd.tau + u_d[n6:], h=cmd.h_c + u_d[:n6]))
        q = team.model.update(s)
        ddx = _task_acceleration(case, q, s, dy, N)
        x_r, dx_r, ddx_r = c.reference(t_now)
        if case == "a":
            _, _, ddp_r = grasp_point_reference(x_r, dx_r, ddx_r, team.model.r_b)
            ddx_r = np.concatenate([ddx_r, ddp_r])
        de_D = ddx_r - ddx
        t = cmd.terms
        K = c.case
        Sz = len(t.e_I)
        gam_e = K.K_I * t.e_I + K.K_P * t.e_P + K.K_D * t.e_D
        expected = -gam_e - (Lambda_d @ (u_d - internal.u_hat))[:Sz]
        assert np.abs(de_D - expected).max() < 1e-7 * max(1.0, np.abs(expected).max())
        if case == "b":  # joint rows: ddgamma = -G7 dgamma + [Lambda_d u~]_joints
            exp_q = -c.gains.G7 * s.dq + (Lambda_d @ (u_d - internal.u_hat))[6:]
            np.testing.assert_allclose(dy[12 + N :], exp_q, atol=1e-7 * np.abs(exp_q).max())


def test_null_space_damping_leaves_task_dynamics_unchanged(paper):
    rng = np.random.default_rng(26)
    s = random_state(paper, rng)
    internal = ControllerInternal(np.zeros(12), np.zeros(24))
    outs = []
    for k in (0.0, 25.0):
        c = _controller(paper, "a", null_space_damping=k)
        cmd, _, _ = c.evaluate(s, 1.0, internal)
        plant = IdealPlant(paper.model, s)
        dy = plant.derivative(plant.y, PlantInput(tau=cmd.tau, h=cmd.h_c))
        q = paper.model.update(s)
        outs.append((_task_acceleration("a", q, s, dy, 12), dy[24:]))
    np.testing.assert_allclose(outs[0][0], outs[1][0], atol=1e-9)
    assert np.abs(outs[0][1] - outs[1][1]).max() > 1e-3  # but the joints do move differently


def test_base_controller_has_no_adaptation(paper):
    rng = np.random.default_rng(27)
    c = _controller(paper, "a", adaptive=False)
    internal = _random_internal(c, rng)
    cmd, _, du = c.evaluate(random_state(paper, rng), 1.0, internal)
    assert np.abs(du).max() == 0 and np.abs(cmd.u_hat).max() == 0


def test_step_integrates_internal_state(paper):
    c = _controller(paper, "a")
    s = random_state(paper, np.random.default_rng(28))
    cmd0, de_I, du = c.evaluate(s, 0.5, c.internal.copy())
    c.step(s, 0.5, 0.001)
    np.testing.assert_allclose(c.internal.e_I, 0.001 * de_I)
    np.testing.assert_allclose(c.internal.u_hat, 0.001 * du)
    c.reset()
    assert np.abs(c.internal.u_hat).max() == 0 and np.abs(c.internal.e_I).max() == 0


def test_gamma_d_readings(paper):
    lit = _controller(paper, "a", gamma_d_reading="literal")
    inv = _controller(paper, "a", gamma_d_reading="inverse")
    np.testing.assert_allclose(lit.gamma_d_eff * inv.gamma_d_eff, 1.0)
    assert lit.gamma_d_eff[0] == 0.01 and lit.gamma_d_eff[-1] == 0.12


# -- references -----------------------------------------------------------------------------
def _fd_check(ref, ts):
    h = 1e-5
    for t in ts:
        x, dx, ddx = ref(t)
        xp, dxp, _ = ref(t + h)
        xm, dxm, _ = ref(t - h)
        np.testing.assert_allclose(dx, (xp - xm) / (2 * h), atol=1e-7)
        np.testing.assert_allclose(ddx, (dxp - dxm) / (2 * h), atol=1e-6)


def test_sinusoid_derivatives_and_blend():
    ref = Sinusoid.create(np.zeros(6), [0.05] * 3 + [0.1] * 3, [5, 4, 3, 5, 6, 7], 0.4, 1.0)
    _fd_check(ref, np.linspace(0.01, 9.9, 37))
    x, dx, ddx = ref(0.0)
    assert np.abs(x).max() == 0 and np.abs(dx).max() == 0 and np.abs(ddx).max() == 0


def test_minimum_jerk_derivatives():
    ref = MinimumJerk.create(np.zeros(6), np.arange(6) * 0.01, 1.0, 2.0)
    _fd_check(ref, np.linspace(0.5, 3.5, 31))
    assert np.allclose(ref(10.0)[0], np.arange(6) * 0.01) and np.allclose(ref(10.0)[1], 0)


def test_grasp_point_reference_is_rigid_motion():
    ref = Sinusoid.create(np.r_[0, 0, 0.3, 0, 0, 0], [0.05] * 3 + [0.1] * 3, 5.0, 0.2, 0.5)
    r_b = np.array([[0.18, 0, 0], [-0.18, 0.02, 0.01], [0.0, 0.17, -0.05]])

    def p_of(t):
        x, dx, ddx = ref(t)
        return grasp_point_reference(x, dx, ddx, r_b)

    h = 1e-5
    for t in (0.3, 1.7, 4.2):
        x, _, _ = ref(t)
        p, dp, ddp = p_of(t)
        np.testing.assert_allclose(p.reshape(3, 3), x[:3] + r_b @ rpy_to_matrix(x[3:]).T)
        np.testing.assert_allclose(dp, (p_of(t + h)[0] - p_of(t - h)[0]) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(ddp, (p_of(t + h)[1] - p_of(t - h)[1]) / (2 * h), atol=1e-7)


# -- gains ----------------------------------------------------------------------------------
def test_table_i_expansion(paper, trio):
    g = GainsA.from_kinds(TABLE_I_A, 2, 12)
    np.testing.assert_allclose(g.G1, [0.5, 0.5, 0.5, 1.5, 0.5, 0.6, 0.4, 0.4, 0.6, 0.4, 0.4, 0.6])
    np.testing.assert_allclose(g.G2[3:6], [120, 42, 160])
    np.testing.assert_allclose(g.Gamma_d, [0.01] * 12 + [0.12] * 12)
    np.testing.assert_allclose(g.sigma, ([0.6] * 3 + [2.4] * 3) * 2 + [1.4] * 12)
    b = GainsB.from_kinds(TABLE_I_B, 3, [6, 6, 6])
    np.testing.assert_allclose(b.G7, ([60.5] * 5 + [300.0]) * 3)
    assert GainsA.from_kinds(TABLE_I_A, 3, 18).G1.shape == (15,)


@pytest.mark.parametrize(
    "patch,field",
    [
        ({"G1": {**TABLE_I_A["G1"], "phi": -1.0}}, "gains.G1.phi"),
        ({"G2": {**TABLE_I_A["G2"], "psi": float("inf")}}, "gains.G2.psi"),
        ({"sigma": {**TABLE_I_A["sigma"], "delta": -0.1}}, "gains.sigma.delta"),
        ({"Gamma_d": {**TABLE_I_A["Gamma_d"], "d_force": 0.0}}, "gains.Gamma_d.d_force"),
        ({"G3": {**TABLE_I_A["G3"], "bogus": 1.0}}, "gains.G3"),
    ],
)
def test_bad_gains_name_the_field(patch, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        GainsA.from_kinds({**TABLE_I_A, **patch}, 2, 12)


def test_gain_shapes_checked(paper):
    g = GainsA.from_kinds(TABLE_I_A, 2, 12)
    bad = dataclasses.replace(g, G1=g.G1[:5])
    with pytest.raises(ConfigError, match=r"gains\.G1.*shape \(12,\)"):
        _controller(paper, "a", gains=bad)


def test_bad_controller_options(paper):
    with pytest.raises(ConfigError, match="controller.case"):
        _controller(paper, "c")
    with pytest.raises(ConfigError, match="controller.feedforward"):
        _controller(paper, "a", feedforward="approx")
    with pytest.raises(ConfigError, match="controller.gamma_d_reading"):
        _controller(paper, "a", gamma_d_reading="both")
