"""The rigid-chain plant (theory (11a)) and the rigid-chain adaptive law (coopmanip.control.
rigid_chain): the plant against MuJoCo, the law's identities, its fast form against its readable
form, and its proof checked on the plant that has the grasp constraint."""

import numpy as np
import pytest

from coopmanip.control.base import ControllerInternal
from coopmanip.control.reference import Sinusoid
from coopmanip.control.rigid_chain import RigidChainControllerConfig
from coopmanip.model.rigid_chain import rigid_chain
from coopmanip.plant.base import PlantInput
from coopmanip.plant.rigid_chain_plant import RigidChainPlant
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.continuous import simulate_rigid_chain_continuous

from .conftest import random_state


def _reference(team):
    return Sinusoid.create(
        np.r_[team.spec.load_position0_m, 0, 0, 0], [0.05] * 3 + [0.1] * 3, 5.0, 0.4, 1.0
    )


def test_the_rigid_chain_plant_moves_as_mujoco():
    """Same torques (gravity compensation through the chain plus a sinusoid on every joint, open
    loop): the load moves by ~20 mm in 0.3 s and both plants agree to a few um / urad. MuJoCo is
    run with RK4 at 0.5 ms for this: its default implicitfast at 1 ms drifts from the rigid
    chain by ~1 mrad over the same motion (measured; its velocity-implicit step is not exact on
    Coriolis terms), while the closed-chain model itself holds (test_allocation)."""
    over = ["disturbances=[]", "plant.timestep_s=0.0005", "plant.weld_timeconst_s=0.001",
            "plant.integrator=rk4", "control_period_s=0.0005"]  # fmt: skip
    b = build(load_scenario("paper-nominal", over))
    tm, mj = b.team, b.plant
    rc = RigidChainPlant(tm, b.ik.q, 0.0005)
    s0 = mj.measure()
    q0 = tm.update(s0)
    tau_g = q0.b_R + q0.J.T @ (q0.G_pinv @ q0.b_L)
    for k in range(600):
        tau = tau_g + 2.0 * np.sin(2 * np.pi * 1.5 * k * 0.0005 + np.arange(tm.N))
        mj.step(PlantInput(tau=tau))
        rc.step(PlantInput(tau=tau))
    a, c = mj.measure(), rc.measure()
    assert np.abs(a.p_L - s0.p_L).max() > 0.01  # it moved
    assert np.abs(a.p_L - c.p_L).max() < 2e-5  # measured 4.8 um
    assert np.abs(a.eta_L - c.eta_L).max() < 5e-5  # measured 16 urad
    assert rc.grasp_error() < 1e-9  # the grasp constraint holds on the rigid chain


