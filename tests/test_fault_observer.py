"""The fault estimator without torque sensors (coopmanip.control.allocation.fault_observer,
theory §13): its compiled rigid-chain terms against the readable ones, its hypothesis bank
against the readable least squares, and on plants: a dead joint isolated to the right joint
and estimated, a load wrench and a payload error not attributed to any joint."""

from __future__ import annotations

import numpy as np
import pytest

from coopmanip.control.allocation.capacity import observe_capacity
from coopmanip.control.allocation.fault_observer import (
    F_AT_ISOLATION,
    FILLED,
    ISOLATED,
    NEXT,
    SETTLE,
    _reverses,
    _window_sums,
    hypothesis_fit,
    isolated_by_margin,
    observe_faults,
    observer_state_size,
    observer_views,
    ring_blocks,
    summed_fit,
)
from coopmanip.experiments.job import run_scenario
from coopmanip.model.rigid_chain import rigid_chain, rigid_chain_terms
from coopmanip.scenario.schema import load_scenario

from .conftest import random_state

OBSERVED = "controller={kind: rigid_chain, allocation: observed, allocation_calibration_s: 0}"


def test_the_compiled_rigid_chain_terms_equal_the_readable_ones(any_arms):
    """rigid_chain_terms (the loops' form) gives (11a)'s A, M_t and b_t of rigid_chain to 1e-10
    at random states of every 6-DoF team, and (13a)'s on a team of redundant arms."""
    rng = np.random.default_rng(140)
    tm = any_arms.model
    for _ in range(5):
        s = random_state(any_arms, rng)
        q = tm.update(s)
        rc = rigid_chain(q, s, tm.arm_slices)
        A, Mt, bt = rigid_chain_terms(tm.arm_offsets, q.M, q.b_L, q.G, q.J, q.dJ, q.B, q.b_R,
                                      q.r, s.v_L, s.dq)  # fmt: skip
        for got, want in ((A, rc.A), (Mt, rc.M_t), (bt, rc.b_t)):
            assert np.abs(got - want).max() <= 1e-10 * max(1.0, np.abs(want).max())


