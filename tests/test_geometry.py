"""Property tests of the rotation, Euler and skew helpers (theory §1)."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from coopmanip import geometry as g

finite = st.floats(-10, 10, allow_nan=False)
vec3 = arrays(np.float64, 3, elements=finite)
# Euler angles away from the theta = +-pi/2 singularity
eta_s = st.tuples(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1)).map(np.array)


@given(vec3, vec3)
def test_skew_is_cross_product(a, b):
    np.testing.assert_allclose(g.skew(a) @ b, np.cross(a, b), atol=1e-12)
    np.testing.assert_allclose(g.skew(a).T, -g.skew(a), atol=0)


@given(eta_s)
def test_rpy_matrix_is_rotation_and_composition(eta):
    R = g.rpy_to_matrix(eta)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    assert abs(np.linalg.det(R) - 1) < 1e-12
    Rz = g.rot_z(eta[2]) @ g.rot_y(eta[1]) @ g.rot_x(eta[0])
    np.testing.assert_allclose(R, Rz, atol=1e-12)


@given(eta_s)
def test_rpy_roundtrip(eta):
    back = g.matrix_to_rpy(g.rpy_to_matrix(eta))
    np.testing.assert_allclose(g.rpy_to_matrix(back), g.rpy_to_matrix(eta), atol=1e-10)
    np.testing.assert_allclose(back, eta, atol=1e-8)


@given(eta_s, vec3)
def test_T_maps_euler_rates_to_world_angular_velocity(eta, deta):
    """omega = T(eta) deta, with S(omega) = dR/dt R^T from central differences."""
    h = 1e-6
    Rp = g.rpy_to_matrix(eta + h * deta)
    Rm = g.rpy_to_matrix(eta - h * deta)
    dR = (Rp - Rm) / (2 * h)
    W = dR @ g.rpy_to_matrix(eta).T
    omega_fd = np.array([W[2, 1], W[0, 2], W[1, 0]])
    np.testing.assert_allclose(
        g.rpy_rate_matrix(eta) @ deta, omega_fd, atol=1e-6 * (1 + np.abs(deta).max() ** 2)
    )


@given(eta_s, vec3)
def test_dT_against_finite_differences(eta, deta):
    h = 1e-6
    fd = (g.rpy_rate_matrix(eta + h * deta) - g.rpy_rate_matrix(eta - h * deta)) / (2 * h)
    np.testing.assert_allclose(
        g.rpy_rate_matrix_dot(eta, deta), fd, atol=1e-7 * (1 + np.abs(deta).max() ** 2)
    )


@given(arrays(np.float64, 4, elements=st.floats(-1, 1)))
def test_quaternion_roundtrip(q):
    if np.linalg.norm(q) < 1e-3:
        return
    R = g.quat_to_matrix(q)
    np.testing.assert_allclose(R.T @ R, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(g.quat_to_matrix(g.matrix_to_quat(R)), R, atol=1e-12)


@given(st.floats(-100, 100))
def test_wrap_angle_range_and_equivalence(a):
    w = float(g.wrap_angle(a))
    assert -np.pi < w <= np.pi
    assert abs(np.sin(w) - np.sin(a)) < 1e-9 and abs(np.cos(w) - np.cos(a)) < 1e-9


@settings(max_examples=50)
@given(eta_s)
def test_rotation_log_norm_is_angle(eta):
    R = g.rpy_to_matrix(eta)
    angle = np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))
    assert abs(np.linalg.norm(g.rotation_log(R)) - angle) < 1e-7
