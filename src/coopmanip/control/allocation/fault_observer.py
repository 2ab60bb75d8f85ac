"""Joint faults without joint torque sensors: detect, isolate and estimate them from the load's
measured motion (theory §13; the rules' measurements: docs/faults-without-sensors.md, "How
each rule was found"). The allocation layer's ``observed`` mode bounds the isolated joint by
the torque this estimator says it delivers, as ``sensed`` bounds a joint by its sensor, and
cancels a torque it adds.

**The residual** (record_residual). On the rigid chain (theory (11a)) M_t dv_L + b_t = A tau
+ w; a fault of joint k (it delivers tau_k + f_k) gives w = a_k f_k, a_k the k-th column of A.
Over each control period, from the measurements alone (the load's twist, the joint state, the
torque sent; no plant parameter, no disturbance),

    rho_j = M_t (v_L(t_j) - v_L(t_{j-1})) / T_c + b_t - A tau_sent          (A, M_t, b_t at t_{j-1})

is the disturbance averaged over the period (a momentum residual: summed over samples the
twist's noise telescopes). Wrenches are compared in the metric |w|^2 = |f|^2 + |m|^2 / l^2, l
the load's radius of gyration (load_weights). The baseline (``baseline_steps``, 50 periods by
default; 0: none) is the slow mean of the samples that have left the window, held while a
joint is isolated, the team struck or the bank loud (LOUD): the model's slowly varying error
(a lab arm's link masses and friction), taken out of every new sample. It also learns a fault
too small to be loud, whose end it may then report as one.

**The bank** (bank). Per sample the ring keeps c_kj = a_k . (rho_j - baseline), g_kj = |a_k|^2
and e_j = |rho_j - baseline|^2 (weighted), W samples. For each joint k and onset m = 1..W
samples ago: f^_k(m) = C_k / G_k and E_k(m) = C_k^2 / G_k (C, G the sums over the newest m
samples; held to the readable least squares, hypothesis_fit, by a test). Over the calibration
(learn_noise) the estimator learns s_m^2, the mean of z_k(m)^2 = C_k^2 / G_k over the joints.
The onset is the m whose best hypothesis exceeds n_sigma^2 s_m^2 the most.

**The states** (Phase, TRANSITIONS; the theory page's table is generated from them). A fault is
isolated (isolate) when the best hypothesis is loud (E_best > n_sigma^2 s_m^2), above the floor
(|f^| > max(detect_nm, FLOOR x its effort limit)) and isolated by the margin
(isolated_by_margin: fitted to the window's summed residual, in which the twist's noise
telescopes, the second best column leaves ``margin`` times the best's unexplained energy; a load
wrench or a payload error is tied to no one column); as a bound at once when it is a shortfall
(|tau_k + f^_k| < |tau_k|: a dead, saturated or braked joint, a bias against the command), as an
added torque when it is a surplus found W periods running (surplus_confirmed). The team is
struck (strike, struck_step) when a loud hypothesis needs more than its joint's effort limit (a
force on the links) or a loud, moving residual over the whole window is explained by no joint
(EXPLAINED, is_steady): nothing is tested until the residual has been free W periods. After
isolation the estimator is a virtual torque sensor of joint k (virtual_sensor): d^_k = sum (c +
g tau) / sum g over the samples since the onset, its threshold detect_nm + n_sigma s_m /
sqrt(G_k). A bound turns into an added torque when its fault keeps its offset as the command
moves (_keeps_offset) or the joint delivers the other sign, and more, over a full window
(_reverses), each beyond its estimate's noise; an added torque turns into a bound when the joint
does not follow its command (_follows_command). The layer (capacity) releases the hypothesis
when the bound is back at the limit or the added torque has gone.

Redundant arms: A = G Jbar^T, M_t and b_t of (14a) (rigid_chain_terms), the same residual.
Not covered (stated): a second fault while one is isolated; wrist force/torque sensors are the
``fused`` mode's (capacity, joint_residual; 6-DoF arms only).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numba import njit

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


class Phase(IntEnum):
    """The estimator's states (PHASE_MEANS; phase() reads one from a state; TRANSITIONS)."""

    CALIBRATING = 0
    TESTING = 1
    STRUCK = 2
    BOUNDING = 3
    ADDING = 4


PHASE_MEANS = {
    Phase.CALIBRATING: "learns the statistic's noise, the team healthy; tests nothing",
    Phase.TESTING: "the bank tests every joint's hypothesis each period",
    Phase.STRUCK: "a force on the team: tests nothing until the residual has been free W "
    "periods running",
    Phase.BOUNDING: "a joint isolated as a bound: the layer holds it at the torque it delivers",
    Phase.ADDING: "a joint isolated as an added torque: the layer cancels it from the command",
}