def test_the_bank_equals_the_readable_least_squares():
    """Fed residual samples rho_j (M_t = I, b_t = rho_j, no torque sent, a still load), the
    bank's window sums give every hypothesis's f^_k and explained energy E_k of the readable
    least squares (hypothesis_fit) over the newest m samples, for every m, to 1e-10."""
    rng = np.random.default_rng(141)
    N, W = 12, 7
    w = np.array([1.0, 1.0, 1.0, 8.0, 8.0, 8.0])
    obs = np.zeros(observer_state_size(N, W))
    rhos, As = [], []
    v = np.zeros(6)
    for _ in range(W + 4):  # the ring wraps
        A = rng.normal(size=(6, N))
        rho = rng.normal(size=6)
        # this step stores A, M_t = I, b_t = rho; the next step's residual is rho through A
        observe_faults(obs, W, A, np.eye(6), rho, v, np.zeros(N), np.full(N, 1e9), w, 1e-3,
                       10**9, 0, 6.0, 0.0, 3.0, 0)  # fmt: skip
        rhos.append(rho)
        As.append(A)
    head, *_, ring = observer_views(obs, N, W)
    # samples 0..len-2 entered the ring (each on the step after it was stored)
    R, AA = np.array(rhos[:-1]), np.array(As[:-1])
    for m in range(1, W + 1):
        C, G, E0, _ = _window_sums(ring, head, N, W, m)
        f_ref, E_ref = hypothesis_fit(R[-m:], AA[-m:], w)
        np.testing.assert_allclose(C / G, f_ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(C * C / G, E_ref, rtol=1e-10, atol=1e-12)
        assert abs(E0 - float(np.sum((R[-m:] * w) ** 2))) <= 1e-10 * E0


def test_the_summed_fit_equals_the_readable_least_squares():
    """summed_fit's energies are np.linalg.lstsq's fits of the window's summed residual by each
    joint's summed column (weighted; A random at every step), for every m, to 1e-10;
    isolated_by_margin is its margin rule, checked on both sides of the margin."""
    rng = np.random.default_rng(144)
    N, W = 12, 7
    w = np.array([1.0, 1.0, 1.0, 8.0, 8.0, 8.0])
    obs = np.zeros(observer_state_size(N, W))
    rhos, As = [], []
    for _ in range(W + 4):  # the ring wraps
        A = rng.normal(size=(6, N))
        rho = rng.normal(size=6)
        observe_faults(obs, W, A, np.eye(6), rho, np.zeros(6), np.zeros(N), np.full(N, 1e9), w,
                       1e-3, 10**9, 0, 6.0, 0.0, 3.0, 0)  # fmt: skip
        rhos.append(rho)
        As.append(A)
    for m in range(1, W + 1):  # samples 0..len-2 entered the ring, each with its own A
        R = np.sum(np.array(rhos[-1 - m : -1]) * w, axis=0)
        S = np.sum(np.array(As[-1 - m : -1]), axis=0) * w[:, None]
        total, E = summed_fit(obs, N, W, m)
        assert abs(total - R @ R) <= 1e-10 * (R @ R)
        for col in range(N):
            x, *_ = np.linalg.lstsq(S[:, col : col + 1], R, rcond=None)
            left = float(np.sum((R - S[:, col] * x[0]) ** 2))
            assert abs((total - E[col]) - left) <= 1e-10 * total
        k = int(np.argmax(E))
        ratio = (total - np.max(np.delete(E, k))) / (total - E[k])
        assert isolated_by_margin(obs, N, W, m, k, 0.99 * ratio)
        assert not isolated_by_margin(obs, N, W, m, k, 1.01 * ratio)


def test_a_fault_under_a_loud_twist_noise_is_isolated_to_its_joint():
    """The margin is judged on the window's summed residual: under a differentiated twist
    noise whose per-sample energy is 25 times the fault's (the load's twist measured with a
    noise of 2e-3, M_t = I, T_c = 1 ms), a 1 N m shortfall of joint 3 is isolated to joint 3
    within a window of its onset, and no joint is isolated before it. Judged on the samples'
    energies (the noise leaves every hypothesis the same unexplained part) it never is."""
    rng = np.random.default_rng(145)
    N, W, calib, K, onset = 6, 10, 300, 420, 350
    obs = np.zeros(observer_state_size(N, W))
    A = rng.normal(size=(6, N))
    sent = np.full(N, -2.0)
    found = []
    for k in range(K):
        f = np.zeros(N)
        if k + 1 > onset:
            f[3] = 1.0
        v = rng.normal(size=6) * 2e-3
        j, *_ = observe_faults(obs, W, A, np.eye(6), A @ (sent + f), v, sent, np.full(N, 20.0),
                               np.ones(6), 1e-3, calib, 60, 6.0, 0.02, 3.0, 0)  # fmt: skip
        if j >= 0:
            found.append((k, j))
    assert found, "the fault was never isolated"
    assert found[0][1] == 3 and onset <= found[0][0] <= onset + W, found[:3]


def test_a_reversal_shorter_than_a_window_does_not_turn_a_bound_into_an_added_torque():
    """_reverses needs a full window of samples (after SETTLE) that deliver the other sign: a
    dead joint whose residual shows the other sign for 5 samples after its isolation (the
    grasp's and the loop's transient after the bound's jump: measured 5-8 N m against a 0.2
    N m command on lab arms, 1 ms loop delay) is not taken for a torque added; one that lasts
    the window is."""
    N, W = 3, 10
    for lasting, want in ((5, False), (W, True)):
        obs = np.zeros(observer_state_size(N, W))
        head, _, _, _, _, _, zs, ring = observer_views(obs, N, W)
        head[FILLED], head[NEXT], head[ISOLATED], head[F_AT_ISOLATION] = W, 0, 1.0, 4.0
        zs[:] = 1e-6  # a quiet residual: the noise threshold is thr alone
        seen = 1.0
        c, g, sent, _, _ = ring_blocks(ring, N)
        verdicts = []
        for post in range(1, SETTLE + lasting + W):
            slot = int(head[NEXT])
            rebound = SETTLE <= post < SETTLE + lasting
            delivered = 2.0 if rebound else 0.0  # the other sign than the -0.2 sent
            g[slot, 0], sent[slot, 0] = 1.0, -0.2
            c[slot, 0] = delivered - sent[slot, 0]
            head[NEXT] = (slot + 1) % W
            verdicts.append(_reverses(ring, head, N, W, post, 0, 0.5, zs, seen, 6.0))
        assert any(verdicts) is want, (lasting, verdicts)


def _columns_and_commands(rng, N, K):
    """Synthetic inputs of the estimator's unit tests: a random A (6, N) per step and constant
    commands of 1-3 N m, either sign, per joint ((K + 1, 6, N), (K + 1, N))."""
    A = rng.normal(size=(K + 1, 6, N))
    sent = np.tile(rng.uniform(1.0, 3.0, size=N) * rng.choice([-1, 1], size=N), (K + 1, 1))
    return A, sent


def test_the_bank_takes_a_shortfall_at_once_and_a_surplus_after_a_window():
    """observe_faults itself, synthetic residuals as below (M_t = I, random columns, noise
    0.05, constant commands of 1-3 N m): a 0.5 N m fault of one joint against its command (a
    shortfall) is isolated to that joint within 2 periods of its onset, as a bound; the same
    fault along the command (the joint delivers more than it is sent: a torque added, what no
    dead or saturated joint does) is isolated to that joint as an added torque once it has
    been found W periods running, not before; a surplus that lasts W / 2 periods (the welds'
    rebound after a bound's release is shorter) is never isolated, though the window's sums
    hold it for W periods more."""
    first = {}
    for case in ("short", "surplus", "brief"):
        rng = np.random.default_rng(143)
        N, W, calib, K = 12, 10, 300, 420
        obs = np.zeros(observer_state_size(N, W))
        A, sent = _columns_and_commands(rng, N, K)
        f = np.zeros((K + 1, N))
        sign = -1.0 if case == "short" else 1.0
        end = 350 + W // 2 if case == "brief" else K + 1
        f[350:end, 5] = sign * np.sign(sent[350:end, 5]) * 0.5
        found = []
        for k in range(K):
            bt = A[k] @ sent[k + 1] + A[k] @ f[k + 1] + rng.normal(size=6) * 0.05
            j, _, _, _, adds = observe_faults(obs, W, A[k], np.eye(6), bt, np.zeros(6),
                                              sent[k], np.full(N, 20.0), np.ones(6), 1e-3,
                                              calib, 60, 4.0, 0.2, 3.0, 0)  # fmt: skip
            if j >= 0:
                found.append((k, j, adds))
        first[case] = found[0] if found else None
    # the fault enters the residual of the period that ends at step 351 (f[k + 1] above)
    assert first["short"] is not None and first["short"][1:] == (5, False), first
    assert 350 <= first["short"][0] <= 352, first
    assert first["surplus"] is not None and first["surplus"][1:] == (5, True), first
    assert 350 + W - 1 <= first["surplus"][0] <= 350 + W + 2, first
    assert first["brief"] is None, first


def test_a_force_no_joint_can_deliver_strikes_the_team():
    """observe_faults on synthetic residuals (M_t = I, random columns, noise 0.05, constant
    commands of 1-3 N m, effort limits 5 N m): a push along joint 5's column that would have
    the joint deliver 7 N m against its command (no joint delivers more than its limit) for
    20 periods, then 0.5 of its command against it for 80 (a shortfall the bank would isolate,
    as it did the paper's collision), is an external force: no joint is isolated while the
    residual stays loud. After it has been quiet W periods, a real shortfall of that joint is
    isolated at once. With limits the push does not reach (100 N m), the same push is isolated
    as joint 5 (a torque added, once found W periods running): the limit is what refuses it."""
    first = {}
    for limit in (5.0, 100.0):
        rng = np.random.default_rng(144)
        N, W, calib, K = 12, 10, 300, 560
        obs = np.zeros(observer_state_size(N, W))
        A, sent = _columns_and_commands(rng, N, K)
        s5 = sent[:, 5]
        f = np.zeros((K + 1, N))
        f[350:370, 5] = -np.sign(s5[350:370]) * (np.abs(s5[350:370]) + 7.0)
        f[370:450, 5] = -1.5 * s5[370:450]
        f[500:, 5] = -0.5 * s5[500:]
        found = []
        for k in range(K):
            bt = A[k] @ sent[k + 1] + A[k] @ f[k + 1] + rng.normal(size=6) * 0.05
            j = observe_faults(obs, W, A[k], np.eye(6), bt, np.zeros(6), sent[k],
                               np.full(N, limit), np.ones(6), 1e-3, calib, 60, 4.0, 0.2, 3.0,
                               0)[0]  # fmt: skip
            if j >= 0:
                found.append((k, j))
        first[limit] = found[0]
    assert first[100.0][1] == 5 and 350 <= first[100.0][0] < 390, first
    assert first[5.0][1] == 5 and 500 <= first[5.0][0] < 505, first


def _first_isolation(seed, wrench, f, limit=20.0, K=560, moving=1.0):
    """observe_faults on synthetic residuals (M_t = I, random columns, noise 0.05, constant
    commands of 1-3 N m, effort limits ``limit``): wrench(k, rng) the load-space wrench of
    period k, f (K + 1, N) the joints' faults. ``moving``: the share of each period's columns
    drawn anew (1: a random A every period; below 1, A moves about a fixed one, as a plant's
    does with its configuration). Returns the first (step, joint) isolated, or None."""
    rng = np.random.default_rng(seed)
    N, W, calib = 12, 10, 300
    obs = np.zeros(observer_state_size(N, W))
    A, sent = _columns_and_commands(rng, N, K)
    A = A[0] + moving * (A - A[0])
    faults = f(sent)
    for k in range(K):
        bt = A[k] @ sent[k + 1] + A[k] @ faults[k + 1] + wrench(k + 1, rng)
        bt = bt + rng.normal(size=6) * 0.05
        j = observe_faults(obs, W, A[k], np.eye(6), bt, np.zeros(6), sent[k],
                           np.full(N, limit), np.ones(6), 1e-3, calib, 60, 4.0, 0.2, 3.0,
                           0)[0]  # fmt: skip
        if j >= 0:
            return k, j
    return None


def _shortfalls(*spans):
    """f(sent): joint 5 delivers half its command over each span [a, b)."""

    def f(sent):
        out = np.zeros_like(sent)
        for a, b in spans:
            out[a:b, 5] = -0.5 * sent[a:b, 5]
        return out

    return f


def test_a_moving_residual_no_joint_explains_strikes_the_team():
    """A push on the team that moves (a wrench of size 3 in a new random direction every
    period, for 50 periods: over the whole window no joint explains half of it, and it is far
    from steady) with a brief one-column residual on top (joint 5 short of half its command
    for 6 periods, as the mixed team's shoulder showed after the paper's collision) is a force
    on the team: nothing is isolated while it lasts. Once the residual has been quiet W
    periods, a real shortfall of that joint is isolated at once. Without the push the brief
    shortfall is isolated at its onset: the push is what refuses it. And a shortfall that
    starts as the push ends, with no quiet period between (a dead joint's own residual can
    strike the team while its command is near zero: the campaign's draw 6, 0.02 N m), is
    isolated once one joint explains the window W periods running, within 2 W + 2 periods."""

    def ringing(size):
        def wrench(k, rng):
            if not 350 <= k < 400:
                return np.zeros(6)
            d = rng.normal(size=6)
            return size * d / np.linalg.norm(d)

        return wrench

    alone = _first_isolation(145, ringing(0.0), _shortfalls((380, 386), (500, 561)))
    pushed = _first_isolation(145, ringing(3.0), _shortfalls((380, 386), (500, 561)))
    assert alone is not None and alone[1] == 5 and 380 <= alone[0] < 383, alone
    assert pushed is not None and pushed[1] == 5 and 500 <= pushed[0] < 503, pushed
    after = _first_isolation(145, ringing(3.0), _shortfalls((400, 561)))
    assert after is not None and after[1] == 5 and 400 <= after[0] < 422, after


def test_a_steady_wrench_does_not_hide_a_joint_fault():
    """A constant wrench on the load from period 350 on (size 1, 20x the noise: a payload error
    or a steady push; no joint explains it) strikes nothing: a shortfall of joint 5 at period
    450 is still isolated at once, as without the wrench. The columns move by 5 % a period
    about fixed ones, as a plant's do (drawn anew every period, the window's summed columns
    are random sums, one of which explains a constant wrench by chance)."""
    for size in (0.0, 1.0):

        def wrench(k, rng, size=size):
            p = np.array([0.6, -0.3, 0.5, 0.2, -0.4, 0.3])
            return size * p / np.linalg.norm(p) if k >= 350 else np.zeros(6)

        found = _first_isolation(146, wrench, _shortfalls((450, 601)), K=600, moving=0.05)
        assert found is not None and found[1] == 5 and 450 <= found[0] < 453, (size, found)


def test_the_baseline_learns_a_slow_error_and_not_a_push():
    """The baseline (50 periods) takes a slow load-space error out (a wrench drifting with a
    10 s period, amplitude 2, 40x the noise: a lab arm's model error) and holds while the bank
    is loud or the team struck: a push that moves (size 30 in a direction that varies about a
    fixed one, 50 periods) leaves it where the drift alone takes it (within 0.3); nothing is
    isolated. Learning from every sample leaving the window, the push moves it past that (the
    mutant observer-baseline-learns-the-loud)."""
    rng = np.random.default_rng(147)
    N, W, calib, K = 12, 10, 300, 520
    obs = np.zeros(observer_state_size(N, W))
    A = rng.normal(size=(6, N))
    sent = np.full(N, 2.0)
    drift_dir = np.array([0.2, 0.5, -0.4, 0.1, 0.3, -0.6])
    push_dir = np.array([0.6, -0.3, 0.5, 0.2, -0.4, 0.3])
    found, bases = [], {}
    for k in range(K):
        w = 2.0 * np.sin(2 * np.pi * k * 1e-3 / 10.0) * drift_dir
        if 400 <= k < 450:
            d = push_dir + 0.5 * rng.normal(size=6)
            w = w + 30.0 * d / np.linalg.norm(d)
        bt = A @ sent + w + rng.normal(size=6) * 0.05
        j = observe_faults(obs, W, A, np.eye(6), bt, np.zeros(6), sent, np.full(N, 1e3),
                           np.ones(6), 1e-3, calib, 60, 6.0, 0.02, 3.0, 50)[0]  # fmt: skip
        found += [(k, j)] if j >= 0 else []
        bases[k] = observer_views(obs, N, W)[5].copy()
    assert not found, found[:3]
    drift = 2.0 * (np.sin(2 * np.pi * 0.5 / 10.0) - np.sin(2 * np.pi * 0.399 / 10.0)) * drift_dir
    moved = bases[500] - bases[399]
    assert np.linalg.norm(moved - drift) <= 0.3, (moved, drift)


def test_a_fault_below_a_thousandth_of_its_limit_is_not_reported():
    """The same shortfall (half of a 1-3 N m command) is isolated at once on joints with 20 N m
    limits and never on joints with 5000 N m limits (FLOOR: a thousandth, 5 N m, above every
    such fault)."""
    none = lambda k, rng: np.zeros(6)  # noqa: E731
    assert _first_isolation(147, none, _shortfalls((400, 561)))[1] == 5
    assert _first_isolation(147, none, _shortfalls((400, 561)), limit=5000.0) is None


def test_every_isolation_reported_acts_on_its_joint():
    """observe_capacity on synthetic residuals (M_t = I, a still load, random columns A, noise
    0.05, constant commands): short shortfalls of 0.1-0.4 N m on random joints, many near the
    threshold. Every step that reports a fault (f^ != 0) bounds that joint below its limit or
    cancels it: a hypothesis the bank isolates whose shortfall is within the threshold at a
    joint at its limit is released the same step and not reported (the paper's collision in
    the fused mode was such a one). Non-vacuous: the bank isolated at least 20 hypotheses more
    than were reported."""
    rng = np.random.default_rng(142)
    N, W, calib, K = 12, 10, 300, 3000
    limits = np.full(N, 20.0)
    cap = limits.copy()
    obs = np.zeros(observer_state_size(N, W))
    fault = np.zeros(N)
    M = np.eye(6)
    A, sent = _columns_and_commands(rng, N, K)
    f = np.zeros((K + 1, N))
    t = calib + 20
    while t < K - 40:
        j, L = rng.integers(N), rng.integers(3, 30)
        f[t : t + L, j] = -np.sign(sent[t : t + L, j]) * rng.uniform(0.1, 0.4)
        t += L + rng.integers(20, 60)
    acted, quiet, episodes, was = 0, 0, 0, False
    for k in range(K):
        # the b_t stored now enters the next step's residual, with the next step's sent torque
        bt = A[k] @ sent[k + 1] + A[k] @ f[k + 1] + rng.normal(size=6) * 0.05
        _, cancel = observe_capacity(cap, limits, obs, W, A[k], M, bt, np.zeros(6), sent[k], M,
                                     0.2, 2000.0, 1e-3, calib, 4.0, 3.0, 0, fault)  # fmt: skip
        now = bool(np.any(fault != 0.0))
        if now:
            j = int(np.flatnonzero(fault)[0])
            acts = bool(cap[j] < limits[j] or cancel)
            acted += int(acts)
            quiet += int(not acts)
        episodes += int(now and not was)
        was = now
    isolations = int(observer_views(obs, N, W)[0][8])
    assert quiet == 0 and acted > 100
    assert isolations >= episodes + 20, (isolations, episodes)


def _run(scenario, sets):
    sc = load_scenario(scenario, sets)
    log, metrics = run_scenario(sc, None, figure=False)
    assert not log.meta["diverged"]
    return log, metrics


def test_a_dead_joint_on_the_rigid_chain_plant_is_isolated_and_estimated():
    """The plant the residual is exact for ((11a), the rigid-chain plant; the Python loop):
    joint 3 of arm 1 dead from 0.3 s. Detected 1 ms after the onset (the first period that
    shows it), isolated to that joint and no other, the missing torque of that period estimated
    within 2 %, and afterwards the joint's delivered torque (what the bound holds it to) within
    2 % of the torque it had before the fault."""
    log, m = _run(
        "paper",
        [
            "plant={kind: rigid_chain}",
            "duration_s=0.45",
            "windows={}",
            OBSERVED,
            "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 0.3, "
            "t_end_s: 0.45}]",
        ],
    )
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2]
    t = log["t"]
    k = int(np.searchsorted(t, det[0]["t_s"] - 1e-9))
    assert det[0]["t_s"] <= 0.3 + 0.0011
    # the fault of the last period: what the joint delivered less what it was sent
    f = log["tau_applied"][k - 1, 2] - log["tau_sent"][k - 1, 2]
    removed = abs(f)
    assert removed > 1.0
    assert abs(log["fault_estimate"][k, 2] - f) <= 0.02 * removed
    assert np.abs(log["fault_estimate"][:, [0, 1, *range(3, 12)]]).max() == 0.0
    # the bound the estimator holds the joint to: its delivered torque, zero for a dead joint
    late = slice(k + 20, len(t))
    assert np.abs(log["tau_hi"][late, 2]).max() <= 0.02 * removed + 0.05


