"""Fault-aware torque allocation across the team (theory §11): a layer after any controller.

With rigid grasps, tau -> tau + D z, D = J^T N_G (N_G a basis of ker G), changes only the
internal wrench: A D = G N_G = 0, so the load and every joint move exactly as they would
under tau (:mod:`coopmanip.model.rigid_chain`). Each control step, when the controller's command
tau_c breaks a bound, this layer picks

    z* = argmin |D z|^2_W   subject to   lo <= tau_c + D z <= hi,    W = diag(1 / limit^2),

the least change of the joint torques, each measured relative to its actuator's limit (so a
UR5 shoulder and a Jaco2 wrist count alike), and sends tau_c + D z*. Where no z is feasible
it sends the least violation instead: argmin |s|^2_W + 1e-6 |D z|^2_W with
lo <= tau_c + D z - s <= hi, logged (status 2, the largest |s|), never an exception. The QP is
solved by DAQP (a dual active-set solver, ~6 us for these 6(n-1)-variable problems here;
through qpsolvers' generic call it took ~21 us, so the hot path calls daqp directly and the
tests hold the answer to a second solver, ProxQP, through qpsolvers).

Bounds (:func:`update_capacity`): lo = -c, hi = c with c the capacity of each joint. Mode
``limits``: c = the actuator (URDF effort) limits. Mode ``sensed``: the joint torque sensors
show what each joint delivered during the last control period; a joint that delivered less
than commanded by more than its threshold gets c = |what it delivered|; otherwise c grows back
toward its limit at ``recover_nm_per_s``, so that the end of a fault is found (a joint still
clipped shows its shortfall again and is tightened again).

Sensors as a lab has them (theory §12): an offset, noise, a slow drift. The layer trusts its
sensors only once it has learned them: over the first ``calibration_s`` of the run (the team at
rest, then starting slowly; no fault is tested then, and a scenario with a joint fault inside
that time is refused) it estimates each sensor's offset o^ (the mean of sensed - sent) and its
noise s^ (the standard deviation), then tests

    |expected| - |sensed - o^| > detect_nm + n_sigma s^

where the expected torque is what the joint's actuator should have delivered: a motor lags
its command and a loop delays it, so that a healthy joint whose command jumps (as when this
layer moves a torque onto it) shows a shortfall to the command just sent. The layer runs a
set of candidate responses (a delay of 0-3 control periods and a first-order lag of 0-4 ms,
RESPONSE_DELAYS x RESPONSE_LAGS_S) beside its actuators and uses the one whose predictions of
the healthy joints' sensed torques have the least mean squared error (time constant
RESPONSE_MEMORY_S); a shortfall must be one to every response whose error is within
RESPONSE_CONSISTENT of the best's (smooth commands do not tell a delay from a lag; the jump a
fault brings does). With ideal actuators the ideal response is the only one with zero error,
and the test is the one with the command just sent. A healthy joint (capacity at its limit)
whose residual lies inside its threshold teaches the responses their errors and tracks o^
online with time constant ``track_s``, so that a drift is followed (a residual outside the
threshold teaches nothing: a fault must not teach the layer to expect it). False alarms: for
Gaussian noise of std s a healthy sample fires with probability Phi(-n_sigma) (n_sigma = 6:
1e-9; 1.2e-4 per 10 s run of 12 joints at 1 kHz), plus what the residual's other parts add (a
scale error times the torque's change; with noise-free sensors that have a scale error, a
jump of the command can fire); measured: no detection in any undisturbed ``lab`` run
(tests/test_realism.py). With exact sensors o^ = s^ = 0 and the threshold is detect_nm.

No wind-up: when the command cannot be brought inside the bounds (status 2), the load moves
differently from what the controller asked for, so its integrators and adaptive estimates are
not advanced on that step (conditional integration). Inside the bounds the applied torque has
exactly the commanded load-space effect and nothing needs to be frozen.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Literal

import daqp
import numpy as np
from numba import njit
from pydantic import Field

from ..config import Strict
from ..errors import ConfigError
from ..geometry import Array
from ..linalg import consistent_inverse, mm, mv
from ..model.rigid_chain import internal_wrench_basis, rigid_chain_terms
from ..model.team import TeamModel, TeamQuantities, TeamState
from .base import Controller, ControllerInternal
from .compiled_law import CompiledLaw
from .fault_observer import (
    load_weights,
    observe_faults,
    observer_state_size,
    release,
    samples_since_onset,
)
from .joint_residual import advance_joint_residual, joint_residual_state_size

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)

ALLOCATION_MODES = ("none", "limits", "sensed", "observed", "fused")
MODE_CODES = {"none": 0, "limits": 1, "sensed": 2, "observed": 3, "fused": 4}
STATUS_NONE, STATUS_CORRECTED, STATUS_LEAST_VIOLATION = 0, 1, 2
LEAST_VIOLATION_REG = 1e-6  # weight of |D z|^2_W beside |s|^2_W when infeasible
# A redundant arm's null-space torque costs (1 + NULL_SPACE_COST) x the weighted joint-torque
# change it makes, an internal wrench 1 x: null-space torques drive the arm's self-motion, which
# the posture task then pulls back, and a fast self-motion moves the load through what one
# control period does not resolve, so they are the last resort. Measured with a dead joint 2 of
# arm 1 over [4, 6) s: on the panda scene, at cost 0 the load moved 4.1 mm RMS over [4, 7) s,
# at 100 0.009 mm; on the panda-jaco2 scene (the Panda's shoulder) at 100 1.18 mm, at 1000 and
# at 1e6 0.010 mm.
NULL_SPACE_COST = 1000.0
DAQP_OPTIMAL = (1, 2)  # DAQP's exit flags for an optimal (2: soft-optimal) solution


class WithAllocation(Strict):
    """The allocation layer's keys, common to every controller kind's configuration."""

    allocation: Literal["none", "limits", "sensed", "observed", "fused"] = Field(
        "none",
        description="torque allocation after the controller (coopmanip.control.allocation): "
        "none; limits (the actuator limits as bounds); sensed (bounds from the joint torque "
        "sensors); observed (bounds from the fault estimator on the load's motion, no torque "
        "sensors: coopmanip.control.fault_observer); fused (observed, and a per-joint "
        "residual from wrist force/torque sensors: coopmanip.control.joint_residual; needs "
        "plant.wrist_force_torque)",
    )
    allocation_detect_nm: float = Field(
        0.02, ge=0, description="shortfall [N m] that marks a joint as unable to deliver"
    )
    allocation_recover_nm_per_s: float = Field(
        10.0, gt=0, description="rate [N m/s] at which a tightened bound grows back"
    )
    allocation_calibration_s: float = Field(
        0.5,
        ge=0,
        allow_inf_nan=False,
        description="time [s] at the start over which the torque sensors' offsets and noise "
        "(sensed) or the fault estimator's noise (observed) are learned before a fault is "
        "tested; a joint fault inside it is refused (0: trust the measurements as they are)",
    )
    allocation_n_sigma: float = Field(
        6.0, ge=0, allow_inf_nan=False, description="fault threshold in learned noise stds"
    )
    allocation_track_s: float = Field(
        5.0,
        ge=0,
        allow_inf_nan=False,
        description="time constant [s] of the online offset tracking on healthy joints (0: off)",
    )
    allocation_window_s: float = Field(
        0.01,
        gt=0,
        le=1.0,
        allow_inf_nan=False,
        description="observed mode: the fault estimator's window [s] (onsets within it are tested)",
    )
    allocation_baseline_s: float = Field(
        0.0,
        ge=0,
        le=10.0,
        allow_inf_nan=False,
        description="observed mode: time constant [s] of the residual's baseline (the model's "
        "slowly varying error, learned from the samples leaving the window; 0: none). It also "
        "learns a fault that goes undetected, whose end is then seen as one",
    )
    allocation_isolation_margin: float = Field(
        3.0,
        ge=1,
        allow_inf_nan=False,
        description="observed mode: the second-best joint hypothesis must leave this many times "
        "the unexplained energy of the best",
    )
    allocation_observer_gain_per_s: float = Field(
        200.0,
        gt=0,
        le=1e4,
        allow_inf_nan=False,
        description="fused mode: gain K [1/s] of the per-joint momentum residual (its low-pass: "
        "delay 1/K against the differentiated rate noise)",
    )
    allocation_friction_frac: float = Field(
        0.02,
        ge=0,
        le=0.2,
        allow_inf_nan=False,
        description="fused mode: the Coulomb friction each joint may have, as a fraction of its "
        "effort limit (harmonic-drive arms: a few % of the rated torque); the residual, which "
        "sees the net torque, allows twice it where a joint sticks or has just reversed",
    )

    friction_coulomb_nm: float | list[float] = Field(
        0.0,
        description="friction compensation: Coulomb level per joint (or one for all) [N m], "
        "e.g. from coopmanip identify-friction; 0: off",
    )
    friction_viscous_nms: float | list[float] = Field(
        0.0, description="friction compensation: viscous coefficient per joint [N m s/rad]"
    )
    friction_smoothing_rad_s: float = Field(
        0.05, gt=0, allow_inf_nan=False, description="joint rate of the tanh that smooths sign"
    )

    def allocation_settings(self) -> AllocationSettings:
        return AllocationSettings(
            self.allocation,
            self.allocation_detect_nm,
            self.allocation_recover_nm_per_s,
            self.allocation_calibration_s,
            self.allocation_n_sigma,
            self.allocation_track_s,
            self.allocation_window_s,
            self.allocation_isolation_margin,
            self.allocation_baseline_s,
            self.allocation_observer_gain_per_s,
            self.allocation_friction_frac,
            _per_joint(self.friction_coulomb_nm),
            _per_joint(self.friction_viscous_nms),
            self.friction_smoothing_rad_s,
        )

    @property
    def compensates_friction(self) -> bool:
        return self.allocation_settings().compensates


def _per_joint(v: float | list[float]) -> tuple[float, ...]:
    return tuple(float(x) for x in (v if isinstance(v, list) else [v]))


@njit(cache=True)
def friction_compensation(tau, dq, coulomb, viscous, eps):
    """Add c tanh(dq / eps) + v dq to tau (N,) in place (coulomb, viscous: (N,))."""
    for k in range(tau.shape[0]):
        tau[k] += coulomb[k] * math.tanh(dq[k] / eps) + viscous[k] * dq[k]


@dataclass(frozen=True)
class AllocationSettings:
    """The allocation layer's configuration.

    Attributes:
        mode: "none" (send tau_c), "limits" (bounds = actuator limits), "sensed" (bounds from
            the joint torque sensors, see the module docstring).
        detect_nm: a joint that delivered less than commanded by more than this [N m] is taken
            as unable to deliver more (keep it above the sensor noise).
        recover_nm_per_s: rate [N m/s] at which a tightened capacity grows back to its limit.
        calibration_s / n_sigma / track_s: the sensors' calibration (module docstring);
            observed: calibration_s and n_sigma are the fault estimator's noise calibration.
        window_s / isolation_margin / baseline_s: the observed mode's fault estimator
            (coopmanip.control.fault_observer); also the fused mode's.
        observer_gain_per_s: the fused mode's per-joint momentum residual's gain K [1/s]
            (coopmanip.control.joint_residual).
        friction_frac: the fused mode's friction allowance: the Coulomb friction a joint may
            have, as a fraction of its effort limit (:func:`friction_allowance`).
        friction_coulomb_nm / friction_viscous_nms / friction_smoothing_rad_s: the friction
            compensation added to the controller's command before the allocation, c tanh(dq /
            eps) + v dq per joint at the measured rates (one value: every joint).
    """

    mode: str = "none"
    detect_nm: float = 0.02
    recover_nm_per_s: float = 10.0
    calibration_s: float = 0.5
    n_sigma: float = 6.0
    track_s: float = 5.0
    window_s: float = 0.01
    isolation_margin: float = 3.0
    baseline_s: float = 0.0
    observer_gain_per_s: float = 200.0
    friction_frac: float = 0.02
    friction_coulomb_nm: tuple[float, ...] = (0.0,)
    friction_viscous_nms: tuple[float, ...] = (0.0,)
    friction_smoothing_rad_s: float = 0.05

    @property
    def compensates(self) -> bool:
        """Whether the friction compensation is on (a coefficient not zero)."""
        return any(v != 0 for v in (*self.friction_coulomb_nm, *self.friction_viscous_nms))

    def friction(self, N: int) -> tuple[Array, Array]:
        """(c, v) per joint for a team of N joints; ConfigError when a list is not N long."""
        out = []
        for name, vals in (("friction_coulomb_nm", self.friction_coulomb_nm),
                           ("friction_viscous_nms", self.friction_viscous_nms)):  # fmt: skip
            if len(vals) not in (1, N):
                raise ConfigError(
                    f"controller.{name}", list(vals), f"one value or one per joint ({N})"
                )
            a = np.full(N, vals[0]) if len(vals) == 1 else np.asarray(vals, float)
            if not np.all(np.isfinite(a)):
                raise ConfigError(f"controller.{name}", list(vals), "finite values")
            out.append(a)
        return out[0], out[1]

    def __post_init__(self) -> None:
        if self.mode not in ALLOCATION_MODES:
            raise ConfigError("controller.allocation", self.mode, f"one of {ALLOCATION_MODES}")
        if not (np.isfinite(self.detect_nm) and self.detect_nm >= 0):
            raise ConfigError(
                "controller.allocation_detect_nm", self.detect_nm, "a finite torque >= 0 [N m]"
            )
        if not (np.isfinite(self.recover_nm_per_s) and self.recover_nm_per_s > 0):
            raise ConfigError(
                "controller.allocation_recover_nm_per_s",
                self.recover_nm_per_s,
                "a finite rate > 0 [N m/s]",
            )
        for name in ("calibration_s", "n_sigma", "track_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"controller.allocation_{name}", v, "a finite value >= 0")
        if not (np.isfinite(self.window_s) and 0 < self.window_s <= 1):
            raise ConfigError(
                "controller.allocation_window_s", self.window_s, "0 < window <= 1 [s]"
            )
        if not (np.isfinite(self.baseline_s) and 0 <= self.baseline_s <= 10):
            raise ConfigError(
                "controller.allocation_baseline_s", self.baseline_s, "0 <= value <= 10 [s]"
            )
        if not (np.isfinite(self.observer_gain_per_s) and 0 < self.observer_gain_per_s <= 1e4):
            raise ConfigError(
                "controller.allocation_observer_gain_per_s",
                self.observer_gain_per_s,
                "0 < gain <= 1e4 [1/s]",
            )
        if not (np.isfinite(self.friction_frac) and 0 <= self.friction_frac <= 0.2):
            raise ConfigError(
                "controller.allocation_friction_frac", self.friction_frac, "0 <= value <= 0.2"
            )
        if not (np.isfinite(self.isolation_margin) and self.isolation_margin >= 1):
            raise ConfigError(
                "controller.allocation_isolation_margin",
                self.isolation_margin,
                "a finite ratio >= 1",
            )


@njit(cache=True)
def allocation_columns(offs):
    """How many freedoms the allocation QP has for arms with column offsets offs (n+1,):
    6(n-1) internal wrenches and, per redundant arm, n_i - 6 null-space torques."""
    n = offs.shape[0] - 1
    k = 6 * (n - 1)
    for i in range(n):
        k += max(offs[i + 1] - offs[i] - 6, 0)
    return k


@njit(cache=True)
def allocation_map(J, B, offs, r):
    """D = [J^T N_G, Z], (N, allocation_columns(offs)): the joint torques of the internal
    wrenches (internal_torque_map) and, for each redundant arm i, an orthonormal basis Z_i
    (n_i, n_i - 6) of its null-space torques, the range of N_i^T = I - J_i^T Jbar_i^T (theory
    §14; Jbar_i^T Z_i = 0, so A Z = 0: the load and the grasp wrenches do not see them, the
    arm's self-motion does, and the posture task of coopmanip.control.rigid_grasp pulls it
    back). In the QP each column costs the joint-torque change it makes, weighted by
    1 / limit^2, and a null-space column NULL_SPACE_COST times more (solve_allocation's
    ``internal``). With 6-DoF arms, D = internal_torque_map(J, offs, r)."""
    n = r.shape[0]
    N = J.shape[1]
    Dint = internal_torque_map(J, offs, r)
    k = allocation_columns(offs)
    if k == Dint.shape[1]:
        return Dint
    D = np.zeros((N, k))
    D[:, : Dint.shape[1]] = Dint
    c = Dint.shape[1]
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        m = a1 - a0
        if m <= 6:
            continue
        Ji = J[6 * i : 6 * i + 6, a0:a1]
        Jbar, _ = consistent_inverse(Ji, B[a0:a1, a0:a1])
        NT = np.eye(m) - mm(np.ascontiguousarray(Ji.T), np.ascontiguousarray(Jbar.T))
        got = 0
        while got < m - 6:  # Gram-Schmidt on N^T's columns, the largest remaining first
            best, bj = -1.0, 0
            for j in range(m):
                v = NT[:, j]
                nv = np.sqrt(np.sum(v * v))
                if nv > best:
                    best, bj = nv, j
            v = NT[:, bj] / best
            D[a0:a1, c + got] = v
            for j in range(m):  # remove v from every column
                NT[:, j] -= v * np.dot(v, NT[:, j])
            got += 1
        c += m - 6
    return D


@njit(cache=True)
def internal_torque_map(J, offs, r):
    """D = J^T N_G, (N, 6(n-1)), with N_G of :func:`coopmanip.model.rigid_chain.
    internal_wrench_basis` (column block j-1: h_j = e, h_1 = -G_1^-1 G_j e), block by block.

    J (6n, N) stacked grasp Jacobians; offs (n+1,) arm column offsets; r (n, 3)."""
    n = r.shape[0]
    N = J.shape[1]
    D = np.zeros((N, 6 * (n - 1)))
    a0, a1 = offs[0], offs[1]
    for j in range(1, n):
        c = 6 * (j - 1)
        # -G_1^-1 G_j = -[[I, 0], [S(r_j - r_1), I]]
        d = r[j] - r[0]
        S = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
        b0, b1 = offs[j], offs[j + 1]
        for col in range(a0, a1):  # arm 1's rows of D: J_1^T (-G_1^-1 G_j)
            for e in range(6):
                acc = -J[e, col]
                if e < 3:
                    for m in range(3):
                        acc -= J[3 + m, col] * S[m, e]
                D[col, c + e] = acc
        for col in range(b0, b1):  # arm j's rows: J_j^T
            for e in range(6):
                D[col, c + e] = J[6 * j + e, col]
    return D


ACONST_HEAD = 12  # the layer's constants before the limits: mode, detect, recover, calibration
#                 steps, n_sigma, track_s, friction smoothing (0: no compensation), the fault
#                 estimator's window [steps], isolation margin and baseline [steps], the joint
#                 residual's gain, its friction allowance (AllocatedController.
#                 compiled_allocation); after the limits: Coulomb (N), viscous (N)

# The actuators' responses the layer chooses among (module docstring): a delay of whole control
# periods and a first-order lag, every pair of these; index 0 is the ideal actuator.
RESPONSE_DELAYS = np.array([0, 1, 2, 3], np.int64)
RESPONSE_LAGS_S = np.array([0.0, 0.0005, 0.001, 0.002, 0.004])
RESPONSES = RESPONSE_DELAYS.shape[0] * RESPONSE_LAGS_S.shape[0]  # P candidate responses
HISTORY = int(RESPONSE_DELAYS.max()) + 1  # D commands kept (newest first)
RESPONSE_MEMORY_S = 1.0  # time constant of each response's mean squared prediction error
CALIBRATION_SETTLE = 0.2  # the first fifth of the calibration is the motors' settling, left out
RESPONSE_CONSISTENT = 2.0  # a response whose error is within this factor of the best's is kept


def calibration_steps(settings: AllocationSettings, control_period_s: float) -> int:
    """How many control periods the sensors' calibration takes."""
    return int(round(settings.calibration_s / control_period_s))


