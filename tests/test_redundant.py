"""Redundant arms (theory §14): the built-in 7-DoF arms and their locked grippers, the augmented
object (14a) against its definition, against (11a) on square arms, against the unreduced
equations and against MuJoCo, the two freedoms that leave the load's motion unchanged, the
posture task that owns the self-motion, and the allocation over both freedoms."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from coopmanip.control.allocation import allocation_columns, allocation_map, solve_allocation
from coopmanip.control.rigid_grasp import rigid_grasp_torques
from coopmanip.errors import ConfigError
from coopmanip.linalg import consistent_inverse as consistent_inverse_fast
from coopmanip.model.arms import builtin_arm, custom_arm, movable_joint_count, prepared_urdf
from coopmanip.model.rigid_chain import consistent_inverse, rigid_chain
from coopmanip.model.scenes import paper_load, ring_team
from coopmanip.plant.base import PlantInput
from coopmanip.plant.mujoco_plant import MujocoPlant

from .conftest import Team, random_state


@pytest.fixture(scope="module")
def xarm():
    x = builtin_arm("xarm7")
    return Team(ring_team([x, x], paper_load(), base_radius_m=0.6, load_height_m=0.35))


@pytest.fixture(scope="module")
def panda_jaco2():
    return Team(
        ring_team(
            [builtin_arm("panda"), builtin_arm("jaco2")],
            paper_load(),
            base_radius_m=0.75,
            load_height_m=0.5,
        )
    )


@pytest.fixture(scope="module", params=["panda", "xarm", "panda_jaco2"])
def redundant(request):
    return request.getfixturevalue(request.param)


def augmented_object(q, s, slices):
    """(14a) written as theory §14 states it, arm by arm (Lambda_i, Jbar_i explicitly)."""
    A = np.zeros((6, q.N))
    M_t = q.M.copy()
    b_t = q.b_L.copy()
    omega = s.v_L[3:]
    for i, sl in enumerate(slices):
        Ji, Bi = q.J[6 * i : 6 * i + 6, sl], q.B[sl, sl]
        Lam = np.linalg.inv(Ji @ np.linalg.inv(Bi) @ Ji.T)
        Jbar = np.linalg.inv(Bi) @ Ji.T @ Lam
        Gi = q.G[:, 6 * i : 6 * i + 6]
        dGv = np.r_[np.cross(omega, np.cross(omega, q.r[i])), np.zeros(3)]
        A[:, sl] = Gi @ Jbar.T
        M_t += Gi @ Lam @ Gi.T
        b_t += Gi @ (Lam @ (dGv - q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]) + Jbar.T @ q.b_R[sl])
    return A, M_t, b_t


def _close(got, want, rel):
    return np.abs(got - want).max() <= rel * max(1.0, np.abs(want).max())


# -- the arms -------------------------------------------------------------------------------
@pytest.mark.parametrize("name,joints", [("panda", 7), ("xarm7", 7), ("jaco2", 6), ("ur5", 6)])
def test_builtin_arms_have_the_joints_of_their_grasp_chain(name, joints):
    """The Panda's two finger joints (one prismatic, one its mimic) are off the chain to the
    grasp frame and become fixed; the arm's joints are exactly the chain's."""
    d = builtin_arm(name)
    assert movable_joint_count(str(d.urdf_path), d.grasp_frame) == joints
    text = prepared_urdf(d, "a/")
    movable = text.count('type="revolute"') + text.count('type="prismatic"')
    assert movable == joints
    assert "<mimic" not in text


def test_a_mimic_joint_on_the_grasp_chain_is_refused(tmp_path):
    urdf = tmp_path / "mimic.urdf"
    link = '<link name="{0}"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>'  # noqa: E501
    joint = '<joint name="{0}" type="revolute"><parent link="{1}"/><child link="{2}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="10" velocity="1"/>{3}</joint>'  # noqa: E501
    urdf.write_text(
        '<robot name="m">'
        + "".join(link.format(x) for x in ("base", "l1", "l2"))
        + joint.format("j1", "base", "l1", "")
        + joint.format("j2", "l1", "l2", '<mimic joint="j1"/>')
        + "</robot>"
    )
    with pytest.raises(ConfigError, match="mimic joint on the chain"):
        prepared_urdf(custom_arm(urdf, "l2"), "a/")


def test_a_locked_joint_off_the_chain_keeps_its_opening(tmp_path):
    """A prismatic joint off the chain whose range excludes 0 is fixed at its nearest limit:
    the child link's origin moves by it along the axis."""
    d = builtin_arm("panda")
    text = d.urdf_path.read_text().replace(
        '<limit effort="100" lower="0.0" upper="0.04" velocity="0.2"/>\n        <mimic',
        '<limit effort="100" lower="0.01" upper="0.04" velocity="0.2"/>\n        <mimic',
    )
    assert 'lower="0.01"' in text
    urdf = tmp_path / "panda.urdf"
    urdf.write_text(text)
    out = prepared_urdf(custom_arm(urdf, d.grasp_frame), "a/")
    i = out.index('name="a/panda_finger_joint2"')
    origin = out[i : out.index("</joint>", i)]
    assert 'type="fixed"' in origin
    # the joint's origin (0 0 0.0584) moved 0.01 m along its axis (0 -1 0)
    assert "-0.01" in origin, origin


