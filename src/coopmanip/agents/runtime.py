"""An agent's process: its :class:`~coopmanip.agents.agent.ArmAgent` on the bus.

Handshake: HELLO (the run hash, the process id, a nonce) to the plant server, which answers
START, or STOP with the reason it refuses the agent. Then, per period k: the driver's
MEASUREMENT of k arrives; the agent publishes its ARM_STATE of k; once it has every live peer's
ARM_STATE of k (lockstep: a barrier per period), it
updates and sends its COMMAND of k. A LOST from the plant stops the team: the agent hands its
arm to its driver (sends nothing more). STOP ends the run; the agent writes its log.
"""

from __future__ import annotations

import math
import os
import queue
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, DivergenceError, IncompleteError
from ..runlog import RunLog
from .agent import ArmAgent, OwnMeasurement, PeerState
from .messages import Kind, MessageError, decode, encode, hash_payload, run_id
from .server import STOP_REASONS
from .setup import (
    EXCHANGE_CODES,
    AgentSettings,
    Layout,
    lost_message,
    pre_start_size,
    run_hash,
)
from .transport import Bus


class AgentRefused(ConfigError):
    """The plant server refused this agent (another run, an arm it lacks, a second agent)."""


@dataclass
class AgentResult:
    log: dict[str, Any]
    meta: dict[str, Any]


def _get(q: queue.Queue, deadline: float) -> Any:
    """The next item by ``deadline`` (monotonic clock); queue.Empty after it. One already
    queued is returned even past the deadline (a loop whose deadline has passed still reads
    what came: a STOP is never left unread)."""
    left = deadline - time.monotonic()
    if left <= 0:
        return q.get_nowait()
    return q.get(timeout=left)


def run_agent(
    sc: Any, settings: AgentSettings, arm: int, connect: str, log_path: str | Path | None
) -> AgentResult:
    """Run arm ``arm``'s agent against the plant server at ``connect`` until the run ends."""
    agent = ArmAgent(arm)
    agent.configure(sc, settings)
    # before connecting: a compile holds the GIL for seconds, in which zenoh's threads could
    # not answer, and the router would end the session at its lease
    expected = expected_layout(sc, agent)
    agent.warm_up(expected)
    hexd = run_hash(sc, settings)
    rid = run_id(hexd)
    n = agent.team.n
    K = int(round(sc.duration_s / sc.control_period_s))
    bus = Bus(hexd, "client", None, connect)
    inbox: queue.Queue = queue.Queue()
    nonce = secrets.randbits(52)
    try:
        bus.subscribe_global(f"reply/{nonce}", inbox)
        bus.subscribe(f"agent/{arm}", inbox)
        bus.subscribe("state/*", inbox)
        bus.subscribe("team", inbox)
        token = bus.alive(f"alive/{arm}")

        def on_plant(key: str, alive: bool) -> None:
            if not alive:
                inbox.put(PLANT_GONE)

        bus.watch_alive("alive/plant", on_plant)
        hello = np.concatenate([hash_payload(hexd), [float(os.getpid()), float(nonce)]])
        layout = _wait_start(
            inbox, rid, settings, agent,
            lambda: bus.put_global("hello", encode(Kind.HELLO, arm, -1, rid, hello)),
        )  # fmt: skip
        if layout != expected:
            raise ConfigError(
                "plant", f"sensors {layout}", f"the scenario's sensors {expected} (another plant?)"
            )
        agent.activate(layout, K)
        meta = _periods(agent, bus, inbox, rid, layout, settings, n, K)
        agent.deactivate()
        del token
    finally:
        bus.close()
    meta.update(arm=arm, pid=os.getpid())
    if log_path is not None:  # (atomically: a killed agent leaves no half-written log)
        RunLog(agent.log, meta).save(Path(log_path))
    return AgentResult(agent.log, meta)


def expected_layout(sc: Any, agent: ArmAgent) -> Layout:
    """The sensors the scenario's plant has (the MuJoCo plant's joint torque sensors always,
    its wrist sensors where the scenario fits them); the plant's START must agree."""
    dofs = tuple(sl.stop - sl.start for sl in agent.team.arm_slices)
    wrist = bool(getattr(sc.plant, "wrist_force_torque", False))
    return Layout(dofs, True, wrist, agent.exchange_kind)


PLANT_GONE = b"plant-gone"  # (put into an agent's inbox when the plant's token vanishes)
HELLO_EVERY_S = 0.25  # an agent repeats its HELLO until answered (a fresh session may drop it)


