"""The team model (Pinocchio): theory §1, §2 and the model-only identities of section 5."""

import numpy as np
import pinocchio as pin
import pytest

from coopmanip.errors import ConfigError, IKError
from coopmanip.geometry import rpy_rate_matrix, rpy_to_matrix
from coopmanip.model.arms import builtin_arm, custom_arm
from coopmanip.model.ik import solve_initial_configuration
from coopmanip.model.load import LoadSpec
from coopmanip.model.scenes import paper_load, ring_team
from coopmanip.model.team import TeamModel

from .conftest import random_state

TOL = 1e-10  # machine-precision identities on matrices of entries O(1..10)


def test_paper_team_dimensions(paper):
    m = paper.model
    assert (m.n, m.N) == (2, 12)
    q = m.update(random_state(paper, np.random.default_rng(0)))
    assert q.G.shape == (6, 12) and q.J.shape == (12, 12) and q.B.shape == (12, 12)
    assert q.P_c.shape == (18, 24) and q.P_c_pinv.shape == (24, 18) and q.P_d.shape == (24, 24)


def test_identities_at_random_states(any_team):
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = any_team.model.update(random_state(any_team, rng))
        n6, N = 6 * q.n, q.N
        assert np.abs(q.P_c @ q.P_c_pinv - np.eye(6 + N)).max() < TOL
        assert np.abs(q.P_c @ q.P_d - q.P_c).max() < TOL
        assert np.abs(q.G @ q.G_pinv - np.eye(6)).max() < TOL
        assert np.abs(q.G @ q.P_G).max() < TOL
        assert np.abs(q.P_G @ q.P_G - q.P_G).max() < TOL  # a projector
        # right pseudo-inverse of the definition A^T (A A^T)^-1 equals the Moore-Penrose one
        assert np.abs(q.G_pinv - np.linalg.pinv(q.G)).max() < TOL
        assert q.P_G.shape == (n6, n6)


def test_block_structure(any_team):
    """B and J are block-diagonal per arm (one Pinocchio model, arms are separate subtrees)."""
    q = any_team.model.update(random_state(any_team, np.random.default_rng(2)))
    sl = any_team.model.arm_slices
    for i, si in enumerate(sl):
        for j, sj in enumerate(sl):
            if i != j:
                assert np.abs(q.B[si, sj]).max() == 0.0
                assert np.abs(q.J[6 * i : 6 * i + 6, sj]).max() == 0.0


def test_grasp_matrix_moves_wrench_to_com(paper):
    """G_i h_i = [f; r_i x f + m]: the moment about the CoM of a wrench applied at grasp i."""
    rng = np.random.default_rng(3)
    q = paper.model.update(random_state(paper, rng))
    h = rng.normal(size=12)
    w = q.G @ h
    f = h[0:3] + h[6:9]
    m = h[3:6] + h[9:12] + np.cross(q.r[0], h[0:3]) + np.cross(q.r[1], h[6:9])
    np.testing.assert_allclose(w, np.concatenate([f, m]), atol=1e-12)


def test_load_inertia_and_bias(paper):
    rng = np.random.default_rng(4)
    s = random_state(paper, rng)
    q = paper.model.update(s)
    R = rpy_to_matrix(s.eta_L)
    I_w = R @ np.diag([0.0297, 0.0316, 0.0440]) @ R.T
    np.testing.assert_allclose(q.M[:3, :3], 2.117 * np.eye(3), atol=0)
    np.testing.assert_allclose(q.M[3:, 3:], I_w, atol=1e-14)
    w = s.v_L[3:]
    np.testing.assert_allclose(q.b_L, np.r_[0, 0, 2.117 * 9.81, np.cross(w, I_w @ w)], atol=1e-12)


def test_dJ_against_finite_differences(any_team):
    """d/dt J(q(t)) along dq: central differences of Pinocchio's LOCAL_WORLD_ALIGNED J."""
    rng = np.random.default_rng(5)
    m = any_team.model
    for _ in range(5):
        s = random_state(any_team, rng)
        q = m.update(s)
        h = 1e-6
        sp, sm = s.copy(), s.copy()
        sp.q = s.q + h * s.dq
        sm.q = s.q - h * s.dq
        fd = (m.update(sp).J - m.update(sm).J) / (2 * h)
        assert np.abs(q.dJ - fd).max() < 1e-7