# -- (14a) ------------------------------------------------------------------------------------
def test_the_augmented_object_is_the_rigid_chain_on_square_arms(paper):
    """(14a) with square J_i equals (11a) to 1e-10 (Jbar_i = J_i^-1, Lambda_i = J^-T B J^-1)."""
    rng = np.random.default_rng(300)
    tm = paper.model
    for _ in range(5):
        s = random_state(paper, rng)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        A, M_t, b_t = augmented_object(q, s, tm.arm_slices)
        assert _close(A, rc.A, 1e-10) and _close(M_t, rc.M_t, 1e-10) and _close(b_t, rc.b_t, 1e-10)


def test_the_augmented_object_on_redundant_arms(redundant):
    """rigid_chain on redundant arms is (14a) as stated; the two freedoms move nothing:
    A N_i^T = 0 and A J^T N_G = 0; Jbar_i is a right inverse (J Jbar = I); the compiled
    consistent inverse equals the readable one."""
    rng = np.random.default_rng(301)
    tm = redundant.model
    for _ in range(5):
        s = random_state(redundant, rng, spread=0.15)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        A, M_t, b_t = augmented_object(q, s, tm.arm_slices)
        assert _close(rc.A, A, 1e-10) and _close(rc.M_t, M_t, 1e-10) and _close(rc.b_t, b_t, 1e-10)
        assert np.abs(rc.A @ rc.D).max() < 1e-10 * np.abs(rc.D).max()
        for i, sl in enumerate(tm.arm_slices):
            Ji, Bi = q.J[6 * i : 6 * i + 6, sl], q.B[sl, sl]
            Jbar, Lam = consistent_inverse(Ji, Bi)
            Jf, Lf = consistent_inverse_fast(Ji, Bi)
            assert _close(Jf, Jbar, 1e-10) and _close(Lf, Lam, 1e-10)
            assert np.abs(Ji @ Jbar - np.eye(6)).max() < 1e-10
            NT = np.eye(sl.stop - sl.start) - Ji.T @ Jbar.T
            assert np.abs(rc.A[:, sl] @ NT).max() < 1e-10 * np.abs(rc.A).max()