#: every transition of the estimator and where its condition is decided (the same table is in
#: docs/theory.md, section 13); tests/test_fault_observer.py drives each one, and finds no other
TRANSITIONS: dict[tuple[Phase, Phase], str] = {
    (Phase.CALIBRATING, Phase.TESTING): "calibration_s of periods taken (observe_faults)",
    (Phase.TESTING, Phase.STRUCK): "strike(): a loud hypothesis needs more than its joint's "
    "limit (BY_FORCE), or a loud residual over the whole window that no joint explains "
    "EXPLAINED of, and that is not steady (BY_MOTION)",
    (Phase.STRUCK, Phase.TESTING): "struck_step(): the residual free W periods running (no "
    "hypothesis loud; struck BY_MOTION, also steady or one joint's to isolate)",
    (Phase.TESTING, Phase.BOUNDING): "a loud hypothesis above FLOOR of its joint's limit, "
    "isolated by the margin test, a shortfall (isolate())",
    (Phase.TESTING, Phase.ADDING): "the same, a surplus, the bank's finding W periods running "
    "(surplus_confirmed(), isolate())",
    (Phase.BOUNDING, Phase.ADDING): "virtual_sensor(): within W periods of the isolation the "
    "fault kept its offset as the command moved (_keeps_offset), or within SETTLE + 3 W the "
    "joint delivered the other sign, and more, over a window, W periods running (_reverses, "
    "reversal_confirmed)",
    (Phase.ADDING, Phase.BOUNDING): "virtual_sensor(): the joint's delivered torque does not "
    "follow its command (_follows_command: a slope below BOUNDED)",
    (Phase.BOUNDING, Phase.TESTING): "release(): its bound grew back to the limit, or the wrist "
    "sensors contradict it (capacity.observe_capacity, fuse_capacity)",
    (Phase.ADDING, Phase.TESTING): "release(): f^ within its threshold, or the wrist sensors "
    "contradict it (capacity.observe_capacity, fuse_capacity)",
}


def phase(obs: np.ndarray, calib_steps: int) -> Phase:
    """The phase the estimator's state ``obs`` (observe_faults') is in: the one its next step
    runs in."""
    head = obs[:HEAD]
    if head[CALIBRATED] < calib_steps:
        return Phase.CALIBRATING
    if head[ISOLATED] > 0.0:
        return Phase.ADDING if head[ADDS] > 0.0 else Phase.BOUNDING
    if head[STRUCK_BY] != NOT_STRUCK:
        return Phase.STRUCK
    return Phase.TESTING


# -- the estimator's state: the head's scalars by name (observer_views), and their values ----
SEEN = 0  # 1 once a step has been taken (the next step has a period's residual)
FILLED = 1  # samples in the ring, at most W
NEXT = 2  # the ring's next slot
CALIBRATED = 3  # calibration steps taken
ACCOMMODATED_AT = 4  # SINCE_ONSET when the accommodation began
ISOLATED = 5  # the isolated joint + 1 (0: none)
SINCE_ONSET = 6  # samples since the isolated fault's onset
NOISE_SAMPLES = 7  # calibration samples in the noise sums
DETECTIONS = 8  # isolations so far
ADDS = 9  # the isolated fault adds a torque (1: accommodated) or bounds the joint (0)
ONSET_TO_ISOLATION = 10  # SINCE_ONSET at the isolation
F_AT_ISOLATION = 11  # f^ at the isolation [N m]
STRUCK_BY = 12  # NOT_STRUCK, BY_FORCE or BY_MOTION
QUIET = 13  # samples running the struck team's residual has been free (quiet, or steady...)
SURPLUS_JOINT = 14  # the joint + 1 of the surplus the bank found last (0: none)
SURPLUS_RUN = 15  # the periods running the bank has found it
REVERSAL_RUN = 16  # the periods running a bounded joint has been found to reverse (_reverses)
LOUD = 17  # 1 when the bank's best hypothesis was loud at the last step (the baseline holds)
HEAD = 18  # the head's size; a zero state is a fresh one
NOT_STRUCK = 0.0
BY_FORCE = 1.0  # a hypothesis that needs more than its joint's limit: a force on the links
BY_MOTION = 2.0  # a loud, moving residual over the window that no joint explains
KEEPS = 0.7  # an added torque keeps at least this share of its size when the command moves
BOUNDED = 0.5  # slope of delivered on sent below which a fault bounds the joint
FOLLOW_SAMPLES = 4  # samples either test needs (after SETTLE)
REVERSAL_SHARE = 0.3  # a reversal's delivered torque is at least this share of the fault found
#                      at the isolation (an added torque's: more than half; measured 0.67-1.15)
FLOOR = 1e-3  # a fault below this share of its joint's effort limit is not reported (a motor's
#              torque resolution and ripple are of this order: 0.15 N m at a UR5 shoulder)
EXPLAINED = 0.5  # a loud residual over the whole window that no joint explains this share of
#                 is a force on the team (measured: 0.95-0.99 for the target scenes' faults)
SETTLE = 3  # periods after the bound's jump left out of that slope (the grasp's compliance:
#             measured on MuJoCo's welds, the residual of the 2-3 periods after a jump of the
#             command does not yet show the new torque)
ACCOMMODATION_SETTLE = 2 * SETTLE  # the same after the accommodation's jump (it takes longer)
STEADY = 6.0  # a residual whose spread about the window's mean is within STEADY W n_sigma^2
#               s_1^2 is steady (a constant wrench); no noise reaches it
MOVED = 0.5  # the offset test needs the command moved by this share of the fault found


