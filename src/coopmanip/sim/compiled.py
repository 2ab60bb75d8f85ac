"""The compiled closed loop: the loop of :func:`coopmanip.sim.runner.run_closed_loop`, with
everything between MuJoCo's step and Pinocchio's algorithms in two compiled calls per step.

Per control step k (t_k = k T_c), the same sequence as the Python loop:

1. Pinocchio, at the measured joint state (views of MuJoCo's qpos/qvel, no copies; off exact
   arms, coopmanip.plant.realism, copies through the encoders and rate sensors, measured by
   the previous step's after_step):
   computeJointJacobiansTimeVariation, crba, nonLinearEffects (three C++ calls; results are
   read in place through :meth:`~coopmanip.model.team.TeamModel.compiled_views`).
2. :func:`control_step` (one compiled call): measurement (quaternion -> roll-pitch-yaw, world
   twist), the grasp-frame Jacobians J, dJ (LOCAL_WORLD_ALIGNED) from Pinocchio's world-frame
   joint Jacobians, B, b_R, the load terms (as one ModelQuantities record), the reference (a
   table computed before the run by the controller's own reference), the controller's
   compiled law: the kernel it handed the loop (coopmanip.control.compiled_law, resolved from
   its parameter record's type when this is compiled; each kind's kernel held to its Python
   form by tests/test_compiled_laws.py), the controller's divergence check, the joint-torque
   disturbances (:func:`coopmanip.torque_rules.apply_torque_rules`), ctrl (through the loop's
   delay, as MujocoPlant.delay_command), forward Euler of e_I and u^_d, and the pre-step part
   of log row k. With an allocation layer (coopmanip.control.allocation) it also advances the
   layer's bounds (its compiled step, ``allocation.layer_bounds``); a command that breaks one
   returns NEEDS_QP, and then :func:`allocation_problem` (compiled: the QP's cost and
   bounds), DAQP (the one Python call of the step; set up once per run and warm-started,
   coopmanip.control.allocation.WarmQP) and :func:`finish_allocation` (compiled: tau_c + D z,
   the logged internal wrench, the rest of the step) follow.
3. Python hooks only for disturbances that act on the plant itself (load wrench, obstacle,
   brake), as in the Python loop.
4. mj_step, T_c / dt times (the guard after each).
5. :func:`after_step` (one compiled call): the plant's divergence guard, the applied torques,
   the grasp wrenches and weld residuals from the constraint rows: the post-step part of row k.

(Over 500 lines on purpose: the compiled loop's steps share one packed layout and one log
layout, and splitting them across files would put numba's per-file cache between callers and
callees, the stale-kernel trap that coopmanip.codehash's keyed cache guards against.)

So the loop costs MuJoCo + three Pinocchio calls + two compiled calls per step (two more and
DAQP on an allocation QP step), with no Python objects made per step. The controller object is
used for its configuration and its internal state (copied back at the end), never stepped:
this module is the runner's, like the Python loop, and the controller still never imports the
simulator. tests/test_compiled.py holds every
logged series of both loops equal on the same scenarios, and each piece (Jacobians, torque
rules) against its reference.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from numba import njit

from ..control.allocation import (
    AC_MODE,
    AC_WINDOW,
    ACONST_HEAD,
    DAQP_OPTIMAL,
    MODE_NONE,
    STATUS_CORRECTED,
    STATUS_LEAST_VIOLATION,
    WarmQP,
    allocation_columns,
    allocation_hessian,
    allocation_map,
    breaks_bounds,
    compensate,
    compiled_layer,
    layer_bounds,
    layer_state_size,
    layer_terms,
    solve_allocation,
    store_compiled_layer,
)
from ..control.base import Controller
from ..control.compiled_law import CompiledLaw, ModelQuantities, law_kernel
from ..disturbances import LoadWrench
from ..errors import DivergenceError
from ..geometry import Array
from ..linalg import mv as matvec
from ..linalg import symmetrize_upper
from ..model.kinematics import grasp_kinematics, load_terms
from ..model.rigid_chain import add_internal_wrench
from ..model.team import GRAVITY_MPS2
from ..plant.mujoco_kernels import (
    guard_kernel,
    measure_kernel,
    noise_columns,
    sense_state,
    weld_rows_kernel,
)
from ..runlog import RunLog
from ..torque_rules import apply_torque_rules
from .loop import ESTIMATE_BOUND, controller_divergence, log_shapes, run_meta, substeps

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)

# Column blocks of the log, in the order of loop.log_shapes (indices into ``lo``).
(
    F_T,
    F_XL,
    F_XR,
    F_DXL,
    F_DXR,
    F_EP,
    F_ED,
    F_Q,
    F_DQ,
    F_TAU_CMD,
    F_TAU_APP,
    F_EFFECT,
    F_HC,
    F_HMEAS,
    F_UHAT,
    F_WELD_POS,
    F_WELD_ANG,
    F_V,
    F_P,
    F_WRENCH,
    F_CONTACT,
    F_TAU_SENT,
    F_TAU_LO,
    F_TAU_HI,
    F_ALLOC_STATUS,
    F_ALLOC_SLACK,
    F_HINT_CMD,
    F_TAU_SENSED,
    F_FAULT_EST,
) = range(29)
LOG_FIELDS = 29
LOG_ORDER = (
    "t x_L x_r dx_L dx_r e_P e_D q dq tau_cmd tau_applied dist_effect h_c h_meas u_hat "
    "weld_pos_m weld_ang_rad V p load_wrench_ext contact_force "
    "tau_sent tau_lo tau_hi alloc_status alloc_slack h_int_cmd tau_sensed fault_estimate"
).split()
NEEDS_QP = 3  # control_step's code: the command breaks a bound, the caller solves the QP

PLANT_ONLY = ("load_wrench", "payload_mismatch", "collision")


def unsupported(plant: Any, controller: Controller, disturbances: Sequence[Any]) -> str | None:
    """Why the compiled loop cannot run this combination, or None when it can."""
    if not hasattr(plant, "compiled_views"):
        return f"needs the MuJoCo plant (got {type(plant).__name__})"
    if controller.compiled_law() is None:
        return controller.no_compiled_form()
    settings = getattr(controller, "settings", None)
    if getattr(settings, "mode", None) == "fused" and not plant.settings.wrist_force_torque:
        # (the Python loop then refuses it with the field to set)
        return "the fused allocation needs wrist force/torque sensors"
    for d in disturbances:
        if not (hasattr(d, "torque_rule") or getattr(d, "kind", None) in PLANT_ONLY):
            return f"does not know the disturbance {getattr(d, 'kind', type(d).__name__)!r}"
    return None


def allocation_arrays(controller: Controller, S: int, U: int) -> tuple[Array, Array, Array]:
    """(aconst, astate, scratch) of the allocation layer for control_step / finish_step:
    aconst = [the ACONST_HEAD constants (allocation.compiled_layer), limits (N), the friction
    compensation's Coulomb (N) and viscous (N) coefficients]; astate =
    [capacity (N), last sent (N), has-last flag, the layer's state (layer_state_size: the sensed
    mode's sensors, the observed mode's fault estimator, the fused mode's joint residual)];
    scratch = [tau_c (N), e_P (S), du (U), r (3n), D (N m)]."""
    team = controller.team
    n, N = team.n, team.N
    limits = team.torque_limits
    head, cap, cal, coulomb, viscous = compiled_layer(controller)
    assert len(head) == ACONST_HEAD
    aconst = np.concatenate([head, limits, coulomb, viscous])
    astate = np.concatenate(
        [
            limits if cap is None else cap,
            np.zeros(N),
            [0.0],
            np.zeros(layer_state_size(N, int(head[AC_WINDOW]))) if cal is None else cal,
        ]
    )
    scratch = np.zeros(N + S + U + 3 * n + N * allocation_columns(team.arm_offsets))
    return aconst, astate, scratch


@njit(cache=True)
def _put(row, lo, f, v):
    a = lo[f]
    for i in range(v.shape[0]):
        row[a + i] = v[i]


# -- the run's constants, packed ------------------------------------------------------------
# Every array argument of a call from Python costs ~0.08 us of dispatch (measured), and the
# loop makes two such calls per step, so the arrays the loop owns travel as few arrays:
#   consts = [fp (the loop's: team model, plant), the allocation layer's aconst];
#   ints = [ip (the loop's), lo (the log's column offsets)];
#   work = [e_I, u^ (the controller's state), astate, scratch];
#   table (K, 24 + 3N + 6n) = [x_r, dx_r, ddx_r, the torque sensors' additive error, the
#             measured twist's noise, the torque sensors' gain, the joint rates' noise, the
#             wrist wrenches' noise] per step (MujocoPlant.sensor_noise_table).
# fp / ip are prefixes of consts / ints, in _unpack's order (pack_parameters, held by a
# round-trip test). The controller's parameters are not among them: they travel as its own
# named record (CompiledLaw.params), the last argument of control_step, whose type selects the
# kernel (coopmanip.control.compiled_law).
REFERENCE_COLS = 18  # the table's first columns: x_r, dx_r, ddx_r (6 each); then the sensors'


@njit(cache=True)
def _noise_columns(N):
    """The table's column of each sensor block (mujoco_kernels.noise_columns, after the
    reference's REFERENCE_COLS): (torque error, twist noise, torque gain, rate noise, wrench
    noise)."""
    a, b, c, d, e = noise_columns(N)
    return (REFERENCE_COLS + a, REFERENCE_COLS + b, REFERENCE_COLS + c, REFERENCE_COLS + d,
            REFERENCE_COLS + e)  # fmt: skip


# fp's scalars by name (pack_parameters writes them; after them r_b (3n), inertia_b (9),
# frame_t (3n), q_nominal (N))
FP_MASS = 0  # the load's mass [kg]
FP_GRAVITY = 1  # g [m/s^2]
FP_DELAY = 2  # the loop's delay [control periods]
FP_TC = 3  # the control period T_c [s]
FP_BOUND = 4  # the estimates' divergence bound
FP_MAX_SPEED = 5  # the guard's largest joint speed [rad/s]
FP_MAX_EXCURSION = 6  # the guard's largest load excursion [m]
FP_P0 = 7  # the load's start position (3) [m]
FP_ENCODER = 10  # the encoders' resolution [rad]
FP_JOINT_SENSORS = 11  # the joint sensors are not exact (1) or are (0)
FP_SCALARS = 12
# ip's scalars by name (after them the arm offsets (n + 1), frame parents (n), weld ids (n),
# load sites (n))
IP_ARMS = 0  # n
IP_JOINTS = 1  # N
IP_S = 2  # the controller's integral state size
IP_U = 3  # its estimate size
IP_INTEGRATES = 4  # it integrates the error (1) or not
IP_LYAP_DQ = 5  # its Lyapunov function includes dq (1) or not
IP_MODEL_INDEX = 6  # MuJoCo's q0, q1, d0, d1, la_q, la_v (6): the arms' and load's slots
IP_NV = 12  # MuJoCo's nv
IP_EQ_TYPE = 13  # the welds' equality type
IP_BADQACC = 14  # MuJoCo's bad-qacc warning number
IP_SCALARS = 15


@njit(cache=True)
def _model_index(ip):
    """MuJoCo's slots of the arms' and the load's coordinates (q0, q1, d0, d1, la_q, la_v)."""
    i = IP_MODEL_INDEX
    return ip[i], ip[i + 1], ip[i + 2], ip[i + 3], ip[i + 4], ip[i + 5]


@njit(cache=True)
def loop_sizes(n, N):
    """(floats, ints) of the loop's own packed constants for n arms, N joints (_unpack's
    layout)."""
    return FP_SCALARS + 6 * n + 9 + N, IP_SCALARS + 4 * n + 1


def pack_parameters(controller: Controller, mv: Any, pv: Any, Tc: float, realism: Any) -> tuple:
    """(fp, ip): float and int constants of the run (the team, the plant and its realism, the
    loop), in _unpack's order; the controller contributes only what its interface declares."""
    tm = controller.team
    n, N = tm.n, tm.N
    if controller.compiled_law() is None:
        raise ValueError(f"the controller {controller.no_compiled_form()}")
    S, U = controller.integral_size, controller.estimate_size
    head = np.zeros(FP_SCALARS)
    head[FP_MASS], head[FP_GRAVITY], head[FP_DELAY] = (
        tm.mass_kg,
        GRAVITY_MPS2,
        realism.loop_delay_periods,
    )
    head[FP_TC], head[FP_BOUND] = Tc, ESTIMATE_BOUND
    head[FP_MAX_SPEED], head[FP_MAX_EXCURSION] = mv.guard[0], mv.guard[1]
    head[FP_P0 : FP_P0 + 3] = mv.load_p0
    head[FP_ENCODER] = realism.encoder_resolution_rad
    head[FP_JOINT_SENSORS] = 1.0 if realism.joint_sensors else 0.0
    fp = np.concatenate(
        [head, tm.r_b.ravel(), tm.inertia_b.ravel(), pv.frame_t.ravel(), tm.q_nominal]
    ).astype(float)
    nf, ni = loop_sizes(n, N)
    if fp.size != nf:
        raise ValueError(f"packed floats: {fp.size} values, _unpack reads {nf}")
    ihead = np.zeros(IP_SCALARS, np.int64)
    ihead[IP_ARMS], ihead[IP_JOINTS], ihead[IP_S], ihead[IP_U] = n, N, S, U
    ihead[IP_INTEGRATES] = controller.integrates_error
    ihead[IP_LYAP_DQ] = controller.lyapunov_includes_dq
    ihead[IP_MODEL_INDEX : IP_MODEL_INDEX + 6] = mv.index
    ihead[IP_NV], ihead[IP_EQ_TYPE], ihead[IP_BADQACC] = mv.nv, mv.eq_type, mv.badqacc
    ip = np.concatenate([ihead, tm.arm_offsets, pv.frame_parent, mv.eq_ids, mv.load_sites]).astype(
        np.int64
    )
    if ip.size != ni:
        raise ValueError(f"packed ints: {ip.size} values, _unpack reads {ni}")
    return fp, ip


@njit(cache=True)
def _unpack(fp, ip):
    """Named views of the packed constants (see pack_parameters)."""
    n = ip[IP_ARMS]
    o = FP_SCALARS
    r_b = fp[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    inertia_b = fp[o : o + 9].reshape((3, 3))
    o += 9
    frame_t = fp[o : o + 3 * n].reshape((n, 3))
    o += 3 * n
    q_nom = fp[o : o + ip[IP_JOINTS]]
    j = IP_SCALARS
    offs = ip[j : j + n + 1]
    frame_parent = ip[j + n + 1 : j + 2 * n + 1]
    eq_ids = ip[j + 2 * n + 1 : j + 3 * n + 1]
    load_sites = ip[j + 3 * n + 1 : j + 4 * n + 1]
    return r_b, inertia_b, frame_t, q_nom, offs, frame_parent, eq_ids, load_sites


def pack_run(fp: Array, ip: Any, aconst: Array, lo: Any) -> tuple:
    """(consts, ints): the loop's fp / ip followed by the allocation layer's constants and by
    the log's column offsets (the order _views reads)."""
    consts = np.concatenate([fp, aconst]).astype(float)
    ints = np.concatenate([ip, lo]).astype(np.int64)
    return consts, ints


@njit(cache=True)
def _views(consts, ints):
    """(aconst, lo): views of the run's packed arrays (pack_run)."""
    n, N = ints[IP_ARMS], ints[IP_JOINTS]
    f0, i0 = loop_sizes(n, N)
    return consts[f0 : f0 + ACONST_HEAD + 3 * N], ints[i0 : i0 + LOG_FIELDS]


@njit(cache=True)
def ASTATE_SIZE(N, W):  # noqa: N802  (a layout's size)
    """The allocation layer's state (allocation_arrays): capacity, last sent, flag, the layer's
    state (W: the fault estimator's window, aconst[AC_WINDOW])."""
    return 2 * N + 1 + layer_state_size(N, W)


@njit(cache=True)
def _work(work, S, U, N, W):
    """(state, astate, scratch): views of the run's work array (allocation_arrays' layout)."""
    a = S + U
    b = a + ASTATE_SIZE(N, W)
    return work[:a], work[a:b], work[b:]


@njit(cache=True)
def control_step(k, t, table, qpos, qvel, ctrl, act, Jw, dJw, Mw, nle, oMi, support, consts,
                 ints, rules, work, ring, log, P):  # fmt: skip
    """Measurement, model, the controller's compiled law (the kernel bound to its parameter
    record P: coopmanip.control.compiled_law.law_kernel, resolved when this is compiled),
    the allocation layer's bounds, disturbances, ctrl, Euler update and the pre-step part of
    log row k (module docstring, step 2).

    table (K, 24 + 3N + 6n): [x_r, dx_r, ddx_r, the torque sensors' additive error, the
    twist's noise, the torque sensors' gain, the joint rates' noise, the wrist wrenches' noise]
    per step; qpos,
    qvel, ctrl, act (actuator_force): MuJoCo's; Jw, dJw, Mw, nle, oMi, support: Pinocchio's
    (PinocchioViews); consts, ints: pack_run (the loop's constants, the allocation layer's
    constants, the log's column offsets); rules (R, 5): torque rules; work = [e_I (S); u^ (U);
    astate; scratch] (allocation_arrays), advanced in place; log (K, W); P: the controller's
    parameter record (CompiledLaw.params).
    Returns (code, value): 0 ok, 1 non-finite output or rate, 2 |u_c| beyond the bound,
    NEEDS_QP: the command breaks a bound; scratch then holds tau_c, D and the rest, and the
    caller solves the allocation QP and calls finish_step."""
    fp, ip = consts, ints  # (their prefixes are the loop's fp, ip)
    r_b, inertia_b, frame_t, q_nom, offs, frame_parent, _, _ = _unpack(fp, ip)
    aconst, lo = _views(consts, ints)
    N, S, U = ip[IP_JOINTS], ip[IP_S], ip[IP_U]
    W = int(aconst[AC_WINDOW])
    state, astate, scratch = _work(work, S, U, N, W)
    lyap_dq = ip[IP_LYAP_DQ] != 0
    q0, q1, d0, d1, la_q, la_v = _model_index(ip)
    mass, grav, Tc, bound = fp[FP_MASS], fp[FP_GRAVITY], fp[FP_TC], fp[FP_BOUND]
    e_I = state[:S]
    u_hat = state[S:]
    q, dq, p_L, eta, v_L = measure_kernel(qpos, qvel, q0, q1, d0, d1, la_q, la_v)
    c_add, c_twist, c_gain, _, c_wrench = _noise_columns(N)
    v_L += table[k, c_twist : c_twist + 6]  # the twist sensor's noise (zero without)
    J, dJ, p = grasp_kinematics(Jw, dJw, oMi, frame_parent, frame_t, support, dq)
    B = symmetrize_upper(Mw)  # crba fills the upper triangle
    b_R = nle
    R, T, Ti, dT, deta, G, Gp, I_w, b_L, r = load_terms(
        eta, v_L[3:].copy(), r_b, mass, inertia_b, grav
    )
    xr, dxr, ddxr = table[k, 0:6], table[k, 6:12], table[k, 12:REFERENCE_COLS]  # (views)
    # the rigid-chain terms, once, when the allocation layer needs them (the law reads them too)
    A, Mt, bt = layer_terms(aconst, offs, mass, I_w, b_L, G, J, dJ, B, b_R, r, v_L, dq)
    m = ModelQuantities(offs, mass, grav, r_b, R, T, Ti, dT, deta, I_w, b_L, G, Gp, J, dJ, B,
                        b_R, r, p, p_L, eta, v_L, q, dq, q_nom, A, Mt, bt)  # fmt: skip
    u, du, e_P, e_D, z1, z2, uh = law_kernel(m, xr, dxr, ddxr, e_I, u_hat, P)
    eI = e_I
    peak = np.max(np.abs(u))
    if not (peak <= bound and np.isfinite(np.sum(du))):
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(du))):
            return 1, peak
        return 2, peak
    n6 = u.shape[0] - N
    tau = u[n6:].copy()
    compensate(tau, dq, aconst)  # the allocation layer's friction compensation (if any)
    row = log[k]
    row[lo[F_T]] = t
    _put(row, lo, F_XL, p_L)
    row[lo[F_XL] + 3 : lo[F_XL] + 6] = eta
    _put(row, lo, F_XR, xr)
    _put(row, lo, F_DXL, v_L[:3])
    row[lo[F_DXL] + 3 : lo[F_DXL] + 6] = deta
    _put(row, lo, F_DXR, dxr)
    _put(row, lo, F_EP, e_P[:S])
    _put(row, lo, F_ED, e_D[:S])
    _put(row, lo, F_Q, q)
    _put(row, lo, F_DQ, dq)
    _put(row, lo, F_TAU_CMD, tau)
    _put(row, lo, F_HC, u[:n6])
    _put(row, lo, F_UHAT, uh)
    v = lo[F_V]
    row[v] = 0.5 * np.dot(eI, eI)
    row[v + 1] = 0.5 * np.dot(z1, z1)
    row[v + 2] = 0.5 * np.dot(z2, z2)
    row[v + 3] = 0.5 * np.dot(dq, dq) if lyap_dq else 0.0
    _put(row, lo, F_P, p)
    _put(row, lo, F_WRENCH, np.zeros(6))
    # the allocation layer (coopmanip.control.allocation): bounds, and whether the QP is needed
    hc = u[:n6]
    Ghc = matvec(G, hc)
    o = lo[F_HINT_CMD]
    for i in range(n6):  # P_G h_c = h_c - G^+ G h_c, written in place
        acc = hc[i]
        for j in range(6):
            acc -= Gp[i, j] * Ghc[j]
        row[o + i] = acc
    o = lo[F_TAU_SENSED]
    for i in range(N):  # the torque sensors: gain x delivered + additive error
        row[o + i] = table[k, c_gain + i] * act[i] + table[k, c_add + i]
    sensed = row[o : o + N]
    o = lo[F_FAULT_EST]
    for i in range(N):
        row[o + i] = 0.0
    h = np.zeros(J.shape[0])  # the wrist wrenches measured over the last period, with noise
    if k > 0:
        hm, c0 = lo[F_HMEAS], c_wrench
        for i in range(h.shape[0]):
            h[i] = log[k - 1, hm + i] + table[k, c0 + i]
    # the allocation layer (coopmanip.control.allocation): the bounds, the accommodation
    if not layer_bounds(m, tau, aconst, astate, sensed, h, Tc, row[o : o + N]):
        # no layer: the bounds are the limits, written into the log once (CompiledLoop)
        finish_step(k, t, tau, 0, 0.0, e_P, du, ctrl, consts, ints, rules, work, ring, log)
        return 0, 0.0
    cap = astate[:N]
    for i in range(N):
        row[lo[F_TAU_LO] + i] = -cap[i]
        row[lo[F_TAU_HI] + i] = cap[i]
    if breaks_bounds(tau, cap):
        scratch[:N] = tau
        scratch[N : N + S] = e_P[:S]
        scratch[N + S : N + S + U] = du
        o = N + S + U
        scratch[o : o + r.size] = r.ravel()
        o += r.size
        scratch[o:] = allocation_map(J, B, offs, r).ravel()
        return NEEDS_QP, 0.0
    finish_step(k, t, tau, 0, 0.0, e_P, du, ctrl, consts, ints, rules, work, ring, log)
    return 0, 0.0