@pytest.mark.parametrize(
    "dist",
    [
        "[{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0.5, 0], t_start_s: 1.0, t_end_s: 1.8}]",
        "[{kind: payload_mismatch, mass_scale: 1.5}]",
        "[{kind: payload_mismatch, mass_scale: 0.5}]",
    ],
    ids=["load-wrench", "payload+50%", "payload-50%"],
)
def test_a_load_wrench_or_a_payload_error_is_not_a_joint_fault(dist):
    """MuJoCo, the paper's team, 2 s: a load-space disturbance that no single joint explains
    (the rank-one fit and the isolation margin refuse it) raises no detection."""
    log, m = _run("paper", ["duration_s=2.0", "windows={}", OBSERVED, f"disturbances={dist}"])
    assert m["fault_detections"] == []
    assert np.abs(log["fault_estimate"]).max() == 0.0


@pytest.mark.parametrize("bias_nm", [2.0, -2.0])
def test_a_bias_either_way_is_found_estimated_and_cancelled(bias_nm):
    """The rigid-chain plant, a 2 N m bias on joint 3 of arm 1 from 0.3 s. Against the command:
    detected 1 ms after the onset on that joint only, first bounded as a shortfall, then found
    to follow its command (SETTLE + 2 periods later). Along it (the joint delivers more than it
    is sent: a surplus): detected on that joint only once the bank has found it W = 10 periods
    running (10-12 ms after the onset), as a torque added. Either way f^ within 2 % of the bias,
    and accommodated: from 10 ms after the detection on the torque sent is the command less the
    bias (within 2 %), the bound back at its limit."""
    log, m = _run(
        "paper",
        [
            "plant={kind: rigid_chain}",
            "duration_s=0.35",
            "windows={}",
            OBSERVED,
            f"disturbances=[{{kind: torque_bias, arm: 0, joint: 2, bias_nm: {bias_nm}, "
            "t_start_s: 0.3, t_end_s: 0.35}]",
        ],
    )
    t = log["t"]
    k0 = int(np.searchsorted(t, 0.3 - 1e-9))
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2]
    k = int(np.searchsorted(t, det[0]["t_s"] - 1e-9))
    if bias_nm * log["tau_sent"][k0, 2] > 0:  # along the command
        assert 0.3 + 0.0095 <= det[0]["t_s"] <= 0.3 + 0.0125
    else:
        assert det[0]["t_s"] <= 0.3 + 0.0011
    assert abs(log["fault_estimate"][k, 2] - bias_nm) <= 0.02 * abs(bias_nm)
    late = slice(k + 10, len(t))
    cancel = log["tau_sent"][late, 2] - log["tau_cmd"][late, 2]
    assert np.abs(cancel + bias_nm).max() <= 0.02 * abs(bias_nm)
    limit = float(log.meta["torque_limits"][2])
    assert np.abs(log["tau_hi"][late, 2] - limit).max() == 0.0
    assert np.abs(log["fault_estimate"][late, 2] - bias_nm).max() <= 0.02 * abs(bias_nm)
    assert np.abs(np.delete(log["fault_estimate"], 2, axis=1)).max() == 0.0