@pytest.mark.parametrize(
    "options",
    [{}, {"adaptive": False}, {"squeeze": "random"}, {"integral": False}, {"prediction_rate": 0}],
)
def test_the_command_has_the_load_effect_asked_for(any_arms, options):
    """A tau_c = M_t dv_c + b_t - w^ (theory §11) at random states, and the squeeze adds exactly
    N_G z_sq to the grasp wrenches; fast and readable forms equal."""
    rng = np.random.default_rng(80)
    tm = any_arms.model
    if options.get("squeeze") == "random":
        options = {"squeeze": list(rng.normal(scale=5.0, size=6 * (tm.n - 1)))}
    cfg = RigidChainControllerConfig(**options)
    fast = cfg.build(tm, _reference(any_arms))
    slow = cfg.build(tm, _reference(any_arms))
    slow.implementation = "reference"
    for _ in range(6):
        s = random_state(any_arms, rng, spread=0.15)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        internal = ControllerInternal(
            rng.normal(size=6) * 0.02, rng.normal(size=fast.estimate_size) * 3.0
        )  # (with the composite term: w^ and the filter states v_f, f_f)
        t = rng.uniform(0, 10)
        a, dIa, dua = fast.evaluate(s, t, internal)
        b, dIb, dub = slow.evaluate(s, t, internal)
        scale = max(1.0, np.abs(b.u_c).max())
        assert np.abs(a.u_c - b.u_c).max() < 1e-9 * scale
        assert np.abs(dua - dub).max() < 1e-9 * max(1.0, np.abs(dub).max())
        np.testing.assert_allclose(dIa, dIb, atol=0)
        # the identity: what (11a) gives for this command is the acceleration asked for
        x_r, dx_r, ddx_r = fast.reference(t)
        dx_L = np.r_[s.v_L[:3], q.deta]
        acc = ddx_r + fast.K_D * b.terms.e_D + fast.K_P * b.terms.e_P + fast.K_I * internal.e_I
        dv_c = q.TT @ acc + q.dTT @ dx_L
        w_hat = internal.u_hat[:6] if fast.adaptive else np.zeros(6)
        lhs = rc.A @ b.tau
        rhs = rc.M_t @ dv_c + rc.b_t - w_hat
        assert np.abs(lhs - rhs).max() < 1e-9 * max(1.0, np.abs(rhs).max())
        internal_part = b.h_c - q.G_pinv @ (q.G @ b.h_c)
        from coopmanip.model.rigid_chain import internal_wrench_basis

        np.testing.assert_allclose(
            internal_part, internal_wrench_basis(q.r) @ fast.squeeze, atol=1e-9 * scale
        )


def test_the_joint_bias_estimate_form_equals_the_readable_one(paper):
    rng = np.random.default_rng(81)
    cfg = RigidChainControllerConfig(joint_bias=True, estimate_bound=5.0, dead_zone=0.0)
    fast = cfg.build(paper.model, _reference(paper))
    slow = cfg.build(paper.model, _reference(paper))
    slow.implementation = "reference"
    for _ in range(6):
        s = random_state(paper, rng, spread=0.15)
        internal = ControllerInternal(
            rng.normal(size=6) * 0.02, rng.normal(size=fast.estimate_size) * 3.0
        )
        assert fast.estimate_size == 6 + paper.model.N + 12
        a, _, dua = fast.evaluate(s, 1.3, internal)
        b, _, dub = slow.evaluate(s, 1.3, internal)
        assert np.abs(a.u_c - b.u_c).max() < 1e-9 * max(1.0, np.abs(b.u_c).max())
        np.testing.assert_allclose(dua, dub, rtol=1e-9, atol=1e-9)
        # the identity with the bias estimate: A tau = M_t dv_c + b_t - (w_L^ + A tau_d^)
        q = paper.model.update(s)
        rc = rigid_chain(q, s, paper.model.arm_slices)
        x_r, dx_r, ddx_r = fast.reference(1.3)
        acc = ddx_r + fast.K_D * b.terms.e_D + fast.K_P * b.terms.e_P + fast.K_I * internal.e_I
        dv_c = q.TT @ acc + q.dTT @ np.r_[s.v_L[:3], q.deta]
        w_tot = internal.u_hat[:6] + rc.A @ internal.u_hat[6 : 6 + paper.model.N]
        rhs = rc.M_t @ dv_c + rc.b_t - w_tot
        assert np.abs(rc.A @ b.tau - rhs).max() < 1e-9 * max(1.0, np.abs(rhs).max())
        est, d_est = internal.u_hat[: 6 + paper.model.N], dua[: 6 + paper.model.N]
        out = np.abs(est) >= 5.0
        assert out.any() and (d_est[out] * est[out] <= 0).all()  # |w^_k| <= bound kept