@njit(cache=True)
def finish_step(k, t, tau, status, slack, e_P, du, ctrl, consts, ints, rules, work, ring, log):
    """The rest of control step k once the torque to send, tau (N,), is known (allocated or
    not; changed in place): the torque disturbances, ctrl (through the loop's delay: ring
    (d + 1, N) holds the last d + 1 commands, the first standing in for those before it, as
    MujocoPlant.delay_command), the log's tau_sent, effect and allocation status, and the
    Euler update of e_I (by e_P) and u^_d (by du) (not on a least-violation step: no
    wind-up)."""
    N, S, U = ints[IP_JOINTS], ints[IP_S], ints[IP_U]
    integrates = ints[IP_INTEGRATES] != 0
    Tc = consts[3]
    aconst, lo = _views(consts, ints)
    W = int(aconst[AC_WINDOW])
    state, astate, _ = _work(work, S, U, N, W)
    row = log[k]
    _put(row, lo, F_TAU_SENT, tau)  # (logged and kept before the rules change tau in place)
    astate[N : 2 * N] = tau
    effect = np.zeros(N)
    apply_torque_rules(t, tau, rules, effect)
    d = int(consts[2])
    if d == 0:
        ctrl[:N] = tau
    else:
        if k == 0:
            for i in range(d + 1):
                ring[i] = tau
        ring[k % (d + 1)] = tau
        ctrl[:N] = ring[(k + 1) % (d + 1)] if k >= d else ring[0]
    _put(row, lo, F_EFFECT, effect)
    row[lo[F_ALLOC_STATUS]] = status
    row[lo[F_ALLOC_SLACK]] = slack
    astate[2 * N] = 1.0
    if status == STATUS_LEAST_VIOLATION:
        return
    if integrates:  # (a controller without integral action leaves e_I alone)
        for i in range(S):
            state[i] += Tc * e_P[i]
    for i in range(U):
        state[S + i] += Tc * du[i]