@njit(cache=True)
def ring_width(N):
    """A ring sample's width: c, g, sent (N each), e, the weighted residual (6), the weighted
    columns of A (6 N)."""
    return 3 * N + 7 + 6 * N


@njit(cache=True)
def observer_state_size(N, W):
    """Size of the estimator's state for N joints and a window of W samples."""
    return HEAD + 6 * N + 36 + 6 + 6 + 6 + W + W * ring_width(N)


@njit(cache=True)
def observer_views(obs, N, W):
    """(head (HEAD,), A (6, N), M_t (6, 6), b_t (6,), v_L (6,) of the previous step, the
    baseline (6,), the statistic's noise sums (W,: per onset m, the sum over the calibration's
    samples of the joints' mean z_k(m)^2), ring (W, ring_width(N)) of [c (N), g (N), sent (N),
    e, the weighted residual (6), the weighted columns (6 N)] per sample, ring_blocks,
    ring_columns): views of the state. The head's scalars are named above (SEEN ...
    LOUD): read and written only through those names."""
    o = HEAD
    A = obs[o : o + 6 * N].reshape((6, N))
    o += 6 * N
    Mt = obs[o : o + 36].reshape((6, 6))
    o += 36
    bt = obs[o : o + 6]
    o += 6
    v = obs[o : o + 6]
    o += 6
    base = obs[o : o + 6]
    o += 6
    zs = obs[o : o + W]
    o += W
    ring = obs[o : o + W * ring_width(N)].reshape((W, ring_width(N)))
    return obs[:HEAD], A, Mt, bt, v, base, zs, ring


@njit(cache=True)
def ring_blocks(ring, N):
    """The ring's blocks as views, each sample a row (observer_views): c (W, N), g (W, N), the
    torque sent (W, N) [N m], e (W,) and the weighted residual (W, 6)."""
    return (ring[:, :N], ring[:, N : 2 * N], ring[:, 2 * N : 3 * N], ring[:, 3 * N],
            ring[:, 3 * N + 1 : 3 * N + 7])  # fmt: skip


@njit(cache=True)
def ring_columns(ring, N):
    """The ring's weighted columns of A, (W, 6 N): sample j's a_k's row a is [j, a N + k]."""
    return ring[:, 3 * N + 7 :]


@njit(cache=True)
def newly_isolated(obs, N, W, k):
    """Whether joint k was isolated at the step just taken (its samples since the onset are
    still those it was isolated with)."""
    head = observer_views(obs, N, W)[0]
    return head[ISOLATED] == k + 1.0 and head[SINCE_ONSET] == head[ONSET_TO_ISOLATION]


@njit(cache=True)
def samples_since_onset(obs, N, W):
    """Samples since the isolated fault's onset (0 when none is isolated)."""
    head = observer_views(obs, N, W)[0]
    return head[SINCE_ONSET] if head[ISOLATED] > 0 else 0.0


@njit(cache=True)
def load_weights(M):
    """The metric's weights (6,): 1 on forces, 1 / l on moments, l = sqrt(tr(I) / (3 m)) the
    load's radius of gyration (M = [m I, I_w] the load's inertia)."""
    m = M[0, 0]
    ell = math.sqrt((M[3, 3] + M[4, 4] + M[5, 5]) / (3.0 * m))
    w = np.ones(6)
    for k in range(3, 6):
        w[k] = 1.0 / ell
    return w


@njit(cache=True)
def _window_sums(ring, head, N, W, m):
    """C (N), G (N), E_0 and D (N: sum of c + g tau) over the newest m samples of the ring."""
    ring_c, ring_g, ring_sent, ring_e, _ = ring_blocks(ring, N)
    C = np.zeros(N)
    G = np.zeros(N)
    D = np.zeros(N)
    E0 = 0.0
    slot = int(head[NEXT])
    for i in range(m):
        j = (slot - 1 - i) % W
        for k in range(N):
            C[k] += ring_c[j, k]
            G[k] += ring_g[j, k]
            D[k] += ring_c[j, k] + ring_g[j, k] * ring_sent[j, k]
        E0 += ring_e[j]
    return C, G, E0, D