def test_a_bias_against_the_command_larger_than_it_is_cancelled_not_held():
    """The rigid-chain plant, a -12 N m bias on joint 3 of arm 1 from 0.3 s against its +8.1
    N m command: the joint delivers -3.9 N m where it is sent +8.1, a shortfall at once, which
    the bound (|d^| = 3.9) then holds at +3.9 while the joint delivers -8.1: the other sign, no
    dead or saturated joint's behaviour. Detected 1 ms after the onset on that joint only, then
    accommodated once a window of the reversal (after SETTLE) has been found W periods running
    (a shorter reversal is the grasp's and the loop's transient after the bound's jump,
    measured on lab arms, or its ringing, on xArm7s): from SETTLE + 2 W + 1 periods on the
    torque sent is the command plus 12 N m (within 2 %), the bound at the limit; the load's RMS
    error over [0.3, 0.4) s <= 1.2 mm (1.0 measured; 0.36 with 4 periods' evidence, 0.62 with
    one window's; held at the bound instead: 3.2)."""
    log, m = _run(
        "paper",
        [
            "plant={kind: rigid_chain}",
            "duration_s=0.4",
            "windows={}",
            OBSERVED,
            "disturbances=[{kind: torque_bias, arm: 0, joint: 2, bias_nm: -12.0, "
            "t_start_s: 0.3, t_end_s: 0.4}]",
        ],
    )
    t = log["t"]
    k0 = int(np.searchsorted(t, 0.3 - 1e-9))
    assert 6.0 < log["tau_sent"][k0, 2] < 12.0  # (the scene: a command the bias exceeds)
    det = m["fault_detections"]
    assert [d["joint"] for d in det] == [2] and det[0]["t_s"] <= 0.3 + 0.0011
    k = int(np.searchsorted(t, det[0]["t_s"] - 1e-9))
    late = slice(k + SETTLE + 2 * 10 + 1, len(t))  # W = 10 periods (allocation_window_s 0.01)
    cancel = log["tau_sent"][late, 2] - log["tau_cmd"][late, 2]
    assert np.abs(cancel - 12.0).max() <= 0.02 * 12.0
    limit = float(log.meta["torque_limits"][2])
    assert np.abs(log["tau_hi"][late, 2] - limit).max() == 0.0
    e = np.linalg.norm(log["x_L"][k0:, :3] - log["x_r"][k0:, :3], axis=1)
    assert float(np.sqrt(np.mean(e**2))) <= 1.2e-3