@njit(cache=True)
def allocation_problem(work, consts, ints, H, upper, lower):
    """The allocation QP of a step whose control_step returned NEEDS_QP, from its scratch
    (tau_c, D): the cost H (allocation_hessian: 6(n-1) internal wrenches, then null-space
    torques) and the bounds on D z, upper = cap - tau_c, lower = -cap - tau_c, written in
    place; the same problem as solve_allocation's."""
    n, N, S, U = ints[IP_ARMS], ints[IP_JOINTS], ints[IP_S], ints[IP_U]
    aconst = _views(consts, ints)[0]
    _, astate, scratch = _work(work, S, U, N, int(aconst[AC_WINDOW]))
    m = H.shape[0]
    o = N + S + U + 3 * n
    D = scratch[o : o + N * m].reshape((N, m))
    allocation_hessian(D, aconst[ACONST_HEAD : ACONST_HEAD + N], 6 * (n - 1), H)
    for i in range(N):
        upper[i] = astate[i] - scratch[i]
        lower[i] = -astate[i] - scratch[i]


@njit(cache=True)
def finish_allocation(k, t, z, status, slack, ctrl, consts, ints, rules, work, ring, log):
    """The rest of a NEEDS_QP step once the QP gave z: tau = tau_c + D z, the internal
    wrench N_G z added to the log's h_int_cmd, then finish_step (status, slack as
    coopmanip.control.allocation.AllocationResult)."""
    n, N, S, U = ints[IP_ARMS], ints[IP_JOINTS], ints[IP_S], ints[IP_U]
    aconst, lo = _views(consts, ints)
    _, _, scratch = _work(work, S, U, N, int(aconst[AC_WINDOW]))
    m = z.shape[0]
    o = N + S + U
    r = scratch[o : o + 3 * n].reshape((n, 3))
    D = scratch[o + 3 * n : o + 3 * n + N * m].reshape((N, m))
    tau = scratch[:N] + matvec(D, z)
    h = lo[F_HINT_CMD]
    add_internal_wrench(r, z, log[k, h : h + 6 * n])
    e_P = scratch[N : N + S].copy()
    du = scratch[N + S : N + S + U].copy()
    finish_step(k, t, tau, status, slack, e_P, du, ctrl, consts, ints, rules, work, ring, log)