def window_steps(settings: AllocationSettings, control_period_s: float) -> int:
    """How many samples the fault estimator's window holds (at least 1)."""
    return max(1, int(round(settings.window_s / control_period_s)))


@njit(cache=True)
def layer_state_size(N, W):
    """The layer's state after capacity, last sent and its flag: the sensed mode's sensor state
    (the fused mode's, on its virtual sensors), the observed mode's fault estimator
    (coopmanip.control.fault_observer), and the fused mode's (fused_state_size)."""
    return sensor_state_size(N) + observer_state_size(N, W) + fused_state_size(N)


@njit(cache=True)
def layer_views(state, N, W):
    """(sensor state, fault estimator state, fused state): views of the layer's state."""
    a = sensor_state_size(N)
    b = a + observer_state_size(N, W)
    return state[:a], state[a:b], state[b:]


@njit(cache=True)
def accommodate(tau, f, limit):
    """The command of a joint that adds f to what it is sent: tau - f, within +-limit."""
    return min(limit, max(-limit, tau - f))


@njit(cache=True)
def observe_capacity(capacity, limits, obs, W, A, Mt, bt, v_L, sent_prev, M, detect, rate, dt,
                     calib_steps, n_sigma, margin, baseline_steps, fault):  # fmt: skip
    """The observed mode's step (module docstring of coopmanip.control.fault_observer):
    advance the fault estimator ``obs`` with this step's rigid-chain terms A, M_t, b_t and
    twist v_L (M: the load's inertia, for the metric), then the capacities (N,) in place. A
    fault that bounds the isolated joint: its capacity is |d^| while it delivers short of what
    it was sent by more than the threshold, and grows back otherwise; a fault that adds a
    torque: the capacity stays at the limit and the caller cancels f^ from the command
    (accommodation). Every other bound grows back toward its limit at ``rate``. The hypothesis
    is released when the bound is back at its limit, or when an added torque has gone (|f^|
    within the threshold). fault (N,) gets f^ over the last period at the isolated joint (it
    delivered sent + f^), 0 elsewhere. Returns (the isolated joint or -1, whether to cancel
    fault from the command)."""
    settle = math.floor(CALIBRATION_SETTLE * calib_steps)
    k, d_hat, thr, f_hat, adds = observe_faults(obs, W, A, Mt, bt, v_L, sent_prev,
                                                load_weights(M), dt, calib_steps, settle,
                                                n_sigma, detect, margin,
                                                baseline_steps)  # fmt: skip
    fault[:] = 0.0
    for j in range(capacity.shape[0]):
        if j != k:
            capacity[j] = min(limits[j], capacity[j] + rate * dt)
    if k < 0:
        return -1, False
    fault[k] = f_hat
    if adds:
        capacity[k] = limits[k]  # (a bound set before the fault was found to add torque)
        if abs(f_hat) <= thr:
            release(obs)
            fault[k] = 0.0
            return -1, False
        return k, True
    if abs(sent_prev[k]) - abs(d_hat) > thr:
        capacity[k] = min(abs(d_hat), limits[k])
    else:
        capacity[k] = min(limits[k], capacity[k] + rate * dt)
        if capacity[k] >= limits[k]:
            release(obs)
    return k, False


