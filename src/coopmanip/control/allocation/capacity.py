"""Each joint's capacity, the bounds the allocation enforces: from the actuator limits, the joint
torque sensors (update_capacity), the fault estimator on the load's motion (observe_capacity)
and, fused, the joint residual from the wrist sensors (fuse_capacity), with the fused mode's
friction allowance and struck arms; and the layer's part of the compiled loop's step around any
law's kernel (compensate, layer_bounds)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ...model.kinematics import load_inertia
from ...model.rigid_chain import rigid_chain_terms
from ..compiled_law import no_terms
from .fault_observer import (
    load_weights,
    newly_isolated,
    observe_faults,
    observer_state_size,
    release,
    samples_since_onset,
)
from .joint_residual import advance_joint_residual, joint_residual_state_size
from .settings import (
    MODE_FUSED,
    MODE_LIMITS,
    MODE_NONE,
    MODE_OBSERVED,
    MODE_SENSED,
    AllocationSettings,
)
from .step import accommodate, friction_compensation

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


# The layer's constants in the compiled loop (aconst), by name: written by AllocatedController.
# compiled_allocation, after them the limits (N), Coulomb (N) and viscous (N) coefficients.
AC_MODE = 0  # the mode's code (settings.MODE_CODES)
AC_DETECT = 1  # detect_nm [N m]
AC_RECOVER = 2  # recover_nm_per_s [N m/s]
AC_CALIB_STEPS = 3  # the calibration [control periods]
AC_N_SIGMA = 4  # n_sigma
AC_TRACK_S = 5  # track_s [s]
AC_FRICTION_SMOOTHING = 6  # the friction compensation's smoothing [rad/s] (0: no compensation)
AC_WINDOW = 7  # the fault estimator's window W [control periods]
AC_MARGIN = 8  # the isolation margin
AC_BASELINE = 9  # the baseline's time constant [control periods] (0: off)
AC_OBSERVER_GAIN = 10  # the joint residual's gain [1/s]
AC_FRICTION_FRAC = 11  # the joint residual's friction allowance
ACONST_HEAD = 12  # the constants before the limits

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
    (coopmanip.control.allocation.fault_observer), and the fused mode's (fused_state_size)."""
    return sensor_state_size(N) + observer_state_size(N, W) + fused_state_size(N)


@njit(cache=True)
def layer_views(state, N, W):
    """(sensor state, fault estimator state, fused state): views of the layer's state."""
    a = sensor_state_size(N)
    b = a + observer_state_size(N, W)
    return state[:a], state[a:b], state[b:]