def test_the_augmented_object_against_the_unreduced_equations(redundant):
    """(14a)'s dv_L for random torques equals the solution of the unreduced equations (the
    arms' dynamics, the rigid-grasp kinematics, the load's Newton-Euler equation), and the grasp
    wrenches of §14 are theirs."""
    rng = np.random.default_rng(302)
    tm = redundant.model
    N, n = tm.N, tm.n
    for _ in range(4):
        s = random_state(redundant, rng, spread=0.15)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        tau = rng.normal(scale=5.0, size=N)
        omega = s.v_L[3:]
        dGv = np.concatenate(
            [np.r_[np.cross(omega, np.cross(omega, q.r[i])), np.zeros(3)] for i in range(n)]
        )
        # unknowns [ddq (N), h (6n), dv (6)]
        K = np.zeros((N + 6 * n + 6, N + 6 * n + 6))
        rhs = np.zeros(N + 6 * n + 6)
        K[:N, :N], K[:N, N : N + 6 * n] = q.B, q.J.T  # B ddq + J^T h = tau - b
        rhs[:N] = tau - q.b_R
        K[N : N + 6 * n, :N], K[N : N + 6 * n, N + 6 * n :] = q.J, -q.G.T  # J ddq - G^T dv
        rhs[N : N + 6 * n] = dGv - q.dJ @ s.dq
        K[N + 6 * n :, N : N + 6 * n], K[N + 6 * n :, N + 6 * n :] = -q.G, q.M  # M dv - G h
        rhs[N + 6 * n :] = -q.b_L
        x = np.linalg.solve(K, rhs)
        dv = x[N + 6 * n :]
        assert _close(rc.load_acceleration(tau), dv, 1e-9)
        h = x[N : N + 6 * n]
        for i, sl in enumerate(tm.arm_slices):
            Ji, Bi = q.J[6 * i : 6 * i + 6, sl], q.B[sl, sl]
            Jbar, Lam = consistent_inverse(Ji, Bi)
            hi = Jbar.T @ (tau[sl] - q.b_R[sl]) - Lam @ (
                q.G[:, 6 * i : 6 * i + 6].T @ dv + dGv[6 * i : 6 * i + 6]
                - q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]
            )  # fmt: skip
            assert _close(hi, h[6 * i : 6 * i + 6], 1e-8)


def test_mujoco_follows_the_augmented_object(panda):
    """M_t dv_L + b_t = A tau of (14a) on the MuJoCo closed chain of two Pandas along a moving
    run (a smooth excitation and a null-space torque on top of gravity compensation), within
    1 % (the welds' compliance)."""
    plant = MujocoPlant(panda.model, panda.q0)
    tm = panda.model
    s0 = plant.measure()
    q0 = tm.update(s0)
    tau_g = q0.b_R + q0.J.T @ (q0.G_pinv @ q0.b_L)
    worst = 0.0
    for k in range(300):
        t = k * plant.timestep_s
        s = plant.measure()
        q = tm.update(s)
        D = allocation_map(q.J, q.B, tm.arm_offsets, q.r)
        tau = tau_g + 2.0 * np.sin(2 * np.pi * 1.5 * t + np.arange(tm.N))
        tau += D[:, 6:] @ np.array([1.0, -1.0]) - 2.0 * (D[:, 6:] @ (D[:, 6:].T @ s.dq))
        plant.step(PlantInput(tau=tau))
        if k < 20 or k % 10:
            continue
        mujoco.mj_forward(plant.model, plant.data)
        s = plant.measure()
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        lhs = rc.M_t @ plant.load_acceleration() + rc.b_t
        rhs = rc.A @ plant.applied_torque()
        worst = max(worst, np.abs(lhs - rhs).max() / np.abs(rhs).max())
    assert np.linalg.norm(plant.measure().v_L) > 0.01  # it moved
    assert worst < 0.01, worst