def test_the_estimate_holds_on_a_joint_stop_and_the_filters_run_on(paper):
    """limit_margin_rad: with a joint within the margin of its URDF limit, du^/dt is zero on
    the estimate (w^, tau^) and not on the filter states, in both forms; 0.03 rad further
    away the estimate moves again; margin 0 turns the hold off."""
    import dataclasses

    rng = np.random.default_rng(82)
    tm = paper.model
    cfg = RigidChainControllerConfig(joint_bias=True, dead_zone=0.0, limit_margin_rad=0.02)
    forms = [cfg.build(tm, _reference(paper)) for _ in range(2)]
    forms[1].implementation = "reference"
    off = RigidChainControllerConfig(joint_bias=True, dead_zone=0.0, limit_margin_rad=0.0)
    free = off.build(tm, _reference(paper))
    ne = 6 + tm.N
    s0 = random_state(paper, rng, spread=0.1)
    internal = ControllerInternal(rng.normal(size=6) * 0.02, rng.normal(size=ne + 12))
    for c in forms + [free]:
        c.start(s0)
    for joint, side in ((2, "lower"), (9, "upper")):
        for gap, held in ((0.01, True), (0.05, False)):
            q = s0.q.copy()
            q[joint] = tm.q_lower[joint] + gap if side == "lower" else tm.q_upper[joint] - gap
            s = dataclasses.replace(s0, q=q)
            for c in forms:
                du = c.evaluate(s, 1.0, internal)[2]
                assert (np.abs(du[:ne]).max() == 0.0) == held, (joint, gap, c.implementation)
                assert np.abs(du[ne:]).max() > 0  # the filters run on
            assert np.abs(free.evaluate(s, 1.0, internal)[2][:ne]).max() > 0


def test_the_matched_joint_gain_is_gamma_w_in_load_space(paper):
    """Gamma_tau = A0^+ diag(Gamma_w) A0^+T (+ a null-space floor): A0 Gamma_tau A0^T equals
    diag(Gamma_w) at the start state, Gamma_tau is symmetric positive definite; a scalar
    gamma_tau gives gamma_tau I."""
    rng = np.random.default_rng(3)
    s = random_state(paper, rng, spread=0.1)
    c = RigidChainControllerConfig(joint_bias=True).build(paper.model, _reference(paper))
    assert c.compiled_law() is None and "start" in c.no_compiled_form()
    c.start(s)
    A = rigid_chain(paper.model.update(s), s, paper.model.arm_slices).A
    G = c.gamma_tau
    np.testing.assert_allclose(G, G.T, atol=0)
    lam = np.linalg.eigvalsh(G)
    assert lam.min() > 0
    got = A @ G @ A.T
    np.testing.assert_allclose(got, np.diag(c.gamma_w[:6]), atol=1e-3 * lam[-6] * 50, rtol=1e-6)
    assert c.compiled_law() is not None
    scalar = RigidChainControllerConfig(joint_bias=True, gamma_tau=0.05).build(
        paper.model, _reference(paper)
    )
    np.testing.assert_array_equal(scalar.gamma_tau, 0.05 * np.eye(paper.model.N))


@pytest.fixture(
    scope="module", params=[("true", 0), ("false", 0), ("true", 50)], ids=lambda p: f"{p[0]}-{p[1]}"
)
def proof_run(request):
    """The rigid-chain plant and the law (Sigma_w = 0, no dead zone: the proof's law) under a
    constant external load wrench, integrated together in continuous time (RK4, 4 ms); with
    the integral stage (three-stage backstepping) and without it (two-stage: V_t and dV_t/dt
    lose their e_I terms); (11b) alone (k_o = 0) and with the composite term (k_o = 50 1/s)."""
    integral, k_o = request.param
    sc = load_scenario(
        "paper-nominal",
        ["plant={kind: rigid_chain}", "disturbances=[]",
         "controller={kind: rigid_chain, dead_zone: 0.0, gamma_w: [3000, 3000, 3000, 100, 100, "
         f"100], integral: {integral}, prediction_rate: {k_o}}}"],
    )  # fmt: skip
    b = build(sc)
    w = np.array([5.0, 0.0, -10.0, 0.0, 0.0, 1.0])
    return simulate_rigid_chain_continuous(b.controller, b.plant, 4.0, 0.004, w), w, (integral, k_o)


