"""``coopmanip agents``: the plant server and one agent per arm as OS processes on this machine,
over zenoh on a free loopback port; their logs merged into what ``run`` writes.

Every child runs ``coopmanip plant-server`` or ``coopmanip agent`` (the commands a user starts
on separate computers), in its own session (a terminal's Ctrl-C reaches this process, which
stops them) and told to die with this process (coopmanip.agents.lifeline: the kernel's
parent-death signal), so that no child outlives it, even killed with SIGKILL. Every wait has a
timeout.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, CoopmanipError, IncompleteError
from ..geometry import Array
from ..io import write_text_atomic
from ..runlog import RunLog
from ..scenario.schema import dump_scenario
from ..sim.runner import CONTROLLER_SERIES
from .lifeline import child_env
from .setup import AgentSettings
from .transport import free_endpoint

PARTS = "agents"  # the folder under --out with the processes' own files
MCAP_NAME = "agents.mcap"  # the run for Foxglove (coopmanip.agents.mcap_log)


def settings_options(s: AgentSettings) -> list[str]:
    """The command-line options that give a child process these settings."""
    out = [
        "--timing", s.timing, "--watchdog-s", repr(s.watchdog_s), "--reaction", s.reaction,
        "--torque-rate-limit", repr(s.torque_rate_limit_nm_per_s),
        "--lockstep-timeout-s", repr(s.lockstep_timeout_s),
        "--start-timeout-s", repr(s.start_timeout_s), "--delay-periods", str(s.delay_periods),
        "--loss", repr(s.loss), "--loss-seed", str(s.loss_seed), "--exchange", s.exchange,
        "--load-source", s.load_source,
    ]  # fmt: skip
    return out


def _spawn(args: list[str], log: Path) -> subprocess.Popen:
    env = child_env(dict(os.environ, PYTHONUNBUFFERED="1"))  # (it dies with this process)
    with open(log, "wb") as f:
        return subprocess.Popen(
            [sys.executable, "-m", "coopmanip.cli", *args],
            stdout=f,
            stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL,
            env=env,
            start_new_session=True,
        )


def _last_error(log: Path) -> str:
    lines = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()]
    errs = [ln for ln in lines if ln.startswith(("error:", "incomplete:"))]
    return (errs or lines or ["(no output)"])[-1]


def run_agents(
    sc: Any, settings: AgentSettings, out_dir: Path, echo: Callable[[str], None] = print
) -> tuple[RunLog, dict[str, Any]]:
    """Run ``sc`` as agents (module docstring); write log.npz, metrics.json, scenario.yaml and
    run.png into out_dir, the processes' own files under out_dir/agents."""
    from ..experiments.job import finish_run
    from ..sim.build import build

    n = len(sc.team.arms)
    settings.check(n, sc.duration_s)
    b = build(sc)  # (the merged log's meta and metrics; also fails on bad input first)
    parts = out_dir / PARTS
    parts.mkdir(parents=True, exist_ok=True)
    for old in parts.glob("*"):
        if old.is_file():
            old.unlink()
    scen = parts / "scenario.yaml"
    write_text_atomic(scen, dump_scenario(sc))
    endpoint = free_endpoint()
    opts = settings_options(settings)
    faults = [f"--kill-agent={a}@{t!r}" for a, t in settings.kill_agent] + [
        f"--stop-agent={a}@{t!r}" for a, t in settings.stop_agent
    ]
    procs: list[tuple[str, subprocess.Popen, Path]] = []
    t0 = time.perf_counter()
    try:
        slog = parts / "plant-server.log"
        server = _spawn(
            ["plant-server", str(scen), "--listen", endpoint, "--out", str(parts), *opts, *faults],
            slog,
        )
        procs.append(("plant server", server, slog))
        _wait_ready(parts / "ready", server, slog, settings.start_timeout_s)
        for i in range(n):
            alog = parts / f"agent-{i}.log"
            args = ["agent", str(scen), "--arm", str(i), "--connect", endpoint]
            p = _spawn([*args, "--log", str(parts / f"agent-{i}.npz"), *opts], alog)
            procs.append((f"agent {i}", p, alog))
        K = int(round(sc.duration_s / sc.control_period_s))
        limit = settings.start_timeout_s + K * settings.lockstep_timeout_s + 60.0
        try:
            server.wait(timeout=limit)
        except subprocess.TimeoutExpired:
            raise IncompleteError(f"the plant server did not finish within {limit:g} s") from None
        if server.returncode != 0:
            raise _child_error("plant server", slog)
        info = json.loads((parts / "plant-server.json").read_text())
        lost = {int(x["arm"]) for x in info["meta"].get("agents_lost", [])}
        for i, (name, p, _) in enumerate(procs[1:]):
            if i in lost and p.poll() is None:
                p.kill()  # (a lost agent is out of the run, a frozen one too)
                p.wait(timeout=10)
                continue
            try:
                p.wait(timeout=30.0)
            except subprocess.TimeoutExpired:
                raise IncompleteError(f"{name} did not stop within 30 s of the run's end") from None
    finally:
        for _, p, _ in procs:
            if p.poll() is None:
                p.kill()
                p.wait(timeout=10)
    wall = time.perf_counter() - t0
    from ..sim.build import reference_of

    log, figures, latency = merge(parts, n, b.team, reference_of(sc, b.team))
    failed = [
        (name, p.returncode)
        for name, p, _ in procs[1:]
        if p.returncode != 0 and name not in figures["lost_agents"]
    ]
    if failed:
        name = failed[0][0]
        raise _child_error(name, parts / f"agent-{name.split()[-1]}.log")
    from .mcap_log import write_mcap
    from .messages import HEADER_SIZE

    starts = [sl.start for sl in b.team.arm_slices]
    figures["mcap"] = str(write_mcap(out_dir / MCAP_NAME, log.data, starts, latency, HEADER_SIZE))
    return finish_run(log, b, sc, out_dir, wall, True, extra={"agents": figures})