@njit(cache=True)
def after_step(k, qpos, qvel, actuator_force, warning_number, efc_J, efc_force, efc_pos,
               efc_type, efc_id, site_xpos, load_xpos, load_xmat, consts, ints, log, table,
               qpos_m, qvel_m):  # fmt: skip
    """The plant's guard, the measured joint state of step k + 1 (qpos_m, qvel_m, through the
    encoders and rate sensors when they are not exact: sense_state), then the post-step part
    of log row k (module docstring, step 5). Returns (code, value, joint, rows_ok): code as
    MujocoPlant.divergence; rows_ok False when the constraint rows are not the welds' (the
    caller then logs through the plant)."""
    fp, ip = consts, ints  # (their prefixes are the loop's fp, ip)
    _, _, _, _, _, _, eq_ids, load_sites = _unpack(fp, ip)
    lo = _views(consts, ints)[1]
    N = ip[IP_JOINTS]
    q0, q1, d0, d1, la_q, la_v = _model_index(ip)
    nv, eq_type, badqacc = ip[IP_NV], ip[IP_EQ_TYPE], ip[IP_BADQACC]
    if warning_number[badqacc] > 0:
        return 4, 0.0, -1, True
    p0 = fp[FP_P0 : FP_P0 + 3]
    code, value, j = guard_kernel(qvel, qpos, d0, d1, la_q, p0, fp[FP_MAX_SPEED],
                                  fp[FP_MAX_EXCURSION])  # fmt: skip
    if code != 0:
        return code, value, j, True
    if fp[FP_JOINT_SENSORS] > 0 and k + 1 < table.shape[0]:
        c_rate = _noise_columns(N)[3]
        sense_state(qpos, qvel, q0, q1, d0, d1, fp[FP_ENCODER], table[k + 1, c_rate : c_rate + N],
                    qpos_m, qvel_m)  # fmt: skip
    row = log[k]
    _put(row, lo, F_TAU_APP, actuator_force[:N])
    nefc = efc_force.shape[0]
    if nefc == 0 or efc_J.shape[0] != nefc * nv:  # none, or not the dense Jacobian
        return 0, 0.0, -1, False
    sp = np.empty((load_sites.shape[0], 3))
    for i in range(load_sites.shape[0]):
        sp[i] = site_xpos[load_sites[i]]
    ok, h, pos, ang = weld_rows_kernel(
        efc_J.reshape((nefc, nv)),
        efc_force,
        efc_pos,
        efc_type,
        efc_id,
        eq_ids,
        eq_type,
        la_v,
        load_xmat.reshape((3, 3)),  # the load's pose of the constraint solve (not qpos: the
        sp,  # next state's, after mj_step; MujocoPlant.grasp_wrenches)
        load_xpos.copy(),
    )
    if ok:
        _put(row, lo, F_HMEAS, h)
        _put(row, lo, F_WELD_POS, pos)
        _put(row, lo, F_WELD_ANG, ang)
    return 0, 0.0, -1, ok