@njit(cache=True)
def observe_faults(obs, W, A, Mt, bt, v_L, sent_prev, limits, weights, Tc, calib_steps, settle,
                   n_sigma, detect, margin, baseline_steps):  # fmt: skip
    """Advance the estimator's state ``obs`` (observer_state_size(N, W)) by one control step
    (module docstring): A, M_t, b_t (rigid_chain_terms) and the measured twist v_L at this
    step, sent_prev (N,) the torque sent at the previous step, limits (N,) the joints' effort
    limits (what no joint can deliver more than: a loud residual whose best hypothesis needs
    more is an external force, and the team is struck until the residual is quiet; so is a
    moving one no joint explains, until it is quiet, steady or one joint's). Returns
    (joint, delivered, threshold, fault): the isolated joint (-1: none), the torque it
    delivered d^, the threshold of its shortfall test [N m], the fault's estimate f^ over the
    last period (d^ - sent for a fault that bounds the joint, the window's mean of delivered -
    sent for one that adds a torque) and whether it adds a torque (accommodated: cancelled from
    the command)."""
    N = A.shape[1]
    head, _, _, _, _, _, zs, ring = observer_views(obs, N, W)
    none = (-1, 0.0, 0.0, 0.0, False)
    record_residual(obs, N, W, A, Mt, bt, v_L, sent_prev, weights, Tc, baseline_steps)
    count = int(head[FILLED])
    if count == 0:
        return none
    if head[CALIBRATED] < calib_steps:  # CALIBRATING: learning the statistic's noise
        head[CALIBRATED] += 1.0
        if head[CALIBRATED] > settle and count == W:
            learn_noise(head, zs, ring, N, W)
        return none
    seen = max(head[NOISE_SAMPLES], 1.0)
    k_iso = int(head[ISOLATED]) - 1
    if k_iso >= 0:  # BOUNDING or ADDING: the virtual sensor of the isolated joint
        return virtual_sensor(head, zs, ring, N, W, k_iso, count, seen, sent_prev, detect,
                              n_sigma)  # fmt: skip
    # TESTING or STRUCK: the bank
    best_x, best_m, best_k, isolable, spread = bank(head, zs, ring, N, W, count, seen, n_sigma,
                                                    margin)  # fmt: skip
    C, G, E0, D = _window_sums(ring, head, N, W, best_m)
    g = max(G[best_k], 1e-300)
    d_hat = D[best_k] / g
    thr = detect + n_sigma * math.sqrt(zs[best_m - 1] / seen / g)
    best_E = C[best_k] * C[best_k] / g
    steady = is_steady(spread, W, n_sigma, zs[0], seen)
    loud = best_x > 0.0
    head[LOUD] = 1.0 if loud else 0.0
    hit = strike(head[STRUCK_BY], loud, d_hat, limits[best_k], thr, best_m, W, best_E, E0, steady)
    if hit != NOT_STRUCK:
        head[STRUCK_BY], head[QUIET] = hit, 0.0
    if head[STRUCK_BY] != NOT_STRUCK:  # STRUCK: nothing is tested until the residual is free
        struck_step(head, W, loud, steady, isolable)
        return none
    f_hat = C[best_k] / g
    floor = max(detect, FLOOR * limits[best_k])
    if loud and abs(f_hat) > floor and isolated_by_margin(obs, N, W, best_m, best_k, margin):
        tau_k = sent_prev[best_k]
        adds = abs(tau_k + f_hat) >= abs(tau_k)  # more than it is sent: a torque added
        if adds and not surplus_confirmed(head, best_k, W):
            return none
        isolate(head, best_k, best_m, f_hat, adds)
        if adds:  # -> ADDING
            return best_k, d_hat, thr, f_hat, True
        return best_k, d_hat, thr, d_hat - tau_k, False  # -> BOUNDING
    head[SURPLUS_JOINT], head[SURPLUS_RUN] = 0.0, 0.0
    return none


@njit(cache=True)
def record_residual(obs, N, W, A, Mt, bt, v_L, sent_prev, weights, Tc, baseline_steps):
    """The residual rho of the period that just ended (module docstring: from the terms stored
    at the last step and the twist now) into the ring's next slot as its bank sample [c (N), g
    (N), sent (N), e, the weighted rho (6)], the baseline's update; then this step's terms
    A, M_t, b_t, v_L stored for the next. The first step stores only."""
    head, Ap, Mp, bp, vp, base, _, ring = observer_views(obs, N, W)
    ring_c, ring_g, ring_sent, ring_e, ring_rho = ring_blocks(ring, N)
    if head[SEEN] > 0.0:
        dv = np.empty(6)
        for e in range(6):
            dv[e] = (v_L[e] - vp[e]) / Tc
        rho = np.empty(6)
        for a in range(6):
            acc = bp[a]
            for e in range(6):
                acc += Mp[a, e] * dv[e]
            for k in range(N):
                acc -= Ap[a, k] * sent_prev[k]
            rho[a] = weights[a] * acc
        j = int(head[NEXT])
        if (baseline_steps > 0 and head[FILLED] >= W and head[ISOLATED] == 0.0
                and head[STRUCK_BY] == NOT_STRUCK and head[LOUD] == 0.0):  # fmt: skip
            # the sample leaving the window joins the baseline (the model's slowly varying
            # error); while a joint is isolated, the team struck or the bank loud (what is
            # in the window is no slow error) the baseline holds
            beta = 1.0 / baseline_steps
            for a in range(6):
                base[a] += beta * (ring_rho[j, a] - base[a])
        for a in range(6):
            ring_rho[j, a] = rho[a]
            rho[a] -= base[a]
        ee = 0.0
        for a in range(6):
            ee += rho[a] * rho[a]
        for k in range(N):
            c, g = 0.0, 0.0
            for a in range(6):
                ak = weights[a] * Ap[a, k]
                c += ak * rho[a]
                g += ak * ak
            ring_c[j, k], ring_g[j, k], ring_sent[j, k] = c, g, sent_prev[k]
        cols = ring_columns(ring, N)
        for a in range(6):
            for k in range(N):
                cols[j, a * N + k] = weights[a] * Ap[a, k]
        ring_e[j] = ee
        head[NEXT] = (head[NEXT] + 1.0) % W
        head[FILLED] = min(head[FILLED] + 1.0, float(W))
        if head[ISOLATED] > 0.0:
            head[SINCE_ONSET] += 1.0
    Ap[:, :] = A
    Mp[:, :] = Mt
    bp[:] = bt
    vp[:] = v_L
    head[SEEN] = 1.0