#: bounds of the proof tests per (integral, k_o), about 2.5-3.5 x above what is measured
#: (RK4 at 4 ms): V_c's largest step rise / V_c(0) (k_o = 0: none, it falls at every step by
#: at least 1.47e-6 V_t(0); k_o = 50: +3.3e-9, the dM_t/dt term the derivation leaves), V_c at
#: 4 s / V_c(0) (0.0030, 0.0030, 6.1e-8), dV_t/dt against its derivation / its peak (4.0e-4,
#: 4.0e-4, 9.0e-6) and the estimate's final error / |w| (0.82 %, 0.80 %, 0.0093 %)
PROOF_BOUNDS = {
    ("true", 0): {"rise": 0.0, "end": 0.01, "dV": 1e-3, "w": 0.01},
    ("false", 0): {"rise": 0.0, "end": 0.01, "dV": 1e-3, "w": 0.01},
    ("true", 50): {"rise": 1e-8, "end": 2e-7, "dV": 3e-5, "w": 3e-4},
}


def test_V_t_never_increases_on_the_rigid_chain(proof_run):
    """(11b): V_t decreases at every step. With the composite term V_c = V_t + k_o / (2 omega)
    |e_o|^2 (module docstring) does, up to the term of dM_t/dt, and V_t itself may rise while
    the filter fills (e_o(0) = w)."""
    log, _, param = proof_run
    b, k_o = PROOF_BOUNDS[param], param[1]
    V = log.V_c
    dV = np.diff(V)
    assert log.V[0] > 0.02  # the estimate error |w~|^2_(Gamma_w^-1)/2 at the start
    if k_o == 0:
        np.testing.assert_array_equal(log.V_c, log.V)
        assert dV.max() < b["rise"]  # strictly, at every step
    else:
        assert V[0] > log.V[0]  # the filter's error term is there
        assert dV.max() <= b["rise"] * V[0]
    assert V[-1] < b["end"] * V[0]


def test_dV_t_matches_its_derivation(proof_run):
    """dV_t/dt = -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3 (- k_o w~^T Gamma_w^-1 (w~ - e_o) with
    the composite term): the estimate's term cancels the disturbance's exactly (the signs of
    (11b) and of the composite term derived again and checked here)."""
    log, _, param = proof_run
    num = np.gradient(log.V, log.t)
    # from 0.1 s on: the composite term's filter fills in 1/omega = 33 ms, which a central
    # difference over 4 ms steps does not resolve (7.8e-3 over its first 0.1 s)
    err = np.abs(num[25:-5] - log.dV_pred[25:-5]).max()
    assert err < PROOF_BOUNDS[param]["dV"] * np.abs(log.dV_pred).max()


def test_the_estimate_converges_to_the_load_wrench(proof_run):
    log, w, param = proof_run
    assert np.abs(log.w_hat[-1] - w).max() < PROOF_BOUNDS[param]["w"] * np.abs(w).max()


def _late_rms(log):
    t = log["t"]
    m = t >= 7.0
    pos = np.linalg.norm(log["x_L"][m, :3] - log["x_r"][m, :3], axis=1)
    att = np.abs(log["x_L"][m, 3:] - log["x_r"][m, 3:]).max(axis=1)
    return np.sqrt(np.mean(pos**2)), np.sqrt(np.mean(att**2))