RESIDUAL_TRACK_S = 0.2  # fused mode: the time constant of the residual test's offset tracking
#   (the sensed mode's track_s follows a torque sensor's drift, 5 s; the residual's offset is the
#   model's error at the joint, which changes with the configuration: measured on lab arms, the
#   paper's path, 0.65-1.6 N m on wrist joints within seconds, which 5 s let grow into false
#   alarms and 0.2 s follows; a fault is a step, outside the band, and teaches nothing)
STICK_RAD_S = 0.02  # fused mode: below this rate [rad/s] a joint's Coulomb friction is taken as
#                    sticking (anywhere within +-F). Measured on lab arms (MuJoCo frictionloss,
#                    the trio's shoulder reversing): the residual moves from -F to +F while the
#                    rate crosses +-0.015 rad/s; the rate noise is 3e-3 rad/s (theory §12)


FRICTION_LEARN_S = 3 * RESIDUAL_TRACK_S  # fused mode: a stick's cycle ends this long after the
#                   joint slides again (the allowance then down to 5 %)
FRICTION_LEARN_MARGIN = 2.0  # the learned allowance: this many times the largest deviation a
#                   healthy joint's residual showed over a stick's cycle (a stop without a
#                   reversal moves it by less than 2F)


@njit(cache=True)
def friction_allowance(fric, limits, dq, frac, dt, allow):
    """The fused mode's allowance (N,) for Coulomb friction in the residual's test, in place.

    The residual sees the net torque a joint delivers, so a joint's Coulomb friction -F sign(dq)
    is part of it; the test's tracked offset (time constant RESIDUAL_TRACK_S) holds it while the
    joint slides one way, and when the joint sticks or reverses the residual moves by up to 2F
    (measured on the lab arms: 2.5 N m at a Jaco2 shoulder, its F 1.2 N m, a false alarm),
    which the offset then follows within a few RESIDUAL_TRACK_S. The allowance is A while
    |dq| < STICK_RAD_S and decays as the offset's tracking does, A exp(-s / RESIDUAL_TRACK_S),
    s the time the joint has slid since. A = 2F with F bounded by frac x the effort limit
    until :func:`learn_friction` has seen one stick's cycle of the joint healthy, then the
    smaller of that and what it learned (on exact arms ~0: the prior's 2F would hide a bias of
    a few N m at a reversal, measured). fric (3N): s, the cycle's largest deviation (-1: no
    cycle being watched), the learned allowance (-1: none yet). frac = 0: no allowance."""
    N = limits.shape[0]
    slid = fric[:N]
    peak = fric[N : 2 * N]
    learned = fric[2 * N : 3 * N]
    for j in range(N):
        if abs(dq[j]) < STICK_RAD_S:
            if slid[j] > 0.0 and peak[j] < 0.0:
                peak[j] = 0.0  # a new stick: watch its cycle
            slid[j] = 0.0
        else:
            slid[j] += dt
        a = 2.0 * frac * limits[j]
        if learned[j] >= 0.0:
            a = min(a, learned[j])
        allow[j] = a * math.exp(-slid[j] / RESIDUAL_TRACK_S)