# -- the two freedoms in the allocation --------------------------------------------------------
def test_the_allocation_map_spans_both_freedoms(redundant):
    """D = [J^T N_G, Z]: 6(n-1) internal wrenches and n_i - 6 orthonormal null-space torques
    per redundant arm, all with A D = 0; a corrected command keeps A tau."""
    rng = np.random.default_rng(303)
    tm = redundant.model
    extra = sum(max(sl.stop - sl.start - 6, 0) for sl in tm.arm_slices)
    assert allocation_columns(tm.arm_offsets) == 6 * (tm.n - 1) + extra
    for _ in range(4):
        s = random_state(redundant, rng, spread=0.15)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        D = allocation_map(q.J, q.B, tm.arm_offsets, q.r)
        assert np.linalg.matrix_rank(D) == D.shape[1]
        assert np.abs(rc.A @ D).max() < 1e-10 * np.abs(D).max()
        Z = D[:, 6 * (tm.n - 1) :]
        np.testing.assert_allclose(Z.T @ Z, np.eye(extra), atol=1e-12)
        tau_c = rng.normal(scale=10.0, size=tm.N)
        cap = np.abs(tau_c).copy()
        cap[np.argmax(cap)] *= 0.3  # one joint that cannot deliver its command
        res = solve_allocation(tau_c, D, -cap, cap, tm.torque_limits, 6 * (tm.n - 1))
        assert _close(rc.A @ res.tau, rc.A @ tau_c, 1e-9)


# -- the posture task -------------------------------------------------------------------------
def test_the_posture_task_is_a_null_space_torque(panda):
    """On a redundant arm the posture term of the rigid-grasp torques is N_i^T B_i d0: it
    leaves A tau (the load's motion) unchanged, and it is not zero away from the posture."""
    rng = np.random.default_rng(304)
    tm = panda.model
    s = random_state(panda, rng, spread=0.15)
    q = tm.update(s)
    rc = rigid_chain(q, s, tm.arm_slices)
    dv, h = rng.normal(size=6), rng.normal(scale=5.0, size=6 * tm.n)
    tau = rigid_grasp_torques(tm, q, s, dv, h)
    saved = tm.q_nominal.copy()
    try:
        tm.q_nominal = s.q.copy()  # at the posture: only the damping of the self-motion acts
        tau_at = rigid_grasp_torques(tm, q, s, dv, h)
    finally:
        tm.q_nominal = saved
    assert np.abs(tau - tau_at).max() > 1e-3
    assert np.abs(rc.A @ (tau - tau_at)).max() < 1e-10 * np.abs(tau).max()


# -- closed loop on the built-in redundant scenes -------------------------------------------------
def _posture_error(team, log):
    """The largest null-space posture error |N_i (q_i - q_nom,i)| over the run (every 100th
    row), N_i = I - Jbar_i J_i the dynamically consistent null-space projector."""
    from coopmanip.model.team import TeamState

    worst = 0.0
    for k in range(0, len(log["t"]), 100):
        q = log["q"][k]
        s = TeamState(q, log["dq"][k], log["x_L"][k, :3], log["x_L"][k, 3:], np.zeros(6))
        Q = team.update(s)
        for i, sl in enumerate(team.arm_slices):
            m = sl.stop - sl.start
            if m > 6:
                Jbar, _ = consistent_inverse(Q.J[6 * i : 6 * i + 6, sl], Q.B[sl, sl])
                Nn = np.eye(m) - Jbar @ Q.J[6 * i : 6 * i + 6, sl]
                worst = max(worst, float(np.linalg.norm(Nn @ (q[sl] - team.q_nominal[sl]))))
    return worst


def test_the_posture_task_holds_the_self_motion():
    """The panda scene undisturbed, the rigid-chain law: the load tracks within 0.05 mm /
    0.2 mrad RMS in every window and the self-motion stays within 0.05 rad of the initial
    posture (measured 0.019 rad; without the posture task it drifts to 0.96 rad in the 10 s)."""
    from coopmanip.experiments.job import run_scenario
    from coopmanip.scenario.schema import load_scenario
    from coopmanip.sim.build import build_team

    sc = load_scenario("panda", ["disturbances=[]"])
    log, metrics = run_scenario(sc, None, figure=False)
    for name, w in metrics["windows"].items():
        assert w["rms_pos_error_m"] < 5e-5 and w["rms_att_error_rad"] < 2e-4, (name, w)
    team, _ = build_team(sc)
    assert _posture_error(team, log) < 0.05


