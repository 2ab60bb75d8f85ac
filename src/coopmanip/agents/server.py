"""The plant as a server: the MuJoCo plant in its own process, each arm's driver.

Every period it publishes each arm's measurement to that arm's agent (its joints, its sensors,
and the load tracker), applies the newest torque each agent sent, and steps. Like a real driver
(:class:`Driver`) it holds an arm's last command through a missed period and, once the watchdog
has run out, applies the arm's reaction: ``brake`` (its joints locked) or ``float`` (gravity
compensation of the arm's own links, from the driver's model). A lost agent (its liveliness
token gone with its connection, or no command within ``lockstep_timeout_s`` in lockstep) stops
the team: the others are told (LOST), hand their arms to their drivers, and the drivers brake
them; the plant then holds TEAM_HOLD_S and the run ends as ``team_stopped``.
"""

from __future__ import annotations

import os
import queue
import signal
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..errors import ConfigError, DivergenceError
from ..geometry import Array
from ..plant.base import PlantInput
from ..sim.loop import log_shapes, run_meta, substeps
from ..sim.runner import CONTROLLER_SERIES, log_plant_row
from .messages import Kind, MessageError, decode, encode, payload_hash, run_id
from .setup import (
    EXCHANGE_CODES,
    REACTION_CODE,
    AgentSettings,
    Layout,
    lost_message,
    pre_start_size,
    run_hash,
)
from .transport import Bus

RESEND_S = 0.05  # a measurement not answered within this is sent again (at least once)
TEAM_HOLD_S = 1.0  # how long the plant runs on with the team stopped before the run ends [s]

#: the STOP payload's codes (an agent's exit reason)
STOP_DONE, STOP_DIVERGED, STOP_OTHER_RUN, STOP_NO_ARM, STOP_TWO_AGENTS, STOP_TEAM = range(6)
STOP_REASONS = {
    STOP_DONE: "the run is complete",
    STOP_DIVERGED: "the run diverged",
    STOP_OTHER_RUN: "the plant server runs another model, reference or settings (run hash)",
    STOP_NO_ARM: "the plant's team has no such arm",
    STOP_TWO_AGENTS: "another agent already drives this arm",
    STOP_TEAM: "the team stopped (an agent was lost)",
}


class Driver:
    """One arm's driver: the timing contract of a hardware driver (libfranka, ur_rtde) that a
    hardware implementation keeps too.

    Each period: :meth:`command` with the newest command received for this period (or None);
    :meth:`torque` the torque to apply, given the driver's measured joint angles. A missing
    command is held for ``watchdog_periods`` periods; then the reaction acts until the run ends.
    """

    def __init__(self, arm: int, sl: slice, watchdog_periods: int, reaction: str):
        self.arm, self.sl = arm, sl
        self.watchdog_periods = watchdog_periods
        self.reaction = reaction
        self.held = np.zeros(sl.stop - sl.start)
        self.last_period = -1  # the period of the newest command received
        self.reacting: str | None = None  # the reaction in force (None: commands)
        self.reacted_at: int | None = None

    def command(self, k: int, tau: Array | None) -> None:
        if tau is not None and self.reacting is None:
            self.held = tau
            self.last_period = k
        elif self.reacting is None and k - self.last_period > self.watchdog_periods:
            self.reacting, self.reacted_at = self.reaction, k

    def stop(self, k: int) -> None:
        """The agent handed the arm over (the team stopped): brake it now."""
        if self.reacting is None:
            self.reacting, self.reacted_at = "brake", k


@dataclass
class NetStats:
    """What the plant server measures of the network (wall clock, this host's)."""

    latency_s: list[float] = field(default_factory=list)  # measurement sent -> command received
    missed: dict[int, int] = field(default_factory=dict)  # arm -> periods without its command
    late: dict[int, int] = field(default_factory=dict)  # arm -> commands of a past period
    refused: list[str] = field(default_factory=list)  # messages refused by the guard
    bytes_in: dict[int, int] = field(default_factory=dict)  # arm -> bytes of its commands
    lost: dict[int, int] = field(default_factory=dict)  # arm -> its commands lost (--loss)

    def summary(self, periods: int) -> dict[str, Any]:
        lat = np.asarray(self.latency_s) * 1e6
        return {
            "periods": periods,
            "command_latency_p50_us": float(np.median(lat)) if lat.size else None,
            "command_latency_p99_us": float(np.percentile(lat, 99)) if lat.size else None,
            "command_latency_max_us": float(lat.max()) if lat.size else None,
            "missed_periods": {str(a): v for a, v in sorted(self.missed.items())},
            "late_commands": {str(a): v for a, v in sorted(self.late.items())},
            "lost_commands": {str(a): v for a, v in sorted(self.lost.items())},
            "refused_messages": self.refused[:20],
            "command_bytes_per_period": {
                str(a): v / max(periods, 1) for a, v in sorted(self.bytes_in.items())
            },
        }