@njit(cache=True)
def learn_noise(head, zs, ring, N, W):
    """One calibration sample of the statistic's noise: per onset m = i + 1 of a full ring,
    the mean over the joints of z_k(m)^2 = C_k(m)^2 / G_k(m) added to zs[i]."""
    ring_c, ring_g, _, _, _ = ring_blocks(ring, N)
    C, G = np.zeros(N), np.zeros(N)
    slot = int(head[NEXT])
    for i in range(W):
        j = (slot - 1 - i) % W
        acc = 0.0
        for k in range(N):
            C[k] += ring_c[j, k]
            G[k] += ring_g[j, k]
            acc += C[k] * C[k] / max(G[k], 1e-300)
        zs[i] += acc / N
    head[NOISE_SAMPLES] += 1.0


@njit(cache=True)
def virtual_sensor(head, zs, ring, N, W, k, count, seen, sent_prev, detect, n_sigma):
    """The isolated joint k's step (BOUNDING or ADDING): the torque it delivered d^ over the
    samples since the onset, its threshold, and the transitions between the two (a bound
    becomes an added torque when its fault keeps its offset as the command moves, or the
    joint reverses; an added torque becomes a bound when the joint does not follow its
    command). Returns observe_faults' (joint, delivered, threshold, fault, adds)."""
    m = int(min(head[SINCE_ONSET], float(count)))
    m = max(m, 1)
    C, G, _, D = _window_sums(ring, head, N, W, m)
    g = max(G[k], 1e-300)
    d_hat = D[k] / g
    thr = detect + n_sigma * math.sqrt(zs[m - 1] / seen / g)
    f_mean = C[k] / g
    if head[ADDS] == 0.0:
        post = int(head[SINCE_ONSET] - head[ONSET_TO_ISOLATION])  # samples since the isolation
        keeps = post <= W and _keeps_offset(ring, head, N, W, post, k, head[F_AT_ISOLATION],
                                            zs, seen, n_sigma)  # fmt: skip
        # a reversal: over a full window after SETTLE, found W periods running
        reverses = post <= SETTLE + 3 * W and reversal_confirmed(
            head, W, _reverses(ring, head, N, W, post, k, thr, zs, seen, n_sigma))  # fmt: skip
        if keeps or reverses:
            # its fault stayed while its command moved, or it delivers the other sign than
            # it is sent (no dead or saturated joint does): it adds a torque (-> ADDING)
            head[ADDS] = 1.0
            head[ACCOMMODATED_AT] = head[SINCE_ONSET]
    else:
        post = int(head[SINCE_ONSET] - head[ACCOMMODATED_AT])  # since the accommodation
        if _follows_command(ring, head, N, W, post, k, abs(f_mean)) == -1:
            head[ADDS] = 0.0  # accommodated, it does not deliver what it is sent (-> BOUNDING)
    if head[ADDS] > 0.0:
        return k, d_hat, thr, f_mean, True
    return k, d_hat, thr, d_hat - sent_prev[k], False


@njit(cache=True)
def bank(head, zs, ring, N, W, count, seen, n_sigma, margin):
    """The bank over the ring's ``count`` newest samples: the onset m and joint k whose
    hypothesis exceeds its noise threshold n_sigma^2 s_m^2 the most (by best_x: loud when > 0),
    whether one joint could be isolated from the whole window (its hypothesis explains the
    share 1 - 1/margin of the window's energy) and the residual's spread about the window's
    mean (stored samples, before the baseline: a shift does not change it). Returns (best_x,
    best_m, best_k, isolable, spread)."""
    ring_c, ring_g, _, ring_e, ring_rho = ring_blocks(ring, N)
    best_x, best_m, best_k = -math.inf, 1, 0
    C, G = np.zeros(N), np.zeros(N)
    slot = int(head[NEXT])
    e0_all = 0.0
    rs, spread = np.zeros(6), 0.0  # the weighted residual's sum and sum of squares
    for i in range(count):  # the sums over the newest m = i + 1 samples, grown one at a time
        j = (slot - 1 - i) % W
        bar = n_sigma * n_sigma * zs[i] / seen
        e0_all += ring_e[j]
        for a in range(6):
            r = ring_rho[j, a]
            rs[a] += r
            spread += r * r
        for k in range(N):
            C[k] += ring_c[j, k]
            G[k] += ring_g[j, k]
            x = C[k] * C[k] / max(G[k], 1e-300) - bar
            if x > best_x:
                best_x, best_m, best_k = x, i + 1, k
    e_all = 0.0
    for k in range(N):
        e_all = max(e_all, C[k] * C[k] / max(G[k], 1e-300))
    isolable = e_all >= (1.0 - 1.0 / margin) * e0_all
    for a in range(6):
        spread -= rs[a] * rs[a] / count
    return best_x, best_m, best_k, isolable, spread