def compiled_entry(dispatcher: Any, args: tuple) -> Callable[..., Any]:
    """The compiled function of an njit ``dispatcher`` for the types of ``args``, compiled or
    loaded from the disk cache once. Calling it skips numba's type resolution of every
    argument on every call (measured: the parameter record alone cost the loop 8-26 % of its
    speed through the dispatcher); every later call must pass arguments of the same types,
    which the loop's own arrays, a step index and a time are."""
    sig = tuple(dispatcher.typeof_pyval(a) for a in args)
    entry: Callable[..., Any] = dispatcher.compile(sig)
    return entry


class CompiledLoop:
    """One run of the compiled loop, prepared: log buffer, views, packed constants, reference
    table, torque rules. :meth:`run` runs it; :meth:`controller_step` is one control step
    alone (Pinocchio + control_step, what ``coopmanip bench`` times)."""

    def __init__(
        self,
        plant: Any,
        controller: Any,
        steps: int,
        control_period_s: float,
        disturbances: Sequence[Any] = (),
    ) -> None:
        team = controller.team
        self.plant, self.controller, self.team = plant, controller, team
        self.disturbances = list(disturbances)
        self.K, self.Tc = int(steps), float(control_period_s)
        self.nsub = substeps(self.Tc, plant.timestep_s)
        self.shapes = log_shapes(controller)
        assert tuple(self.shapes) == tuple(LOG_ORDER)  # F_* follow loop.log_shapes
        self.widths = [int(np.prod(sh)) for sh in self.shapes.values()]
        self.lo = np.concatenate([[0], np.cumsum(self.widths)[:-1]]).astype(np.int64)
        self.log = np.full((self.K, int(sum(self.widths))), np.nan)
        self.pv, self.mv = team.views, plant.compiled_views()
        fp, ip = pack_parameters(controller, self.mv, self.pv, self.Tc, plant.realism)
        law = controller.compiled_law()
        assert isinstance(law, CompiledLaw)  # pack_parameters raised otherwise
        self.law = law
        ref = reference_table(controller.reference, self.K, self.Tc)
        sensors = plant.sensor_noise_table(self.K, self.Tc)
        self.table = np.ascontiguousarray(np.hstack([ref, sensors]))
        self.rules = np.array(
            [d.torque_rule(team) for d in disturbances if hasattr(d, "torque_rule")], float
        ).reshape(-1, 5)
        self.S = S = controller.integral_size
        U = controller.estimate_size
        aconst, astate, scratch = allocation_arrays(controller, S, U)
        self.consts, self.ints = pack_run(fp, ip, aconst, self.lo)
        state = np.concatenate([controller.internal.e_I, controller.internal.u_hat])
        self.work = np.concatenate([state, astate, scratch]).astype(float)
        N = team.N
        # views of work (what control_step and finish_step advance in place), in _work's layout
        self.state, self.astate, self.scratch = _work.py_func(
            self.work, S, U, N, int(aconst[AC_WINDOW])
        )
        q0, q1, d0, d1 = (int(v) for v in self.mv.index[:4])
        mv, pv = self.mv, self.pv
        realism = plant.realism
        # the measured joint state: MuJoCo's own buffers, or copies through the encoders and
        # rate sensors (coopmanip.plant.mujoco_kernels.sense_state) when they are not exact
        self.sensed = realism.joint_sensors
        self.qpos_m, self.qvel_m = (
            (mv.qpos.copy(), mv.qvel.copy()) if self.sensed else (mv.qpos, mv.qvel)
        )
        self.sense_args = (q0, q1, d0, d1, realism.encoder_resolution_rad)
        c_rate = _noise_columns(N)[3]
        self.rate_cols = slice(c_rate, c_rate + N)
        self.qv, self.dqv = self.qpos_m[q0:q1], self.qvel_m[d0:d1]
        # the commands on their way (the loop's delay, finish_step)
        self.ring = np.zeros((realism.loop_delay_periods + 1, N))
        self.ctrl_args = (self.qpos_m, self.qvel_m, mv.ctrl, mv.actuator_force, pv.J, pv.dJ, pv.M,
                          pv.nle, pv.oMi, pv.support, self.consts, self.ints, self.rules,
                          self.work, self.ring, self.log, law.params)  # fmt: skip
        # control_step's compiled entry for these arguments' types, resolved once (below)
        self.control_step = compiled_entry(control_step, (0, 0.0, self.table, *self.ctrl_args))
        # and after_step's (its constraint rows' arrays keep their types from step to step)
        self.after_step = compiled_entry(
            after_step,
            (0, mv.qpos, mv.qvel, mv.actuator_force, mv.warning_number, *plant.constraint_rows(),
             mv.site_xpos, mv.load_xpos, mv.load_xmat, self.consts, self.ints, self.log,
             self.table, self.qpos_m, self.qvel_m),
        )  # fmt: skip
        self.finish_args = (mv.ctrl, self.consts, self.ints, self.rules, self.work, self.ring,
                            self.log)  # fmt: skip
        n = team.n
        o = N + S + U
        self._D_slice = slice(o + 3 * n, None)
        m = allocation_columns(self.team.arm_offsets)
        self._D = self.scratch[self._D_slice].reshape(N, m)  # (a view: control_step fills it)
        self._H, self._f = np.zeros((m, m)), np.zeros(m)
        self._upper, self._lower = np.zeros(N), np.zeros(N)
        self._qp = WarmQP()  # DAQP set up once, warm-started from the previous QP step
        # (the QP step's two compiled calls, resolved once as control_step's)
        self._problem = compiled_entry(
            allocation_problem, (self.work, self.consts, self.ints, self._H, self._upper,
                                 self._lower),
        )  # fmt: skip
        self._finish = compiled_entry(
            finish_allocation, (0, 0.0, self._f, 0, 0.0, *self.finish_args)
        )
        self.limits = aconst[ACONST_HEAD : ACONST_HEAD + N]
        if aconst[AC_MODE] == MODE_NONE:  # no allocation layer: the bounds in force are the limits
            a, b = int(self.lo[F_TAU_LO]), int(self.lo[F_TAU_HI])
            self.log[:, a : a + N] = -self.limits
            self.log[:, b : b + N] = self.limits

    def _allocate(self, k: int, t: float) -> None:
        """The allocation QP of step k (control_step returned NEEDS_QP): its terms and the
        step's end compiled, DAQP between; an infeasible step goes through solve_allocation's
        least violation (the same problem, readable)."""
        self._problem(self.work, self.consts, self.ints, self._H, self._upper, self._lower)
        z, flag = self._qp.solve(self._H, self._f, self._D, self._upper, self._lower)
        status, slack = STATUS_CORRECTED, 0.0
        if flag not in DAQP_OPTIMAL:
            N, n = self.team.N, self.team.n
            tau_c = self.scratch[:N]
            cap = self.astate[:N]
            res = solve_allocation(tau_c, self._D, -cap, cap, self.limits, 6 * (n - 1))
            z, status, slack = np.ascontiguousarray(res.z, float), int(res.status), res.slack_nm
        self._finish(k, t, z, status, float(slack), *self.finish_args)

    def sense(self, k: int) -> None:
        """The measured joint state of step k (only when the sensors are not exact; in a run,
        after_step measures it for the next step)."""
        mv = self.mv
        noise = self.table[k, self.rate_cols]
        sense_state(mv.qpos, mv.qvel, *self.sense_args, noise, self.qpos_m, self.qvel_m)

    def controller_step(self, k: int) -> None:
        """Model (Pinocchio), control_step and (when needed) the allocation QP at step k,
        raising DivergenceError on a bad command (the plant is not stepped)."""
        t = k * self.Tc
        if self.sensed:
            self.sense(k)
        self.team.compute_in_place(self.qv, self.dqv)
        code, value = self.control_step(k, t, self.table, *self.ctrl_args)
        if code == NEEDS_QP:
            self._allocate(k, t)
        elif code != 0:
            raise controller_divergence(t, code, value)

    def run(
        self,
        progress: Callable[[float], None] | None = None,
        stop_on_divergence: bool = True,
    ) -> RunLog:
        plant, team, mv, lo, log = self.plant, self.team, self.mv, self.lo, self.log
        n, K, Tc, nsub, table, ctrl_args, step = (
            team.n,
            self.K,
            self.Tc,
            self.nsub,
            self.table,
            self.ctrl_args,
            self.control_step,
        )
        consts, ints = self.consts, self.ints
        wrenches = [d for d in self.disturbances if isinstance(d, LoadWrench)]
        hooks = [d for d in self.disturbances if hasattr(d, "before_step")]
        has_obstacles = bool(getattr(plant, "obstacles", None))
        every = max(1, int(round(0.01 / Tc)))
        compute, raw_step, rows = team.compute_in_place, plant.raw_step, plant.constraint_rows
        post = self.after_step
        qv, dqv = self.qv, self.dqv
        qpos_m, qvel_m = self.qpos_m, self.qvel_m
        if self.sensed:
            self.sense(0)  # (after_step measures every later step's)
        qpos, qvel, act, warn = mv.qpos, mv.qvel, mv.actuator_force, mv.warning_number
        sxp, lxp, lxm = mv.site_xpos, mv.load_xpos, mv.load_xmat
        meta = run_meta(Tc, plant.timestep_s, K, "compiled")
        k = 0
        try:
            for k in range(K):
                t = k * Tc
                compute(qv, dqv)
                code, value = step(k, t, table, *ctrl_args)
                if code == NEEDS_QP:
                    self._allocate(k, t)
                elif code != 0:
                    raise controller_divergence(t, code, value)
                if wrenches:
                    w = sum((d.wrench_at(t) for d in wrenches), np.zeros(6))
                    mv.load_xfrc[:] = w
                    log[k, lo[F_WRENCH] : lo[F_WRENCH] + 6] = w
                for d in hooks:
                    d.before_step(t, plant, team)
                for _ in range(nsub - 1):
                    raw_step()
                    plant.check_state()
                raw_step()
                code, value, j, ok = post(
                    k,
                    qpos,
                    qvel,
                    act,
                    warn,
                    *rows(),
                    sxp,
                    lxp,
                    lxm,
                    consts,
                    ints,
                    log,
                    table,
                    qpos_m,
                    qvel_m,
                )
                if code != 0:
                    raise plant.divergence(code, value, j)
                if not ok:
                    log[k, lo[F_HMEAS] : lo[F_HMEAS] + 6 * n] = plant.grasp_wrenches()
                    pos, ang = plant.weld_violation()
                    log[k, lo[F_WELD_POS] : lo[F_WELD_POS] + n] = pos
                    log[k, lo[F_WELD_ANG] : lo[F_WELD_ANG] + n] = ang
                if has_obstacles:
                    log[k, lo[F_CONTACT]] = plant.obstacle_contact_force()
                if progress is not None and k % every == 0:
                    progress(t)
            k = K
        except DivergenceError as exc:
            if stop_on_divergence:
                _store_state(self.controller, self.state, self.S)
                _store_allocation(self.controller, self.astate)
                raise
            meta.update(diverged=True, diverged_at_s=exc.time_s, diverged_where=exc.where)
        _store_state(self.controller, self.state, self.S)
        _store_allocation(self.controller, self.astate)
        # views of the log buffer, no copies (the series are disjoint column blocks; copying
        # the ~270 columns cost 13 ms per 10 s run, 3 % of it)
        data = {
            name: log[:k, a : a + w].reshape((k, *shape))
            for (name, shape), a, w in zip(self.shapes.items(), lo, self.widths, strict=True)
        }
        return RunLog(data, meta)