def test_dJ_gives_the_acceleration_of_the_grasp_point(paper):
    """d/dt (J dq) = J ddq + dJ dq, checked on the grasp-point velocity with FD in time."""
    rng = np.random.default_rng(6)
    m = paper.model
    s = random_state(paper, rng)
    ddq = rng.normal(size=m.N)
    h = 1e-6

    def vel(t):
        st = s.copy()
        st.q = s.q + s.dq * t + 0.5 * ddq * t * t
        st.dq = s.dq + ddq * t
        return m.update(st).J @ st.dq

    fd = (vel(h) - vel(-h)) / (2 * h)
    q = m.update(s)
    np.testing.assert_allclose(q.J @ ddq + q.dJ @ s.dq, fd, atol=1e-6)


def test_dTT_against_finite_differences(paper):
    rng = np.random.default_rng(7)
    m = paper.model
    s = random_state(paper, rng)
    q = m.update(s)
    deta = np.linalg.solve(rpy_rate_matrix(s.eta_L), s.v_L[3:])
    np.testing.assert_allclose(q.deta, deta, atol=1e-12)
    h = 1e-6
    fd = (rpy_rate_matrix(s.eta_L + h * deta) - rpy_rate_matrix(s.eta_L - h * deta)) / (2 * h)
    assert np.abs(q.dTT[3:, 3:] - fd).max() < 1e-8
    assert np.abs(q.dTT[:3]).max() == 0 and np.abs(q.dTT[:, :3]).max() == 0


def test_grasp_points_come_from_forward_kinematics(paper):
    q = paper.model.update(random_state(paper, np.random.default_rng(8)))
    poses = paper.model.grasp_poses(random_state(paper, np.random.default_rng(8)).q)
    np.testing.assert_allclose(q.p, np.concatenate([p.translation for p in poses]), atol=1e-14)


def test_ik_places_each_grasp_frame(any_team):
    r = any_team.ik
    assert r.position_error_m < 1e-9 and r.orientation_error_rad < 1e-8
    assert r.limit_margin_rad > 0.1
    assert (r.sigma_min > 0.05).all()  # away from singularities
    for i, oMf in enumerate(any_team.model.grasp_poses(r.q)):
        target = any_team.spec.T_world_grasp0(i)
        assert np.linalg.norm(pin.log6(target.inverse() * oMf).vector) < 1e-8


# -- bad input ------------------------------------------------------------------------------
def test_unknown_arm_name():
    with pytest.raises(ConfigError, match="arm = 'kuka'.*built-in arms are"):
        builtin_arm("kuka")


def test_urdf_without_the_frame(tmp_path):
    desc = custom_arm(builtin_arm("ur5").urdf_path, "no_such_link")
    with pytest.raises(ConfigError, match="grasp_frame = 'no_such_link'.*no such link"):
        TeamModel(ring_team([desc, desc], paper_load()))


def test_missing_urdf_file(tmp_path):
    with pytest.raises(ConfigError, match="urdf = .*no such file"):
        custom_arm(tmp_path / "missing.urdf", "tool0")


def test_custom_arm_from_urdf_path():
    d = custom_arm(builtin_arm("ur5").urdf_path, "tool0", name="my_ur5")
    tm = TeamModel(ring_team([d, builtin_arm("jaco2")], paper_load()))
    assert tm.N == 12


@pytest.mark.parametrize("mass", [0.0, -1.0, float("nan"), "heavy"])
def test_non_positive_mass(mass):
    with pytest.raises(ConfigError, match="load.mass_kg"):
        LoadSpec.create(mass, (0.03, 0.03, 0.04))


@pytest.mark.parametrize(
    "inertia", [(0.03, -0.03, 0.04), (0.01, 0.01, 0.05), [[1, 2, 0], [0, 1, 0], [0, 0, 1]], (1, 2)]
)
def test_bad_inertia(inertia):
    with pytest.raises(ConfigError, match="load.inertia_b_kgm2"):
        LoadSpec.create(2.0, inertia)


def test_unreachable_grasp_raises_ik_error():
    j = builtin_arm("jaco2")
    spec = ring_team([j, j], paper_load(), base_radius_m=2.0)
    with pytest.raises(IKError, match="out of reach"):
        solve_initial_configuration(TeamModel(spec), seeds=2)


def test_team_needs_two_arms():
    with pytest.raises(ConfigError, match="at least 2 arms"):
        ring_team([builtin_arm("jaco2")], paper_load())
