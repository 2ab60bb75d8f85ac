"""Rigid-chain quantities (theory §11) and the allocation layer (coopmanip.control.allocation):
identities at random states of every built-in team, the QP against a second solver, the
least-violation answer, MuJoCo against (11a), and closed-loop runs with faults."""

import daqp
import mujoco
import numpy as np
import pytest
import qpsolvers

from coopmanip.control.allocation import (
    DAQP_OPTIMAL,
    NULL_SPACE_COST,
    STATUS_CORRECTED,
    STATUS_LEAST_VIOLATION,
    AllocationSettings,
    WarmQP,
    allocation_hessian,
    internal_torque_map,
    sensor_state_size,
    solve_allocation,
    update_capacity,
)
from coopmanip.errors import ConfigError
from coopmanip.experiments.job import run_scenario
from coopmanip.model.arms import builtin_arm
from coopmanip.model.rigid_chain import add_internal_wrench, internal_wrench_basis, rigid_chain
from coopmanip.model.scenes import paper_load, ring_team
from coopmanip.plant.base import PlantInput
from coopmanip.plant.mujoco_plant import MujocoPlant
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop

from .conftest import Team, random_state


@pytest.fixture(scope="module")
def quad():
    j = builtin_arm("jaco2")
    return Team(ring_team([j, j, j, j], paper_load()))


@pytest.fixture(scope="module", params=["paper", "trio", "mixed", "quad", "panda"])
def every_team(request):
    return request.getfixturevalue(request.param)


def test_internal_wrenches_move_nothing(every_team):
    """G N_G = 0, A J^T N_G = 0 (so A tau is unchanged by any internal-wrench correction), the
    compiled D = J^T N_G equals the dense product, and N_G has full column rank 6(n-1)."""
    rng = np.random.default_rng(70)
    tm = every_team.model
    for _ in range(6):
        s = random_state(every_team, rng)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        N_G = internal_wrench_basis(q.r)
        assert np.linalg.matrix_rank(N_G) == 6 * (tm.n - 1)
        assert np.abs(q.G @ N_G).max() < 1e-13
        D = internal_torque_map(q.J, tm.arm_offsets, q.r)
        np.testing.assert_allclose(D, q.J.T @ N_G, atol=1e-13)
        np.testing.assert_allclose(rc.D, D, atol=1e-13)
        tau = rng.normal(scale=10.0, size=tm.N)
        z = rng.normal(scale=5.0, size=6 * (tm.n - 1))
        At = rc.A @ tau
        assert np.abs(rc.A @ (tau + D @ z) - At).max() < 1e-10 * max(1.0, np.abs(At).max())


def test_rigid_chain_terms_match_their_definitions(paper):
    """A = G J^-T, M_t symmetric positive definite, and (11a) against the unreduced equations:
    with ddgamma from the rigid-grasp kinematics and h = J^-T (tau - B ddgamma - b_R), the load's
    Newton-Euler equation (2a) holds for the dv_L that (11a) gives."""
    rng = np.random.default_rng(71)
    tm = paper.model
    for _ in range(6):
        s = random_state(paper, rng)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        for i, sl in enumerate(tm.arm_slices):
            Ji = q.J[6 * i : 6 * i + 6, sl]
            np.testing.assert_allclose(rc.A[:, sl], q.G[:, 6 * i : 6 * i + 6] @ np.linalg.inv(Ji).T)
        assert np.abs(rc.M_t - rc.M_t.T).max() < 1e-12
        assert np.linalg.eigvalsh(rc.M_t).min() > 0
        tau = rng.normal(scale=10.0, size=tm.N)
        dv = rc.load_acceleration(tau)
        omega = s.v_L[3:]
        dGv = np.concatenate(
            [np.r_[np.cross(omega, np.cross(omega, q.r[i])), np.zeros(3)] for i in range(tm.n)]
        )
        ddq = rc.J_inv @ (q.G.T @ dv + dGv - q.dJ @ s.dq)
        h = rc.J_inv.T @ (tau - q.B @ ddq - q.b_R)
        lhs = q.M @ dv + q.b_L
        assert np.abs(lhs - q.G @ h).max() < 1e-9 * max(1.0, np.abs(lhs).max())


def test_arms_of_fewer_than_six_joints_are_refused(paper):
    from coopmanip.errors import ModelError
    from coopmanip.model.rigid_chain import grasp_jacobian_blocks

    s = paper.model.update(random_state(paper, np.random.default_rng(1)))
    with pytest.raises(ModelError, match="at least 6 are needed"):
        grasp_jacobian_blocks(s, [slice(0, 5), slice(5, 12)])