@njit(cache=True)
def learn_friction(fric, dev, healthy):
    """Learn each joint's friction allowance (friction_allowance's fric, in place) from its
    residual's deviations dev (N,) over a stick's cycle (from the stick to FRICTION_LEARN_S of
    sliding after it): FRICTION_LEARN_MARGIN x the largest |dev|, the largest over the cycles
    seen. A cycle in which the joint is not healthy (N,: calibrated, at its limit, not held,
    isolated or struck) teaches nothing (a fault must not teach the allowance)."""
    N = dev.shape[0]
    slid = fric[:N]
    peak = fric[N : 2 * N]
    learned = fric[2 * N : 3 * N]
    for j in range(N):
        if peak[j] < 0.0:
            continue
        if not healthy[j]:
            peak[j] = -1.0
        elif slid[j] < FRICTION_LEARN_S:
            peak[j] = max(peak[j], abs(dev[j]))
        else:
            learned[j] = max(learned[j], FRICTION_LEARN_MARGIN * peak[j])
            peak[j] = -1.0


STRUCK_MARGIN = 10.0  # fused mode: the second-best single joint must leave this many times the
#                     squares the best leaves unexplained for one joint to explain an arm's
#                     residual (struck_arms). Measured (N m^2 ratio, while two or more joints
#                     are outside their bands): the paper's collision 1.3-3.2 over its first
#                     6 ms; a dead shoulder on lab arms 56-640 before its bound (its neighbours
#                     moved by the model's error); the estimator's 3 took the collision for
#                     joint 1's fault 6 ms into it