# the largest load position error in the first second of each scene, per controller kind
# (its defaults), with margin over what was measured: the paper's case A 1.0-2.6 mm, the
# decentralized baseline 29-31 mm (its mass estimate starts at zero), traditional and the
# rigid-chain law 0.03-0.05 mm, the joint-space PD 0.24-0.27 mm (Pandas) and 4.4 mm (xArm7:
# no integral action, and its light wrists get small gains). (The paper's case B, not a
# default, measured 53-65 mm there, as on the paper's own scene: 37-44 mm RMS.) A kind not
# listed (a new one) is held to 5 cm: it runs and does not lose the load.
FIRST_SECOND_PEAK_M = {
    "framework": 5e-3,
    "traditional": 2e-4,
    "decentralized": 0.05,
    "rigid_chain": 2e-4,
    "pd": 6e-3,
}
NEW_KIND_PEAK_M = 0.05


@pytest.mark.parametrize("scene", ["panda", "panda-jaco2", "xarm7"])
def test_every_controller_kind_runs_on_the_redundant_scenes(scene):
    """Each controller kind of the registry (its defaults), the first second of the scene
    (undisturbed): no divergence, the load within its bound of its path."""
    from coopmanip.control.registry import CONTROLLER_KINDS
    from coopmanip.scenario.schema import load_scenario
    from coopmanip.sim.build import build
    from coopmanip.sim.runner import run_closed_loop

    for kind in CONTROLLER_KINDS:
        sc = load_scenario(scene, [f"controller={{kind: {kind}}}"])
        b = build(sc)
        log = run_closed_loop(b.plant, b.controller, 1.0, sc.control_period_s, [])
        err = np.linalg.norm(log["x_L"][:, :3] - log["x_r"][:, :3], axis=1)
        bound = FIRST_SECOND_PEAK_M.get(kind, NEW_KIND_PEAK_M)
        assert np.isfinite(err).all() and err.max() < bound, (kind, err.max())


# -- the rigid-chain law's proof on a redundant team -------------------------------------------
@pytest.mark.parametrize("k_o", [0, 50])
def test_the_rigid_chain_laws_proof_holds_on_a_redundant_team(k_o):
    """The rigid-chain plant of two Pandas (the unreduced dynamics with the self-motion,
    theory §14) and the proof's law under a constant load wrench, in continuous time (RK4,
    4 ms, as tests/test_rigid_chain.py on the paper team): V_t falls at every step (k_o = 0;
    with the composite term V_c, up to its dM_t/dt term), dV_t/dt is its derivation, the
    estimate converges. Measured: V rise / V(0) -3.3e-6 and 2.3e-9, V(4 s) / V(0) 1.5e-3 and
    1.7e-7, dV_t/dt against its derivation 1.6e-4 and 3.6e-5 of its peak, |w^ - w| / |w|
    2.3 % and 0.012 %."""
    from coopmanip.scenario.schema import load_scenario
    from coopmanip.sim.build import build
    from coopmanip.sim.continuous import simulate_rigid_chain_continuous

    sc = load_scenario(
        "panda",
        ["plant={kind: rigid_chain}", "disturbances=[]",
         "controller={kind: rigid_chain, dead_zone: 0.0, gamma_w: [3000, 3000, 3000, 100, 100, "
         f"100], integral: true, prediction_rate: {k_o}}}"],
    )  # fmt: skip
    b = build(sc)
    assert b.plant.redundant and b.plant.y.size == 12 + 2 * b.team.N
    w = np.array([5.0, 0.0, -10.0, 0.0, 0.0, 1.0])
    log = simulate_rigid_chain_continuous(b.controller, b.plant, 4.0, 0.004, w)
    V, dV = log.V_c, np.diff(log.V_c)
    bounds = {0: (0.0, 5e-3, 5e-4, 0.05), 50: (1e-8, 1e-6, 1e-4, 1e-3)}[k_o]
    assert dV.max() <= bounds[0] * V[0]
    assert V[-1] < bounds[1] * V[0]
    num = np.gradient(log.V, log.t)
    assert np.abs(num[25:-5] - log.dV_pred[25:-5]).max() < bounds[2] * np.abs(log.dV_pred).max()
    assert np.abs(log.w_hat[-1] - w).max() < bounds[3] * np.abs(w).max()