def test_mujoco_follows_the_rigid_chain_dynamics(paper):
    """M_t dv_L + b_t = A tau on the MuJoCo closed chain along a moving run (torques that keep
    the chain moving, dv_L from MuJoCo's forward pass): equal to within the welds' compliance."""
    plant = MujocoPlant(paper.model, paper.q0)
    tm = paper.model
    squeeze = np.random.default_rng(72).normal(scale=5.0, size=6)  # an internal wrench too
    s0 = plant.measure()
    q0 = tm.update(s0)
    hold = rigid_chain(q0, s0, tm.arm_slices)
    # gravity compensation through the chain plus a smooth excitation
    tau_g = q0.b_R + q0.J.T @ (q0.G_pinv @ q0.b_L)
    worst = 0.0
    for k in range(300):
        t = k * plant.timestep_s
        tau = tau_g + 2.0 * np.sin(2 * np.pi * 1.5 * t + np.arange(tm.N)) + hold.D @ squeeze
        plant.step(PlantInput(tau=tau))
        if k < 20 or k % 10:
            continue
        mujoco.mj_forward(plant.model, plant.data)  # acceleration at this state and torque
        s = plant.measure()
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        applied = plant.applied_torque()
        dv = plant.load_acceleration()
        lhs = rc.M_t @ dv + rc.b_t
        rhs = rc.A @ applied
        worst = max(worst, np.abs(lhs - rhs).max() / np.abs(rhs).max())
    assert np.linalg.norm(plant.measure().v_L) > 0.01  # it moved
    assert worst < 0.01, worst  # measured 0.0038


def _random_problem(rng, N=12, m=6, scale=20.0, cap=15.0):
    D = rng.normal(size=(N, m))
    tau_c = rng.normal(scale=scale, size=N)
    limits = np.full(N, 40.0)
    return tau_c, D, -np.full(N, cap), np.full(N, cap), limits