@dataclass
class ServerResult:
    data: dict[str, Array]
    meta: dict[str, Any]
    net: dict[str, Any]


def _get(q: queue.Queue, deadline: float) -> Any:
    """The next item by ``deadline`` (monotonic clock); queue.Empty after it. One already
    queued is returned even past the deadline (a loop whose deadline has passed still reads
    what came: a STOP is never left unread)."""
    left = deadline - time.monotonic()
    if left <= 0:
        return q.get_nowait()
    return q.get(timeout=left)


def start_payload(layout: Layout) -> Array:
    """START's payload: the plant's sensors (joint torque, wrist) and the exchange's code."""
    return np.array([layout.tau, layout.wrist, EXCHANGE_CODES[layout.exchange]], float)


def build_plant(sc: Any) -> Any:
    """The scenario's objects, the MuJoCo plant with a brake on every joint (its drivers')."""
    from ..disturbances import plant_requirements
    from ..plant.registry import config_model
    from ..sim.build import Built, build_controller_side, build_team

    if sc.plant.kind != "mujoco":
        raise ConfigError(
            "plant.kind", sc.plant.kind, "mujoco: the plant server drives the MuJoCo plant"
        )
    team, ik = build_team(sc)
    ctrl = build_controller_side(sc, team, ik)
    dist = list(sc.disturbances)
    for d in dist:
        d.check_team(team)
    req = plant_requirements(dist, team)
    req["lockable_joints"] = sorted(set(req.get("lockable_joints", [])) | set(range(team.N)))
    plant = config_model(sc.plant.kind).build(sc.plant, team, ik.q, req)
    return Built(sc, team, ik, plant, ctrl, dist)


def serve(
    sc: Any,
    settings: AgentSettings,
    listen: str,
    ready: Callable[[str], None] | None = None,
    echo: Callable[[str], None] = print,
) -> ServerResult:
    """Run the plant server (module docstring) for ``sc`` until the run ends; its plant-side
    log, meta and network figures. ``ready`` is called once it listens."""
    b = build_plant(sc)
    team, plant = b.team, b.plant
    settings.check(team.n, sc.duration_s)
    dt = sc.control_period_s
    nsub = substeps(dt, plant.timestep_s)
    K = int(round(sc.duration_s / dt))
    hexd = run_hash(sc, settings)
    rid = run_id(hexd)
    s0 = plant.measure()
    from .agent import exchange_kind

    layout = Layout(
        tuple(sl.stop - sl.start for sl in team.arm_slices),
        s0.tau_sensed is not None,
        s0.h_sensed is not None,
        exchange_kind(b.controller, settings),
    )
    plant.reset()  # (the probe above drew the sensors' noise once: start them afresh)
    bus = Bus(hexd, "router", listen, None)
    inbox: queue.Queue = queue.Queue()
    bus.subscribe("plant", inbox)
    bus.subscribe("state/*", inbox)  # (only to tell a silent agent from one waiting for it)
    bus.subscribe_global("hello", inbox)

    def on_alive(key: str, alive: bool) -> None:
        who = key.rsplit("/", 1)[1]
        if who.isdigit():
            inbox.put(("alive", int(who), alive))

    bus.watch_alive("alive/*", on_alive)
    plant_token = bus.alive("alive/plant")  # (the agents see the plant server go)
    net = NetStats()
    try:
        if ready is not None:
            ready(listen)
        pids, nonces = _handshake(bus, inbox, rid, hexd, team.n, settings, net, echo)
        echo(f"running: an agent for each of the {team.n} arms (pids {sorted(pids.values())})")
        start = encode(Kind.START, 0, -1, rid, start_payload(layout))
        bus.put("team", start)
        hello = (start, nonces)
        return _periods(b, settings, bus, inbox, rid, layout, pids, hello, net, K, dt, nsub)
    finally:
        del plant_token
        bus.close()