def test_on_redundant_arms_a_dead_shoulder_is_bounded_not_taken_for_a_bias():
    """MuJoCo, two xArm7s (7-DoF: A = G Jbar^T, theory §14), exact arms, observed: arm 1's
    shoulder (joint 2) dead from 4 s. One detection, that joint, within 5 ms; the load's RMS
    error over [4, 4.5) s <= 0.3 mm (0.04 measured). After the bound's jump the grasp rings
    (the joint's residual swings -14..+20 N m, a period of ~10 ms) and a window's mean reverses
    for a few periods: taken for a torque added, the shoulder was accommodated to its limit
    and the load moved 5.6 mm RMS over [4, 7) s (reversal_confirmed: W periods running)."""
    log, m = _run(
        "xarm7",
        [
            "controller={kind: rigid_chain, allocation: observed}",
            "duration_s=4.5",
            "windows={}",
            "disturbances=[{kind: joint_failure, mode: free, arm: 0, joint: 1, "
            "t_start_s: 4.0, t_end_s: 4.5}]",
        ],
    )
    det = [(d["joint"], d["t_s"]) for d in m["fault_detections"]]
    assert len(det) == 1 and det[0][0] == 1 and det[0][1] <= 4.005 + 1e-9, det
    t = log["t"]
    k0 = int(np.searchsorted(t, 4.0 - 1e-9))
    e = np.linalg.norm(log["x_L"][k0:, :3] - log["x_r"][k0:, :3], axis=1)
    assert float(np.sqrt(np.mean(e**2))) <= 0.3e-3


