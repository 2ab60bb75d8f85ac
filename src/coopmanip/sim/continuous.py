"""The continuous-time closed loop on the ideal plant (theory §6).

The plant state, the integral e_I and the estimate u^_d are integrated together by RK4, with
the control law evaluated inside every RK4 stage, so that the only deviation from the
continuous-time system the proofs describe is RK4's truncation error. The disturbance is the
paper's model: u = u_c + u_d with u_d constant (or any function of time).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.base import ControllerInternal
from ..control.framework import AdaptiveController
from ..geometry import Array
from ..model.rigid_chain import rigid_chain
from ..model.team import TeamState
from ..plant.base import PlantInput
from ..plant.ideal import IdealPlant, pack, unpack


@dataclass
class ContinuousLog:
    """Time series, one row per step. t (K,), V (K,) the full V_A (with the estimate error when
    u_d is known), dV_pred (K,) = -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3 (- |dgamma|^2_G7),
    e_P (K, S), u_hat and du_hat (K, 6n+N), states (K,) TeamState."""

    t: Array
    V: Array
    V_err: Array
    dV_pred: Array
    e_P: Array
    u_hat: Array
    du_hat: Array
    states: list[TeamState]


def simulate_ideal_continuous(
    controller: AdaptiveController,
    initial: TeamState,
    t_end_s: float,
    dt_s: float,
    u_d: Callable[[float], Array] | Array | None = None,
) -> ContinuousLog:
    """Integrate the closed loop controller + ideal plant from ``initial`` over [0, t_end]."""
    team = controller.team
    N, n6 = team.N, 6 * team.n
    plant = IdealPlant(team, initial, dt_s)
    ud_fun: Callable[[float], Array]
    if u_d is None:
        ud_fun = lambda t: np.zeros(n6 + N)  # noqa: E731
    elif callable(u_d):
        ud_fun = u_d
    else:
        const = np.asarray(u_d, float)
        ud_fun = lambda t: const  # noqa: E731
    nI = controller.case.integral_size
    ny = 12 + 2 * N

    def split(y: Array) -> tuple[Array, ControllerInternal]:
        return y[:ny], ControllerInternal(y[ny : ny + nI], y[ny + nI :])

    def f(t: float, y: Array) -> Array:
        yp, internal = split(y)
        s = unpack(yp, N)
        cmd, de_I, du = controller.evaluate(s, t, internal)
        d = ud_fun(t)
        u = PlantInput(tau=cmd.tau + d[n6:], h=cmd.h_c + d[:n6])
        return np.concatenate([plant.derivative(yp, u), de_I, du])

    y = np.concatenate([pack(initial), controller.internal.e_I, controller.internal.u_hat])
    steps = int(round(t_end_s / dt_s))
    ts, V, Verr, dVp, eP, uh, duh, states = [], [], [], [], [], [], [], []
    gains: Any = controller.gains
    weights = (
        (gains.G1, gains.G2, gains.G3)
        if controller.case.name == "a"
        else (gains.G4, gains.G5, gains.G6)
    )
    for k in range(steps + 1):
        t = k * dt_s
        yp, internal = split(y)
        s = unpack(yp, N)
        cmd, _, du_now = controller.evaluate(s, t, internal)
        lt = cmd.terms
        ly = cmd.lyapunov
        verr = ly["V_eI"] + ly["V_z1"] + ly["V_z2"] + ly["V_dq"]
        u_tilde = ud_fun(t) - internal.u_hat
        v_est = (
            0.5 * float(u_tilde @ (u_tilde / controller.gamma_d_eff))
            if controller.adaptive
            else 0.0
        )
        dv = -(
            lt.e_I @ (weights[0] * lt.e_I)
            + lt.z1 @ (weights[1] * lt.z1)
            + lt.z2 @ (weights[2] * lt.z2)
        )
        if controller.case.name == "b":
            dv -= s.dq @ (gains.G7 * s.dq)
        ts.append(t)
        V.append(verr + v_est)
        Verr.append(verr)
        dVp.append(dv)
        eP.append(lt.e_P.copy())
        uh.append(internal.u_hat.copy())
        duh.append(du_now.copy())
        states.append(s)
        if k == steps:
            break
        k1 = f(t, y)
        k2 = f(t + dt_s / 2, y + dt_s / 2 * k1)
        k3 = f(t + dt_s / 2, y + dt_s / 2 * k2)
        k4 = f(t + dt_s, y + dt_s * k3)
        y = y + dt_s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        if not np.isfinite(y).all():
            from ..errors import DivergenceError

            raise DivergenceError(t + dt_s, "ideal closed loop state not finite")
    return ContinuousLog(
        np.array(ts),
        np.array(V),
        np.array(Verr),
        np.array(dVp),
        np.array(eP),
        np.array(uh),
        np.array(duh),
        states,
    )


@dataclass
class RigidChainContinuousLog:
    """The rigid-chain closed loop in continuous time. t (K,); V (K,) = V_t with the estimate
    error |w~|^2_(Gamma_w^-1)/2; dV_pred (K,) = -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3; e_P
    (K, 6); w_hat (K, 6)."""

    t: Array
    V: Array
    dV_pred: Array
    e_P: Array
    w_hat: Array
    V_c: Array


def simulate_rigid_chain_continuous(
    controller: Any, plant: Any, t_end_s: float, dt_s: float, w_ext: Array
) -> RigidChainContinuousLog:
    """Integrate the rigid-chain plant (theory (11a), coopmanip.plant.rigid_chain_plant) and the
    rigid-chain controller's e_I and u^ together by RK4, the law evaluated in every stage,
    under a constant external load wrench w_ext (6,): the system the proof of
    coopmanip.control.rigid_chain is about. Logs V_t, its derivative as derived (dV_pred) and,
    with the composite term (k_o > 0), V_c = V_t + k_o / (2 omega) |w - w_o|^2_(Gamma_w^-1)
    (V_c = V_t without it)."""
    w = np.asarray(w_ext, float)
    ny = plant.y.size

    def split(y: Array) -> tuple[Array, ControllerInternal]:
        return y[:ny], ControllerInternal(y[ny : ny + 6], y[ny + 6 :])

    def f(t: float, y: Array) -> tuple[Array, Any]:
        yp, internal = split(y)
        s, _, _ = plant.state(yp)
        cmd, de_I, du = controller.evaluate(s, t, internal)
        dyp = plant.derivative(yp, PlantInput(tau=cmd.tau, load_wrench_w=w))
        return np.concatenate([dyp, de_I, du]), cmd

    y = np.concatenate([plant.y, controller.internal.e_I, controller.internal.u_hat])
    steps = int(round(t_end_s / dt_s))
    ts, V, dVp, eP, wh, Vc = [], [], [], [], [], []
    G1, G2, G3, gam = controller.G1, controller.G2, controller.G3, controller.gamma_w
    k_o, om = controller.prediction_rate, controller.observer_bandwidth
    for k in range(steps + 1):
        t = k * dt_s
        k1, cmd = f(t, y)
        lt = cmd.terms
        _, internal = split(y)
        w_err = w - internal.u_hat[:6]
        ts.append(t)
        V.append(
            0.5 * (lt.e_I @ lt.e_I + lt.z1 @ lt.z1 + lt.z2 @ lt.z2)
            + 0.5 * float(w_err @ (w_err / gam[:6]))
        )
        dV = -(lt.e_I @ (G1 * lt.e_I) + lt.z1 @ (G2 * lt.z1) + lt.z2 @ (G3 * lt.z2))
        e_o = np.zeros(6)
        if k_o > 0:
            s = plant.state(y[:ny])[0]
            M_t = rigid_chain(controller.team.update(s), s, controller.team.arm_slices).M_t
            e_o = w - controller.observed_disturbance(M_t, s.v_L, internal.u_hat)[0]
            dV -= k_o * float(w_err @ ((w_err - e_o) / gam[:6]))
        dVp.append(dV)
        Vc.append(V[-1] + k_o / (2 * om) * float(e_o @ (e_o / gam[:6])))
        eP.append(lt.e_P.copy())
        wh.append(internal.u_hat[:6].copy())
        if k == steps:
            break
        k2, _ = f(t + dt_s / 2, y + dt_s / 2 * k1)
        k3, _ = f(t + dt_s / 2, y + dt_s / 2 * k2)
        k4, _ = f(t + dt_s, y + dt_s * k3)
        y = y + dt_s / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return RigidChainContinuousLog(
        np.array(ts), np.array(V), np.array(dVp), np.array(eP), np.array(wh), np.array(Vc)
    )