def test_on_mujoco_adaptation_rejects_constant_disturbances_and_leaves_tracking_alone():
    """Paper scene, MuJoCo: a constant load wrench, and a 3 N m bias on arm 1's joint 3, from
    3 s on; late-window RMS of the adaptive law (composite term, the default) at most 0.06 of
    the non-adaptive one's (2-3 x above the measured 0.01 / 0.02 and 0.03 / 0.03; (11b) alone:
    0.18 / 0.04 and 1.00 / 0.21). Undisturbed: at most 1.2 x (measured 0.98 / 0.99), and (11b)
    alone with a dead zone above the nominal error (1e-4) equals the non-adaptive law: its
    estimate stays still."""
    from coopmanip.experiments.job import run_scenario

    wrench = ("disturbances=[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 3, "
              "t_end_s: 10}]")  # fmt: skip
    bias = ("disturbances=[{kind: torque_bias, arm: 0, joint: 2, bias_nm: 3.0, t_start_s: 3, "
            "t_end_s: 10}]")  # fmt: skip
    none = "disturbances=[]"
    runs = [(d, a) for d in (wrench, bias, none) for a in ("true", "false")]
    out = {}
    for dist, adaptive in [*runs, (none, "true, prediction_rate: 0, dead_zone: 1e-4")]:
        sc = load_scenario(
            "paper-nominal", [dist, f"controller={{kind: rigid_chain, adaptive: {adaptive}}}"]
        )
        log, m = run_scenario(sc, None, figure=False)
        assert not m["diverged"] and log.meta["loop"] == "compiled"
        out[dist, adaptive] = log
    for dist, bound in ((wrench, 0.06), (bias, 0.06), (none, 1.2)):
        pa, aa = _late_rms(out[dist, "true"])
        pb, ab = _late_rms(out[dist, "false"])
        assert pa < bound * pb and aa < bound * ab, (dist, pa, pb, aa, ab)
    np.testing.assert_allclose(
        out[none, "true, prediction_rate: 0, dead_zone: 1e-4"]["x_L"],
        out[none, "false"]["x_L"],
        atol=1e-7,
    )


def test_the_rigid_chain_update_map_is_what_the_rigid_chain_does(paper):
    """Lambda_d,rc (controller.update_map: rigid_chain) against the rigid-chain plant's own
    response: a joint-torque disturbance delta changes case A's task acceleration [ddx_L; ddp]
    by Lambda_d,rc [0; delta], and a grasp-wrench disturbance d (G d on the load, -J^T d on the
    arms) changes nothing."""
    from coopmanip.control.framework.update_map import rigid_chain_update_map
    from coopmanip.geometry import skew

    rng = np.random.default_rng(82)
    tm = paper.model
    plant = RigidChainPlant(tm, paper.q0)
    n, N = tm.n, tm.N
    for _ in range(4):
        y = plant.y.copy()
        y[6:12] = rng.normal(scale=0.3, size=6)
        y[12:] += rng.normal(scale=0.05, size=N)
        s, q, _ = plant.state(y)
        tau = rng.normal(scale=5.0, size=N)
        delta = rng.normal(scale=2.0, size=N)
        d = rng.normal(scale=3.0, size=6 * n)
        base = plant.derivative(y, PlantInput(tau=tau))[6:12]
        with_delta = plant.derivative(y, PlantInput(tau=tau + delta))[6:12]
        with_d = plant.derivative(y, PlantInput(tau=tau - q.J.T @ d, load_wrench_w=q.G @ d))
        np.testing.assert_allclose(with_d[6:12], base, atol=1e-9)
        dv = with_delta - base
        task = np.concatenate(
            [q.TT_inv @ dv]
            + [dv[:3] - skew(q.r[i]) @ dv[3:] for i in range(n)]  # dv_lin + domega x r_i
        )
        L = rigid_chain_update_map(q, s, tm)
        np.testing.assert_allclose(L[:, 6 * n :] @ delta, task, rtol=1e-9, atol=1e-9)
        assert np.abs(L[:, : 6 * n]).max() == 0.0


def _axis_roots(c, k, kappa):
    """Eigenvalues of the closed loop of row k linearised (lambda = 1): de_I = e_P (when the
    integral stage is on), de_P = e_D, de_D = -(K_I e_I + K_P e_P + K_D e_D) - w~,
    dw~/dt = kappa z_2, z_2 = (G1 G2 + 1) e_I + (G1 + G2) e_P + e_D (the kernel's formulas)."""
    G1, G2 = c.G1[k], c.G2[k]
    z2 = np.array([G1 * G2 + 1.0, G1 + G2, 1.0])
    A = np.zeros((4, 4))
    A[0, 1] = 1.0 if c.integral else 0.0
    A[1, 2] = 1.0
    A[2, :3] = -np.array([c.K_I[k], c.K_P[k], c.K_D[k]])
    A[2, 3] = -1.0
    A[3, :3] = kappa * z2
    return np.linalg.eigvals(A)