def test_the_diagnosis_scores_detections_against_the_fault():
    """fault_diagnosis: detected, the isolated joint and the delay from the first detection in
    the fault's window (from the onset, and from the fault's first effect), the estimate
    error against the previous step's fault (the sign of each kind's logged effect), false
    alarms outside the window (or any, without a fault)."""
    from coopmanip.analysis.metrics import fault_diagnosis
    from coopmanip.runlog import RunLog

    t = np.arange(10) * 0.1
    eff = np.zeros((10, 3))
    eff[4:8, 1] = 2.0  # the torque a saturation removed: f = -2
    fe = np.zeros((10, 3))
    fe[5:8, 1] = -1.9  # the estimate, one step behind
    log = RunLog({"t": t, "dist_effect": eff, "fault_estimate": fe}, {})
    det = [{"t_s": 0.5, "joint": 1}, {"t_s": 0.95, "joint": 2}]
    d = fault_diagnosis(log, det, [("torque_saturation", 1, 0.4, 0.8)])
    assert d["detected"] and d["isolated_joint"] == 1
    assert d["detection_delay_s"] == pytest.approx(0.1)
    assert d["estimate_error_nm"] == pytest.approx(0.1)
    assert d["false_alarm"] and d["wrong_detections"] == 1
    d = fault_diagnosis(log, det[:1], [("torque_bias", 1, 0.4, 0.8)])  # a bias: f = +effect
    assert d["estimate_error_nm"] == pytest.approx(3.9) and not d["false_alarm"]
    assert fault_diagnosis(log, [], [])["false_alarm"] is False
    assert fault_diagnosis(log, det, [])["wrong_detections"] == 2
    assert fault_diagnosis(log, det, [("joint_failure", 0, 0, 1)] * 2)["detected"] is None
    # a saturation from 0.2 s that binds at 0.4 s (the first nonzero effect): the delay from
    # the onset counts the 0.2 s in which it did not act, the delay from its effect does not
    d = fault_diagnosis(log, det[:1], [("torque_saturation", 1, 0.2, 0.8)])
    assert d["detection_delay_s"] == pytest.approx(0.3)
    assert d["first_effect_s"] == pytest.approx(0.4)
    assert d["detection_delay_effect_s"] == pytest.approx(0.1)
    d = fault_diagnosis(log, [], [("torque_saturation", 0, 0.2, 0.8)])  # never acts, undetected
    assert d["first_effect_s"] is None and d["detection_delay_effect_s"] is None