def run_compiled(
    plant: Any,
    controller: Controller,
    t_end_s: float,
    control_period_s: float,
    disturbances: Sequence[Any] = (),
    *,
    progress: Callable[[float], None] | None = None,
    stop_on_divergence: bool = True,
) -> RunLog:
    """The compiled loop (module docstring); arguments and result as run_closed_loop. Call it
    through run_closed_loop(loop="compiled"|"auto"), which validates and dispatches."""
    K = int(round(t_end_s / control_period_s))
    loop = CompiledLoop(plant, controller, K, control_period_s, disturbances)
    return loop.run(progress, stop_on_divergence)


def _store_state(controller: Any, state: Array, S: int) -> None:
    controller.internal.e_I = state[:S].copy()
    controller.internal.u_hat = state[S:].copy()


def _store_allocation(controller: Controller, astate: Array) -> None:
    """Hand the layer's bound state back to the controller (as the Python loop leaves it)."""
    N = controller.team.N
    sent = astate[N : 2 * N].copy() if astate[2 * N] > 0 else None
    store_compiled_layer(controller, astate[:N].copy(), sent, astate[2 * N + 1 :].copy())


def reference_table(reference: Any, K: int, Tc: float) -> Array:
    """[x_r, dx_r, ddx_r] at t_k = k T_c, (K, 18), from the reference's own ``table`` when it
    has one (compiled), else by calling it K times."""
    if hasattr(reference, "table"):
        return reference.table(np.arange(K) * Tc)
    ref = np.empty((K, 18))
    for k in range(K):
        x, dx, ddx = reference(k * Tc)
        ref[k, :6], ref[k, 6:12], ref[k, 12:] = x, dx, ddx
    return ref