def test_the_slow_modes_are_those_the_docstring_derives(paper):
    """Three stages: as the adaptation gain grows, a root tends to the slow root of
    s^2 + (G1 + G2) s + (G1 G2 + 1) (-0.53 1/s on the position rows), whatever kappa; two
    stages: the oscillatory pair decays at ~G3 / 2, and no root is slower."""
    from coopmanip.control.rigid_chain import RigidChainControllerConfig

    ref = _reference(paper)
    three = RigidChainControllerConfig(integral=True).build(paper.model, ref)
    two = RigidChainControllerConfig(integral="auto").build(paper.model, ref)
    assert (
        three.integral and not two.integral and three.integrates_error and not two.integrates_error
    )
    assert (
        RigidChainControllerConfig(integral="auto", adaptive=False).build(paper.model, ref).integral
    )
    G1, G2, G3 = three.G1[0], three.G2[0], three.G3[0]
    slow = np.roots([1.0, G1 + G2, G1 * G2 + 1.0]).real.max()
    assert slow == pytest.approx(-0.533, abs=1e-3)
    for kappa in (1e2, 1e4, 1e6):
        r = _axis_roots(three, 0, kappa)
        assert np.all(r.real < 0)
        assert r.real.max() == pytest.approx(slow, rel=0.05 if kappa > 1e3 else 0.3)
    r = _axis_roots(two, 0, 1e6)
    r = r[np.abs(r) > 1e-9]  # (the e_I state is not integrated: a zero root that never moves)
    assert np.all(r.real < 0) and r.real.max() == pytest.approx(-G3 / 2, rel=0.02)


# -- the defaults as the docstring and the README state them (a changed default fails here) ---


def _default_on_the_rigid_chain(w, t_end=0.4):
    sc = load_scenario(
        "paper-nominal",
        ["plant={kind: rigid_chain}", "disturbances=[]", "controller.kind=rigid_chain"],
    )
    b = build(sc)
    return simulate_rigid_chain_continuous(b.controller, b.plant, t_end, 0.002, np.asarray(w))


def test_the_default_composite_term_learns_a_load_wrench_in_tens_of_milliseconds():
    """Default k_o = 100 1/s, omega = 60 rad/s: a step load wrench from rest is 90 % learnt
    after 54 ms and the load moves 0.66 mm at most (measured; k_o = 50: 72 ms, 0.88 mm; k_o =
    20: 132 ms; omega = 30: 90 ms; (11b) alone: not in 0.4 s)."""
    w = np.array([5.0, 0.0, -10.0, 0.0, 0.0, 1.0])
    log = _default_on_the_rigid_chain(w)
    frac = (log.w_hat @ w) / (w @ w)
    assert (frac >= 0.9).any()
    assert log.t[np.argmax(frac >= 0.9)] <= 0.062
    assert np.abs(log.e_P).max() < 0.75e-3


def test_the_default_dead_zone_lets_little_of_a_payload_error_through():
    """Default dead zone 1e-5: the estimate of a 10 N weight error (a payload 1 kg heavier
    than the model) ends within 4.3 mN of it after 1 s (measured; 3e-5: 6.6 mN, 1e-4: 12 mN)."""
    w = np.array([0.0, 0.0, -10.0, 0.0, 0.0, 0.0])
    log = _default_on_the_rigid_chain(w, t_end=1.0)
    assert np.abs(log.w_hat[-1] - w).max() < 5.5e-3