@njit(cache=True)
def observe_capacity(capacity, limits, obs, W, A, Mt, bt, v_L, sent_prev, M, detect, rate, dt,
                     calib_steps, n_sigma, margin, baseline_steps, fault):  # fmt: skip
    """The observed mode's step (module docstring of coopmanip.control.allocation.fault_observer):
    advance the fault estimator ``obs`` with this step's rigid-chain terms A, M_t, b_t and
    twist v_L (M: the load's inertia, for the metric), then the capacities (N,) in place. A
    fault that bounds the isolated joint: its capacity is |d^| while it delivers short of what
    it was sent by more than the threshold, and grows back otherwise; a fault that adds a
    torque: the capacity stays at the limit and the caller cancels f^ from the command
    (accommodation). Every other bound grows back toward its limit at ``rate``. The hypothesis
    is released when the bound is back at its limit, or when an added torque has gone (|f^|
    within the threshold); a released joint is not isolated any more (-1, no f^): so a
    hypothesis whose shortfall is within the threshold at a joint at its limit, released the
    step it is isolated, is no detection (it never bounds the joint). fault (N,) gets f^ over
    the last period at the isolated joint (it delivered sent + f^), 0 elsewhere. Returns (the
    isolated joint or -1, whether to cancel fault from the command)."""
    settle = math.floor(CALIBRATION_SETTLE * calib_steps)
    k, d_hat, thr, f_hat, adds = observe_faults(obs, W, A, Mt, bt, v_L, sent_prev, limits,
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
        if capacity[k] >= limits[k]:  # released: no longer isolated, as an added torque's
            release(obs)
            fault[k] = 0.0
            return -1, False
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


RESIDUAL_SETTLE = 5.0  # fused mode: time constants 1/K of the residual's low-pass after which it
#                        is within 1 % (e^-5) of a step: its findings count from then on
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
    residual accommodates + 1 (0: none), the joint residual (.joint_residual, sized for 6n = N:
    6-DoF arms)."""
    return 8 * N + 1 + joint_residual_state_size(N, N)


@njit(cache=True)
def contradicts(k, sent_prev, raw, off, expected, band):
    """Whether the unfiltered joint residual contradicts a fault of joint k (fused mode): k
    delivers what it is expected to within its band (sent + raw - offset against the expected
    response), while another joint of its arm (6 joints each) delivers short of its expected
    response by more than its band."""
    if abs(sent_prev[k] + raw[k] - off[k] - expected[k]) > band[k]:
        return False
    a0 = 6 * (k // 6)
    for j in range(a0, a0 + 6):
        if j != k and abs(expected[j]) - abs(sent_prev[j] + raw[j] - off[j]) > band[j]:
            return True
    return False


@njit(cache=True)
def fuse_capacity(capacity, limits, state, W, A, Mt, bt, v_L, sent_prev, M, B, b_R, J, dq, h,
                  detect, rate, dt, calib_steps, n_sigma, margin, baseline_steps, gain,
                  friction_frac, fault):  # fmt: skip
    """The fused mode's step: both estimators on one step's measurements.

    The joint residual (.joint_residual, from the wrist wrenches h (6n,) and B, b_R, J, dq)
    gives each joint's delivered torque, which the sensed mode's test
    (:func:`update_capacity`: calibration of its offset and noise, the candidate actuator
    responses, the threshold; its offset tracked with RESIDUAL_TRACK_S; the threshold widened by
    :func:`friction_allowance` where a joint's friction may have moved) reads as a torque
    sensor, with its own capacities; the load-space estimator (:func:`observe_capacity`) runs
    beside it with its own. The estimator decides first (unless the unfiltered residual
    contradicts its isolation the step it is made: :func:`contradicts`, the isolation is then
    dropped): the joint it isolates takes its bound, or its accommodation (a torque the joint
    adds cancelled from the command, the joint at its limit; a joint both have found, not
    accommodated, takes the tighter bound). A joint the residual's test finds short CONFIRM
    periods running, the estimator not isolating it, is confirmed: its bound is then the smaller
    of the two until the residual's is back at the limit (what the estimator cannot isolate: two
    hypotheses alike, a fault with no effect on the load). fault (N,) gets f^: for the
    isolated joint the estimator's while the residual's
    filter settles (its window's least squares is exact for a step from the onset on; the
    residual follows through a low-pass, 5/K to 1 %), then the residual's (what the joint
    delivered less what it was expected to: per joint, not through the load); the residual's for
    every confirmed joint; 0 elsewhere. A joint that delivers more than expected along its
    command (beyond the test's threshold, not held short: a torque added, which the estimator
    accommodates itself once its bank has found it W periods running, within 5/K on exact arms)
    or the other sign than its command (a bias larger than the command), in the unfiltered
    residual 5/K periods running, is accommodated by the residual (r^ cancelled from its
    command) until r^ is back inside the threshold. An arm with two or more joints outside
    their bands at once that no one joint explains is taken as struck (:func:`struck_arms`: an
    external force on its links, not a joint fault) until every one of its joints is back
    inside: no joint of it is bounded, accommodated or reported then, by either test. Returns
    (the joint to accommodate or -1, whether to), as observe_capacity."""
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
    best = update_capacity(cap_s, limits, sent_prev, delivered, detect, rate, dt, MODE_SENSED,
                           sens, calib_steps, n_sigma, RESIDUAL_TRACK_S, allow)  # fmt: skip
    off, sig, count, _, pred, _, _ = _sensor_views(sens, N)
    calibrated = count[0] >= calib_steps
    settled = RESIDUAL_SETTLE / (gain * dt)  # periods for the residual's filter to settle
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
        # (not while the estimator's isolation of another joint of the arm is newer than the
        # residual's settling: its bound's jump moved this joint's command, and the residual's
        # test shows the move as a shortfall for a few periods; measured, the trio's arm 3
        # shoulder dead, its fourth joint confirmed 2 periods after the shoulder's bound)
        if (hold[j] > CONFIRM - 0.5 and calibrated
                and not (k >= 0 and k // 6 == j // 6
                         and samples_since_onset(obs, N, W) < settled)):  # fmt: skip
            hold[j] = CONFIRM + 1.0
            capacity[j] = min(cap_o[j], cap_s[j])
            fault[j] = r_j
    # the estimator's isolation dropped (no bound, no estimate: no detection) when its joint is
    # on a struck arm, or when, the step it is isolated, the unfiltered residual contradicts it:
    # two joints of one arm can have columns of A alike (the trio's arm 3, joints 1 and 4:
    # within 1.4 %), and the estimator's best is then the other one; the wrist sensors say the
    # isolated joint delivers what it is expected to and another joint of its arm is short,
    # which the residual's own test then finds (CONFIRM)
    if k >= 0 and (
        struck[k] != 0.0
        or (not cancel and calibrated and newly_isolated(obs, N, W, k)
            and contradicts(k, sent_prev, raw, off, pred[best], band))
    ):  # fmt: skip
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

    MODE_LIMITS: c = limits. MODE_SENSED: sent_prev (N,) is what the layer sent during
    the last period, sensed (N,) what the sensors measured over it; allow (N,) widens each
    joint's threshold (the fused mode's friction allowance; zeros for torque sensors)."""
    N = capacity.shape[0]
    if mode != MODE_SENSED:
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