@njit(cache=True)
def struck_arms(struck, dev, thr, margin, busy):
    """Which arms an external force acts on, in place: struck (N,) 1 for each joint of an arm
    (6 joints each) when two or more of its joints' residual deviations dev (N,) lie outside
    their thresholds thr (N,) at once, no one joint explains them and no joint of the arm is
    busy (N,: bounded, isolated or accommodated), until none lies outside (0 then; a
    collision's residual comes to look more like one joint's as it goes on: the paper's
    collision, the ratio below from 1.1 at its onset to 10 after 30 ms, as joint 1's grows).
    A joint fault is one joint's: the residual is per joint, from the
    measured wrist wrench, so the others stay inside but for the model's error times the
    accelerations the fault brings; a force on the arm's links acts through J_c^T F on every
    joint up to the contact (the paper's collision: -130, -90, +29 N m on joints 1-3 within
    2 ms, measured), which neither test may take for one joint's fault. "Explains" is the
    load-space estimator's isolation test on the arm's deviations in N m: the best single
    joint leaves the others' squares unexplained, the second best ``margin`` times that or
    more (STRUCK_MARGIN; in units of the thresholds, which differ a hundredfold between a
    joint whose friction allowance is on and one whose is not, the collision looked like one
    joint's, measured). Why busy: once a joint is bounded, the allocation moves
    its torque onto its neighbours, whose deviations (the lab arms' lag and model error) then
    outgrow the bounded joint's own (measured on lab arms, a dead Jaco2 shoulder: the arm
    struck two periods after each bound, the bound released, the fault found again, every
    10 ms). A force on a link whose Jacobian has one non-zero row (the first link) is a joint
    fault to any measurement of the joints."""
    for a in range(dev.shape[0] // 6):
        out = 0
        free = True
        total = 0.0
        best = 0.0
        second = 0.0
        for j in range(6 * a, 6 * a + 6):
            e = dev[j] * dev[j]
            total += e
            if e > best:
                second = best
                best = e
            elif e > second:
                second = e
            if abs(dev[j]) > thr[j]:
                out += 1
            if busy[j]:
                free = False
        isolated = total - second >= margin * (total - best)
        was = struck[6 * a] != 0.0
        if (out >= 2 and free and not isolated) or (out > 0 and was):
            for j in range(6 * a, 6 * a + 6):
                struck[j] = 1.0
        else:
            for j in range(6 * a, 6 * a + 6):
                struck[j] = 0.0


CONFIRM = 3  # fused mode: periods a joint's residual must show a shortfall (the estimator not
#             isolating it) before its bound is used (the estimator's own, on the load's motion,
#             comes first: measured, a bound from the residual one period after the onset moves
#             the team's torques before the estimator's window has seen the fault alone)


@njit(cache=True)
def fused_state_size(N):
    """The fused mode's own state: the estimator's capacities (N), the residual test's
    capacities (N), each joint's count of short periods (N; CONFIRM + 1: confirmed) and of
    periods delivering more than expected (N), the friction allowance's state (3N,
    friction_allowance), whether each joint's arm is struck (N, struck_arms), the joint the
    residual accommodates + 1 (0: none), the joint residual (coopmanip.control.joint_residual,
    sized for 6n = N: 6-DoF arms)."""
    return 8 * N + 1 + joint_residual_state_size(N, N)


@njit(cache=True)
def fuse_capacity(capacity, limits, state, W, A, Mt, bt, v_L, sent_prev, M, B, b_R, J, dq, h,
                  detect, rate, dt, calib_steps, n_sigma, margin, baseline_steps, gain,
                  friction_frac, fault):  # fmt: skip
    """The fused mode's step: both estimators on one step's measurements.

    The joint residual (coopmanip.control.joint_residual, from the wrist wrenches h (6n,) and B,
    b_R, J, dq) gives each joint's delivered torque, which the sensed mode's test
    (:func:`update_capacity`: calibration of its offset and noise, the candidate actuator
    responses, the threshold; its offset tracked with RESIDUAL_TRACK_S; the threshold widened by
    :func:`friction_allowance` where a joint's friction may have moved) reads as a torque
    sensor, with its own capacities; the load-space estimator (:func:`observe_capacity`) runs
    beside it with its own. The estimator decides first: the joint it isolates takes its bound,
    or its accommodation (a torque the joint adds cancelled from the command, the joint at its
    limit; a joint both have found, not accommodated, takes the tighter bound). A joint the
    residual's test finds short CONFIRM periods running, the estimator not isolating it, is
    confirmed: its bound is then the smaller of the two until the residual's is back at the
    limit (what the estimator cannot isolate: two hypotheses alike, a fault with no effect on
    the load). fault (N,) gets f^: for the isolated joint the estimator's while the residual's
    filter settles (its window's least squares is exact for a step from the onset on; the
    residual follows through a low-pass, 5/K to 1 %), then the residual's (what the joint
    delivered less what it was expected to: per joint, not through the load); the residual's for
    every confirmed joint; 0 elsewhere. A joint that delivers more than expected along its
    command (beyond the test's threshold, not held short: a torque added, which the estimator
    does not test) or the other sign than its command (a bias larger than the command, which the
    estimator holds to a bound the joint delivers the opposite of), in the unfiltered residual
    5/K periods running, is accommodated by the residual (r^ cancelled from its command) until
    r^ is back inside the threshold. An arm with two or more joints outside their bands at once
    that no one joint explains is taken as struck (:func:`struck_arms`: an external force on
    its links, not a joint fault) until every one of its joints is back inside: no joint of it
    is bounded, accommodated or reported then, by either test. Returns (the joint to
    accommodate or -1, whether to), as observe_capacity."""
    N = capacity.shape[0]
    sens, obs, fused = layer_views(state, N, W)
    cap_o = fused[:N]
    cap_s = fused[N : 2 * N]
    hold = fused[2 * N : 3 * N]
    excess = fused[3 * N : 4 * N]
    fric = fused[4 * N : 7 * N]
    struck = fused[7 * N : 8 * N]
    acc = fused[8 * N : 8 * N + 1]
    jr = fused[8 * N + 1 :]
    if jr[jr.shape[0] - 1] == 0.0:  # first step: both tests' capacities start at the limits
        cap_o[:] = limits
        cap_s[:] = limits
        fric[2 * N : 3 * N] = -1.0  # (no friction learned yet; the start, at rest, is a stick)
    prev = capacity.copy()  # the bounds of the last step
    delivered = np.zeros(N)
    raw = np.zeros(N)
    ok = advance_joint_residual(jr, B, b_R, J, dq, h, sent_prev, dt, gain, delivered, raw)
    k, cancel = observe_capacity(cap_o, limits, obs, W, A, Mt, bt, v_L, sent_prev, M, detect,
                                 rate, dt, calib_steps, n_sigma, margin, baseline_steps,
                                 fault)  # fmt: skip
    capacity[:] = cap_o
    if not ok:
        return k, cancel
    before = cap_s.copy()
    allow = np.empty(N)
    friction_allowance(fric, limits, dq, friction_frac, dt, allow)
    best = update_capacity(cap_s, limits, sent_prev, delivered, detect, rate, dt, 2, sens,
                           calib_steps, n_sigma, RESIDUAL_TRACK_S, allow)  # fmt: skip
    off, sig, count, _, pred, _, _ = _sensor_views(sens, N)
    calibrated = count[0] >= calib_steps
    settled = 5.0 / (gain * dt)  # periods for the residual's filter to settle within 1 %
    dev = delivered - off - pred[best]  # each joint's deviation from what it was expected to
    band = detect + n_sigma * sig + allow  # and the test's threshold
    if calibrated:
        busy = np.zeros(N, np.bool_)
        for j in range(N):
            busy[j] = prev[j] < limits[j] or j == k or acc[0] == j + 1
        struck_arms(struck, dev, band, STRUCK_MARGIN, busy)
    mine = -1  # the joint the residual accommodates (a torque added: more than expected)
    for j in range(N):
        if struck[j] != 0.0:  # an external force on the arm: no joint fault of it is reported
            hold[j] = 0.0
            excess[j] = 0.0
            if acc[0] == j + 1:
                acc[0] = 0.0
            continue
        short = cap_s[j] < min(limits[j], before[j] + rate * dt) - 1e-12
        if cap_s[j] >= limits[j]:
            hold[j] = 0.0
        elif hold[j] <= CONFIRM:
            hold[j] = hold[j] + 1.0 if short else 0.0
        r_j = dev[j]
        thr = band[j]
        if acc[0] == j + 1:  # accommodated: until the added torque is back inside the band
            if abs(r_j) <= thr:
                acc[0] = 0.0
                excess[j] = 0.0
            else:
                mine = j
                fault[j] = r_j
            continue
        # a torque added (what no dead or saturated joint delivers), in the unfiltered residual,
        # settled periods running: more than expected along the command, on a joint the
        # residual does not hold short (a shorter run took a lab arm's friction at a rate's
        # reversal for one, measured), or the other sign than the command (the filtered
        # residual lags a bound's jump and shows the other sign for a few 1/K, measured on a
        # dead joint; a bias larger than the command shows it for as long as it lasts, and the
        # estimator holds such a joint to a bound it delivers the opposite of, measured)
        e = pred[best, j]
        d_raw = sent_prev[j] + raw[j] - off[j]
        along = hold[j] == 0.0 and d_raw * e > 0 and abs(d_raw) > abs(e) + thr
        flipped = d_raw * e < 0 and abs(d_raw) > thr
        excess[j] = excess[j] + 1.0 if calibrated and (along or flipped) else 0.0
        if acc[0] == 0.0 and excess[j] >= settled and (k < 0 or (k == j and not cancel)):
            acc[0] = j + 1.0
            mine = j
            fault[j] = r_j
            continue
        if j == k:
            if calibrated and samples_since_onset(obs, N, W) >= settled:
                fault[j] = r_j
            if hold[j] > CONFIRM and not cancel:  # both found it: the tighter bound
                capacity[j] = min(cap_o[j], cap_s[j])
            continue
        if hold[j] > CONFIRM - 0.5 and calibrated:
            hold[j] = CONFIRM + 1.0
            capacity[j] = min(cap_o[j], cap_s[j])
            fault[j] = r_j
    if k >= 0 and struck[k] != 0.0:  # the estimator's joint is on a struck arm: no fault
        capacity[k] = limits[k]
        cap_o[k] = limits[k]
        fault[k] = 0.0
        release(obs)
        k, cancel = -1, False
    healthy = np.zeros(N, np.bool_)
    for j in range(N):
        healthy[j] = (calibrated and cap_s[j] >= limits[j] and capacity[j] >= limits[j]
                      and hold[j] == 0.0 and excess[j] == 0.0 and struck[j] == 0.0 and j != k
                      and j != mine)  # fmt: skip
    learn_friction(fric, dev, healthy)
    if k >= 0 and cancel and mine < 0:
        capacity[k] = limits[k]
        return k, cancel
    if mine >= 0:
        capacity[mine] = limits[mine]
        return mine, True
    return k, cancel


@njit(cache=True)
def sensor_state_size(N):
    """Size of the layer's sensor state (update_capacity's ``sens``) for N joints."""
    P, D = RESPONSES, HISTORY
    return 2 * N + 1 + D * N + P * N + P + 1


@njit(cache=True)
def _sensor_views(sens, N):
    """(offset o^ (N), noise std s^ (N), [samples], history (D, N) newest first, predictions
    (P, N), mean squared errors (P,), [initialised]): views of the sensor state."""
    P, D = RESPONSES, HISTORY
    o = 2 * N + 1
    hist = sens[o : o + D * N].reshape((D, N))
    o += D * N
    pred = sens[o : o + P * N].reshape((P, N))
    o += P * N
    return sens[:N], sens[N : 2 * N], sens[2 * N : 2 * N + 1], hist, pred, sens[o : o + P], \
        sens[o + P : o + P + 1]  # fmt: skip


@njit(cache=True)
def _advance_responses(hist, pred, sent_prev, dt):
    """Push the command just sent into the history and advance every candidate response's
    prediction of the torque delivered over the last period."""
    D = hist.shape[0]
    for d in range(D - 1, 0, -1):
        hist[d] = hist[d - 1]
    hist[0] = sent_prev
    L = RESPONSE_LAGS_S.shape[0]
    for p in range(pred.shape[0]):
        lag = RESPONSE_LAGS_S[p % L]
        a = 1.0 if lag == 0.0 else 1.0 - math.exp(-dt / lag)
        src = hist[RESPONSE_DELAYS[p // L]]
        for k in range(pred.shape[1]):
            pred[p, k] += a * (src[k] - pred[p, k])


@njit(cache=True)
def update_capacity(capacity, limits, sent_prev, sensed, detect, rate, dt, mode, sens,
                    calib_steps, n_sigma, track_s, allow):  # fmt: skip
    """Advance the per-joint capacity c (N,) and the layer's sensor state ``sens``
    (sensor_state_size(N): the sensors' offsets o^ and noise s^, the candidate actuator
    responses and their errors) in place (module docstring); return the index of the response
    in use (0: the ideal actuator).

    mode 1 (limits): c = limits. mode 2 (sensed): sent_prev (N,) is what the layer sent during
    the last period, sensed (N,) what the sensors measured over it; allow (N,) widens each
    joint's threshold (the fused mode's friction allowance; zeros for torque sensors)."""
    N = capacity.shape[0]
    if mode != 2:
        capacity[:] = limits
        return 0
    off, sig, count, hist, pred, err, init = _sensor_views(sens, N)
    if init[0] == 0.0:  # the first command stands in for the ones before it
        for d in range(hist.shape[0]):
            hist[d] = sent_prev
        for p in range(pred.shape[0]):
            pred[p] = sent_prev
        init[0] = 1.0
    _advance_responses(hist, pred, sent_prev, dt)
    c = count[0]
    if c < calib_steps:  # learning the sensors (Welford's running mean and variance)
        c += 1.0
        count[0] = c
        settle = math.floor(CALIBRATION_SETTLE * calib_steps)
        if c > settle:  # (the motors' first response to the first command left out)
            m = c - settle
            for k in range(N):
                r = sensed[k] - sent_prev[k]
                d = r - off[k]
                off[k] += d / m
                sig[k] += d * (r - off[k])
        if c >= calib_steps:
            for k in range(N):
                sig[k] = math.sqrt(sig[k] / max(c - settle - 1.0, 1.0))
        return 0
    best = 0  # the response that predicted the healthy joints best (ties: the simplest)
    for p in range(1, err.shape[0]):
        if err[p] < err[best]:
            best = p
    beta = dt / RESPONSE_MEMORY_S
    for k in range(N):
        signed = sensed[k] - off[k]
        delivered = abs(signed)
        expected = pred[best, k]
        # the shortfall to the least that any response the data has not ruled out expected
        # (the best one among them)
        short = math.inf
        for p in range(err.shape[0]):
            if err[p] <= RESPONSE_CONSISTENT * err[best]:
                short = min(short, abs(pred[p, k]) - delivered)
        threshold = detect + n_sigma * sig[k] + allow[k]
        if short > threshold:
            capacity[k] = min(delivered, limits[k])
        else:
            capacity[k] = min(limits[k], capacity[k] + rate * dt)
        # a healthy joint whose residual is within the band teaches the offset and the
        # responses (a fault below the threshold must not teach the layer to expect it)
        if capacity[k] >= limits[k] and abs(signed - expected) <= threshold:
            if track_s > 0:
                off[k] += (dt / track_s) * (signed - expected)
            for p in range(err.shape[0]):
                e = signed - pred[p, k]
                err[p] += beta * (e * e - err[p]) / N
    return best


@njit(cache=True)
def breaks_bounds(tau, capacity):
    """True when some |tau_k| exceeds its capacity."""
    for k in range(tau.shape[0]):
        if abs(tau[k]) > capacity[k]:
            return True
    return False


@njit(cache=True)
def allocation_hessian(D, limits, internal, H):
    """The allocation QP's cost, written into H (m, m): D^T W D + 1e-12 I with W =
    diag(1 / max(limit, 1e-9)^2), and the diagonal of each column from ``internal`` on (the
    null-space torques of allocation_map) NULL_SPACE_COST times more on top. One form, used
    by solve_allocation and by the compiled loop's allocation step."""
    N, m = D.shape
    w = np.empty(N)
    for i in range(N):
        li = max(limits[i], 1e-9)
        w[i] = 1.0 / (li * li)
    for a in range(m):
        for b in range(a, m):
            acc = 0.0
            for i in range(N):
                acc += D[i, a] * w[i] * D[i, b]
            H[a, b] = acc
            H[b, a] = acc
        H[a, a] += 1e-12
    for a in range(internal, m):
        H[a, a] += NULL_SPACE_COST * H[a, a]


@dataclass(frozen=True)
class AllocationResult:
    """One allocation. tau (N,): what is sent; z (6(n-1),): the internal-wrench coordinates
    (D z the torque change, N_G z the internal wrench it adds); status: 0 nothing needed,
    1 corrected inside the bounds, 2 infeasible (least violation); slack_nm: the largest bound
    violation of tau [N m] (0 unless status 2)."""

    tau: Array
    z: Array
    status: int
    slack_nm: float


def solve_allocation(
    tau_c: Array, D: Array, lo: Array, hi: Array, limits: Array, internal: int | None = None
) -> AllocationResult:
    """The allocation QP of the module docstring for the command tau_c (N,), D (N, m), bounds
    lo, hi (N,), limits (N,) (the weights W = diag(1/limit^2)). Never raises on infeasibility.
    internal: how many of D's columns are internal wrenches (allocation_map: the rest are
    null-space torques, which cost NULL_SPACE_COST more); None: all of them."""
    N, m = D.shape
    w = 1.0 / np.maximum(np.asarray(limits, float), 1e-9) ** 2
    D = np.ascontiguousarray(D, dtype=float)
    H = np.empty((m, m))
    allocation_hessian(D, np.asarray(limits, float), m if internal is None else internal, H)
    upper, lower = hi - tau_c, lo - tau_c
    z, _, flag, _ = daqp.solve(H, np.zeros(m), D, upper, lower)
    if flag in DAQP_OPTIMAL:
        # feasible: inside the bounds to DAQP's primal tolerance (~1e-15 N m here)
        # (D z by linalg.mv, as the compiled loop's allocation step: both round alike)
        z = np.asarray(z, float)
        return AllocationResult(tau_c + mv(D, z), z, STATUS_CORRECTED, 0.0)
    # infeasible: least violation, variables [z; s]
    Hf = np.zeros((m + N, m + N))
    Hf[:m, :m] = LEAST_VIOLATION_REG * H
    Hf[m:, m:] = np.diag(w)
    Hf[m:, m:] += 1e-12 * np.eye(N)
    Af = np.hstack([D, -np.eye(N)])
    x, _, flag2, _ = daqp.solve(Hf, np.zeros(m + N), Af, upper, lower)
    if flag2 not in DAQP_OPTIMAL:  # cannot happen for this always-feasible QP; be safe
        x = np.zeros(m + N)
    z = np.asarray(x[:m], float)
    tau = tau_c + mv(D, z)
    slack = float(max(0.0, np.max(tau - hi), np.max(lo - tau)))
    return AllocationResult(tau, z, STATUS_LEAST_VIOLATION, slack)


@dataclass(frozen=True)
class AllocationStep:
    """What the layer did at one control step (carried by the Command).

    tau_c (N,): the controller's command; lo, hi (N,): the bounds in force; status, slack_nm
    as AllocationResult; h_int_cmd (6n,): the commanded internal wrench P_G h_c + N_G z;
    fault_estimate (N,): the observed mode's estimate f^ of the isolated joint's fault over the
    last period (it delivered what was sent + f^), the fused mode's of every bounded or
    accommodated joint; zeros elsewhere and in the other modes."""

    tau_c: Array
    lo: Array
    hi: Array
    status: int
    slack_nm: float
    h_int_cmd: Array
    fault_estimate: Array


class AllocatedController(Controller):
    """Any controller followed by the allocation layer (module docstring), itself a
    :class:`~coopmanip.control.base.Controller`: the command's tau is replaced by the allocated
    torque and :attr:`Command.allocation` filled. ``evaluate`` advances the layer's bound state
    (the loops call it once per control step). Its compiled form is the inner controller's,
    with the layer's constants (:meth:`compiled_allocation`) for the compiled loop's own
    allocation step.

    Args:
        inner: the controller (the framework's cases, the baselines, ...).
        settings: AllocationSettings (mode "none" passes tau_c through, logging the bounds).
        control_period_s: the period at which evaluate is called (the capacity's clock).
    """

    kind = "allocated"

    def __init__(
        self, inner: Controller, settings: AllocationSettings, control_period_s: float
    ) -> None:
        self.inner = inner
        self.settings = settings
        self.team: TeamModel = inner.team
        self.reference = inner.reference
        self.adaptive = inner.adaptive
        self.lyapunov_includes_dq = inner.lyapunov_includes_dq
        self.integrates_error = inner.integrates_error
        self.control_period_s = float(control_period_s)
        self.limits = self.team.torque_limits
        self.capacity: Array = self.limits.copy()
        self.sent_prev: Array | None = None
        self.calib_steps = calibration_steps(settings, self.control_period_s)
        self.window = window_steps(settings, self.control_period_s)
        self.baseline_steps = int(round(settings.baseline_s / self.control_period_s))
        self.coulomb, self.viscous = settings.friction(self.team.N)
        self.compensates = settings.compensates
        self.sensors: Array = np.zeros(layer_state_size(self.team.N, self.window))
        if settings.mode in ("observed", "fused") and any(
            sl.stop - sl.start != 6 for sl in self.team.arm_slices
        ):
            raise ConfigError(
                "controller.allocation",
                settings.mode,
                "a team of 6-DoF arms (the fault estimator works on the rigid chain, theory §11)",
            )

    # -- the wrapped controller's interface --------------------------------------------
    @property
    def internal(self) -> ControllerInternal:  # type: ignore[override]
        return self.inner.internal

    @internal.setter
    def internal(self, value: ControllerInternal) -> None:
        self.inner.internal = value

    @property
    def name(self) -> str:
        return f"{self.inner.name}+{self.settings.mode}"

    @property
    def integral_size(self) -> int:
        return self.inner.integral_size

    def initial_internal(self) -> ControllerInternal:
        return self.inner.initial_internal()

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        return self.inner.estimate_groups()

    def start(self, s: TeamState) -> None:
        self.inner.start(s)

    def compiled_law(self) -> CompiledLaw | None:
        return self.inner.compiled_law()

    def no_compiled_form(self) -> str:
        return self.inner.no_compiled_form()

    def compiled_allocation(self) -> tuple[list[float], Array | None, Array | None]:
        st = self.settings
        head = [float(self.mode_code), st.detect_nm, st.recover_nm_per_s]
        head += [float(self.calib_steps), st.n_sigma, st.track_s]
        head += [st.friction_smoothing_rad_s if self.compensates else 0.0]
        head += [float(self.window), st.isolation_margin, float(self.baseline_steps)]
        head += [st.observer_gain_per_s, st.friction_frac]
        return head, self.capacity, self.sensors

    def compiled_friction(self) -> tuple[Array, Array]:
        return self.coulomb, self.viscous

    def store_compiled_allocation(
        self, capacity: Array, sent_prev: Array | None, sensors: Array
    ) -> None:
        self.capacity = capacity
        self.sent_prev = sent_prev
        self.sensors = sensors

    def reset(self) -> None:
        self.inner.reset()
        self.reset_allocation()

    def reset_allocation(self) -> None:
        self.capacity = self.limits.copy()
        self.sent_prev = None
        self.sensors = np.zeros(layer_state_size(self.team.N, self.window))

    @property
    def mode_code(self) -> int:
        return MODE_CODES[self.settings.mode]

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Any, Array, Array]:
        if q is None:
            q = self.team.update(s)
        cmd, de_I, du = self.inner.evaluate(s, t, internal, q)
        tau_c = np.asarray(cmd.tau, float).copy()
        if self.compensates:
            st = self.settings
            friction_compensation(tau_c, s.dq, self.coulomb, self.viscous,
                                  st.friction_smoothing_rad_s)  # fmt: skip
        mode = self.mode_code
        N = self.team.N
        fault = np.zeros(N)
        tau_in = tau_c.copy()  # what the allocation starts from (tau_c: logged as commanded)
        if mode in (3, 4):
            st = self.settings
            A, Mt, bt = rigid_chain_terms(self.team.arm_offsets, q.M, q.b_L, q.G, q.J, q.dJ,
                                          q.B, q.b_R, q.r, s.v_L, s.dq)  # fmt: skip
            sent = np.zeros(N) if self.sent_prev is None else self.sent_prev
            if mode == 3:
                k, cancel = observe_capacity(
                    self.capacity, self.limits, layer_views(self.sensors, N, self.window)[1],
                    self.window, A, Mt, bt, s.v_L, sent, q.M, st.detect_nm,
                    st.recover_nm_per_s, self.control_period_s, self.calib_steps, st.n_sigma,
                    st.isolation_margin, self.baseline_steps, fault,
                )  # fmt: skip
            else:
                if s.h_sensed is None:
                    raise ConfigError(
                        "controller.allocation",
                        "fused",
                        "needs wrist force/torque sensors (plant.wrist_force_torque: true)",
                    )
                k, cancel = fuse_capacity(
                    self.capacity, self.limits, self.sensors, self.window, A, Mt, bt, s.v_L,
                    sent, q.M, q.B, q.b_R, q.J, s.dq, s.h_sensed, st.detect_nm,
                    st.recover_nm_per_s, self.control_period_s, self.calib_steps, st.n_sigma,
                    st.isolation_margin, self.baseline_steps, st.observer_gain_per_s,
                    st.friction_frac, fault,
                )  # fmt: skip
            if cancel:  # accommodation: the added torque cancelled, within the joint's limit
                tau_in[k] = accommodate(tau_in[k], fault[k], self.limits[k])
        elif mode == 2:
            if s.tau_sensed is None:
                raise ConfigError(
                    "controller.allocation",
                    "sensed",
                    "needs joint torque sensing from the plant (the MuJoCo plant has it)",
                )
            if self.sent_prev is not None:
                st = self.settings
                update_capacity(
                    self.capacity, self.limits, self.sent_prev, s.tau_sensed,
                    st.detect_nm, st.recover_nm_per_s, self.control_period_s, mode,
                    layer_views(self.sensors, N, self.window)[0], self.calib_steps, st.n_sigma,
                    st.track_s, np.zeros(N),
                )  # fmt: skip
        elif mode == 1:
            self.capacity[:] = self.limits
        h_int = cmd.h_c - q.G_pinv @ (q.G @ cmd.h_c)  # P_G h_c
        if mode != 0 and breaks_bounds(tau_in, self.capacity):
            D = allocation_map(q.J, q.B, self.team.arm_offsets, q.r)
            res = solve_allocation(
                tau_in, D, -self.capacity, self.capacity, self.limits, 6 * (self.team.n - 1)
            )
            h_int = h_int + internal_wrench_basis(q.r) @ res.z[: 6 * (self.team.n - 1)]
            tau, status, slack = res.tau, res.status, res.slack_nm
        else:
            tau, status, slack = tau_in, STATUS_NONE, 0.0
        if status == STATUS_LEAST_VIOLATION:  # no wind-up (module docstring)
            de_I = np.zeros_like(de_I)
            du = np.zeros_like(du)
        self.sent_prev = tau.copy()
        cmd.tau = tau
        cmd.u_c = np.concatenate([cmd.h_c, tau])
        cmd.allocation = AllocationStep(
            tau_c, -self.capacity.copy(), self.capacity.copy(), status, slack, h_int, fault
        )
        return cmd, de_I, du


# The compiled loop's view of "no layer": mode 0 with the ACONST_HEAD layout's neutral values (a
# window of 1 sample, which the state's layout needs).
NO_LAYER_HEAD = [0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0]


def compiled_layer(
    controller: Controller,
) -> tuple[list[float], Array | None, Array | None, Array, Array]:
    """The allocation layer's part of the compiled loop for any controller: (the ACONST_HEAD
    constants, capacity (N,) or None, the layer's state or None, the friction compensation's
    Coulomb and viscous coefficients (N,)); an AllocatedController's own, for any other
    controller no layer (NO_LAYER_HEAD, no compensation). The layer is this module's: a
    controller kind knows nothing of it."""
    if isinstance(controller, AllocatedController):
        head, cap, state = controller.compiled_allocation()
        coulomb, viscous = controller.compiled_friction()
        return head, cap, state, coulomb, viscous
    N = controller.team.N
    return list(NO_LAYER_HEAD), None, None, np.zeros(N), np.zeros(N)


def store_compiled_layer(
    controller: Controller, capacity: Array, sent_prev: Array | None, state: Array
) -> None:
    """Hand the layer's state back at the end of a compiled run (a controller without a layer
    keeps nothing)."""
    if isinstance(controller, AllocatedController):
        controller.store_compiled_allocation(capacity, sent_prev, state)