def _handshake(
    bus: Bus,
    inbox: queue.Queue,
    rid: bytes,
    hexd: str,
    n: int,
    settings: AgentSettings,
    net: NetStats,
    echo: Callable[[str], None],
) -> tuple[dict[int, int], dict[int, int]]:
    """Wait for one HELLO per arm with this run's hash; refuse the others (each told why).
    Returns each arm's agent's process id and nonce."""
    pids: dict[int, int] = {}
    nonces: dict[int, int] = {}
    want = payload_hash(np.frombuffer(bytes.fromhex(hexd[:64]), dtype="<f8"))
    deadline = time.monotonic() + settings.start_timeout_s
    while len(pids) < n:
        try:
            item = _get(inbox, deadline)
        except queue.Empty:
            missing = sorted(set(range(n)) - set(pids))
            raise ConfigError(
                "agents",
                f"arms {missing} missing",
                f"an agent per arm connected within {settings.start_timeout_s:g} s",
            ) from None
        if isinstance(item, tuple):
            continue
        try:
            m = decode(item, None, pre_start_size)
        except MessageError as exc:
            net.refused.append(str(exc))
            continue
        if m.kind != Kind.HELLO:
            continue
        nonce = int(m.payload[5])
        if nonces.get(m.arm) == nonce:  # (a repeated HELLO: answer again)
            bus.put_global(f"reply/{nonce}", encode(Kind.START, m.arm, -2, rid, np.zeros(3)))
            continue
        code = None
        if payload_hash(m.payload[:4]) != want:
            code = STOP_OTHER_RUN
        elif not 0 <= m.arm < n:
            code = STOP_NO_ARM
        elif m.arm in pids:
            code = STOP_TWO_AGENTS
        if code is not None:
            echo(f"refused an agent for arm {m.arm}: {STOP_REASONS[code]}")
            bus.put_global(f"reply/{nonce}", encode(Kind.STOP, m.arm, -1, rid, np.array([code])))
            continue
        pids[m.arm] = int(m.payload[4])
        nonces[m.arm] = nonce
        bus.put_global(f"reply/{nonce}", encode(Kind.START, m.arm, -2, rid, np.zeros(3)))
    return pids, nonces


LEAVE_S = 5.0  # how long the plant waits for the agents to leave after its STOP [s]


def _stop_team(bus: Bus, inbox: queue.Queue, stop: bytes, live: set[int]) -> None:
    """Send STOP until every live agent has left (its liveliness token gone), for at most
    LEAVE_S: the plant's session stays open until then, so that no agent sees the plant go
    before it has read the STOP (and a lost STOP is sent again)."""
    left = set(live)
    deadline = time.monotonic() + LEAVE_S
    while left and time.monotonic() < deadline:
        bus.put("team", stop)
        try:
            item = _get(inbox, min(deadline, time.monotonic() + 0.25))
        except queue.Empty:
            continue
        if isinstance(item, tuple) and not item[2]:
            left.discard(item[1])