@njit(cache=True)
def summed_fit(obs, N, W, m):
    """The one-column fits of the window's summed residual: R = sum over the newest m samples
    of (rho_j - baseline) (weighted), fitted by each joint l's summed column S_l = sum of a_lj
    (weighted) over the same samples (the fault of joint l constant since its onset: R = S_l
    f + noise). Returns (|R|^2, E (N,)), E_l = (S_l . R)^2 / |S_l|^2 the energy S_l explains
    (held to np.linalg.lstsq by a test)."""
    head, _, _, _, _, base, _, ring = observer_views(obs, N, W)
    ring_rho = ring_blocks(ring, N)[4]
    cols = ring_columns(ring, N)
    R = np.zeros(6)
    S = np.zeros((6, N))
    slot = int(head[NEXT])
    for i in range(m):
        j = (slot - 1 - i) % W
        for a in range(6):
            R[a] += ring_rho[j, a] - base[a]
            for k in range(N):
                S[a, k] += cols[j, a * N + k]
    total = 0.0
    for a in range(6):
        total += R[a] * R[a]
    E = np.zeros(N)
    for col in range(N):
        c, g = 0.0, 0.0
        for a in range(6):
            c += S[a, col] * R[a]
            g += S[a, col] * S[a, col]
        E[col] = c * c / max(g, 1e-300)
    return total, E


@njit(cache=True)
def isolated_by_margin(obs, N, W, m, k, margin):
    """Whether joint k's hypothesis over the newest m samples is isolated by the margin: the
    window's summed residual (summed_fit), fitted by one column at a time, leaves for every
    other joint l at least ``margin`` times what it leaves for k: |R|^2 - E_l >= margin
    (|R|^2 - E_k). The sum, not the samples: the twist's differentiated noise telescopes in
    it, where in the samples' energies it leaves every hypothesis the same large unexplained
    part (on arms that differ from their model no two columns were told apart); a load wrench
    or a payload error is tied to no one column."""
    total, E = summed_fit(obs, N, W, m)
    second = 0.0
    for col in range(N):
        if col != k:
            second = max(second, E[col])
    return total - second >= margin * (total - E[k])


@njit(cache=True)
def struck_step(head, W, loud, steady, isolable):
    """A struck team's step: the residual is free when it is quiet (no hypothesis loud) or,
    struck BY_MOTION, steady or one joint's to isolate; free W samples running, the team is
    released (STRUCK -> TESTING)."""
    free = not loud or (head[STRUCK_BY] == BY_MOTION and (steady or isolable))
    head[QUIET] = head[QUIET] + 1.0 if free else 0.0
    if head[QUIET] >= W:
        head[STRUCK_BY], head[QUIET] = NOT_STRUCK, 0.0


@njit(cache=True)
def surplus_confirmed(head, k, W):
    """A surplus of joint k found by the bank this period: whether it has been its finding W
    periods running (only then is it isolated, as an added torque)."""
    if head[SURPLUS_JOINT] == k + 1.0:
        head[SURPLUS_RUN] += 1.0
    else:
        head[SURPLUS_JOINT], head[SURPLUS_RUN] = k + 1.0, 1.0
    return head[SURPLUS_RUN] >= W


@njit(cache=True)
def reversal_confirmed(head, W, reverses):
    """A bounded joint found to reverse this period (``reverses``, _reverses): whether it has
    been found W periods running (a grasp's ringing after the bound's jump reverses the
    window's mean for a few periods, then not: measured on two xArm7s, a dead shoulder's
    residual swings -14..+20 N m with a period of ~10 ms; a bias keeps it)."""
    head[REVERSAL_RUN] = head[REVERSAL_RUN] + 1.0 if reverses else 0.0
    return head[REVERSAL_RUN] >= W


@njit(cache=True)
def isolate(head, k, onset, f_hat, adds):
    """Joint k isolated (TESTING -> BOUNDING, or -> ADDING when its fault adds a torque), its
    fault's onset ``onset`` samples ago and f^ = f_hat [N m] at the isolation."""
    head[SURPLUS_JOINT], head[SURPLUS_RUN], head[REVERSAL_RUN] = 0.0, 0.0, 0.0
    head[ISOLATED] = float(k + 1)
    head[SINCE_ONSET] = float(onset)
    head[ONSET_TO_ISOLATION] = float(onset)
    head[DETECTIONS] += 1.0
    head[F_AT_ISOLATION] = f_hat
    head[ADDS] = 1.0 if adds else 0.0
    if adds:
        head[ACCOMMODATED_AT] = head[SINCE_ONSET]