def test_the_strike_rule_at_its_thresholds():
    """strike() on each side of each of its thresholds (a threshold moved tenfold, or a
    comparison turned, fails here): the joint's limit + thr for BY_FORCE; EXPLAINED of the
    window's energy, the onset at the window's start and not steady for BY_MOTION; quiet
    hypotheses strike nothing; a team struck by force is not re-struck by motion."""
    from coopmanip.control.allocation.fault_observer import (
        BY_FORCE,
        BY_MOTION,
        EXPLAINED,
        NOT_STRUCK,
        strike,
    )  # fmt: skip

    W, lim, thr = 20, 30.0, 2.0
    assert strike(NOT_STRUCK, True, 32.1, lim, thr, 3, W, 9.0, 10.0, True) == BY_FORCE
    assert strike(NOT_STRUCK, True, -32.1, lim, thr, 3, W, 9.0, 10.0, True) == BY_FORCE
    assert strike(NOT_STRUCK, True, 31.9, lim, thr, 3, W, 9.0, 10.0, True) == NOT_STRUCK
    assert strike(NOT_STRUCK, False, 40.0, lim, thr, 3, W, 9.0, 10.0, True) == NOT_STRUCK
    e0 = 10.0
    below, above = 0.9 * EXPLAINED * e0, 1.1 * EXPLAINED * e0
    assert strike(NOT_STRUCK, True, 5.0, lim, thr, W, W, below, e0, False) == BY_MOTION
    assert strike(NOT_STRUCK, True, 5.0, lim, thr, W, W, above, e0, False) == NOT_STRUCK
    assert strike(NOT_STRUCK, True, 5.0, lim, thr, W, W, below, e0, True) == NOT_STRUCK  # steady
    assert strike(NOT_STRUCK, True, 5.0, lim, thr, W - 1, W, below, e0, False) == NOT_STRUCK
    assert strike(NOT_STRUCK, False, 5.0, lim, thr, W, W, below, e0, False) == NOT_STRUCK
    assert strike(BY_FORCE, True, 5.0, lim, thr, W, W, below, e0, False) == NOT_STRUCK
    assert strike(BY_MOTION, True, 32.1, lim, thr, W, W, below, e0, False) == BY_FORCE
    assert 0.3 < EXPLAINED < 0.9  # (measured: faults 0.947-0.992, collisions 0.07-0.59)


def test_a_steady_residual_at_its_threshold():
    """is_steady: the spread about the window's mean within STEADY W n_sigma^2 s_1^2, and not
    at 1.1 times that (STEADY, W, n_sigma and the noise each scale it)."""
    from coopmanip.control.allocation.fault_observer import STEADY, is_steady

    W, n_sigma, noise_sum, seen = 20, 4.0, 3.0, 6.0
    bar = STEADY * W * n_sigma**2 * noise_sum / seen
    assert is_steady(0.99 * bar, W, n_sigma, noise_sum, seen)
    assert not is_steady(1.01 * bar, W, n_sigma, noise_sum, seen)
    assert bar == pytest.approx(6.0 * 20 * 16.0 * 0.5)  # STEADY is 6: a tenfold change fails


def test_the_diagnosis_window_edges():
    """A detection counts as the fault's from its onset t0 (inclusive) to its end t1
    (exclusive): one step before the onset is a false alarm and no detection, and it is not
    the fault's first detection when one follows; after t1, a detection within the grace is
    not a false alarm, one after it is."""
    from coopmanip.analysis.metrics import FALSE_ALARM_GRACE_S, fault_diagnosis
    from coopmanip.runlog import RunLog

    t = np.arange(100) * 0.01
    log = RunLog({"t": t}, {})
    fault = [("joint_failure", 1, 0.4, 0.8)]
    early = {"t_s": 0.39, "joint": 1}
    d = fault_diagnosis(log, [early], fault)
    assert d["detected"] is False and d["false_alarm"] is True and d["wrong_detections"] == 1
    d = fault_diagnosis(log, [early, {"t_s": 0.45, "joint": 1}], fault)
    assert d["detected"] and d["detection_delay_s"] == pytest.approx(0.05)  # not -0.01
    d = fault_diagnosis(log, [{"t_s": 0.4, "joint": 1}], fault)
    assert d["detected"] and d["detection_delay_s"] == 0.0 and d["false_alarm"] is False
    d = fault_diagnosis(log, [{"t_s": 0.8, "joint": 1}], fault)
    assert d["detected"] is False and d["false_alarm"] is False
    late = 0.8 + FALSE_ALARM_GRACE_S
    d = fault_diagnosis(log, [{"t_s": late - 0.01, "joint": 1}], fault)
    assert d["false_alarm"] is False
    d = fault_diagnosis(log, [{"t_s": late + 0.01, "joint": 1}], fault)
    assert d["false_alarm"] is True
    assert 0.02 <= FALSE_ALARM_GRACE_S <= 0.5