def test_the_default_holds_the_estimate_near_a_joint_stop(paper):
    """Default limit_margin_rad = 0.02: 0.01 rad from a stop the estimate does not move; 0.05
    rad away it does (the filter states run on in both)."""
    rng = np.random.default_rng(83)
    c = RigidChainControllerConfig(dead_zone=0.0).build(paper.model, _reference(paper))
    tm = paper.model
    s = random_state(paper, rng, spread=0.1)
    internal = ControllerInternal(rng.normal(size=6) * 0.02, rng.normal(size=c.estimate_size))
    for gap, held in ((0.01, True), (0.05, False)):
        q = s.q.copy()
        q[3] = tm.q_upper[3] - gap
        s2 = type(s)(q, s.dq, s.p_L, s.eta_L, s.v_L)
        _, _, du = c.evaluate(s2, 1.1, internal)
        assert (np.abs(du[:6]).max() == 0.0) == held, gap
        assert np.abs(du[6:]).max() > 0


#: a value other than the default for every option of the rigid-chain law (the allocation's
#: fields are the layer's, held by tests/test_allocation.py); a new option without an entry
#: here fails the test below, so the fast form cannot gain an option the oracle never checks
OTHER_VALUES = {
    "kind": None,
    "adaptive": [False],
    "gains": [{"G1": {"phi": 1.0}, "G2": {"load_pos": 20.0}, "G3": {"psi": 1.5}}],
    "gamma_w": [[100.0, 200.0, 300.0, 0.2, 0.3, 0.5]],
    "sigma_w": [[0.1, 0.2, 0.3, 0.4, 0.5, 0.6]],
    "squeeze": ["random"],
    "estimate_bound": [2.0, None],
    "dead_zone": [0.0, 1e9],  # the dead zone never, then always, holding
    "integral": [False, "auto"],
    "joint_bias": [True],
    "gamma_tau": [0.05],  # (with joint_bias)
    "sigma_tau": [0.1],  # (with joint_bias)
    "prediction_rate": [0.0, 30.0],
    "observer_bandwidth": [20.0],
    "limit_margin_rad": [0.0, 3.0],  # off, and holding at every state
}


def _option_cases():
    from coopmanip.control.allocation import WithAllocation

    own = [
        f for f in RigidChainControllerConfig.model_fields if f not in WithAllocation.model_fields
    ]
    missing = sorted(set(own) - set(OTHER_VALUES))
    assert not missing, f"give OTHER_VALUES for {missing}"
    for name in own:
        for v in OTHER_VALUES[name] or []:
            extra = {"joint_bias": True} if name in ("gamma_tau", "sigma_tau") else {}
            yield pytest.param(name, v, extra, id=f"{name}={v}")


@pytest.mark.parametrize("name,value,extra", list(_option_cases()))
def test_every_option_of_the_law_leaves_its_fast_form_equal_to_its_readable_form(
    paper, name, value, extra
):
    """The fast kernel and the readable numpy form at random states, for every option of the
    configuration model set away from its default in turn (generated from its fields)."""
    rng = np.random.default_rng(84)
    tm = paper.model
    if value == "random":
        value = list(rng.normal(scale=5.0, size=6 * (tm.n - 1)))
    cfg = RigidChainControllerConfig(**{name: value, **extra})
    fast, slow = (cfg.build(tm, _reference(paper)) for _ in range(2))
    slow.implementation = "reference"
    s0 = random_state(paper, rng, spread=0.1)
    fast.start(s0)
    slow.start(s0)
    for _ in range(3):
        s = random_state(paper, rng, spread=0.12)
        internal = ControllerInternal(rng.normal(size=6) * 0.02,
                                      rng.normal(size=fast.estimate_size) * 3.0)  # fmt: skip
        a, dIa, dua = fast.evaluate(s, 2.3, internal)
        b, dIb, dub = slow.evaluate(s, 2.3, internal)
        assert np.abs(a.u_c - b.u_c).max() <= 1e-10 * max(1.0, np.abs(b.u_c).max())
        assert np.abs(dua - dub).max() <= 1e-10 * max(1.0, np.abs(dub).max())
        np.testing.assert_array_equal(dIa, dIb)
