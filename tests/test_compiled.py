"""The compiled closed loop (coopmanip.sim.compiled) against the Python loop and its pieces
against their references: small linear algebra vs numpy, grasp-frame Jacobians vs Pinocchio,
torque rules vs the disturbances' apply chain, packed constants round trip, whole runs equal."""

import numpy as np
import pinocchio as pin
import pytest

from coopmanip.control.framework.controller import AdaptiveController
from coopmanip.control.reference import MinimumJerk, Sinusoid
from coopmanip.disturbances import JointFailure, TorqueBias, TorqueSaturation
from coopmanip.errors import ConfigError
from coopmanip.linalg import cholesky, mm, mtv, mtv_add, mv, mv_into, spd_inverse, spd_solve
from coopmanip.plant.base import PlantInput
from coopmanip.plant.mujoco_plant import MujocoPlant
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim import compiled
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop
from coopmanip.torque_rules import apply_torque_rules

from .conftest import random_state


def test_small_linear_algebra_equals_numpy():
    rng = np.random.default_rng(50)
    for m, n in ((3, 3), (6, 6), (6, 12), (3, 7)):
        big = rng.normal(size=(2 * m + 1, 3 * n))
        A = big[1 : 1 + 2 * m : 2, n : 2 * n]  # a strided view, as the kernels take blocks
        x, y = rng.normal(size=n), rng.normal(size=m)
        np.testing.assert_allclose(mv(A, x), A @ x, rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(mtv(A, y), A.T @ y, rtol=1e-13, atol=1e-13)
        Bm = rng.normal(size=(n, 4))
        np.testing.assert_allclose(mm(A, Bm), A @ Bm, rtol=1e-13, atol=1e-13)
        out = rng.normal(size=m + 5)
        ref = out.copy()
        ref[2 : 2 + m] = A @ x
        mv_into(out, 2, A, x)
        np.testing.assert_allclose(out, ref, rtol=1e-13, atol=1e-13)
        out2 = rng.normal(size=n + 3)
        ref2 = out2.copy()
        ref2[1 : 1 + n] += 0.7 * A.T @ y
        mtv_add(out2, 1, A, y, 0.7)
        np.testing.assert_allclose(out2, ref2, rtol=1e-13, atol=1e-13)
    for n in (3, 6, 7):
        X = rng.normal(size=(n, n))
        S = X @ X.T + 0.1 * np.eye(n)
        b = rng.normal(size=n)
        L = cholesky(S)
        np.testing.assert_allclose(L @ L.T, S, atol=1e-12)
        assert np.abs(np.triu(L, 1)).max() == 0.0
        np.testing.assert_allclose(spd_solve(S, b), np.linalg.solve(S, b), rtol=1e-9)
        np.testing.assert_allclose(spd_inverse(S), np.linalg.inv(S), rtol=1e-9, atol=1e-12)
    # not positive definite: NaN (caught by the loop as a non-finite command), no exception
    assert np.isnan(spd_solve(-np.eye(3), np.ones(3))).all()


def test_grasp_kinematics_equals_pinocchio(any_team):
    """TeamModel.update's grasp-frame J, dJ, p, R (compiled, from the joint quantities)
    against Pinocchio's own frame functions, LOCAL_WORLD_ALIGNED."""
    rng = np.random.default_rng(51)
    tm = any_team.model
    model, data = tm.model, tm.data
    for _ in range(10):
        s = random_state(any_team, rng)
        q = tm.update(s)
        pin.computeJointJacobiansTimeVariation(model, data, s.q, s.dq)
        pin.updateFramePlacements(model, data)
        lwa = pin.LOCAL_WORLD_ALIGNED
        for i, fid in enumerate(tm.grasp_frame_ids):
            rows = slice(6 * i, 6 * i + 6)
            J_ref = pin.getFrameJacobian(model, data, fid, lwa)
            dJ_ref = pin.getFrameJacobianTimeVariation(model, data, fid, lwa)
            assert np.abs(q.J[rows] - J_ref).max() < 1e-13
            assert np.abs(q.dJ[rows] - dJ_ref).max() < 1e-12 * max(1.0, np.abs(dJ_ref).max())
            assert np.abs(q.p[3 * i : 3 * i + 3] - data.oMf[fid].translation).max() < 1e-14
            assert np.abs(q.R_grasp[i] - data.oMf[fid].rotation).max() < 1e-14
        M_ref = pin.crba(model, data, s.q)
        B_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
        assert np.abs(q.B - B_ref).max() < 1e-14 and q.B.flags["C_CONTIGUOUS"]
        assert np.abs(q.b_R - pin.nonLinearEffects(model, data, s.q, s.dq)).max() < 1e-13


def test_traditional_kernel_equals_the_python_baseline(any_arms):
    from coopmanip.control.reference import Sinusoid as Sin
    from coopmanip.control.traditional.controller import TraditionalController
    from coopmanip.control.traditional.kernel import traditional_kernel

    rng = np.random.default_rng(53)
    tm = any_arms.model
    ref = Sin.create(np.r_[any_arms.spec.load_position0_m, 0, 0, 0], 0.05, 5.0, 0.4, 1.0)
    c = TraditionalController(tm, ref)
    g = c.gains
    for _ in range(8):
        s = random_state(any_arms, rng)
        q = tm.update(s)
        e_I = rng.normal(size=6) * 0.02
        t = rng.uniform(0, 10)
        cmd, de_I, _ = c.evaluate(s, t, type(c.internal)(e_I, c.internal.u_hat))
        x_r, dx_r, ddx_r = ref(t)
        u, e_P, e_D, z1, z2 = traditional_kernel(
            tm.arm_offsets, tm.mass_kg, q.T, q.dT, q.deta, q.I_w, q.b_L, q.G, q.G_pinv, q.J,
            q.dJ, q.B, q.b_R, q.r, s.p_L, s.eta_L, s.v_L, s.q, s.dq, tm.q_nominal, x_r, dx_r,
            ddx_r, e_I, c.K_I, c.K_P, c.K_D, g.G4, g.G5,
        )  # fmt: skip
        assert np.abs(u - cmd.u_c).max() < 1e-9 * max(1.0, np.abs(cmd.u_c).max())
        np.testing.assert_allclose(e_P, cmd.terms.e_P, atol=1e-14)
        np.testing.assert_allclose(e_D, cmd.terms.e_D, atol=1e-13)
        np.testing.assert_allclose(z2, cmd.terms.z2, atol=1e-12)
        np.testing.assert_array_equal(de_I, cmd.terms.e_P)


def test_decentralized_kernel_equals_the_python_baseline(any_arms):
    from coopmanip.control.decentralized import DecentralizedAdaptiveController
    from coopmanip.control.decentralized.kernel import decentralized_kernel
    from coopmanip.model.team import GRAVITY_MPS2

    rng = np.random.default_rng(54)
    tm = any_arms.model
    ref = Sinusoid.create(np.r_[any_arms.spec.load_position0_m, 0, 0, 0], 0.05, 5.0, 0.4, 1.0)
    c = DecentralizedAdaptiveController(tm, ref)
    g = c.gains
    for trial in range(8):
        s = random_state(any_arms, rng)
        q = tm.update(s)
        a_hat = rng.normal(size=7 * tm.n)
        if trial == 0:
            a_hat[0] = 0.0  # the mass projection: this agent's m^ cannot go below zero
        internal = type(c.internal)(np.zeros(6), a_hat)
        t = rng.uniform(0, 10)
        cmd, _, du_ref = c.evaluate(s, t, internal)
        x_r, dx_r, ddx_r = ref(t)
        u, du, e_P, e_D, z1, z2 = decentralized_kernel(
            tm.arm_offsets, q.R_L, q.J, q.dJ, q.B, q.b_R, q.r, s.p_L, s.eta_L, s.v_L, q.deta,
            s.q, s.dq, tm.q_nominal, x_r, dx_r, ddx_r, a_hat, g.lam_p, g.lam_R, np.asarray(g.K_D),
            np.asarray(g.Gamma), GRAVITY_MPS2,
        )  # fmt: skip
        assert np.abs(u - cmd.u_c).max() < 1e-9 * max(1.0, np.abs(cmd.u_c).max())
        assert np.abs(du - du_ref).max() < 1e-10 * max(1.0, np.abs(du_ref).max())
        np.testing.assert_allclose(e_P, cmd.terms.e_P, atol=1e-14)
        np.testing.assert_allclose(z2, cmd.terms.z2, atol=1e-12)
        np.testing.assert_allclose(z1, cmd.terms.z1, atol=1e-14)


def test_rotation_log_kernel():
    from coopmanip.geometry import rotation_log, rpy_to_matrix
    from coopmanip.rotations import rotation_log3

    rng = np.random.default_rng(55)
    angles = [rng.uniform(-3, 3, 3) for _ in range(30)] + [np.zeros(3), np.r_[np.pi - 1e-8, 0, 0]]
    for eta in angles:
        R = rpy_to_matrix(eta)
        np.testing.assert_allclose(rotation_log3(R), rotation_log(R), atol=1e-9)


def test_placement_view_follows_pinocchio(paper):
    tm = paper.model
    pv = tm.compiled_views()
    q = paper.q0 + 0.3
    pin.forwardKinematics(tm.model, tm.data, q)
    for j in range(tm.model.njoints):
        X = tm.data.oMi[j]
        np.testing.assert_array_equal(pv.oMi[j, :9].reshape(3, 3).T, X.rotation)
        np.testing.assert_array_equal(pv.oMi[j, 9:], X.translation)


def test_torque_rules_equal_the_apply_chain(paper):
    tm = paper.model
    ds = [
        TorqueSaturation(arm=0, joint=2, limit_nm=3.0, t_start_s=0.2, t_end_s=0.6),
        # overlaps the saturation: order matters
        TorqueBias(arm=0, joint=2, bias_nm=1.5, t_start_s=0.4, t_end_s=0.8),
        JointFailure(arm=1, joint=1, mode="free", t_start_s=0.1, t_end_s=0.5),
        JointFailure(arm=1, joint=3, mode="locked", t_start_s=0.3, t_end_s=0.9),
        TorqueBias(arm=1, joint=5, bias_nm=-0.7, t_start_s=0.0, t_end_s=1.0),
    ]
    rules = np.array([d.torque_rule(tm) for d in ds], float)
    rng = np.random.default_rng(52)
    for t in np.linspace(0.0, 1.0, 41):
        tau = rng.normal(scale=6.0, size=tm.N)
        u, effect = PlantInput(tau.copy()), np.zeros(tm.N)
        for d in ds:
            u, eff = d.apply(t, u, tm)
            effect += eff
        tau_k, effect_k = tau.copy(), np.zeros(tm.N)
        apply_torque_rules(t, tau_k, rules, effect_k)
        np.testing.assert_array_equal(tau_k, u.tau)
        np.testing.assert_allclose(effect_k, effect, atol=1e-15)


@pytest.mark.parametrize("case", ["a", "b"])
def test_packed_constants_round_trip(paper, case):
    """The loop's constants (team, plant) read back as they went in; the controller's own
    travel as its named record (CompiledLaw.params), each field what the controller holds, and
    a field of the wrong size is an exception naming it, not a silent shift."""
    from coopmanip.control.compiled_law import KernelError, f64

    tm = paper.model
    ref = Sinusoid.create(np.r_[paper.spec.load_position0_m, 0, 0, 0], 0.05, 5.0)
    c = AdaptiveController(tm, case, ref, null_space_damping=2.5 if case == "a" else 0.0)
    plant = MujocoPlant(tm, paper.q0)
    pv, mv_ = tm.compiled_views(), plant.compiled_views()
    fp, ip = compiled.pack_parameters(c, mv_, pv, 0.002, plant.realism)
    r_b, I_b, frame_t, q_nom, offs, parent, eq, sites = compiled._unpack(fp, ip)
    np.testing.assert_array_equal(r_b, tm.r_b)
    np.testing.assert_array_equal(q_nom, tm.q_nominal)
    np.testing.assert_array_equal(I_b, tm.inertia_b)
    np.testing.assert_array_equal(frame_t, pv.frame_t)
    np.testing.assert_array_equal(offs, tm.arm_offsets)
    np.testing.assert_array_equal(parent, pv.frame_parent)
    np.testing.assert_array_equal(eq, mv_.eq_ids)
    np.testing.assert_array_equal(sites, mv_.load_sites)
    assert fp[compiled.FP_TC] == 0.002
    S, U = c.integral_size, 6 * 2 + tm.N
    assert list(ip[: compiled.IP_MODEL_INDEX]) == [2, tm.N, S, U, 1, case == "b"]
    i = compiled.IP_MODEL_INDEX
    assert list(ip[i : i + 6]) == list(mv_.index)
    got = c.compiled_law().params
    np.testing.assert_array_equal(got.K_I, c.case.K_I)
    np.testing.assert_array_equal(got.K_D, c.case.K_D)
    np.testing.assert_array_equal(got.gamma, c.gamma_d_eff)
    np.testing.assert_array_equal(got.sigma, c.sigma)
    assert got.adaptive is True
    if case == "a":
        assert got.k_null == 2.5 and got.K_P.shape == (S,)
    else:
        np.testing.assert_array_equal(got.G7, c.case.gains.G7)
    with pytest.raises(KernelError, match="K_P has 13 values, the record wants 12"):
        f64(np.zeros(13), 12, "K_P")


def test_the_loop_runs_the_kernel_its_controller_hands_it(paper):
    """The compiled loop knows no law: it runs the kernel bound to the controller's parameter
    record. A record class belongs to one kernel (binding it to another is an error naming the
    controller and both kernels), a kernel must be compiled, a record bound to no kernel does
    not compile, and a controller handing a kernel of its own gets that kernel run."""
    from typing import NamedTuple

    from numba import njit
    from numba.core.errors import TypingError

    from coopmanip.control.compiled_law import CompiledLaw, KernelError, law_kernel
    from coopmanip.control.framework.controller import CaseAParams, case_b_law

    tm = paper.model
    ref = Sinusoid.create(np.r_[paper.spec.load_position0_m, 0, 0, 0], 0.05, 5.0)
    c = AdaptiveController(tm, "a", ref)
    law = c.compiled_law()
    assert isinstance(law.params, CaseAParams)
    with pytest.raises(
        KernelError, match=r"mine: the record CaseAParams .*case_a_law, not .*case_b_law"
    ):
        CompiledLaw(case_b_law, law.params, "mine")
    with pytest.raises(KernelError, match="mine: .* is not an njit function"):
        CompiledLaw(law.kernel.py_func, law.params, "mine")

    class Unbound(NamedTuple):
        gain: float

    @njit
    def call(P):
        z = np.zeros(3)
        return law_kernel(None, z, z, z, z, z, P)

    with pytest.raises(TypingError, match="no compiled kernel is bound to the parameter record"):
        call(Unbound(1.0))

    class Halted(NamedTuple):
        scale: float

    @njit(cache=False)
    def halted_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
        u = np.full(6 * (m.offs.shape[0] - 1) + m.dq.shape[0], P.scale)
        z = np.zeros(6)
        return u, np.zeros(u_hat.shape[0]), z, z, z, z, np.zeros(u_hat.shape[0])

    c.compiled_law = lambda: CompiledLaw(halted_law, Halted(np.nan), "mine")
    log = run_closed_loop(MujocoPlant(tm, paper.q0), c, 0.01, 0.001, [], loop="compiled",
                          stop_on_divergence=False)  # fmt: skip
    assert log.meta["diverged"] and log.meta["loop"] == "compiled"


def test_reference_table_equals_calls():
    sin = Sinusoid.create(np.r_[0.1, 0.2, 0.3, 0, 0, 0], [0.05] * 3 + [0.1] * 3, 5.0, 0.3, 1.0)
    mj = MinimumJerk.create(np.zeros(6), np.ones(6) * 0.1, 0.2, 1.0)
    for r in (sin, mj):
        tab = compiled.reference_table(r, 300, 0.005)
        for k in (0, 1, 57, 199, 299):
            np.testing.assert_allclose(tab[k], np.concatenate(r(k * 0.005)), atol=1e-15)


# Each series of both loops, on scenarios that exercise every branch of the compiled one.
DIST = "disturbances="
EQUAL_RUNS = {
    "a-adaptive-saturation": (
        "paper",
        ["disturbances.0.t_start_s=0.2", "disturbances.0.t_end_s=0.45"],
    ),
    "b-adaptive": ("paper", [DIST + "[]", "controller.case=b"]),
    "a-variants": (
        "paper",
        [
            DIST + "[]",
            "controller.feedforward=paper",
            "controller.null_space_damping=3.0",
            "controller.disturbance_map=identity",
        ],
    ),
    "a-base-trio-bias-free": (
        "trio",
        [
            "controller.adaptive=false",
            DIST + "[{kind: torque_bias, arm: 2, joint: 1, bias_nm: 2.0, t_start_s: 0.1, "
            "t_end_s: 0.4}, {kind: joint_failure, arm: 0, joint: 3, mode: free, "
            "t_start_s: 0.2, t_end_s: 0.5}]",
        ],
    ),
    "traditional-saturation": (
        "paper",
        [
            "controller.kind=traditional",
            "disturbances.0.t_start_s=0.2",
            "disturbances.0.t_end_s=0.45",
        ],
    ),
    "decentralized-payload": (
        "trio",
        ["controller.kind=decentralized", DIST + "[{kind: payload_mismatch, mass_scale: 1.5}]"],
    ),
    "traditional-sensed-allocation-noisy-sensors": (
        "paper",
        [
            "controller.kind=traditional",
            "controller.allocation=sensed",
            "controller.allocation_calibration_s=0",
            "controller.allocation_detect_nm=0.05",
            "plant.torque_noise_nm=0.01",
            "plant.torque_bias_nm=0.002",
            "plant.torque_sensor_seed=3",
            "disturbances.0.t_start_s=0.2",
            "disturbances.0.t_end_s=0.45",
        ],
    ),
    "b-adaptive-sensed-allocation-infeasible": (
        "paper",
        [
            "controller.case=b",
            "controller.allocation=sensed",
            "controller.allocation_calibration_s=0",
            # every joint held to 1 N m for 50 ms: no internal wrench can help, the QP has no
            # feasible point, the least violation is sent and integrators/estimates freeze
            DIST
            + "["
            + ", ".join(
                f"{{kind: torque_saturation, arm: {a}, joint: {j}, limit_nm: 1.0, "
                "t_start_s: 0.1, t_end_s: 0.15}"
                for a in (0, 1)
                for j in range(6)
            )
            + "]",
        ],
    ),
    "rigid-chain-observed-dead-joint": (
        "paper",
        [
            "controller={kind: rigid_chain, allocation: observed, allocation_calibration_s: 0.1}",
            DIST + "[{kind: joint_failure, arm: 0, joint: 2, mode: free, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "rigid-chain-observed-bias-accommodated": (
        "paper",
        [
            "controller={kind: rigid_chain, allocation: observed, allocation_calibration_s: 0.1}",
            DIST + "[{kind: torque_bias, arm: 0, joint: 2, bias_nm: -3.0, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "rigid-chain-fused-dead-joint": (
        "paper",
        [
            "controller={kind: rigid_chain, allocation: fused, allocation_calibration_s: 0.1}",
            "plant.wrist_force_torque=true",
            DIST + "[{kind: joint_failure, arm: 0, joint: 2, mode: free, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "rigid-chain-fused-bias-plus": (  # (one sign adds to the command, the other opposes it)
        "paper",
        [
            "controller={kind: rigid_chain, allocation: fused, allocation_calibration_s: 0.1}",
            "plant.wrist_force_torque=true",
            DIST + "[{kind: torque_bias, arm: 0, joint: 2, bias_nm: 4.0, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "rigid-chain-fused-bias-minus": (
        "paper",
        [
            "controller={kind: rigid_chain, allocation: fused, allocation_calibration_s: 0.1}",
            "plant.wrist_force_torque=true",
            DIST + "[{kind: torque_bias, arm: 0, joint: 2, bias_nm: -4.0, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "rigid-chain-fused-lab-bias": (  # (lab: every sensor's noise, the wrist wrenches' too)
        "paper",
        [
            "controller={kind: rigid_chain, allocation: fused, allocation_calibration_s: 0.1}",
            "plant.wrist_force_torque=true",
            "plant.realism=lab",
            DIST + "[{kind: torque_bias, arm: 0, joint: 2, bias_nm: -6.0, t_start_s: 0.25, "
            "t_end_s: 0.45}]",
        ],
    ),
    "decentralized-limits-allocation": (
        "mixed",
        ["controller.kind=decentralized", "controller.allocation=limits", DIST + "[]"],
    ),
    "rigid-chain-wrench-no-dead-zone-11b-alone": (
        "paper",
        [
            "controller={kind: rigid_chain, dead_zone: 0.0, prediction_rate: 0}",
            DIST + "[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 0.1, "
            "t_end_s: 0.5}]",
        ],
    ),
    "rigid-chain-matched-joint-bias-two-stage-sensed": (
        "trio",
        [
            "controller={kind: rigid_chain, joint_bias: true, integral: false, dead_zone: 0.0, "
            "allocation: sensed, allocation_calibration_s: 0}",
            DIST + "[{kind: torque_bias, arm: 0, joint: 2, bias_nm: 3.0, t_start_s: 0.1, "
            "t_end_s: 0.5}, {kind: torque_saturation, arm: 1, joint: 1, limit_nm: 2.0, "
            "t_start_s: 0.2, t_end_s: 0.4}]",
        ],
    ),
    "rigid-chain-twist-noise": (
        "paper",
        [
            "controller={kind: rigid_chain}",
            "plant.twist_noise_m_s=0.002",
            "plant.twist_noise_rad_s=0.01",
            DIST + "[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: 0.1, "
            "t_end_s: 0.5}]",
        ],
    ),
    "a-two-physics-steps-per-control-step": (
        "paper",
        [DIST + "[]", "plant.timestep_s=0.0005", "plant.weld_timeconst_s=0.002"],
    ),
    "mixed-plant-hooks": (
        "mixed",
        [
            DIST + "[{kind: load_wrench, wrench_w: [3, 0, -2, 0, 0.2, 0], t_start_s: 0.1, "
            "t_end_s: 0.5, pulse_period_s: 0.1, duty: 0.5}, {kind: joint_failure, arm: 1, "
            "joint: 2, mode: locked, t_start_s: 0.2, t_end_s: 0.4}, {kind: collision, arm: 0, "
            "joint: 2, t_start_s: 0.1, t_end_s: 0.35, ramp_s: 0.05}, "
            "{kind: payload_mismatch, mass_scale: 1.3}]",
        ],
    ),
}


def _both(name, overrides, duration):
    sc = load_scenario(name, [f"duration_s={duration}", "windows={}", *overrides])
    out = {}
    for loop in ("python", "compiled"):
        b = build(sc)
        log = run_closed_loop(
            b.plant,
            b.controller,
            sc.duration_s,
            sc.control_period_s,
            b.disturbances,
            stop_on_divergence=False,
            loop=loop,
        )
        assert log.meta["loop"] == loop
        out[loop] = (log, b.controller.internal.copy())
    return out


def _assert_logs_equal(a, b, rtol):
    assert set(a.data) == set(b.data)
    for key in a.data:
        x, y = a[key], b[key]
        assert x.shape == y.shape, key
        assert (np.isnan(x) == np.isnan(y)).all(), key
        finite = ~np.isnan(x)
        if not finite.any():
            continue
        scale = max(1e-9, np.abs(x[finite]).max())
        if key == "h_int_cmd":  # P_G h_c: zero up to rounding unless allocated, so relative
            scale = max(scale, np.abs(a["h_c"]).max())  # to the wrench it is a part of
        err = np.abs(x[finite] - y[finite]).max()
        assert err <= rtol * scale, f"{key}: {err:.3g} vs scale {scale:.3g}"


@pytest.mark.parametrize("run", sorted(EQUAL_RUNS))
def test_compiled_loop_equals_python_loop(run):
    name, overrides = EQUAL_RUNS[run]
    out = _both(name, overrides, 0.5)
    (a, ia), (b, ib) = out["python"], out["compiled"]
    assert not a.meta["diverged"] and not b.meta["diverged"]
    _assert_logs_equal(a, b, 1e-7)
    assert np.abs(ia.e_I - ib.e_I).max() < 1e-9
    assert np.abs(ia.u_hat - ib.u_hat).max() < 1e-7 * max(1.0, np.abs(ia.u_hat).max())
    if "saturation" in run:  # the rule acted: effect logged in the window only
        eff = b["dist_effect"]
        t = b["t"]
        assert np.abs(eff[(t >= 0.2) & (t < 0.45)]).max() > 0.1
        assert np.abs(eff[(t < 0.2) | (t >= 0.45)]).max() == 0.0
    if "allocation" in run:  # the layer acted (and, where named, found no feasible point)
        status = b["alloc_status"]
        assert (status > 0).any() == ("limits" not in run)
        assert (status == 2).any() == ("infeasible" in run)
    if "observed" in run:  # the fault estimator isolated the faulty joint, and only it
        fe = b["fault_estimate"]
        assert np.abs(fe[:, 2]).max() > 1.0
        assert np.abs(np.delete(fe, 2, axis=1)).max() == 0.0
    if "fused" in run:  # the faulty joint found (its bound or its estimate), and only it
        fe = b["fault_estimate"]
        assert np.abs(fe[:, 2]).max() > 1.0
        if "lab" not in run:
            assert np.abs(np.delete(fe, 2, axis=1)).max() == 0.0
        if "bias" in run and "lab" not in run:  # cancelled from the command
            cancel = b["tau_sent"][:, 2] - b["tau_cmd"][:, 2]
            assert np.abs(np.abs(cancel) - 4.0).min() < 0.01
    if "accommodated" in run:  # the bias found to add torque and cancelled from the command
        cancel = b["tau_sent"][:, 2] - b["tau_cmd"][:, 2]
        assert np.abs(cancel - 3.0).min() < 0.1
    if run == "mixed-plant-hooks":
        assert np.nanmax(b["contact_force"]) > 1.0  # the obstacle struck
        assert np.abs(b["load_wrench_ext"]).max() == 3.0


def test_unexpected_constraint_rows_fall_back_to_the_plant(monkeypatch):
    """When the weld rows are not where the kernel expects them, the post-step log comes from
    the plant's own (general) methods: same values."""
    sc = load_scenario("paper", ["duration_s=0.2", "windows={}", DIST + "[]"])
    ref_log = run_closed_loop(*_run_args(sc), loop="python")
    b = build(sc)
    rows = b.plant.constraint_rows

    def shifted():
        J, f, pos, typ, ids = rows()
        return J, f, pos, typ, ids + 1  # ids the kernel does not recognise

    monkeypatch.setattr(b.plant, "constraint_rows", shifted)
    calls = []
    wrenches = b.plant.grasp_wrenches
    monkeypatch.setattr(b.plant, "grasp_wrenches", lambda: calls.append(1) or wrenches())
    log = run_closed_loop(
        b.plant, b.controller, sc.duration_s, sc.control_period_s, b.disturbances, loop="compiled"
    )
    _assert_logs_equal(ref_log, log, 1e-7)
    assert np.isfinite(log["h_meas"]).all() and len(calls) == len(log["t"])


def _run_args(sc):
    b = build(sc)
    return b.plant, b.controller, sc.duration_s, sc.control_period_s, b.disturbances


def test_compiled_loop_stops_where_the_python_loop_stops():
    # the inverse reading of Gamma_d diverges within tens of ms in case B (docs/reproduction)
    out = _both(
        "paper", [DIST + "[]", "controller.case=b", "controller.gamma_d_reading=inverse"], 0.3
    )
    (a, _), (b, _) = out["python"], out["compiled"]
    assert a.meta["diverged"] and b.meta["diverged"]
    assert a.meta["diverged_at_s"] == b.meta["diverged_at_s"]
    assert a.meta["diverged_where"] == b.meta["diverged_where"]
    assert len(a["t"]) == len(b["t"]) > 0
    _assert_logs_equal(a, b, 1e-6)


def test_loop_choice_is_validated(paper):
    sc = load_scenario("paper", ["duration_s=0.05", "windows={}", DIST + "[]"])
    b = build(sc)
    with pytest.raises(ConfigError, match="loop"):
        run_closed_loop(b.plant, b.controller, 0.05, 0.001, loop="fast")
    b.controller.implementation = "reference"
    with pytest.raises(ConfigError, match="implementation='reference'"):
        run_closed_loop(b.plant, b.controller, 0.05, 0.001, loop="compiled")
    d = build(load_scenario("paper", ["duration_s=0.05", "windows={}", DIST + "[]",
                                      "plant.kind=ideal"]))  # fmt: skip
    with pytest.raises(ConfigError, match="needs the MuJoCo plant"):
        run_closed_loop(d.plant, d.controller, 0.05, 0.001, loop="compiled")
    log = run_closed_loop(b.plant, b.controller, 0.05, 0.001)  # auto: falls back
    assert log.meta["loop"] == "python"
    with pytest.raises(ConfigError, match="loop"):
        load_scenario("paper", ["loop=numba"])


def test_bench_writes_the_promised_keys(monkeypatch):
    from coopmanip.experiments import bench

    res = bench.run_benchmarks((2,), reps=20, warmup=5, closed_loop_s=0.2, repeats=1, by_n_s=0.05)
    names = {(r["name"], r["case"]) for r in res["results"]}
    assert names == {
        ("model_update", None),
        ("controller_step", "a"),
        ("controller_step", "b"),
        ("controller_step_compiled", "a"),
        ("controller_step_compiled", "b"),
        ("plant_step", None),
    }
    for r in res["results"]:
        assert r["n_arms"] == 2 and 0 < r["median_us"] <= r["p99_us"]
    assert res["realtime_factor"] > 0 and res["closed_loop_over_plant"] > 0
    assert res["realtime_factor_python_loop"] > 0
    assert res["realtime_factor_allocation"] > 0
    assert res["realtime_factor_rigid_chain"] > 0
    assert res["realtime_factor_lab"] > 0
    assert res["realtime_factor_observed"] > 0
    assert res["realtime_factor_fused"] > 0
    assert res["realtime_factor_panda"] > 0
    assert [r["n_arms"] for r in res["closed_loop_by_n"]] == [2, 3, 4]
    assert res["closed_loop"]["simulated_s"] == pytest.approx(0.2)
    assert "cpu" in res["machine"] and "mujoco" in res["versions"]
    assert "controller_step_compiled" in bench.format_table(res)
    # the team as agents (three processes over zenoh): lockstep and realtime figures
    assert res["realtime_factor_agents"] > 0 and res["agents_update_p50_us"] > 0
    assert res["agents_update_p50_us"] <= res["agents_update_p99_us"]
    assert res["agents_latency_p50_us"] > 0
    assert 0 <= res["agents_missed_periods"] <= res["agents_realtime_periods"]
    assert "as agents" in bench.format_table(res)


def test_bench_cli_rejects_bad_team_sizes():
    from typer.testing import CliRunner

    from coopmanip.cli import app

    # (coopmanip.cli.main turns a ConfigError into "error: ..." and exit status 2)
    res = CliRunner().invoke(app, ["bench", "--arms", "2,x"])
    assert isinstance(res.exception, ConfigError) and "--arms" in str(res.exception)
    res = CliRunner().invoke(app, ["bench", "--arms", "1"])
    assert isinstance(res.exception, ConfigError) and "2 to 16" in str(res.exception)
    res = CliRunner().invoke(app, ["bench", "--step-reps", "5"])
    assert isinstance(res.exception, ConfigError) and "--step-reps" in str(res.exception)
    assert CliRunner().invoke(app, ["bench", "--reps", "50"]).exit_code == 2  # one name each


def _registry_product():
    from coopmanip.control.allocation import ALLOCATION_MODES
    from coopmanip.control.registry import CONTROLLER_KINDS

    return [(k, a) for k in sorted(CONTROLLER_KINDS) for a in ALLOCATION_MODES]


@pytest.mark.parametrize("kind,allocation", _registry_product())
def test_every_controller_kind_and_allocation_mode_runs_alike_in_both_loops(kind, allocation):
    """Generated from the registries (a new kind or mode is in the table the day it is added):
    the paper's saturation moved to [0.2, 0.45) s, 0.5 s, both loops log the same run."""
    over = [
        f"controller={{kind: {kind}, allocation: {allocation}"
        + ("}" if allocation in ("none", "limits") else ", allocation_calibration_s: 0}"),
        "disturbances.0.t_start_s=0.2",
        "disturbances.0.t_end_s=0.45",
        "plant.wrist_force_torque=true",
    ]  # fmt: skip  (the fused mode reads them)
    out = _both("paper", over, 0.5)
    (a, ia), (b, ib) = out["python"], out["compiled"]
    assert not a.meta["diverged"] and not b.meta["diverged"]
    if allocation in ("sensed", "fused"):
        # the sensed layer (the fused mode's, on its virtual sensors) decides by a threshold (a
        # shortfall above 0.02 N m tightens the bound; a bound grows back by 0.01 N m a step): when
        # the two loops' sensed torques, equal to rounding, straddle it, the bound steps once
        # differently (seen: traditional, step 223 of 500, by 0.03 N m, the load then 0.7 um apart).
        # Equal up to that step; that one step of one bound is all that differs in the decision; the
        # load stays within 10 um
        d = np.abs(a["tau_hi"] - b["tau_hi"]).max(axis=1)
        k = int(np.argmax(d > 1e-9)) if (d > 1e-9).any() else len(d)
        assert k == len(d) or d[k] <= 0.02 + 0.01 + 1e-9
        head = type(a)({key: v[:k] for key, v in a.data.items()}, a.meta)
        tail = type(b)({key: v[:k] for key, v in b.data.items()}, b.meta)
        _assert_logs_equal(head, tail, 1e-7)
        assert np.abs(a["x_L"] - b["x_L"]).max() < 1e-5
        return
    _assert_logs_equal(a, b, 1e-7)
    assert np.abs(ia.u_hat - ib.u_hat).max() < 1e-7 * max(1.0, np.abs(ia.u_hat).max())


@pytest.mark.parametrize("plant", ["ideal", "rigid_chain"])
def test_a_plant_without_a_compiled_form_runs_the_python_loop_and_says_so(plant):
    """Every plant kind but MuJoCo's: 'auto' takes the Python loop, 'compiled' is refused by
    name (the registry's plants, so a new one is checked too)."""
    from coopmanip.plant.registry import PLANT_KINDS

    assert set(PLANT_KINDS) == {"mujoco", "ideal", "rigid_chain"}
    sc = load_scenario("paper-nominal", ["duration_s=0.05", "windows={}", f"plant.kind={plant}",
                                         "controller.kind=rigid_chain"])  # fmt: skip
    b = build(sc)
    args = (b.plant, b.controller, sc.duration_s, sc.control_period_s, b.disturbances)
    assert run_closed_loop(*args, loop="auto").meta["loop"] == "python"
    b = build(sc)
    with pytest.raises(ConfigError, match="MuJoCo"):
        run_closed_loop(b.plant, b.controller, sc.duration_s, sc.control_period_s, loop="compiled")