def _phases(seed, sent_of, f_of, K=700, limit=20.0, layer=True):
    """observe_capacity (layer=False: the estimator alone, observe_faults, which releases no
    hypothesis) on synthetic residuals (M_t = I, a still load, random columns A, noise 0.05;
    the commands sent_of(K + 1, N) and the joints' faults f_of(sent) given), the estimator's
    phase after every step."""
    from coopmanip.control.allocation.fault_observer import phase

    rng = np.random.default_rng(seed)
    N, W, calib = 12, 10, 300
    A = rng.normal(size=(K + 1, 6, N))
    sent = sent_of(K + 1, N)
    f = f_of(sent)
    limits = np.full(N, limit)
    cap, fault, M = limits.copy(), np.zeros(N), np.eye(6)
    obs = np.zeros(observer_state_size(N, W))
    out = []
    for k in range(K):
        bt = A[k] @ sent[k + 1] + A[k] @ f[k + 1] + rng.normal(size=6) * 0.05
        if layer:
            observe_capacity(cap, limits, obs, W, A[k], M, bt, np.zeros(6), sent[k], M, 0.2,
                             2000.0, 1e-3, calib, 4.0, 3.0, 0, fault)  # fmt: skip
        else:
            observe_faults(obs, W, A[k], M, bt, np.zeros(6), sent[k], limits, np.ones(6), 1e-3,
                           calib, 60, 4.0, 0.2, 3.0, 0)  # fmt: skip
        out.append(phase(obs, calib))
    return out


def _transitions(phases):
    return [(a, b) for a, b in zip(phases, phases[1:], strict=False) if a != b]


def test_every_transition_of_the_estimator_is_in_its_table_and_each_is_taken():
    """Five synthetic runs (a shortfall that ends; a push no joint can deliver; a torque added
    along the command; a bias against a command that then ramps; an accommodated joint that
    then delivers 2.5 N m and a quarter of its command's swing, the estimator alone: the layer
    would release it the same step, as it delivers more than a bound would let it) take every
    transition of TRANSITIONS, and none that is not in it; each run the one its case names.
    A joint that follows its command (the slope 1, BOUNDED 0.5 below) stays accommodated."""
    from coopmanip.control.allocation.fault_observer import TRANSITIONS, Phase

    P = Phase
    steady = lambda K, N: np.tile(np.linspace(1.0, 3.0, N), (K, 1))  # noqa: E731

    def on(a, b, j=5, of=lambda s: -0.5 * s):
        def f(sent):
            out = np.zeros_like(sent)
            out[a:b, j] = of(sent[a:b, j])
            return out

        return f

    runs = {}
    runs["shortfall"] = _phases(150, steady, on(400, 450))
    beyond = lambda s: -(np.abs(s) + 7.0) * np.sign(s)  # noqa: E731 (past a 5 N m limit)
    runs["push"] = _phases(151, steady, on(400, 420, of=beyond), limit=5.0)
    runs["added"] = _phases(152, steady, on(400, 500, of=lambda s: 0.5 * np.sign(s)))

    def ramp(K, N):
        s = steady(K, N)
        s[401:, 5] += 0.2 * np.arange(K - 401)  # (from the isolation on)
        return s

    runs["ramped"] = _phases(153, ramp, on(400, 700, of=lambda s: -0.5 + 0 * s), K=520)

    def wobble(K, N):
        s = steady(K, N)
        s[400:, 5] = 2.0 + 1.5 * np.sin(np.arange(K - 400) * 0.7)
        return s

    def added_then_stuck(sent):  # 0.6 N m added along the command, then 2.5 N m delivered
        out = np.zeros_like(sent)  # and a quarter of the command's swing (a slope of 0.25)
        out[400:430, 5] = 0.6
        out[430:, 5] = 2.5 + 0.25 * (sent[430:, 5] - 2.0) - sent[430:, 5]
        return out

    runs["stuck"] = _phases(154, wobble, added_then_stuck, K=520, layer=False)
    # the same torque added, the joint following its swinging command (a slope of 1): it
    # stays accommodated
    follows = _phases(154, wobble, on(400, 520, of=lambda s: 0.6 + 0 * s), K=520, layer=False)
    assert (P.TESTING, P.ADDING) in _transitions(follows)
    assert (P.ADDING, P.BOUNDING) not in _transitions(follows), _transitions(follows)
    taken = {t for ph in runs.values() for t in _transitions(ph)}
    assert taken <= set(TRANSITIONS), {k: _transitions(v) for k, v in runs.items()}
    assert set(TRANSITIONS) <= taken, set(TRANSITIONS) - taken
    assert _transitions(runs["shortfall"]) == [
        (P.CALIBRATING, P.TESTING), (P.TESTING, P.BOUNDING), (P.BOUNDING, P.TESTING)
    ], runs["shortfall"]  # fmt: skip
    assert (P.TESTING, P.STRUCK) in _transitions(runs["push"])
    assert (P.TESTING, P.ADDING) in _transitions(runs["added"])
    assert (P.BOUNDING, P.ADDING) in _transitions(runs["ramped"])
    assert (P.ADDING, P.BOUNDING) in _transitions(runs["stuck"])