def _child_error(name: str, log: Path) -> CoopmanipError:
    text = _last_error(log)
    if text.startswith("error: "):
        return ConfigError(name, "", text[len("error: ") :])
    return IncompleteError(f"{name} failed: {text} (its output: {log})")


def _wait_ready(flag: Path, server: subprocess.Popen, log: Path, timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not flag.is_file():
        if server.poll() is not None:
            raise _child_error("plant server", log)
        if time.monotonic() > deadline:
            raise IncompleteError(f"the plant server did not listen within {timeout:g} s")
        time.sleep(0.05)


def merge(
    parts: Path, n: int, team: Any, reference: Any = None
) -> tuple[RunLog, dict[str, Any], Array | None]:
    """The run's log from the plant server's (plant side) and the agents' (each agent's copy of
    the team law: each row from the first agent that computed it), and the network figures,
    with the spread between the agents' copies (zero when they stay equal) and the net wrench
    their inconsistency leaks onto the load (:func:`leaked_wrench`). A period no agent updated
    (realtime: each skips to its newest measurement) has no controller row; its reference
    x_r, dx_r is filled in from ``reference`` (a function of time), so that the load's
    tracking error is scored on every period the plant ran."""
    info = json.loads((parts / "plant-server.json").read_text())
    data = dict(RunLog.load(parts / "plant.npz").data)  # (read through the log's guard)
    latency = data.pop("cmd_latency_s", None)
    K = len(data["t"])
    copies: list[tuple[int, dict[str, Array], dict[str, Any]]] = []
    for i in range(n):
        f = parts / f"agent-{i}.npz"
        if f.is_file():
            alog = RunLog.load(f)
            missing = [k for k in CONTROLLER_SERIES if k not in alog.data]
            if missing:
                raise IncompleteError(f"{f}: an agent log without {missing}")
            copies.append((i, {k: v[:K] for k, v in alog.data.items()}, alog.meta))
    spread: dict[str, float] = {}
    exchange = str(copies[0][2].get("exchange", "arm_state")) if copies else "arm_state"
    shared = exchange != "arm_state"  # each agent logs its own rows of the law only
    for key in CONTROLLER_SERIES:
        rows = None
        for _, c, _ in copies:
            if rows is None:
                rows = c[key].copy()
            elif shared and key == "V":  # (each agent's share of V: its rows' squares)
                rows = rows + np.nan_to_num(c[key]) * np.isfinite(rows)
            else:
                gap = np.isnan(rows)
                rows[gap] = c[key][gap]
        if rows is None:
            raise IncompleteError("no agent wrote its log")
        data[key] = rows
        if shared and key == "V":
            continue
        for _, c, _ in copies[1:]:
            both = np.isfinite(c[key]) & np.isfinite(copies[0][1][key])
            d = np.abs(c[key] - copies[0][1][key])[both]
            spread[key] = max(spread.get(key, 0.0), float(d.max()) if d.size else 0.0)
    if shared:
        fill_internal_wrench(data, team)
    if reference is not None:
        for k in np.flatnonzero(np.isnan(data["x_r"]).any(axis=1)):
            x, dx, _ = reference(float(data["t"][k]))
            data["x_r"][k], data["dx_r"][k] = x, dx
    leak = leaked_wrench(data, copies, team) if figures_spread(spread) else np.zeros((0, 6))
    agents = []
    for i in range(n):
        f = parts / f"agent-{i}.json"
        agents.append(json.loads(f.read_text()) if f.is_file() else {"arm": i, "log": None})
    lost = [f"agent {a['arm']}" for a in info["meta"].get("agents_lost", [])]
    figures = {
        "network": info["net"],
        "agents": agents,
        "replica_spread_max": max(spread.values()) if spread else 0.0,
        "replica_spread": spread,
        "lost_agents": lost,
        "lost": info["meta"].get("agents_lost", []),
        "injected": info["meta"].get("agents_injected", []),
        "drivers": info["meta"].get("drivers", []),
        "exchange": exchange,
        "loop_wall_s": info["meta"].get("loop_wall_s"),
        "realtime_factor_loop": (
            info["meta"]["loop_periods"]
            * float(info["meta"]["control_period_s"])
            / info["meta"]["loop_wall_s"]
            if info["meta"].get("loop_wall_s")
            else None
        ),
        "leaked_force_peak_n": float(np.abs(leak[:, :3]).max()) if leak.size else 0.0,
        "leaked_moment_peak_nm": float(np.abs(leak[:, 3:]).max()) if leak.size else 0.0,
        "leaked_force_rms_n": float(np.sqrt(np.mean(leak[:, :3] ** 2))) if leak.size else 0.0,
    }
    return RunLog(data, info["meta"]), figures, latency


def figures_spread(spread: dict[str, float]) -> bool:
    return any(v > 0 for v in spread.values())


def leaked_wrench(
    data: dict[str, Array], copies: list[tuple[int, dict[str, Array], dict[str, Any]]], team: Any
) -> Array:
    """Per row, the net wrench on the load [force; moment] (K, 6) that the agents' copies'
    disagreement puts there: sum_i G_i J_i^-T (tau_i of agent i's copy - tau_i of the first
    agent's copy), at the logged state (J_i^T's pseudo-inverse for a redundant arm). Zero while
    every agent solves on the same data (theory §16)."""
    from ..model.team import TeamState

    ref = copies[0][1]["tau_team"]
    K = len(data["t"])
    out = np.zeros((K, 6))
    for k in range(K):
        d = np.zeros(team.N)
        for i, c, _ in copies:
            sl = team.arm_slices[i]
            d[sl] = c["tau_team"][k, sl] - ref[k, sl]
        if not np.isfinite(d).all() or not d.any():
            continue
        x = data["x_L"][k]
        s = TeamState(q=data["q"][k], dq=data["dq"][k], p_L=x[:3], eta_L=x[3:], v_L=np.zeros(6))
        q = team.update(s)
        h = np.zeros(6 * team.n)
        for i, sl in enumerate(team.arm_slices):
            Ji = q.J[6 * i : 6 * i + 6, sl]
            h[6 * i : 6 * i + 6] = np.linalg.pinv(Ji.T) @ d[sl]
        out[k] = q.G @ h
    return out


def fill_internal_wrench(data: dict[str, Array], team: Any) -> None:
    """h_int_cmd = h_c - G^+ G h_c per row, from the agents' grasp wrenches stacked (an agent
    of a split law knows its own h_i only); G from the logged load pose."""
    from ..model.team import TeamState

    q0 = np.asarray(team.q_nominal, float)
    for k in np.flatnonzero(np.isnan(data["h_int_cmd"]).any(axis=1)):
        h, x = data["h_c"][k], data["x_L"][k]
        if not (np.isfinite(h).all() and np.isfinite(x).all()):
            continue
        s = TeamState(q=q0, dq=np.zeros(team.N), p_L=x[:3], eta_L=x[3:], v_L=np.zeros(6))
        q = team.update(s)
        data["h_int_cmd"][k] = h - q.G_pinv @ (q.G @ h)