def _periods(
    b: Any,
    settings: AgentSettings,
    bus: Bus,
    inbox: queue.Queue,
    rid: bytes,
    layout: Layout,
    pids: dict[int, int],
    hello: tuple[bytes, dict[int, int]],
    net: NetStats,
    K: int,
    dt: float,
    nsub: int,
) -> ServerResult:
    """The periods (module docstring). ``hello``: the START message and each arm's agent's
    nonce, for an agent whose START, or the answer to its HELLO, was lost: sent again."""
    start, nonces = hello
    team, plant = b.team, b.plant
    shapes = log_shapes(b.controller)
    data = {k: np.full((K, *sh), np.nan) for k, sh in shapes.items() if k not in CONTROLLER_SERIES}
    latency = np.full((K, team.n), np.nan)  # each period's command latency [s] (wall clock)
    meta = run_meta(dt, plant.timestep_s, K, "agents")
    wd = max(1, int(round(settings.watchdog_s / dt)))
    drivers = [Driver(i, sl, wd, settings.reaction) for i, sl in enumerate(team.arm_slices)]
    faults = sorted(
        [(t, a, signal.SIGKILL) for a, t in settings.kill_agent]
        + [(t, a, signal.SIGSTOP) for a, t in settings.stop_agent]
    )
    hooks = [(d, hasattr(d, "before_step")) for d in b.disturbances]
    has_wrench = hasattr(plant, "grasp_wrenches")
    has_obstacles = bool(getattr(plant, "obstacles", None))
    live = set(range(team.n))
    lost: dict[int, dict[str, Any]] = {}
    stopped_at: int | None = None
    injected: list[dict[str, Any]] = []
    realtime = settings.timing == "realtime"
    tick0 = time.monotonic()
    overruns = 0
    killed_at: dict[int, float] = {}
    k = 0
    stop_code = STOP_DONE

    def lose(arm: int, k: int, why: str) -> None:
        nonlocal stopped_at
        if arm in lost:
            return
        lost[arm] = {"arm": arm, "detected_at_s": k * dt, "period": k, "why": why}
        since = killed_at.get(arm)
        if since is not None:  # wall time from the injected fault to its detection
            lost[arm]["detected_after_wall_s"] = time.monotonic() - since
        live.discard(arm)
        if stopped_at is None:
            stopped_at = k
            bus.put(
                "team",
                encode(Kind.LOST, arm, k, rid, np.array([arm, REACTION_CODE[settings.reaction]])),
            )
            for j in list(live):
                drivers[j].stop(k)

    try:
        for k in range(K):
            t = k * dt
            while faults and faults[0][0] <= t + 1e-12:
                tf, arm, sig = faults.pop(0)
                os.kill(pids[arm], sig)
                killed_at[arm] = time.monotonic()
                injected.append({"arm": arm, "t_s": t, "signal": signal.Signals(sig).name})
            if stopped_at is not None and k - stopped_at > int(round(TEAM_HOLD_S / dt)):
                stop_code = STOP_TEAM
                break
            if realtime and k > 0:  # (the tick of period k on the wall clock)
                left = tick0 + k * dt - time.monotonic()
                if left > 0:
                    time.sleep(left)
                else:
                    overruns += 1  # the plant itself behind its clock
            s = plant.measure()
            track = np.concatenate([s.p_L, s.eta_L, s.v_L])
            sent_at = time.monotonic()
            waiting = set(live) if stopped_at is None else set()
            measurements: dict[int, bytes] = {}
            for i in waiting:
                sl = team.arm_slices[i]
                parts = [s.q[sl], s.dq[sl]]
                if layout.tau:
                    parts.append(s.tau_sensed[sl])
                if layout.wrist:
                    parts.append(s.h_sensed[6 * i : 6 * i + 6])
                parts.append(track)
                measurements[i] = encode(Kind.MEASUREMENT, i, k, rid, np.concatenate(parts))
                bus.put(f"agent/{i}", measurements[i])
            got: dict[int, Array] = {}
            stated: set[int] = set()  # the agents whose ARM_STATE of k arrived
            # (period 0 waits as long as the start: the agents load their kernels first)
            wait_s = settings.start_timeout_s if k == 0 else settings.lockstep_timeout_s
            deadline = sent_at + wait_s
            if realtime and k > 0:  # a command is due before the next tick, as on hardware
                deadline = tick0 + (k + 1) * dt
            resend = sent_at + RESEND_S
            lockstep = not (realtime and k > 0)
            while waiting:
                now = time.monotonic()
                if lockstep and resend <= now < deadline:
                    # (at least once: again, to the silent, on the clock whatever else comes)
                    if k == 0:
                        bus.put("team", start)
                    for i in waiting:
                        bus.put(f"agent/{i}", measurements[i])
                    resend = now + RESEND_S
                try:
                    item = _get(inbox, min(deadline, resend) if lockstep else deadline)
                except queue.Empty:
                    if not lockstep:
                        if time.monotonic() >= deadline:
                            break  # missed: the drivers hold (and their watchdogs count)
                        continue
                    if time.monotonic() < deadline:
                        continue
                    # the silent one: no state of k either (the others wait for it)
                    silent = sorted(waiting - stated) or sorted(waiting)
                    lose(silent[0], k, f"silent for {wait_s:g} s")
                    break
                if isinstance(item, tuple):
                    _, arm, alive = item
                    if not alive and arm in live:
                        lose(arm, k, "its connection closed (liveliness token gone)")
                        waiting.clear()  # the team stops: no one's command of k is awaited
                    continue
                try:
                    m = decode(item, rid, layout.size)
                except MessageError as exc:
                    net.refused.append(str(exc))
                    continue
                if m.kind == Kind.HELLO and nonces.get(m.arm) == int(m.payload[5]):
                    # (its answer was lost: again, and the START)
                    reply = encode(Kind.START, m.arm, -2, rid, np.zeros(3))
                    bus.put_global(f"reply/{nonces[m.arm]}", reply)
                    bus.put("team", start)
                    continue
                if m.kind == Kind.ERROR:
                    raise DivergenceError(m.period * dt, f"agent {m.arm}: controller diverged")
                if m.kind == Kind.ARM_STATE and m.period == k:
                    stated.add(m.arm)
                if m.kind != Kind.COMMAND or m.arm not in live:
                    continue
                net.bytes_in[m.arm] = net.bytes_in.get(m.arm, 0) + len(item)
                if m.period == k and lost_message(settings, -1, m.arm, k):
                    waiting.discard(m.arm)  # (lost on its way: the driver holds the last)
                    net.lost[m.arm] = net.lost.get(m.arm, 0) + 1
                    continue
                if m.period == k:
                    got[m.arm] = m.payload
                    waiting.discard(m.arm)
                    net.latency_s.append(time.monotonic() - sent_at)
                    latency[k, m.arm] = net.latency_s[-1]
                elif m.period < k:
                    net.late[m.arm] = net.late.get(m.arm, 0) + 1  # (a repeat: dropped)
            if k == 0:
                tick0 = time.monotonic()  # (realtime: the wall clock starts after period 0;
                # the loop's wall time too: period 0 waits for the agents' first kernels)
            tau = np.zeros(team.N)
            for dr in drivers:
                if dr.arm not in got and dr.reacting is None:
                    net.missed[dr.arm] = net.missed.get(dr.arm, 0) + 1
                dr.command(k, got.get(dr.arm))
                if realtime and dr.reacting is not None and dr.arm in live and stopped_at is None:
                    lose(dr.arm, k, f"no command for {settings.watchdog_s:g} s (its watchdog)")
                if dr.reacting is None:
                    tau[dr.sl] = dr.held
                elif dr.reacting == "brake":
                    for j in range(dr.sl.start, dr.sl.stop):
                        plant.set_joint_lock(j, True)
                else:  # float: the arm's own gravity, from the driver's model
                    g = pin.computeGeneralizedGravity(team.model, team.data, s.q)
                    tau[dr.sl] = g[dr.sl]
            sent = tau.copy()
            u = PlantInput(tau=tau)
            effect = np.zeros(team.N)
            for d, hook in hooks:
                u, eff = d.apply(t, u, team)
                effect += eff
                if hook:
                    d.before_step(t, plant, team)
            plant.step(u, nsub)
            log_plant_row(data, k, t, s, plant, u, effect, sent, has_wrench, has_obstacles)
        else:
            k = K
    except DivergenceError as exc:
        meta.update(diverged=True, diverged_at_s=exc.time_s, diverged_where=exc.where)
        stop_code = STOP_DIVERGED
    _stop_team(bus, inbox, encode(Kind.STOP, 0, k, rid, np.array([stop_code], float)), live)
    data["cmd_latency_s"] = latency
    data = {key: v[:k] for key, v in data.items()}
    meta.update(
        agents_lost=list(lost.values()),
        agents_injected=injected,
        drivers=[
            {
                "arm": d.arm,
                "reaction": d.reacting,
                "at_s": None if d.reacted_at is None else d.reacted_at * dt,
            }
            for d in drivers
        ],
        agent_pids={str(a): p for a, p in pids.items()},
        server_pid=os.getpid(),
        timing=settings.timing,
        plant_overruns=overruns,
        # periods 1.. per wall second of the loop (period 0 waits for every agent's start)
        loop_wall_s=time.monotonic() - tick0,
        loop_periods=max(k - 1, 0),
    )
    if stopped_at is not None:
        meta["team_stopped"] = {
            "at_s": stopped_at * dt,
            "arm": next(iter(lost)),
            "reaction": settings.reaction,
            "held_s": TEAM_HOLD_S,
        }
    return ServerResult(data, meta, net.summary(k))