@njit(cache=True)
def is_steady(spread, W, n_sigma, noise_sum, seen):
    """Whether the window's residual is steady (a constant wrench: a payload error, a steady
    push): its spread about the window's mean, sum_j |rho_j - mean|^2, within STEADY W n_sigma^2
    s_1^2 (s_1^2 = noise_sum / seen, the one-sample statistic's learned noise)."""
    return spread <= STEADY * W * n_sigma * n_sigma * noise_sum / seen


@njit(cache=True)
def strike(struck, loud, delivered, limit, thr, onset, W, explained, energy, steady):
    """What strikes the team at this step (module docstring, "A force no joint can deliver"):
    BY_FORCE when the best hypothesis is loud and its joint would deliver |d^| = |delivered|
    more than its limit + thr [N m]; BY_MOTION when the team is not struck (``struck``) and
    the loud best hypothesis, its onset at the window's start (onset == W), explains less than
    EXPLAINED of the window's energy (explained < EXPLAINED energy) and the residual is not
    steady; NOT_STRUCK otherwise (the team keeps the state it had)."""
    if loud and abs(delivered) > limit + thr:
        return BY_FORCE  # no joint delivers that: a force on the team's links
    if struck == NOT_STRUCK and loud and onset == W and explained < EXPLAINED * energy:
        if not steady:
            return BY_MOTION  # no joint explains it, and it moves: a force within the limits
    return NOT_STRUCK


@njit(cache=True)
def _keeps_offset(ring, head, N, W, post, k, f0, zs, seen, n_sigma):
    """Whether joint k's fault is a torque added to its command: the bound set at the
    isolation moved the command by at least half the fault found then (f0), and the fault over
    the newest ``post`` samples less the first SETTLE (at least FOLLOW_SAMPLES) kept the sign
    and at least KEEPS of the size of f0 beyond its own threshold (n_sigma s_m / sqrt(G):
    a few samples of a lab arm's residual are noisy). A dead or saturated joint's fault
    shrinks as its command comes down to what it delivers (and on MuJoCo's soft welds, the
    residual of a
    dead joint decays with the grasp's stored torque, with the bound following it: a slope of
    delivered on sent cannot tell the two apart, the offset can)."""
    ring_c, ring_g, ring_sent, _, _ = ring_blocks(ring, N)
    slot = int(head[NEXT])
    m = min(post - SETTLE, int(head[FILLED]))
    if m < FOLLOW_SAMPLES or f0 == 0.0:
        return False
    c_sum, g_sum = 0.0, 0.0
    lo, hi = math.inf, -math.inf
    for i in range(min(post, int(head[FILLED]))):
        j = (slot - 1 - i) % W
        sent = ring_sent[j, k]
        lo, hi = min(lo, sent), max(hi, sent)
        if i < m:
            c_sum += ring_c[j, k]
            g_sum += ring_g[j, k]
    if g_sum <= 0.0 or hi - lo < MOVED * abs(f0):
        return False
    f = c_sum / g_sum
    noise = n_sigma * math.sqrt(zs[m - 1] / seen / g_sum)  # the m-sample estimate's threshold
    return f * f0 > 0.0 and abs(f) - noise >= KEEPS * abs(f0)


@njit(cache=True)
def _sent_and_delivered(ring, head, N, W, m, k):
    """Over the newest m samples of the ring, joint k's sums (sum g, sum g sent, sum g
    delivered) and the smallest and largest torque sent (g = |a_k|^2, the sample's weight)."""
    ring_c, ring_g, ring_sent, _, _ = ring_blocks(ring, N)
    slot = int(head[NEXT])
    sw, ss, sd = 0.0, 0.0, 0.0
    lo, hi = math.inf, -math.inf
    for i in range(m):
        j = (slot - 1 - i) % W
        g, sent = ring_g[j, k], ring_sent[j, k]
        sw += g
        ss += g * sent
        sd += ring_c[j, k] + g * sent  # g x delivered
        lo, hi = min(lo, sent), max(hi, sent)
    return sw, ss, sd, lo, hi