def test_the_compiled_internal_wrench_is_n_g_z(every_team):
    """add_internal_wrench (the compiled loop's allocation step) adds N_G z to what it is
    given, without forming N_G: equal to internal_wrench_basis(r) @ z at random states."""
    rng = np.random.default_rng(71)
    tm = every_team.model
    for _ in range(6):
        q = tm.update(random_state(every_team, rng))
        z = rng.normal(scale=5.0, size=6 * (tm.n - 1) + 3)  # (null-space entries ignored)
        h0 = rng.normal(size=6 * tm.n)
        out = h0.copy()
        add_internal_wrench(q.r, z, out)
        want = h0 + internal_wrench_basis(q.r) @ z[: 6 * (tm.n - 1)]
        np.testing.assert_allclose(out, want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_the_allocation_cost_is_its_definition():
    """allocation_hessian against D^T W D + 1e-12 I, W = diag(1/limit^2), with the diagonal
    of the columns from ``internal`` on (null-space torques) NULL_SPACE_COST times more."""
    rng = np.random.default_rng(72)
    for internal in (12, 9, 6):
        _, D, _, _, limits = _random_problem(rng, m=12)
        limits = rng.uniform(5.0, 80.0, size=limits.size)
        m = D.shape[1]
        H = np.empty((m, m))
        allocation_hessian(np.ascontiguousarray(D), limits, internal, H)
        want = D.T @ (D / limits[:, None] ** 2) + 1e-12 * np.eye(m)
        d = np.arange(internal, m)
        want[d, d] *= 1.0 + NULL_SPACE_COST
        np.testing.assert_allclose(H, want, rtol=1e-13, atol=1e-13 * np.abs(want).max())


def test_allocation_qp_matches_a_second_solver():
    """DAQP (the loop's solver) against ProxQP through qpsolvers, on random feasible problems
    that need a correction: same torques, inside the bounds, A tau unchanged by construction."""
    rng = np.random.default_rng(73)
    solved = 0
    for _ in range(40):
        tau_c, D, lo, hi, limits = _random_problem(rng)
        # feasible by construction: a point inside the bounds, moved out along D
        tau_c = rng.uniform(lo, hi) - D @ rng.normal(scale=8.0, size=D.shape[1])
        if not (np.abs(tau_c) > hi).any():
            continue
        res = solve_allocation(tau_c, D, lo, hi, limits)
        assert res.status == STATUS_CORRECTED
        solved += 1
        w = 1.0 / limits**2
        P = D.T @ (D * (w / w.max())[:, None])  # the same minimiser, better scaled for ProxQP
        x = qpsolvers.solve_qp(
            P, np.zeros(D.shape[1]), np.vstack([D, -D]), np.r_[hi - tau_c, tau_c - lo],
            solver="proxqp", eps_abs=1e-9,
        )  # fmt: skip
        assert x is not None
        np.testing.assert_allclose(res.tau, tau_c + D @ x, atol=1e-6)
        assert (res.tau <= hi + 1e-9).all() and (res.tau >= lo - 1e-9).all()
        assert res.slack_nm == 0.0
    assert solved >= 30


def test_the_warm_qp_solves_what_a_cold_solve_does():
    """WarmQP (the compiled loop's DAQP, set up once and warm-started) against daqp.solve set
    up cold on every problem, along a slowly drifting sequence as a run makes them (the active
    set carries over), with infeasible problems between (the workspace is dropped, the next
    solve is cold): the same z to 1e-12 and the same exit flags."""
    rng = np.random.default_rng(75)
    _, D, lo, hi, limits = _random_problem(rng, m=8)
    inside, z0 = rng.uniform(lo, hi), rng.normal(scale=8.0, size=8)
    qp = WarmQP()
    flags = []
    for step in range(60):
        D = D + rng.normal(scale=0.02, size=D.shape)
        inside = np.clip(inside + rng.normal(scale=0.3, size=inside.size), lo, hi)
        z0 = z0 + rng.normal(scale=0.2, size=8)
        tau_c = inside - D @ z0  # feasible by construction, out of the bounds along D
        cap = 0.5 if step in (20, 21, 40) else 15.0  # three infeasible problems
        H = np.empty((8, 8))
        allocation_hessian(np.ascontiguousarray(D), limits, 6, H)
        upper, lower = cap - tau_c, -cap - tau_c
        z, flag = qp.solve(H, np.zeros(8), D, upper, lower)
        z_cold, _, flag_cold, _ = daqp.solve(H, np.zeros(8), D, upper, lower)
        assert flag == flag_cold
        flags.append(flag)
        if flag in DAQP_OPTIMAL:
            np.testing.assert_allclose(
                z, z_cold, rtol=0, atol=1e-12 * max(1.0, np.abs(z_cold).max())
            )
    assert flags.count(1) >= 50 and sum(f not in DAQP_OPTIMAL for f in flags) == 3


def test_infeasible_request_gets_the_least_violation():
    """No z brings every joint inside: the answer is the least (weighted) violation, logged as
    status 2 with its slack, never an exception; ProxQP on the same slack problem agrees, and
    the violation is smaller than without any correction."""
    rng = np.random.default_rng(74)
    for _ in range(10):
        tau_c, D, lo, hi, limits = _random_problem(rng, scale=60.0, cap=2.0)
        res = solve_allocation(tau_c, D, lo, hi, limits)
        assert res.status == STATUS_LEAST_VIOLATION and res.slack_nm > 0
        viol = np.maximum(0, np.maximum(res.tau - hi, lo - res.tau))
        assert res.slack_nm == pytest.approx(viol.max())
        none = np.maximum(0, np.maximum(tau_c - hi, lo - tau_c))
        assert (viol**2).sum() < (none**2).sum()
        # the same problem as one QP in [z; s] for ProxQP
        N, m = D.shape
        w = 1.0 / limits**2
        P = np.zeros((m + N, m + N))
        P[:m, :m] = 1e-6 * D.T @ (D * w[:, None])
        P[m:, m:] = np.diag(w)
        A = np.hstack([D, -np.eye(N)])
        x = qpsolvers.solve_qp(
            P + 1e-12 * np.eye(m + N), np.zeros(m + N), np.vstack([A, -A]),
            np.r_[hi - tau_c, tau_c - lo], solver="proxqp", eps_abs=1e-9,
        )  # fmt: skip
        np.testing.assert_allclose(res.tau, tau_c + D @ x[:m], atol=1e-5)


def test_capacity_tightens_on_a_shortfall_and_recovers_at_its_rate():
    limits = np.array([40.0, 40.0])
    cap = limits.copy()
    sens = np.zeros(sensor_state_size(2))  # exact sensors: no calibration (0 steps)

    def update(sent, sensed, mode=2):
        return update_capacity(cap, limits, np.array(sent, float), np.array(sensed, float),
                               0.02, 10.0, 1e-3, mode, sens, 0, 6.0, 5.0, np.zeros(2))  # fmt: skip

    # joint 0 was sent 8 N m and delivered 4: capacity 4; joint 1 delivered what it was sent
    update([8.0, -3.0], [4.0, -3.0])
    np.testing.assert_allclose(cap, [4.0, 40.0])
    for _ in range(100):  # fault gone: it delivers what it is sent, and grows back at 10 N m/s
        assert update([4.0, 1.0], [4.0, 1.0]) == 0  # (the ideal actuator's response in use)
    np.testing.assert_allclose(cap, [5.0, 40.0])
    update([0.0, 0.0], [0.0, 0.0], mode=1)  # limits mode
    np.testing.assert_allclose(cap, limits)
    with pytest.raises(ConfigError, match="controller.allocation"):
        AllocationSettings.of("always")
    with pytest.raises(ConfigError, match="recover"):
        AllocationSettings.of("sensed", recover_nm_per_s=0.0)


def test_a_constant_internal_wrench_leaves_the_load_on_its_trajectory():
    """On MuJoCo, adding J^T N_G z0 (a squeeze of 20 N between the grasps, constant in z) to the
    traditional controller's torques changes the measured internal wrench by that much and
    the load's trajectory only within the welds' compliance."""
    sc = load_scenario("paper", ["duration_s=1.0", "windows={}", "disturbances=[]",
                                 "controller.kind=traditional", "loop=python"])  # fmt: skip

    class Squeezed:
        def __init__(self, inner, z0):
            self.inner, self.z0 = inner, z0

        def __getattr__(self, name):
            return getattr(self.inner, name)

        def evaluate(self, s, t, internal, q=None):
            q = q if q is not None else self.inner.team.update(s)
            cmd, de_I, du = self.inner.evaluate(s, t, internal, q)
            D = internal_torque_map(q.J, self.inner.team.arm_offsets, q.r)
            cmd.tau = cmd.tau + D @ self.z0
            return cmd, de_I, du

    logs = []
    z0 = np.zeros(6)
    for z in (z0, np.r_[20.0, 0, 0, 0, 0, 0]):
        b = build(sc)
        ctrl = Squeezed(b.controller, z)
        logs.append(run_closed_loop(b.plant, ctrl, 1.0, 0.001, loop="python"))
    a, b_ = logs
    dx = np.abs(a["x_L"] - b_["x_L"]).max()
    dh = np.abs(b_["h_meas"][-200:, 0] - a["h_meas"][-200:, 0]).mean()
    assert dh > 15.0  # the squeeze is really there (arm 2 pushes 20 N along x)
    assert dx < 2e-5, dx  # the load did not notice it (weld compliance: um)


@pytest.mark.parametrize(
    "fault",
    [
        "{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4, t_start_s: 4, t_end_s: 6}",
        "{kind: joint_failure, arm: 0, joint: 2, mode: free, t_start_s: 4, t_end_s: 6}",
    ],
)
def test_sensed_allocation_keeps_the_load_on_its_path_through_a_dead_joint(fault):
    """The traditional controller with the sensed allocation, the paper's scene: RMS over
    [4, 7) s within 0.1 mm and 0.5 mrad (without it: 17 mm / 26 mrad under the saturation)."""
    sc = load_scenario("paper", ["duration_s=7", "windows={during: {t0: 4, t1: 7}}",
                                 "controller.kind=traditional", "controller.allocation=sensed",
                                 f"disturbances=[{fault}]"])  # fmt: skip
    log, m = run_scenario(sc, None, figure=False)
    w = m["windows"]["during"]
    assert not m["diverged"]
    assert w["rms_pos_error_m"] < 1e-4 and w["rms_att_error_rad"] < 5e-4, w
    t = log["t"]
    during = (t >= 4.0) & (t < 6.0)
    assert (log["alloc_status"][during] == STATUS_CORRECTED).mean() > 0.95
    k = int(np.argmax(t >= 4.1))
    # the bound in force on the faulty joint: what it delivers, plus at most the detection
    # threshold (0.02 N m) that the recovery probes before the shortfall shows again
    assert abs(log["tau_hi"][k, 2]) <= (4.0 if "saturation" in fault else 0.0) + 0.03


def test_the_layers_settings_are_the_scenarios_keys():
    """AllocationSettings has no defaults or bounds of its own: each attribute is one key of
    WithAllocation (its ``allocation_`` name, or the friction compensation's), every key is
    one attribute, and AllocationSettings.of() gives WithAllocation's defaults."""
    from dataclasses import fields

    from coopmanip.control.allocation import WithAllocation

    names = [f.name for f in fields(AllocationSettings)]
    keys = {("allocation" if n == "mode" else n) for n in names}
    keys = {k if k in WithAllocation.model_fields else f"allocation_{k}" for k in keys}
    assert keys == set(WithAllocation.model_fields)
    assert all(f.default is f.default_factory for f in fields(AllocationSettings))  # (MISSING)
    assert AllocationSettings.of() == WithAllocation().allocation_settings()
    assert AllocationSettings.of("sensed", n_sigma=4.0).n_sigma == 4.0