def _wait_start(
    inbox: queue.Queue,
    rid: bytes,
    settings: AgentSettings,
    agent: ArmAgent,
    say_hello: Callable[[], None],
) -> Layout:
    deadline = time.monotonic() + settings.start_timeout_s
    accepted = False
    while True:
        if not accepted:
            say_hello()
        try:
            raw = _get(inbox, min(deadline, time.monotonic() + HELLO_EVERY_S))
        except queue.Empty:
            if time.monotonic() < deadline:
                continue
            raise ConfigError(
                "--connect",
                "",
                f"a plant server that starts the run within {settings.start_timeout_s:g} s",
            ) from None
        if raw is PLANT_GONE:
            raise IncompleteError("the plant server's connection closed before the run started")
        try:  # (any run id: a refusal of another run's agent carries the plant's)
            m = decode(raw, None, pre_start_size)
        except MessageError:
            continue
        if m.kind == Kind.STOP:
            code = int(m.payload[0])
            raise AgentRefused(
                "--arm", agent.arm, f"refused by the plant server: {STOP_REASONS.get(code, code)}"
            )
        if m.kind == Kind.START and m.period == -2:
            accepted = True  # (the reply to this agent's HELLO)
            continue
        if m.kind == Kind.START and m.period == -1 and accepted:
            dofs = tuple(sl.stop - sl.start for sl in agent.team.arm_slices)
            kinds = {v: k for k, v in EXCHANGE_CODES.items()}
            ex = kinds.get(float(m.payload[2]), "?")
            return Layout(dofs, bool(m.payload[0]), bool(m.payload[1]), ex)


def measurement(
    agent: ArmAgent, settings: AgentSettings, k: int, payload: Any, d: int
) -> OwnMeasurement:
    """Period k's own measurement: the arm's state and the load state, the plant's tracker or
    (``--load-source kinematics``) the agent's own arm's forward kinematics."""
    arm_state = payload[:d]
    if settings.load_source == "kinematics":
        return OwnMeasurement(k, arm_state, agent.load_from_kinematics(arm_state))
    return OwnMeasurement(k, arm_state, payload[d:])


RESEND_S = 0.05  # a message not answered within this is sent again (receivers drop repeats)
RT_PEER_WAIT = 0.5  # realtime: how long after its measurement an agent waits for its peers
# before it updates with the newest states it has [control periods]