@njit(cache=True)
def _reverses(ring, head, N, W, post, k, thr, zs, seen, n_sigma):
    """Whether bounded joint k delivers the other sign than it is sent, and more than it is
    sent: over the newest ``post`` samples (those since the isolation) less the first SETTLE
    (the grasp's compliance after the bound's jump), a full window of W, the g-weighted means
    of the sent and of the delivered torque have opposite signs, |delivered| > |sent| +
    max(thr, n_sigma s_m / sqrt(G), the m-sample mean's own threshold) and |delivered| >=
    REVERSAL_SHARE |f0| (f0 the fault found at the isolation). A dead
    joint delivers nothing and a saturated one its limit, of the command's sign. A torque b
    added against a command s0 that the shortfall test isolated (|b| < 2 |s0|) and that is
    larger than it: the bound holds the joint at |b| - |s0|, where it delivers -|s0|, more
    than it is sent and more than half of b (the campaign's draws 49 and 84: a 16 N m bias
    against a -15 N m command, bounded at 4.6 N m, delivering +12 N m for 1.4 s; measured
    |delivered| / |f0| 0.67-1.15). Measured: without the share, dead joints were taken for
    added torques (the weld's rebound after the bound's jump shows the other sign at a few %
    of the fault, 0.21 N m of 3.6 on the paper team's joint 3 of arm 2, just above |sent| +
    thr: 4-9 target scenes, up to 115 mm). On lab arms (1 period's loop delay, a motor lag)
    the redistributed joints' lag shows the other sign for 5-8 periods after each jump of the
    bound, 5-8 N m against a 0.2 N m command (a dead shoulder, 74-130 mm when taken for a
    torque added): FOLLOW_SAMPLES were not enough, a window is."""
    m = min(post - SETTLE, int(head[FILLED]))
    if m < W:  # a full window: one shorter is the grasp's and the loop's transient
        return False
    sw, ss, sd, _, _ = _sent_and_delivered(ring, head, N, W, m, k)
    if sw <= 0.0:
        return False
    s_bar, d_bar = ss / sw, sd / sw
    noise = n_sigma * math.sqrt(zs[m - 1] / seen / sw)  # the m-sample mean's threshold
    return (
        s_bar * d_bar < 0.0
        and abs(d_bar) > abs(s_bar) + max(thr, noise)
        and abs(d_bar) >= REVERSAL_SHARE * abs(head[F_AT_ISOLATION])
    )


@njit(cache=True)
def _follows_command(ring, head, N, W, post, k, spread):
    """Whether an accommodated joint k's delivered torque follows what it is sent: -1 when the
    slope of delivered on sent (weighted by g) is below BOUNDED (a bound: a dead or saturated
    joint delivers what it can, whatever it is sent; accommodating it would send it ever more),
    1 otherwise, 0 when the question has no answer (the sent torque has not spread over more
    than ``spread``, the size of the accommodated fault: an accommodated bias is sent a smooth
    command, a dead joint mistaken for one is sent its own command again each period). Over the
    newest ``post`` samples (those since the accommodation began) less the first 2 SETTLE of
    them (the grasp's compliance: after the accommodation's jump of the command the residual
    takes longer to show the torque the joint delivers), at most the ring's; at least
    FOLLOW_SAMPLES."""
    ring_c, ring_g, ring_sent, _, _ = ring_blocks(ring, N)
    slot = int(head[NEXT])
    m = min(post - ACCOMMODATION_SETTLE, int(head[FILLED]))
    if m < FOLLOW_SAMPLES:
        return 0
    sw, ss, sd, lo, hi = _sent_and_delivered(ring, head, N, W, m, k)
    if hi - lo <= spread or sw <= 0.0:
        return 0
    s_bar, d_bar = ss / sw, sd / sw
    sxx, sxy = 0.0, 0.0
    for i in range(m):
        j = (slot - 1 - i) % W
        g, sent = ring_g[j, k], ring_sent[j, k]
        delivered = (ring_c[j, k] + g * sent) / max(g, 1e-300)
        sxx += g * (sent - s_bar) ** 2
        sxy += g * (sent - s_bar) * (delivered - d_bar)
    if sxx <= 0.0:
        return 0
    return -1 if sxy / sxx < BOUNDED else 1


@njit(cache=True)
def release(obs):
    """Drop the isolated joint's hypothesis (its bound is back at the limit)."""
    obs[ISOLATED] = 0.0
    obs[SINCE_ONSET] = 0.0
    obs[ADDS] = 0.0
    obs[ONSET_TO_ISOLATION] = 0.0
    obs[ACCOMMODATED_AT] = 0.0
    obs[F_AT_ISOLATION] = 0.0
    obs[REVERSAL_RUN] = 0.0


def hypothesis_fit(
    rho: np.ndarray, A: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The readable form of one hypothesis test (held to observe_faults by a test): for
    residual samples rho (m, 6) and the columns A (m, 6, N) at those samples, each joint's
    least-squares fault f^_k = argmin_f sum_j |rho_j - a_kj f|^2_W and the energy it explains,
    E_k = sum_j |rho_j|^2_W - min_f (...). Returns (f^ (N,), E (N,))."""
    r = rho * weights
    a = A * weights[None, :, None]
    N = A.shape[2]
    f, E = np.zeros(N), np.zeros(N)
    e0 = float(np.sum(r * r))
    for k in range(N):
        x = a[:, :, k].reshape(-1, 1)
        sol, *_ = np.linalg.lstsq(x, r.reshape(-1), rcond=None)
        f[k] = sol[0]
        E[k] = e0 - float(np.sum((r.reshape(-1) - x[:, 0] * sol[0]) ** 2))
    return f, E
