"""The plants: Pinocchio model against the MuJoCo plant, weld wrenches, the divergence guard."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from coopmanip.errors import ConfigError, DivergenceError
from coopmanip.geometry import rpy_rate_matrix, wrap_angle
from coopmanip.plant.base import PlantInput
from coopmanip.plant.ideal import IdealPlant
from coopmanip.plant.mujoco_plant import MujocoPlant, MujocoSettings

from .conftest import random_state

DYN_TOL = 1e-10  # mass matrix and bias forces, [kg m^2] and [N m]
KIN_TOL = 1e-12  # grasp poses [m] and Jacobians


@pytest.fixture(scope="module")
def plants(paper, mixed):
    return {
        "paper": (paper, MujocoPlant(paper.model, paper.q0)),
        "mixed": (mixed, MujocoPlant(mixed.model, mixed.q0)),
    }


@pytest.mark.parametrize("which", ["paper", "mixed"])  # Jaco2 x2, then UR5 + Jaco2
def test_pinocchio_matches_mujoco(plants, which):
    team, plant = plants[which]
    m, d = plant.model, plant.data
    tm = team.model
    rng = np.random.default_rng(10)
    worst = {"B": 0.0, "b": 0.0, "pose": 0.0, "J": 0.0}
    for _ in range(25):
        q = team.q0 + rng.normal(scale=0.5, size=tm.N)
        dq = rng.normal(scale=1.5, size=tm.N)
        d.qpos[plant.qadr] = q
        d.qvel[plant.dadr] = dq
        mujoco.mj_forward(m, d)
        Mfull = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, Mfull)
        B = pin.crba(tm.model, tm.data, q)
        B = np.triu(B) + np.triu(B, 1).T
        worst["B"] = max(worst["B"], np.abs(Mfull[np.ix_(plant.dadr, plant.dadr)] - B).max())
        nle = pin.nonLinearEffects(tm.model, tm.data, q, dq)
        worst["b"] = max(worst["b"], np.abs(d.qfrc_bias[plant.dadr] - nle).max())
        J = tm.arm_jacobian(q, 0)  # also updates frames
        for i, oMf in enumerate(tm.grasp_poses(q)):
            site = plant.arm_sites[i]
            worst["pose"] = max(
                worst["pose"],
                np.abs(d.site_xpos[site] - oMf.translation).max(),
                np.abs(d.site_xmat[site].reshape(3, 3) - oMf.rotation).max(),
            )
            jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, jr, site)
            J = tm.arm_jacobian(q, i)
            Jm = np.vstack([jp, jr])[:, plant.dadr[tm.arm_slices[i]]]
            worst["J"] = max(worst["J"], np.abs(Jm - J).max())
    assert worst["B"] < DYN_TOL and worst["b"] < DYN_TOL, worst
    assert worst["pose"] < KIN_TOL and worst["J"] < KIN_TOL, worst
    plant.reset()


def test_initial_state_is_consistent(plants):
    team, plant = plants["paper"]
    pos, ang = plant.weld_violation()
    assert pos.max() < 1e-12 and ang.max() < 1e-12
    assert plant.contact_count() == 0
    s = plant.measure()
    np.testing.assert_allclose(s.q, team.q0, atol=0)
    np.testing.assert_allclose(s.p_L, team.spec.load_position0_m, atol=1e-15)


def _gravity_hold(team, s):
    q = team.model.update(s)
    return q.b_R + q.J.T @ q.G_pinv @ q.b_L


def test_transmitted_wrenches_satisfy_load_dynamics(paper):
    """G h_measured = M dv_L + b_L along a moving trajectory: pins signs, frames, moment point."""
    plant = MujocoPlant(paper.model, paper.q0)
    rng = np.random.default_rng(11)
    amp = rng.uniform(0.5, 2.0, size=paper.model.N)
    worst = 0.0
    moved = 0.0
    for k in range(600):
        s = plant.measure()
        tau = _gravity_hold(paper, s) + amp * np.sin(2 * np.pi * 1.5 * k * plant.timestep_s)
        plant.data.ctrl[plant.act_ids] = tau
        mujoco.mj_forward(plant.model, plant.data)
        if k % 50 == 0 and k > 0:
            q = paper.model.update(s)
            lhs = q.G @ plant.grasp_wrenches()
            rhs = q.M @ plant.load_acceleration() + q.b_L
            worst = max(worst, np.abs(lhs - rhs).max() / np.abs(rhs).max())
            moved = max(moved, np.linalg.norm(s.v_L))
        plant.step(PlantInput(tau))
    assert moved > 0.01  # it really moved
    assert worst < 1e-8, worst


def _arm_side_mismatch(plant):
    """max over arms of |tau_weld_i + J_i^T h_i| / max |tau_weld_i| (weld_arm_torques)."""
    tau_weld, JTh = plant.weld_arm_torques()
    offs = plant.team.arm_offsets
    return max(
        np.abs(tau_weld[a0:a1] + JTh[a0:a1]).max() / np.abs(tau_weld[a0:a1]).max()
        for a0, a1 in zip(offs[:-1], offs[1:], strict=True)
    )


def test_wrist_wrenches_after_a_step_are_what_the_arms_feel(paper):
    """The wrist wrench the plant reports after mj_step is the one its constraint solve put on
    the arms: -J_i^T h_i equals each weld's force on its arm's joints, to rounding, while the
    load moves (the pose of the solve, not the next state's qpos: with qpos the moment was off
    by v_L T x f, a relative 1e-4 here and 0.035 N m at the joints in a violent collision)."""
    plant = MujocoPlant(paper.model, paper.q0)
    rng = np.random.default_rng(13)
    amp = rng.uniform(2.0, 4.0, size=paper.model.N)
    worst, fastest = 0.0, 0.0
    for k in range(400):
        s = plant.measure()
        tau = _gravity_hold(paper, s) + amp * np.sin(2 * np.pi * 2.0 * k * plant.timestep_s)
        plant.step(PlantInput(tau))
        if k % 20 == 19:
            worst = max(worst, _arm_side_mismatch(plant))
            fastest = max(fastest, np.linalg.norm(plant.data.qvel[plant.load_dadr :][:3]))
    assert fastest > 0.05  # the load really moved (the old error grew with its speed)
    assert worst < 1e-9, worst


def test_measured_twist_matches_pose_rates(paper):
    """v_L from the plant: world linear CoM velocity and world angular velocity T(eta) deta."""
    plant = MujocoPlant(paper.model, paper.q0)
    rng = np.random.default_rng(12)
    d = plant.data
    d.qvel[plant.load_dadr : plant.load_dadr + 6] = rng.normal(size=6)
    plant.model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_EQUALITY)
    mujoco.mj_forward(plant.model, d)
    s0 = plant.measure()
    h = 1e-5
    plant.model.opt.timestep = h
    mujoco.mj_step(plant.model, d)
    s1 = plant.measure()
    deta = wrap_angle(s1.eta_L - s0.eta_L) / h
    omega = rpy_rate_matrix(0.5 * (s0.eta_L + s1.eta_L)) @ deta
    np.testing.assert_allclose(omega, 0.5 * (s0.v_L[3:] + s1.v_L[3:]), atol=1e-4)
    np.testing.assert_allclose((s1.p_L - s0.p_L) / h, 0.5 * (s0.v_L[:3] + s1.v_L[:3]), atol=1e-4)


def test_effort_limits_clip_the_torque(paper):
    plant = MujocoPlant(paper.model, paper.q0)
    tau = np.full(paper.model.N, 500.0)
    plant.step(PlantInput(tau))
    np.testing.assert_allclose(plant.applied_torque(), paper.model.effort_limit)
    np.testing.assert_allclose(plant.data.actuator_force[plant.act_ids], paper.model.effort_limit)


def test_collision_filter(paper):
    """Geoms of different arms collide, of one arm do not, arms collide with the load."""
    plant = MujocoPlant(paper.model, paper.q0)
    m = plant.model
    load_geom = m.geom("load_box").id
    arm_of = {}
    for g in range(m.ngeom):
        if g == load_geom:
            continue
        arm_of[g] = int(np.log2(m.geom_contype[g]))

    def collide(a, b):
        return bool(
            (m.geom_contype[a] & m.geom_conaffinity[b])
            or (m.geom_contype[b] & m.geom_conaffinity[a])
        )

    gs = list(arm_of)
    same = [(a, b) for a in gs for b in gs if a < b and arm_of[a] == arm_of[b]]
    other = [(a, b) for a in gs for b in gs if a < b and arm_of[a] != arm_of[b]]
    assert same and other
    assert not any(collide(a, b) for a, b in same)
    assert all(collide(a, b) for a, b in other)
    assert all(collide(g, load_geom) for g in gs)
    assert m.nexclude == paper.model.n  # each grasping link vs the load


def test_divergence_guard_raises_typed_error(paper):
    plant = MujocoPlant(paper.model, paper.q0, MujocoSettings(max_joint_speed_rad_s=1.0))
    with pytest.raises(DivergenceError, match=r"joint \d+ speed .* exceeds 1.0") as exc:
        for _ in range(4000):
            tau = _gravity_hold(paper, plant.measure())
            tau[0] += 30.0
            plant.step(PlantInput(tau))
    assert 0 < exc.value.time_s < 2.0
    plant.reset()
    plant.data.qvel[plant.dadr[0]] = np.nan
    with pytest.raises(DivergenceError):
        plant.step(PlantInput(np.zeros(paper.model.N)))


def test_bad_physics_settings():
    """Built in Python: pydantic's ValidationError names the field; through a scenario: a
    ConfigError with the scenario's dotted field (tests/test_cli_errors.py for the CLI)."""
    from pydantic import ValidationError

    from coopmanip.scenario.schema import load_scenario

    with pytest.raises(ValidationError, match="plant.weld_timeconst_s"):
        MujocoSettings(timestep_s=0.002, weld_timeconst_s=0.002)
    with pytest.raises(ValidationError, match="integrator"):
        MujocoSettings(integrator="verlet")
    with pytest.raises(ConfigError, match=r"paper\.plant\.weld_timeconst_s = 0\.002"):
        load_scenario("paper", ["plant.timestep_s=0.002", "control_period_s=0.002"])
    with pytest.raises(ConfigError, match=r"paper\.plant\.integrator = 'verlet'"):
        load_scenario("paper", ["plant.integrator=verlet"])


def test_ideal_plant_is_system_3(paper):
    """One RK4 derivative equals BB^-1 (P_c u - b) exactly (theory (3))."""
    rng = np.random.default_rng(13)
    s = random_state(paper, rng)
    plant = IdealPlant(paper.model, s)
    u = PlantInput(tau=rng.normal(size=12), h=rng.normal(size=12))
    dy = plant.derivative(plant.y, u)
    q = paper.model.update(s)
    dv = np.linalg.solve(q.BB, q.P_c @ np.concatenate([u.h, u.tau]) - q.b)
    np.testing.assert_allclose(np.concatenate([dy[6:12], dy[24:]]), dv, atol=1e-10)


def test_ideal_plant_free_fall(paper):
    """With u = 0 the ideal load falls freely: p_z(t) = p_z0 - g t^2 / 2 (RK4 is exact here)."""
    s = random_state(paper, np.random.default_rng(14))
    s.v_L[:] = 0.0
    plant = IdealPlant(paper.model, s, timestep_s=0.001)
    plant.step(PlantInput(tau=np.zeros(12)), n_steps=100)
    assert abs(plant.measure().p_L[2] - (s.p_L[2] - 0.5 * 9.81 * 0.1**2)) < 1e-12