def test_the_redundant_rigid_chain_plant_keeps_its_constraints():
    """Stepped at 1 ms under the rigid-chain law for 1 s of the panda scene, the redundant
    rigid-chain plant keeps J dgamma = G^T v_L and the grasp poses to its integrator's accuracy
    while the self-motion is free to move, and its load follows MuJoCo's."""
    from coopmanip.scenario.schema import load_scenario
    from coopmanip.sim.build import build
    from coopmanip.sim.runner import run_closed_loop

    sc = load_scenario("panda", ["plant={kind: rigid_chain}", "disturbances=[]",
                                 "controller={kind: rigid_chain}"])  # fmt: skip
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, 1.0, sc.control_period_s, [])
    assert b.plant.rate_error() < 1e-9 and b.plant.grasp_error() < 1e-9
    err = np.linalg.norm(log["x_L"][:, :3] - log["x_r"][:, :3], axis=1)
    assert err.max() < 1e-5  # the law is exact on the plant it is derived on
    assert np.abs(log["dq"]).max() > 0.05  # the arms moved


def test_a_dead_panda_joint_is_relieved_by_internal_wrenches_first():
    """The panda-jaco2 scene, the Panda's joint 2 (its shoulder) dead over [4, 6) s, the
    rigid-chain law with the sensed allocation: within 0.2 mm / 1 mrad RMS over [4, 7) s
    (measured 0.010 mm / 0.037 mrad). The null-space torques' cost is what keeps it there: at
    101 x the internal wrenches' cost the QP took them and the self-motion they drove moved the
    load 1.18 mm."""
    from coopmanip.experiments.job import run_scenario
    from coopmanip.scenario.schema import load_scenario

    sc = load_scenario(
        "panda-jaco2",
        ["disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, t_start_s: 4.0, "
         "t_end_s: 6.0}]"],
    )  # fmt: skip
    _, metrics = run_scenario(sc, None, figure=False)
    w = metrics["windows"]["during"]
    assert w["rms_pos_error_m"] < 2e-4 and w["rms_att_error_rad"] < 1e-3, w


def test_compare_and_the_campaign_accept_the_redundant_scenes():
    """Every controller of compare's grid and of the panda-faults campaign resolves on the
    redundant scenes (validated, not run): their overrides are written against the default
    controller, which the scenes' own controller block must not break."""
    from coopmanip.experiments.campaign import check, load_campaign
    from coopmanip.experiments.compare import CONTROLLERS, DISTURBANCES, cell_scenario

    for team in ("panda", "panda-jaco2", "xarm7"):
        for controller in CONTROLLERS:
            for disturbance in ("none", "joint-free"):
                assert disturbance in DISTURBANCES
                cell = {"team": team, "controller": controller, "disturbance": disturbance,
                        "seed": 0}  # fmt: skip
                sc = cell_scenario(cell)
                assert sc.team.arms[0].arm in ("panda", "xarm7")
    c = load_campaign("panda-faults")
    assert c.scenario == "panda" and "rigid-chain+sensed" in c.controllers
    check(c)  # every controller resolved on the scene (ConfigError otherwise)
