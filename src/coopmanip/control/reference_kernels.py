"""The sinusoid reference, compiled (numba): the fast form of
:class:`coopmanip.control.reference.Sinusoid`, held to its readable form by tests.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def sinusoid_reference(t, x0, amplitude, period_s, phase_rad, blend_s):
    """coopmanip.control.reference.Sinusoid.__call__, compiled: x0 + s(t) A sin(w t + phase),
    s the quintic blend-in over blend_s; returns x, dx, ddx (6,) each."""
    if blend_s <= 0.0 or t >= blend_s:
        s, ds, dds = 1.0, 0.0, 0.0
    elif t <= 0.0:
        s, ds, dds = 0.0, 0.0, 0.0
    else:
        a = t / blend_s
        s = a**3 * (10.0 - 15.0 * a + 6.0 * a * a)
        ds = 30.0 * a * a * (1.0 - a) ** 2 / blend_s
        dds = 60.0 * a * (1.0 - a) * (1.0 - 2.0 * a) / (blend_s * blend_s)
    x = np.empty(6)
    dx = np.empty(6)
    ddx = np.empty(6)
    for k in range(6):
        w = 2.0 * math.pi / period_s[k]
        arg = w * t + phase_rad[k]
        f = amplitude[k] * math.sin(arg)
        df = amplitude[k] * w * math.cos(arg)
        ddf = -amplitude[k] * w * w * math.sin(arg)
        x[k] = x0[k] + s * f
        dx[k] = ds * f + s * df
        ddx[k] = dds * f + 2.0 * ds * df + s * ddf
    return x, dx, ddx


@njit(cache=True)
def sinusoid_table(times, x0, amplitude, period_s, phase_rad, blend_s):
    """sinusoid_reference at each of times (K,), stacked as (K, 18) rows [x, dx, ddx]."""
    out = np.empty((times.shape[0], 18))
    for k in range(times.shape[0]):
        x, dx, ddx = sinusoid_reference(times[k], x0, amplitude, period_s, phase_rad, blend_s)
        out[k, :6] = x
        out[k, 6:12] = dx
        out[k, 12:] = ddx
    return out