# -- the layer in the compiled loop, around any law's kernel ---------------------------------
@njit(cache=True)
def compensate(tau, dq, aconst):
    """The friction compensation (AllocationSettings' coulomb / viscous, smoothed by
    aconst[AC_FRICTION_SMOOTHING]; 0: none) added to the law's tau (N,) in place, at the
    measured rates dq."""
    eps = aconst[AC_FRICTION_SMOOTHING]
    if eps > 0:
        N = tau.shape[0]
        a = ACONST_HEAD + N
        friction_compensation(tau, dq, aconst[a : a + N], aconst[a + N : a + 2 * N], eps)


@njit(cache=True)
def layer_terms(aconst, offs, mass, I_w, b_L, G, J, dJ, B, b_R, r, v_L, dq):
    """The rigid-chain terms (A (6, N), M_t, b_t; coopmanip.model.rigid_chain.rigid_chain_terms)
    at the measured state when the layer's mode needs them (observed, fused), else A (6, 0) and
    empty M_t, b_t (coopmanip.control.compiled_law.no_terms): the compiled loop computes them once
    per step, before the law, into the model record that the law and layer_bounds both read."""
    mode = int(aconst[AC_MODE])
    if mode == MODE_OBSERVED or mode == MODE_FUSED:
        return rigid_chain_terms(offs, load_inertia(mass, I_w), b_L, G, J, dJ, B, b_R, r, v_L, dq)
    return no_terms()


@njit(cache=True)
def layer_bounds(m, tau, aconst, astate, sensed, h, dt, est):
    """One control period of the layer in the compiled loop: each joint's capacity (the bounds
    of the mode aconst[AC_MODE], in astate[:N]) from the torque sensors' reading ``sensed``
    (N,), the model record m (coopmanip.control.compiled_law.ModelQuantities) and the wrist wrenches
    measured over the last period h (6n,) (m carries the rigid-chain terms in the observed and
    fused modes: layer_terms); the accommodation of an isolated bias on tau (N,),
    in place; the fault estimate in est (N,). Returns False when there is no layer (mode 0:
    the bounds are the limits, which the loop logs once), True otherwise."""
    mode = int(aconst[AC_MODE])
    if mode == MODE_NONE:
        return False
    N = tau.shape[0]
    W = int(aconst[AC_WINDOW])
    limits = aconst[ACONST_HEAD : ACONST_HEAD + N]
    cap = astate[:N]
    layer = astate[2 * N + 1 :]  # the modes' states (layer_views)
    detect, rate = aconst[AC_DETECT], aconst[AC_RECOVER]
    calib, n_sigma = aconst[AC_CALIB_STEPS], aconst[AC_N_SIGMA]
    sent = astate[N : 2 * N]
    if mode == MODE_SENSED and astate[2 * N] > 0:
        update_capacity(
            cap, limits, sent, sensed, detect, rate, dt, MODE_SENSED, layer_views(layer, N, W)[0],
            calib, n_sigma, aconst[AC_TRACK_S], np.zeros(N),
        )  # fmt: skip
    elif mode == MODE_OBSERVED or mode == MODE_FUSED:  # the estimator on the load's motion
        M = load_inertia(m.mass, m.I_w)
        A, Mt, bt = m.A, m.Mt, m.bt  # (layer_terms: computed before the law, which reads them)
        margin, baseline = aconst[AC_MARGIN], aconst[AC_BASELINE]
        if mode == MODE_OBSERVED:
            kf, cancel = observe_capacity(
                cap, limits, layer_views(layer, N, W)[1], W, A, Mt, bt, m.v_L, sent, M, detect,
                rate, dt, calib, n_sigma, margin, baseline, est,
            )  # fmt: skip
        else:  # and the joint residual from the wrist sensors (joint_residual)
            kf, cancel = fuse_capacity(
                cap, limits, layer, W, A, Mt, bt, m.v_L, sent, M, m.B, m.b_R, m.J, m.dq, h,
                detect, rate, dt, calib, n_sigma, margin, baseline, aconst[AC_OBSERVER_GAIN],
                aconst[AC_FRICTION_FRAC], est,
            )  # fmt: skip
        if cancel:  # accommodation (the command of the joint, less what it adds)
            tau[kf] = accommodate(tau[kf], est[kf], limits[kf])  # (tau_cmd logged: without)
    elif mode == MODE_LIMITS:
        cap[:] = limits
    return True
