"""Reference trajectories of the load pose, and the consistent grasp-point references of case A.

A reference maps time t [s] to (x_r, dx_r, ddx_r), each (6,) = [p (m); roll, pitch, yaw (rad)]
and their first and second time derivatives.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np

from ..errors import ConfigError
from ..geometry import Array, rpy_rate_matrix, rpy_rate_matrix_dot, rpy_to_matrix
from .reference_kernels import sinusoid_reference, sinusoid_table


class Reference(Protocol):
    def __call__(self, t: float) -> tuple[Array, Array, Array]: ...


def _quintic(t: float, T: float) -> tuple[float, float, float]:
    """Smoothstep s(t) = 10 tau^3 - 15 tau^4 + 6 tau^5 on [0, T] and its derivatives."""
    if T <= 0 or t >= T:
        return 1.0, 0.0, 0.0
    if t <= 0:
        return 0.0, 0.0, 0.0
    a = t / T
    s = a**3 * (10 - 15 * a + 6 * a * a)
    ds = 30 * a * a * (1 - a) ** 2 / T
    dds = 60 * a * (1 - a) * (1 - 2 * a) / (T * T)
    return s, ds, dds


@dataclass(frozen=True)
class Sinusoid:
    """x_r(t) = x0 + s(t) * A sin(2 pi t / period + phase), s a quintic blend-in over blend_s.

    The blend makes x_r, dx_r and ddx_r start at (x0, 0, 0), consistent with a load at rest:
    a sinusoid that starts at full speed excites the slow integral mode (theory §10).

    Attributes:
        x0: centre pose, (6,). amplitude: A, (6,) [m, rad]. period_s: (6,) or scalar [s].
        phase_rad: (6,). blend_s: blend-in duration [s] (0: the pure sinusoid).
    """

    x0: Array
    amplitude: Array
    period_s: Array
    phase_rad: Array
    blend_s: float = 1.0

    @staticmethod
    def create(
        x0: object,
        amplitude: object,
        period_s: object = 5.0,
        phase_rad: object = 0.0,
        blend_s: float = 1.0,
    ) -> Sinusoid:
        x0a = np.asarray(x0, float)
        A = np.broadcast_to(np.asarray(amplitude, float), (6,)).copy()
        P = np.broadcast_to(np.asarray(period_s, float), (6,)).copy()
        ph = np.broadcast_to(np.asarray(phase_rad, float), (6,)).copy()
        if x0a.shape != (6,) or not np.isfinite(x0a).all():
            raise ConfigError("reference.x0", x0, "6 finite numbers")
        if not np.isfinite(A).all():
            raise ConfigError("reference.amplitude", amplitude, "finite numbers")
        if not (np.isfinite(P).all() and (P > 0).all()):
            raise ConfigError("reference.period_s", period_s, "positive periods [s]")
        if not (np.isfinite(blend_s) and blend_s >= 0):
            raise ConfigError("reference.blend_s", blend_s, "a non-negative duration [s]")
        if np.abs(x0a[4]) + np.abs(A[4]) >= 1.4:
            raise ConfigError(
                "reference.amplitude",
                amplitude,
                "pitch must stay away from +-pi/2 (Euler singularity)",
            )
        return Sinusoid(x0a, A, P, ph, float(blend_s))

    def __call__(self, t: float) -> tuple[Array, Array, Array]:
        return sinusoid_reference(
            float(t), self.x0, self.amplitude, self.period_s, self.phase_rad, self.blend_s
        )

    def table(self, times: Array) -> Array:
        """[x_r, dx_r, ddx_r] at each time, (len(times), 18), in one compiled call."""
        return sinusoid_table(
            np.asarray(times, float),
            self.x0,
            self.amplitude,
            self.period_s,
            self.phase_rad,
            self.blend_s,
        )

    def reference_numpy(self, t: float) -> tuple[Array, Array, Array]:
        """The same in numpy (the readable form the compiled one is tested against)."""
        w = 2 * np.pi / self.period_s
        arg = w * t + self.phase_rad
        f = self.amplitude * np.sin(arg)
        df = self.amplitude * w * np.cos(arg)
        ddf = -self.amplitude * w * w * np.sin(arg)
        s, ds, dds = _quintic(t, self.blend_s)
        return (self.x0 + s * f, ds * f + s * df, dds * f + 2 * ds * df + s * ddf)


@dataclass(frozen=True)
class MinimumJerk:
    """Point-to-point move x0 -> x1 over [t0, t0 + duration], minimum-jerk (quintic) profile,
    at rest before and after."""

    x0: Array
    x1: Array
    t0_s: float
    duration_s: float

    @staticmethod
    def create(x0: object, x1: object, t0_s: float = 0.0, duration_s: float = 2.0) -> MinimumJerk:
        a, b = np.asarray(x0, float), np.asarray(x1, float)
        for name, v, raw in (("x0", a, x0), ("x1", b, x1)):
            if v.shape != (6,) or not np.isfinite(v).all():
                raise ConfigError(f"reference.{name}", raw, "6 finite numbers")
        if not (duration_s > 0):
            raise ConfigError("reference.duration_s", duration_s, "a positive duration [s]")
        return MinimumJerk(a, b, float(t0_s), float(duration_s))

    def __call__(self, t: float) -> tuple[Array, Array, Array]:
        s, ds, dds = _quintic(t - self.t0_s, self.duration_s)
        d = self.x1 - self.x0
        return self.x0 + s * d, ds * d, dds * d


def grasp_point_reference(
    x_r: Array, dx_r: Array, ddx_r: Array, r_b: Array
) -> tuple[Array, Array, Array]:
    """Consistent grasp-point references of case A (theory §4), each (3n,).

    p_r,i = p_L,r + R(eta_r) r_i^b; dp = dp_L + omega_r x r_i;
    ddp = ddp_L + alpha_r x r_i + omega_r x (omega_r x r_i), with omega_r = T(eta_r) deta_r and
    alpha_r = T deta_r' + dT deta_r. ``r_b`` is (n, 3).
    """
    eta, deta, ddeta = x_r[3:], dx_r[3:], ddx_r[3:]
    R = rpy_to_matrix(eta)
    T = rpy_rate_matrix(eta)
    omega = T @ deta
    alpha = T @ ddeta + rpy_rate_matrix_dot(eta, deta) @ deta
    r = r_b @ R.T  # (n, 3)
    p = x_r[:3] + r
    dp = dx_r[:3] + np.cross(omega, r)
    ddp = ddx_r[:3] + np.cross(alpha, r) + np.cross(omega, np.cross(omega, r))
    return p.ravel(), dp.ravel(), ddp.ravel()
