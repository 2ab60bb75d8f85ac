"""An agent's process: its :class:`~coopmanip.agents.agent.ArmAgent` on the bus.

Handshake: HELLO (the run hash, the process id, a nonce) to the plant server, which answers
START, or STOP with the reason it refuses the agent. Then, per period k: the driver's
MEASUREMENT of k arrives; the agent publishes its ARM_STATE of k; once it has every live peer's
ARM_STATE of k (lockstep), or at the period's end with the newest it has (realtime), it
updates and sends its COMMAND of k. A LOST from the plant stops the team: the agent hands its
arm to its driver (sends nothing more). STOP ends the run; the agent writes its log.
"""

from __future__ import annotations

import os
import queue
import secrets
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, CoopmanipError, DivergenceError
from .agent import ArmAgent, OwnMeasurement, PeerState
from .messages import Kind, MessageError, decode, encode, hash_payload, run_id
from .server import STOP_REASONS, STOP_DONE, STOP_TEAM, STOP_DIVERGED
from .setup import AgentSettings, Layout, pre_start_size, run_hash
from .transport import Bus


class AgentRefused(ConfigError):
    """The plant server refused this agent (another run, an arm it lacks, a second agent)."""


@dataclass
class AgentResult:
    log: dict[str, Any]
    meta: dict[str, Any]


def _get(q: queue.Queue, deadline: float) -> Any:
    left = deadline - time.monotonic()
    if left <= 0:
        raise queue.Empty
    return q.get(timeout=left)


def run_agent(
    sc: Any, settings: AgentSettings, arm: int, connect: str, log_path: str | Path | None
) -> AgentResult:
    """Run arm ``arm``'s agent against the plant server at ``connect`` until the run ends."""
    agent = ArmAgent(arm)
    agent.configure(sc, settings)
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
        hello = np.concatenate([hash_payload(hexd), [float(os.getpid()), float(nonce)]])
        layout = _wait_start(
            inbox, rid, settings, agent,
            lambda: bus.put_global("hello", encode(Kind.HELLO, arm, -1, rid, hello)),
        )  # fmt: skip
        agent.warm_up(layout)
        agent.activate(layout, K)
        meta = _periods(agent, bus, inbox, rid, layout, settings, n, K)
        agent.deactivate()
        del token
    finally:
        bus.close()
    meta.update(arm=arm, pid=os.getpid())
    if log_path is not None:
        np.savez(Path(log_path), **agent.log)
    return AgentResult(agent.log, meta)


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
                "--connect", "", f"a plant server that starts the run within {settings.start_timeout_s:g} s"
            ) from None
        try:
            m = decode(raw, rid, pre_start_size)
        except MessageError:
            continue
        if m.kind == Kind.STOP:
            code = int(m.payload[0])
            raise AgentRefused("--arm", agent.arm, f"refused by the plant server: {STOP_REASONS.get(code, code)}")
        if m.kind == Kind.START and m.period == -2:
            accepted = True  # (the reply to this agent's HELLO)
            continue
        if m.kind == Kind.START and m.period == -1 and accepted:
            dofs = tuple(sl.stop - sl.start for sl in agent.team.arm_slices)
            return Layout(dofs, bool(m.payload[0]), bool(m.payload[1]))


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
    arm = agent.arm
    dt = agent.dt
    own: dict[int, OwnMeasurement] = {}
    peers: dict[int, dict[int, PeerState]] = {}
    newest_peer: dict[int, PeerState] = {}
    live = set(range(n))
    sent_bytes = 0
    refused: list[str] = []
    peer_latency: list[float] = []
    update_s: list[float] = []
    peer_age: list[int] = []
    stop_code: int | None = None
    handed_over = False
    k = 0
    realtime = settings.timing == "realtime"
    timeout = settings.lockstep_timeout_s * 3 + 1.0
    deadline = time.monotonic() + timeout
    while stop_code is None:
        try:
            raw = _get(inbox, deadline)
        except queue.Empty:
            if realtime and k in own and not handed_over:
                raw = None  # the period's end: update with the newest peers
            else:
                raise ConfigError("--connect", "", f"a plant server that sends within {timeout:g} s") from None
        if raw is not None:
            try:
                m = decode(raw, rid, layout.size)
            except MessageError as exc:
                refused.append(str(exc))
                continue
            if m.kind == Kind.STOP:
                stop_code = int(m.payload[0])
                break
            if m.kind == Kind.LOST:
                live.discard(int(m.payload[0]))
                handed_over = True  # the team stops: the drivers brake
                continue
            if m.kind == Kind.MEASUREMENT and m.arm == arm:
                meas = OwnMeasurement(m.period, m.payload[: layout.arm_state(arm)], m.payload[layout.arm_state(arm):])
                if realtime:
                    own = {m.period: meas}  # only the newest counts
                    k = m.period
                    deadline = time.monotonic() + 0.8 * dt
                else:
                    own[m.period] = meas
                if not handed_over:
                    data = encode(Kind.ARM_STATE, arm, m.period, rid, agent.exchange(meas))
                    bus.put(f"state/{arm}", data)
                    sent_bytes += len(data)
            elif m.kind == Kind.ARM_STATE and m.arm != arm:
                ps = PeerState(m.arm, m.period, m.payload)
                peers.setdefault(m.period, {})[m.arm] = ps
                if m.arm not in newest_peer or newest_peer[m.arm].period < m.period:
                    newest_peer[m.arm] = ps
                peer_latency.append(time.time() - m.sent_s)
        if handed_over or k not in own:
            if not realtime:
                deadline = time.monotonic() + timeout
            continue
        have = peers.get(k, {})
        others = live - {arm}
        if not realtime and not others <= set(have):
            continue
        if realtime:
            if raw is not None and not others <= set(have):
                continue  # wait for the peers until the period's end
            have = {j: newest_peer[j] for j in others if j in newest_peer}
            if set(have) != others:
                own.pop(k)
                continue  # a peer never heard from: no team state
            peer_age.extend(k - have[j].period for j in others)
        t0 = time.perf_counter()
        try:
            tau = agent.update(k * dt, own[k], have)
        except DivergenceError:
            agent.error()
            bus.put("plant", encode(Kind.ERROR, arm, k, rid, np.array([1.0])))
            handed_over = True
            continue
        update_s.append(time.perf_counter() - t0)
        data = encode(Kind.COMMAND, arm, k, rid, tau)
        bus.put("plant", data)
        sent_bytes += len(data)
        own.pop(k)
        peers.pop(k, None)
        for old in [p for p in peers if p < k]:
            peers.pop(old)
        k += 1
        deadline = time.monotonic() + timeout
    up = np.asarray(update_s) * 1e6
    return {
        "stop": STOP_REASONS.get(stop_code, stop_code) if stop_code is not None else None,
        "stop_code": stop_code,
        "periods_updated": len(update_s),
        "sent_bytes": sent_bytes,
        "sent_bytes_per_period": sent_bytes / max(len(update_s), 1),
        "update_p50_us": float(np.median(up)) if up.size else None,
        "update_p99_us": float(np.percentile(up, 99)) if up.size else None,
        "peer_latency_p50_us": float(np.median(peer_latency) * 1e6) if peer_latency else None,
        "peer_latency_p99_us": float(np.percentile(peer_latency, 99) * 1e6) if peer_latency else None,
        "peer_age_max_periods": int(max(peer_age)) if peer_age else 0,
        "rate_limited_periods": agent.rate_limited,
        "torque_limited_periods": agent.torque_limited,
        "refused_messages": refused[:20],
        "handed_over": handed_over,
    }