def _periods(
    agent: ArmAgent,
    bus: Bus,
    inbox: queue.Queue,
    rid: bytes,
    layout: Layout,
    settings: AgentSettings,
    n: int,
    K: int,
) -> dict[str, Any]:
    """The lockstep periods (module docstring). Delivery is at least once: until the next
    period's measurement comes, an agent sends its recent ARM_STATEs again every RESEND_S on
    the clock, and it answers a repeated MEASUREMENT with its COMMAND again (a fresh zenoh
    session may drop the first samples on a key before it has learnt who subscribes to it)."""
    arm = agent.arm
    dt = agent.dt
    own: dict[int, OwnMeasurement] = {}
    peers: dict[int, dict[int, PeerState | None]] = {}  # period -> sender -> state (None: lost)
    live = set(range(n))
    sent_bytes = 0
    resent = 0
    refused: list[str] = []
    peer_latency: list[float] = []
    update_s: list[float] = []
    stop_code: int | None = None
    handed_over = False
    k = 0
    D = settings.delay_periods
    newest: dict[int, PeerState] = {}  # each peer's newest state used
    ages: list[int] = []  # the age of each peer state used [periods]
    dropped = 0
    last_state: bytes | None = None
    # its ARM_STATEs of the last D + 1 periods: a peer that waits for one of them (the data
    # D periods old) gets them again, not only the newest
    recent: dict[int, bytes] = {}
    last_command: bytes | None = None
    # (the plant server tells a silent agent, and its own loss is seen by its liveliness
    # token: this is only the last resort; a peer may take seconds in a first-call compile)
    timeout = settings.start_timeout_s + settings.lockstep_timeout_s
    deadline = time.monotonic() + timeout
    realtime = settings.timing == "realtime"
    compute_by = math.inf  # realtime: when this period's update goes with the newest peers
    skipped = 0  # realtime: measurements replaced by a newer one before this agent used them
    # the states a peer may still wait for go again every RESEND_S on the clock,
    # whatever else arrives, also once this agent has sent its command and waits for the next
    # measurement (an agent that resent only while it waited itself left a peer that had lost
    # its state of period 0 waiting for good: a hung run in a clean-clone CI)
    resend_at = time.monotonic() + RESEND_S
    while stop_code is None:
        now = time.monotonic()
        if now >= resend_at:  # (realtime too: period 0's states can be lost the same way)
            if recent and not handed_over:
                for data in recent.values():
                    bus.put(f"state/{arm}", data)
                resent += 1
            resend_at = now + RESEND_S
        if realtime:
            wake = min(deadline, compute_by if k in own else now + RESEND_S)
        else:
            wake = min(deadline, resend_at)
        try:
            raw = _get(inbox, wake)
        except queue.Empty:
            if time.monotonic() >= deadline:
                raise ConfigError(
                    "--connect", "", f"a plant server that sends within {timeout:g} s"
                ) from None
            if not realtime:
                continue
            raw = None  # (the period's moment to update has come)
        if raw is PLANT_GONE:
            raise IncompleteError("the plant server's connection closed before the run ended")
        m = None
        if raw is not None:
            try:
                m = decode(raw, rid, layout.size)
            except MessageError as exc:
                refused.append(str(exc))
                continue
        if m is None:
            pass
        elif m.kind == Kind.STOP:
            stop_code = int(m.payload[0])
            break
        elif m.kind == Kind.LOST:
            live.discard(int(m.payload[0]))
            handed_over = True  # the team stops: the drivers brake
            own.clear()  # (nothing more to update: wait for the STOP)
            continue
        elif m.kind == Kind.MEASUREMENT and m.arm == arm and realtime:
            if m.period < k or m.period in own:
                continue  # (older than the one in hand: late)
            skipped += len(own)
            own.clear()  # only the newest measurement counts
            k = m.period
            d = layout.arm_state(arm)
            own[k] = measurement(agent, settings, k, m.payload, d)
            compute_by = time.monotonic() + RT_PEER_WAIT * dt
            payload = agent.exchange(own[k]) if not handed_over else None
            if payload is not None:
                last_state = encode(Kind.ARM_STATE, arm, k, rid, payload)
                recent[k] = last_state
                for old in [p for p in recent if p < k - D]:
                    recent.pop(old)
                bus.put(f"state/{arm}", last_state)
                sent_bytes += len(last_state)
        elif m.kind == Kind.MEASUREMENT and m.arm == arm:
            if m.period == k - 1 and last_command is not None:
                bus.put("plant", last_command)  # (the plant did not get it: again)
                resent += 1
                continue
            if m.period != k or k in own:
                continue
            d = layout.arm_state(arm)
            own[k] = measurement(agent, settings, k, m.payload, d)
            payload = agent.exchange(own[k]) if not handed_over else None
            if payload is not None:
                last_state = encode(Kind.ARM_STATE, arm, k, rid, payload)
                recent[k] = last_state
                for old in [p for p in recent if p < k - D]:
                    recent.pop(old)
                bus.put(f"state/{arm}", last_state)
                sent_bytes += len(last_state)
        elif m.kind == Kind.ARM_STATE and m.arm != arm and m.period >= k - D:
            if m.arm not in peers.setdefault(m.period, {}):
                if lost_message(settings, arm, m.arm, m.period):
                    peers[m.period][m.arm] = None  # (lost: known here, the draw is ours)
                    dropped += 1
                else:
                    peers[m.period][m.arm] = PeerState(m.arm, m.period, m.payload)
                    peer_latency.append(time.time() - m.sent_s)
        if handed_over or k not in own:
            deadline = time.monotonic() + timeout
            continue
        target = max(k - D, 0)  # the period of the exchanged data this period uses
        others = set() if agent.exchange_kind == "none" else live - {arm}
        complete = others <= set(peers.get(target, {}))
        if not complete and not (realtime and time.monotonic() >= compute_by):
            continue
        have: dict[int, PeerState] = {}
        for j in others:
            if complete:
                ps = peers[target][j]
            else:  # realtime, late peers: the newest state of each up to the target period
                seen = [p for p in peers if p <= target and peers[p].get(j) is not None]
                ps = peers[max(seen)][j] if seen else None
            if ps is None:
                ps = newest.get(j)  # the sender's newest older state (lost: age + 1)
            else:
                newest[j] = ps
            if ps is None:
                break  # (realtime: nothing of this peer yet; wait for it)
            have[j] = ps
            ages.append(k - ps.period)
        if len(have) < len(others):
            compute_by = time.monotonic() + RT_PEER_WAIT * dt
            continue
        t0 = time.perf_counter()
        try:
            tau = agent.update(k * dt, own[k], have)
        except DivergenceError:
            agent.error()
            bus.put("plant", encode(Kind.ERROR, arm, k, rid, np.array([1.0])))
            handed_over = True
            continue
        update_s.append(time.perf_counter() - t0)
        last_command = encode(Kind.COMMAND, arm, k, rid, tau)
        bus.put("plant", last_command)
        sent_bytes += len(last_command)
        own.pop(k)
        for old in [p for p in peers if p <= k - D]:
            peers.pop(old)
        k += 1
        compute_by = math.inf
        deadline = time.monotonic() + timeout
    up = np.asarray(update_s) * 1e6
    return {
        "stop": STOP_REASONS.get(stop_code, stop_code) if stop_code is not None else None,
        "stop_code": stop_code,
        "periods_updated": len(update_s),
        "sent_bytes": sent_bytes,
        "sent_bytes_per_period": sent_bytes / max(len(update_s), 1),
        "resent_messages": resent,
        "update_p50_us": float(np.median(up)) if up.size else None,
        "update_p99_us": float(np.percentile(up, 99)) if up.size else None,
        "peer_latency_p50_us": float(np.median(peer_latency) * 1e6) if peer_latency else None,
        "peer_latency_p99_us": (
            float(np.percentile(peer_latency, 99) * 1e6) if peer_latency else None
        ),
        "peer_age_mean_periods": float(np.mean(ages)) if ages else 0.0,
        "peer_age_max_periods": int(max(ages)) if ages else 0,
        "lost_peer_messages": dropped,
        "skipped_measurements": skipped,
        "rate_limited_periods": agent.rate_limited,
        "torque_limited_periods": agent.torque_limited,
        "refused_messages": refused[:20],
        "handed_over": handed_over,
        "exchange": agent.exchange_kind,
    }
