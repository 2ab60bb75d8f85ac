"""The team as agents (coopmanip.agents): the message guard, the partition without a plant
(each agent's torques from its own arm and the others' messages equal the centralized command),
and through the real command line, with the processes really separate and talking over zenoh on
loopback: lockstep runs equal to the in-process Python loop, a killed and a frozen agent, no
orphan process, and bad input refused with one line."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time

import numpy as np
import pytest

from coopmanip.agents.agent import ArmAgent, OwnMeasurement, PeerState
from coopmanip.agents.messages import Kind, MessageError, decode, encode, run_id
from coopmanip.agents.setup import AgentSettings, Layout
from coopmanip.runlog import RunLog
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build_controller_side, build_team
from coopmanip.sim.runner import controller_period

from .test_cli_errors import cli

CLI = [sys.executable, "-m", "coopmanip.cli"]
SHORT = ["--set", "disturbances=[]", "--set", "windows={}", "--set", "loop=python"]


@pytest.fixture(scope="module", autouse=True)
def _kernels_compiled():
    """Compile (or load) the kernels the agents' runs below use, once, in this process: on a
    cold cache every process of a run would otherwise compile them at once (minutes on 2
    cores, against the start's timeout)."""
    from coopmanip.experiments.job import run_scenario

    for scene, sets in (
        ("paper", ["controller.kind=framework"]),
        ("paper", ["controller.kind=rigid_chain"]),
        ("paper", ["controller.kind=rigid_chain", "controller.allocation=sensed"]),
        ("trio", ["controller.kind=rigid_chain", "controller.allocation=sensed"]),
    ):
        over = ["disturbances=[]", "windows={}", "loop=python", "duration_s=0.02", *sets]
        run_scenario(load_scenario(scene, over), None, figure=False)


# -- the message guard -----------------------------------------------------------------


def test_messages_round_trip_and_guard():
    rid = run_id("ab" * 32)
    lay = Layout((6, 7), True, False)
    x = np.arange(lay.size(Kind.ARM_STATE, 1), dtype=float) * 0.1
    raw = encode(Kind.ARM_STATE, 1, 42, rid, x)
    m = decode(raw, rid, lay.size)
    assert (m.kind, m.arm, m.period) == (Kind.ARM_STATE, 1, 42)
    assert np.array_equal(m.payload, x)  # bit-exact
    assert abs(m.sent_s - time.time()) < 60
    bad = {
        "magic": b"XXXX" + raw[4:],
        "layout": raw[:4] + bytes([9]) + raw[5:],
        "another run": raw[:24] + b"\0" * 8 + raw[32:],
        "unknown message kind": raw[:5] + bytes([99]) + raw[6:],
        "values": raw[:-8],
        "header alone": raw[:10],
    }
    for _what, r in bad.items():
        with pytest.raises(MessageError):
            decode(r, rid, lay.size)
    # an arm the team does not have: no payload fits
    with pytest.raises(MessageError, match="layout has -1"):
        decode(encode(Kind.COMMAND, 5, 0, rid, np.zeros(6)), rid, lay.size)


# -- the partition, without a plant ------------------------------------------------------

PARTITION_CASES = [
    ("paper", ["controller.kind=framework", "controller.case=a"]),
    ("paper", ["controller.kind=framework", "controller.case=b"]),
    ("paper", ["controller.kind=rigid_chain"]),
    ("paper", ["controller.kind=rigid_chain", "controller.allocation=sensed"]),
    ("trio", ["controller.kind=rigid_chain", "controller.allocation=sensed"]),
    ("paper", ["controller.kind=rigid_chain", "controller.allocation=observed"]),
    ("paper", ["controller.kind=decentralized"]),
    ("paper", ["controller.kind=traditional"]),
    ("paper", ["controller.kind=pd"]),
]


@pytest.mark.parametrize("scene,sets", PARTITION_CASES, ids=lambda v: str(v))
def test_agents_torques_equal_the_centralized_command(scene, sets):
    """On random team states (three periods, so that the state of each law and of the
    allocation is exercised), every agent's torques, from its own arm's measurement and the
    others' ARM_STATE messages only, equal the centralized command's slice exactly."""
    sc = load_scenario(scene, ["disturbances=[]", "windows={}", *sets])
    team, ik = build_team(sc)
    central = build_controller_side(sc, team, ik)
    # (the replicated law for every kind: case A's split has its own test below)
    settings = AgentSettings(torque_rate_limit_nm_per_s=float("inf"), exchange="arm_state")
    lay = Layout(tuple(sl.stop - sl.start for sl in team.arm_slices), True, False)
    agents = []
    for i in range(team.n):
        a = ArmAgent(i)
        a.configure(sc, settings)
        a.activate(lay, 3)
        agents.append(a)
    rng = np.random.default_rng(7)
    from coopmanip.model.team import TeamState

    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    for k in range(3):
        s = TeamState(
            q=ik.q + 0.02 * rng.standard_normal(team.N), dq=0.1 * rng.standard_normal(team.N),
            p_L=x0[:3] + 1e-3 * rng.standard_normal(3),
            eta_L=x0[3:] + 1e-3 * rng.standard_normal(3),
            v_L=0.01 * rng.standard_normal(6), tau_sensed=rng.standard_normal(team.N),
        )  # fmt: skip
        t = k * sc.control_period_s
        cmd, _ = controller_period(central, s, t, sc.control_period_s)
        tau_c = np.clip(cmd.tau, -team.torque_limits, team.torque_limits)
        states = {}
        for i, sl in enumerate(team.arm_slices):
            states[i] = np.concatenate([s.q[sl], s.dq[sl], s.tau_sensed[sl]])
        tracker = np.concatenate([s.p_L, s.eta_L, s.v_L])
        for i, a in enumerate(agents):
            own = OwnMeasurement(k, a.exchange(OwnMeasurement(k, states[i], tracker)), tracker)
            peers = {j: PeerState(j, k, states[j]) for j in states if j != i}
            tau = a.update(t, own, peers)
            sl = team.arm_slices[i]
            assert np.array_equal(tau, tau_c[sl]), (k, i, np.abs(tau - tau_c[sl]).max())


def test_an_agent_reads_only_its_own_arm_and_messages():
    """The agent's inputs are typed: its update takes its own measurement and PeerState
    messages; a peer missing from the messages is an error, not a read of the plant."""
    sc = load_scenario("paper", ["disturbances=[]", "windows={}"])
    a = ArmAgent(0)
    a.configure(sc, AgentSettings(exchange="arm_state"))
    lay = Layout(tuple(sl.stop - sl.start for sl in a.team.arm_slices), True, False)
    a.activate(lay, 1)
    x = np.zeros(lay.arm_state(0))
    with pytest.raises(KeyError):
        a.update(0.0, OwnMeasurement(0, x, np.zeros(12)), {})
    import inspect

    params = list(inspect.signature(ArmAgent.update).parameters)
    assert params == ["self", "t", "own", "peers"]


def test_agent_torque_rate_limit_is_applied_before_sending():
    sc = load_scenario("paper", ["disturbances=[]", "windows={}"])
    team, ik = build_team(sc)
    a = ArmAgent(0)
    a.configure(sc, AgentSettings(torque_rate_limit_nm_per_s=100.0, exchange="arm_state"))
    lay = Layout(tuple(sl.stop - sl.start for sl in team.arm_slices), True, False)
    a.activate(lay, 2)
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    tr = np.concatenate([x0, np.zeros(6)])
    st = {
        i: np.concatenate([ik.q[sl], np.zeros(2 * (sl.stop - sl.start))])
        for i, sl in enumerate(team.arm_slices)
    }
    tau0 = a.update(0.0, OwnMeasurement(0, st[0], tr), {1: PeerState(1, 0, st[1])})
    st[0] = st[0].copy()
    st[0][:6] += 0.05  # a jump of the state: the law's torque jumps by more than 0.1 N m
    tau1 = a.update(0.001, OwnMeasurement(1, st[0], tr), {1: PeerState(1, 1, st[1])})
    assert np.abs(tau1 - tau0).max() <= 100.0 * 0.001 + 1e-12
    assert a.rate_limited == 1


class _RecordingBus:
    """A bus that records what an agent publishes (the loop's only output) and delivers
    nothing: the test plays the plant server and the peer by putting into the inbox."""

    def __init__(self) -> None:
        self.sent: list[tuple[str, float, bytes]] = []

    def put(self, name: str, data: bytes) -> None:
        self.sent.append((name, time.monotonic(), data))


def test_a_state_lost_before_the_peer_subscribed_is_sent_again():
    """Agent 1 gets its measurement of period 0 and its peer's state, sends its command, and
    waits for period 1's measurement; its peer lost agent 1's state of period 0 (a first sample
    zenoh drops before the subscription reaches the router). Agent 1 must send that state again
    while it waits, on the clock, though the plant keeps it busy with repeated measurements
    (the run that hung in CI: agent 1 resent only while it waited for a peer itself)."""
    import queue
    import threading

    from coopmanip.agents.runtime import RESEND_S, _periods
    from coopmanip.agents.server import STOP_DONE

    sc = load_scenario("paper", ["disturbances=[]", "windows={}"])
    team, ik = build_team(sc)
    settings = AgentSettings(exchange="arm_state", torque_rate_limit_nm_per_s=float("inf"))
    lay = Layout(tuple(sl.stop - sl.start for sl in team.arm_slices), True, False, "arm_state")
    a = ArmAgent(1)
    a.configure(sc, settings)
    a.activate(lay, 5)
    rid = b"testrun1"
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad, np.zeros(6)])
    st = {i: np.concatenate([ik.q[sl], np.zeros(2 * (sl.stop - sl.start))])
          for i, sl in enumerate(team.arm_slices)}  # fmt: skip
    inbox: queue.Queue = queue.Queue()
    bus = _RecordingBus()
    out: dict = {}
    th = threading.Thread(
        target=lambda: out.update(_periods(a, bus, inbox, rid, lay, settings, 2, 5)), daemon=True
    )
    th.start()
    inbox.put(encode(Kind.MEASUREMENT, 1, 0, rid, np.concatenate([st[1], x0])))
    inbox.put(encode(Kind.ARM_STATE, 0, 0, rid, st[0]))
    deadline = time.monotonic() + 30
    while not any(n == "plant" for n, _, _ in bus.sent) and time.monotonic() < deadline:
        time.sleep(0.005)
    commanded = next(t for n, t, _ in bus.sent if n == "plant")
    # the plant, waiting for agent 0's command, repeats period 0's measurement every 20 ms
    # (faster than RESEND_S: a timer restarted by each message would never fire)
    until = commanded + 10 * RESEND_S
    while time.monotonic() < until:
        inbox.put(encode(Kind.MEASUREMENT, 1, 0, rid, np.concatenate([st[1], x0])))
        time.sleep(0.02)
    inbox.put(encode(Kind.STOP, 1, 1, rid, np.array([float(STOP_DONE)])))
    th.join(timeout=30)
    assert not th.is_alive()
    again = [decode(d, rid, lay.size) for n, t, d in bus.sent if n == "state/1" and t > commanded]
    assert len(again) >= 5, len(again)  # about one every RESEND_S over 10 of them
    assert all(m.kind == Kind.ARM_STATE and m.period == 0 for m in again)
    assert out["periods_updated"] == 1 and out["stop"] is not None


# -- end to end: real processes over zenoh ------------------------------------------------


def _cli(*args: str, timeout: float = 240) -> subprocess.CompletedProcess:
    """``run`` and ``agents`` through the command line's entry point in this process (its plant
    server and agents are processes of their own all the same: the launcher's waits have their
    own timeouts); ``agent`` and ``plant-server``, which open a zenoh session and serve, in a
    process of their own, within ``timeout``."""
    if args[0] in ("run", "agents"):
        return cli(*args)
    return subprocess.run(
        [*CLI, *args], capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL
    )


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie is dead
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


LOCKSTEP_CASES = [
    ("paper", ["--set", "controller.kind=framework", "--exchange=arm_state"]),
    ("paper", ["--set", "controller.kind=rigid_chain", "--set", "controller.allocation=sensed"]),
    ("trio", ["--set", "controller.kind=rigid_chain", "--set", "controller.allocation=sensed"]),
    # case A split by arm (theory §16): the 6-vector s only, and nothing for the base law
    ("paper", ["--set", "controller.kind=framework"]),
    ("trio", ["--set", "controller.kind=framework", "--no-adaptive"]),
]


@pytest.mark.parametrize(
    "scene,sets",
    LOCKSTEP_CASES,
    ids=[
        "paper-case-a",
        "paper-rc-sensed",
        "trio-rc-sensed",
        "paper-case-a-split",
        "trio-case-a-base-split",
    ],
)
def test_lockstep_agents_equal_the_in_process_loop(tmp_path, scene, sets):
    """Lockstep, exact arms, the plant's load measurement: every logged series of the agents
    run equals the in-process Python loop's to 1e-9 (relative to the series' size); the
    processes are distinct and the copies of the team law stay equal."""
    common = [*SHORT, "--set", "duration_s=0.25", *sets]
    r = _cli("run", scene, "--out", str(tmp_path / "in"), *[x for x in common if "--ex" not in x])
    assert r.returncode == 0, r.stderr
    r = _cli("agents", scene, "--out", str(tmp_path / "ag"), *common, "--torque-rate-limit", "inf")
    assert r.returncode == 0, r.stdout + r.stderr
    a, b = RunLog.load(tmp_path / "in" / "log.npz"), RunLog.load(tmp_path / "ag" / "log.npz")
    assert set(a.data) == set(b.data)
    for key in a.data:
        x, y = a[key], b[key]
        assert x.shape == y.shape, key
        assert np.array_equal(np.isfinite(x), np.isfinite(y)), key
        m = np.isfinite(x)
        scale = max(float(np.abs(x[m]).max()) if m.any() else 0.0, 1e-300)
        # (1e-12 in the series' unit: a series that is zero to rounding, P_G h_c, has no scale)
        gap = float(np.abs(x[m] - y[m]).max() if m.any() else 0.0)
        assert gap <= 1e-9 * scale + 1e-12, (key, gap, scale)
    met = json.loads((tmp_path / "ag" / "metrics.json").read_text())
    ag = met["agents"]
    pids = {int(p) for p in b.meta["agent_pids"].values()}
    assert len(pids) == len(ag["agents"]) and b.meta["server_pid"] not in pids
    assert os.getpid() not in pids
    assert ag["replica_spread_max"] == 0.0
    # what each agent sent per period: its COMMAND (32 + 8 d_i bytes) and its exchange
    from coopmanip.agents.messages import HEADER_SIZE

    exchange = {"--no-adaptive": "none"}.get(sets[-1], "case_a_s")
    if "--exchange=arm_state" in sets or "controller.kind=rigid_chain" in sets:
        exchange = "arm_state"
    assert ag["exchange"] == exchange
    dofs = [sl.stop - sl.start for sl in build_team(load_scenario(scene))[0].arm_slices]
    for x, d in zip(ag["agents"], dofs, strict=True):
        extra = {"none": 0, "case_a_s": HEADER_SIZE + 48, "arm_state": HEADER_SIZE + 8 * 3 * d}
        assert x["sent_bytes_per_period"] == HEADER_SIZE + 8 * d + extra[exchange]
    assert ag["network"]["missed_periods"] == {}
    assert not any(_alive(p) for p in pids | {b.meta["server_pid"]})
    # the MCAP log: every period on every topic, JSON that parses
    from mcap.reader import make_reader

    counts: dict[str, int] = {}
    with open(tmp_path / "ag" / "agents.mcap", "rb") as f:
        for _, ch, msg in make_reader(f).iter_messages():
            counts[ch.topic] = counts.get(ch.topic, 0) + 1
            json.loads(msg.data)
    K = len(b["t"])
    n = len(ag["agents"])
    assert counts["/load/pose"] == K and counts["/team/estimate"] == K
    assert all(counts[f"/arm{i}/joints"] == K == counts[f"/arm{i}/command"] for i in range(n))


def test_mcap_pose_quaternion_is_the_attitude():
    from coopmanip.agents.mcap_log import quaternion_xyzw
    from coopmanip.geometry import rpy_to_matrix

    rng = np.random.default_rng(3)
    for _ in range(20):
        rpy = rng.uniform(-1.2, 1.2, 3)
        x, y, z, w = quaternion_xyzw(rpy)
        R = np.array(
            [
                [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
            ]
        )
        assert np.abs(R - rpy_to_matrix(rpy)).max() < 1e-12


def test_a_killed_agent_stops_the_team_and_the_drivers_hold(tmp_path):
    r = _cli(
        "agents", "paper", "--out", str(tmp_path), *SHORT, "--set", "duration_s=1.0",
        "--set", "controller.kind=rigid_chain", "--kill-agent", "1@0.3",
    )  # fmt: skip
    assert r.returncode == 5, r.stdout + r.stderr
    assert "team stopped at t = 0.300 s: agent 1 lost" in r.stdout
    met = json.loads((tmp_path / "metrics.json").read_text())
    assert met["team_stopped"]["arm"] == 1 and met["windows"] == {}
    lost = met["agents"]["lost"]
    assert [x["arm"] for x in lost] == [1]
    assert lost[0]["detected_after_wall_s"] < 2.0
    drivers = {d["arm"]: d for d in met["agents"]["drivers"]}
    # the lost arm's driver holds its last command for the watchdog, then brakes
    assert drivers[1]["reaction"] == "brake" and drivers[1]["at_s"] == pytest.approx(0.32)
    assert drivers[0]["reaction"] == "brake" and drivers[0]["at_s"] == pytest.approx(0.3)
    log = RunLog.load(tmp_path / "log.npz")
    t, dq = log["t"], log["dq"]
    assert np.abs(dq[t > t[-1] - 0.1]).max() < 1e-3  # at rest, held
    assert not any(_alive(int(p)) for p in log.meta["agent_pids"].values())


def test_a_frozen_agent_is_found_silent(tmp_path):
    r = _cli(
        "agents", "paper", "--out", str(tmp_path), *SHORT, "--set", "duration_s=0.8",
        "--stop-agent", "0@0.2", "--lockstep-timeout-s", "0.5", "--reaction", "float",
    )  # fmt: skip
    assert r.returncode == 5, r.stdout + r.stderr
    met = json.loads((tmp_path / "metrics.json").read_text())
    lost = met["agents"]["lost"]
    assert [x["arm"] for x in lost] == [0] and "silent" in lost[0]["why"]
    drivers = {d["arm"]: d for d in met["agents"]["drivers"]}
    assert drivers[0]["reaction"] == "float" and drivers[1]["reaction"] == "brake"
    log = RunLog.load(tmp_path / "log.npz")
    assert not any(_alive(int(p)) for p in log.meta["agent_pids"].values())


def _signal_state(pid: int) -> str:
    try:
        lines = open(f"/proc/{pid}/status").read().splitlines()
    except OSError as exc:
        return str(exc)
    return ", ".join(ln for ln in lines if ln.startswith(("SigBlk", "SigIgn", "SigCgt")))


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True)
    return [int(x) for x in out.stdout.split()]


def test_a_child_whose_parent_died_before_it_held_on_exits():
    """lifeline.hold_on in a child: with the pid of a process that is not its parent (the
    parent died between the fork and the prctl) it exits 1 at once; with its parent's pid it
    runs on (and the parent-death signal is set: the killed-parent test below)."""
    from coopmanip.agents.lifeline import PARENT_ENV

    code = "from coopmanip.agents.lifeline import hold_on; hold_on(); print('alive')"
    for parent, rc, out in ((1, 1, ""), (os.getpid(), 0, "alive\n")):
        env = dict(os.environ, **{PARENT_ENV: str(parent)})
        r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                           text=True, timeout=60)  # fmt: skip
        assert (r.returncode, r.stdout) == (rc, out), r.stderr


def test_no_orphan_when_the_parent_is_killed(tmp_path):
    p = subprocess.Popen(
        [*CLI, "agents", "paper", "--out", str(tmp_path), *SHORT, "--set", "duration_s=5"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        kids: list[int] = []
        while time.monotonic() < deadline and len(kids) < 3:
            time.sleep(0.2)
            kids = _children(p.pid)
        assert len(kids) == 3, kids  # the plant server and two agents
        p.send_signal(signal.SIGKILL)
        p.wait(timeout=10)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline and any(_alive(k) for k in kids):
            time.sleep(0.1)
        assert not any(_alive(k) for k in kids)
    finally:
        if p.poll() is None:
            p.kill()


#: the CLI as a terminal's foreground command starts it, SIGINT at its default (a test runner
#: started in the background by a non-interactive shell, `nohup make test &`, has SIGINT
#: ignored, its children inherit that, and Python then raises no KeyboardInterrupt: measured,
#: /proc's SigIgn 0x1001007, this test's failure in two CI runs launched so)
FOREGROUND_CLI = [sys.executable, "-c", "import runpy, signal; signal.signal(signal.SIGINT, "
                  "signal.default_int_handler); runpy.run_module('coopmanip.cli', "
                  "run_name='__main__')"]  # fmt: skip


def test_ctrl_c_stops_every_process(tmp_path):
    p = subprocess.Popen(
        [*FOREGROUND_CLI, "agents", "paper", "--out", str(tmp_path), *SHORT, "--set",
         "duration_s=5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
    )  # fmt: skip
    try:
        deadline = time.monotonic() + 120
        kids: list[int] = []
        while time.monotonic() < deadline and len(kids) < 3:
            time.sleep(0.2)
            kids = _children(p.pid)
        assert len(kids) == 3
        status = _signal_state(p.pid)  # (SigBlk, SigIgn, SigCgt: what a lost SIGINT hit)
        p.send_signal(signal.SIGINT)
        try:
            _, err = p.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            raise AssertionError(f"no exit 30 s after SIGINT; its signals: {status}") from None
        assert p.returncode == 4 and "interrupted" in err and "Traceback" not in err
        time.sleep(0.5)
        assert not any(_alive(k) for k in kids)
    finally:
        if p.poll() is None:
            p.kill()


# -- bad input ---------------------------------------------------------------------------


def _one_line_error(r: subprocess.CompletedProcess, *words: str) -> None:
    assert r.returncode == 2, r.stdout + r.stderr
    assert "Traceback" not in r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


def test_plant_server_port_in_use(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        r = _cli(
            "plant-server",
            "paper",
            "--listen",
            f"tcp/127.0.0.1:{port}",
            "--out",
            str(tmp_path),
            timeout=60,
        )
    _one_line_error(r, "--listen", "a free port")


def test_agent_bad_arm_endpoint_and_unreachable():
    _one_line_error(
        _cli("agent", "paper", "--arm", "2", "--connect", "tcp/127.0.0.1:9", timeout=60),
        "--arm",
        "0..1",
    )
    _one_line_error(
        _cli("agent", "paper", "--arm", "0", "--connect", "udp:nothing", timeout=60), "--connect"
    )
    _one_line_error(
        _cli("agent", "paper", "--arm", "0", "--connect", "tcp/127.0.0.1:9", timeout=120),
        "--connect",
    )


def test_losses_are_seeded_order_free_and_at_their_rate():
    from coopmanip.agents.setup import lost_message

    st = AgentSettings(loss=0.2, loss_seed=5)
    draws = [lost_message(st, 0, 1, k) for k in range(1, 5001)]
    assert draws == [lost_message(st, 0, 1, k) for k in range(1, 5001)]  # the same every run
    assert abs(np.mean(draws) - 0.2) < 4 * np.sqrt(0.2 * 0.8 / 5000)  # 4 sigma
    other = [lost_message(AgentSettings(loss=0.2, loss_seed=6), 0, 1, k) for k in range(1, 5001)]
    assert draws != other
    assert not any(lost_message(st, r, s_, 0) for r in range(-1, 3) for s_ in range(3))
    assert not lost_message(AgentSettings(), 0, 1, 7)


def test_delay_and_loss_runs_are_deterministic_and_leak_a_wrench(tmp_path):
    """Delayed and lossy exchanged data: two runs of one seed give the same log; the agents'
    copies then disagree, and the wrench their disagreement leaks onto the load is logged
    (zero in lockstep without either: test_lockstep_agents_equal_the_in_process_loop)."""
    args = [*SHORT, "--set", "duration_s=0.3", "--set", "controller.kind=rigid_chain"]
    args += ["--delay-periods", "2", "--loss", "0.1", "--loss-seed", "1"]
    for name in ("a", "b"):
        r = _cli("agents", "paper", "--out", str(tmp_path / name), *args)
        assert r.returncode == 0, r.stdout + r.stderr
    a, b = RunLog.load(tmp_path / "a" / "log.npz"), RunLog.load(tmp_path / "b" / "log.npz")
    for key in a.data:
        assert np.array_equal(a[key], b[key], equal_nan=True), key
    ag = json.loads((tmp_path / "a" / "metrics.json").read_text())["agents"]
    assert ag["replica_spread_max"] > 0 and ag["leaked_force_peak_n"] > 0
    assert sum(x["lost_peer_messages"] for x in ag["agents"]) > 0
    assert sum(ag["network"]["lost_commands"].values()) > 0
    assert all(x["peer_age_mean_periods"] >= 2 for x in ag["agents"])


def test_realtime_runs_on_the_wall_clock(tmp_path):
    """Realtime: the plant on the wall clock; late commands are late. The figures are the
    machine's (2 shared cores here): the test asks only that they are reported, with a
    watchdog long enough that a loaded machine does not stop the team."""
    r = _cli(
        "agents", "paper", "--out", str(tmp_path), *SHORT, "--set", "duration_s=0.3",
        "--set", "control_period_s=0.004", "--timing", "realtime", "--watchdog-s", "1.0",
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    met = json.loads((tmp_path / "metrics.json").read_text())
    net = met["agents"]["network"]
    assert net["command_latency_p50_us"] > 0 and net["periods"] == 75
    log = RunLog.load(tmp_path / "log.npz")
    assert log.meta["timing"] == "realtime" and log.meta["plant_overruns"] >= 0


def test_agents_bad_options():
    _one_line_error(_cli("agents", "paper", "--loss", "1.5", timeout=60), "--loss")
    _one_line_error(_cli("agents", "paper", "--loss-seed", "3", timeout=60), "--loss-seed")
    _one_line_error(_cli("agents", "paper", "--delay-periods", "-1", timeout=60), "--delay")
    _one_line_error(_cli("agents", "paper", "--timing", "fast", timeout=60), "--timing")
    _one_line_error(
        _cli("agents", "paper", "--kill-agent", "7@1", timeout=60), "--kill-agent", "0..1"
    )
    _one_line_error(
        _cli("agents", "paper", "--kill-agent", "1", timeout=60), "--kill-agent", "ARM@T"
    )
    _one_line_error(_cli("agents", "paper", "--plant", "ideal", timeout=60), "plant.kind")


def test_the_plant_refuses_a_second_agent_and_another_model(tmp_path):
    """Two agents for one arm, and an agent whose model or settings differ (the run hash of
    its HELLO): each refused with its reason; the run goes on with the right agents."""
    port = socket.socket()
    port.bind(("127.0.0.1", 0))
    ep = f"tcp/127.0.0.1:{port.getsockname()[1]}"
    port.close()
    common = [*SHORT, "--set", "duration_s=0.1"]
    # (the long-lived processes write to files, not to pipes nobody reads while they run)
    server_err = open(tmp_path / "server.err", "w")  # noqa: SIM115
    first_err = open(tmp_path / "first.err", "w")  # noqa: SIM115
    server = subprocess.Popen(
        [*CLI, "plant-server", "paper", "--listen", ep, "--out", str(tmp_path), *common,
         "--start-timeout-s", "120"],
        stdout=subprocess.DEVNULL, stderr=server_err, stdin=subprocess.DEVNULL,
    )  # fmt: skip
    procs = []
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "ready").is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        first = subprocess.Popen(
            [*CLI, "agent", "paper", "--arm", "0", "--connect", ep, *common],
            stdout=subprocess.DEVNULL, stderr=first_err, stdin=subprocess.DEVNULL,
        )  # fmt: skip
        procs.append(first)
        other = subprocess.Popen(  # (refused whenever it comes: started beside the first)
            [*CLI, "agent", "paper", "--arm", "1", "--connect", ep, *SHORT, "--set",
             "duration_s=0.2"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
            stdin=subprocess.DEVNULL,
        )  # fmt: skip
        procs.append(other)
        time.sleep(3.0)  # (the first's HELLO first)
        second = _cli("agent", "paper", "--arm", "0", "--connect", ep, *common, timeout=120)
        _one_line_error(second, "another agent already drives this arm")
        out, err = other.communicate(timeout=120)
        refused = subprocess.CompletedProcess(other.args, other.returncode, out, err)
        _one_line_error(refused, "another model, reference or settings")
        good = _cli("agent", "paper", "--arm", "1", "--connect", ep, *common, timeout=120)
        assert good.returncode == 0, good.stderr
        assert first.wait(timeout=60) == 0, (tmp_path / "first.err").read_text()
        assert server.wait(timeout=60) == 0, (tmp_path / "server.err").read_text()
    finally:
        for p in [server, *procs]:
            if p.poll() is None:
                p.kill()
        server_err.close()
        first_err.close()


# -- the partition of case A (theory §16) -------------------------------------------------

SHARE_CASES = [
    ("paper", []),
    ("paper", ["controller.feedforward=paper"]),
    ("paper", ["controller.adaptive=false"]),
    ("paper", ["controller.disturbance_map=identity"]),
    ("paper", ["controller.null_space_damping=2.0"]),
    ("trio", []),
    ("mixed", []),
    ("panda", []),
]


@pytest.mark.parametrize("scene,sets", SHARE_CASES, ids=lambda v: str(v))
def test_case_a_split_by_arm_equals_the_centralized_law(scene, sets):
    """On random team states and random controller states, each agent's share of case A, from
    its own arm, the load state, the reference and s = sum_j G_j d^_j (the one exchange),
    gives the centralized law's torques, grasp wrenches, estimate rates and error rows."""
    from coopmanip.agents.partition import CaseAShare, ShareState
    from coopmanip.control.base import ControllerInternal
    from coopmanip.model.team import TeamState

    sc = load_scenario(scene, ["disturbances=[]", "windows={}", "controller.kind=framework",
                               "controller.case=a", *sets])  # fmt: skip
    team, ik = build_team(sc)
    central = build_controller_side(sc, team, ik)
    shares = [CaseAShare(central, i) for i in range(team.n)]
    rng = np.random.default_rng(11)
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    n, N, S = team.n, team.N, 6 + 3 * team.n
    for trial in range(4):
        s = TeamState(
            q=ik.q + 0.05 * rng.standard_normal(N), dq=0.2 * rng.standard_normal(N),
            p_L=x0[:3] + 1e-2 * rng.standard_normal(3),
            eta_L=x0[3:] + 1e-2 * rng.standard_normal(3), v_L=0.05 * rng.standard_normal(6),
        )  # fmt: skip
        internal = ControllerInternal(
            1e-3 * rng.standard_normal(S), 0.5 * rng.standard_normal(6 * n + N)
        )
        t = 0.3 + trial
        cmd, de_I, du = central.evaluate(s, t, internal)
        tracker = np.concatenate([s.p_L, s.eta_L, s.v_L])
        states, qqs = [], []
        for i, sh in enumerate(shares):
            sl = team.arm_slices[i]
            u = internal.u_hat
            states.append(ShareState(
                internal.e_I[:6].copy(), internal.e_I[6 + 3 * i : 9 + 3 * i].copy(),
                u[6 * i : 6 * i + 6].copy(), u[6 * n + sl.start : 6 * n + sl.stop].copy(),
            ))  # fmt: skip
            qqs.append(sh.quantities(s.q[sl], s.dq[sl], tracker))
        total = sum(sh.contribution(qq, st) for sh, qq, st in zip(shares, qqs, states, strict=True))
        scale = max(1.0, float(np.abs(cmd.tau).max()))
        for i, sh in enumerate(shares):
            sl = team.arm_slices[i]
            out = sh.output(qqs[i], s.dq[sl], tracker, t, states[i], total)
            assert np.abs(out.tau - cmd.tau[sl]).max() <= 1e-11 * scale, (trial, i)
            assert np.allclose(out.h, cmd.h_c[6 * i : 6 * i + 6], rtol=0, atol=1e-10 * scale)
            assert np.allclose(out.de_I_L, de_I[:6], rtol=0, atol=1e-13)
            assert np.allclose(out.de_I_p, de_I[6 + 3 * i : 9 + 3 * i], rtol=0, atol=1e-13)
            dscale = max(1.0, float(np.abs(du).max()))
            assert np.abs(out.dd_hat - du[6 * i : 6 * i + 6]).max() <= 1e-11 * dscale
            assert (
                np.abs(out.ddelta_hat - du[6 * n + sl.start : 6 * n + sl.stop]).max()
                <= 1e-11 * dscale
            )
        assert shares[0].exchanges == (central.adaptive and not central.pd_identity)


def test_the_load_state_from_an_arms_own_kinematics_is_the_plants():
    """Under the welds an arm's forward kinematics and grasp offset give the load's state: on
    exact arms within the welds' compliance of the plant's load (1e-6 m here)."""
    from coopmanip.plant.base import PlantInput
    from coopmanip.sim.build import build

    sc = load_scenario("trio", ["disturbances=[]", "windows={}"])
    b = build(sc)
    agents = [ArmAgent(i) for i in range(b.team.n)]
    for a in agents:
        a.configure(sc, AgentSettings())
    worst = np.zeros(4)
    for k in range(200):
        s = b.plant.measure()
        cmd = b.controller.step(s, k * sc.control_period_s, sc.control_period_s)
        b.plant.step(PlantInput(tau=cmd.tau), 1)
        tr = np.concatenate([s.p_L, s.eta_L, s.v_L])
        for a in agents:
            e = np.abs(a.load_from_kinematics(np.concatenate([s.q[a.sl], s.dq[a.sl]])) - tr)
            worst = np.maximum(worst, [e[:3].max(), e[3:6].max(), e[6:9].max(), e[9:].max()])
    assert worst[0] < 5e-6 and worst[1] < 5e-5, worst  # [m], [rad]
    assert worst[2] < 1e-3 and worst[3] < 1e-2, worst  # [m/s], [rad/s] (the welds settling)
    assert worst[0] > 0  # (the welds' compliance: not the plant's own value)


def test_case_a_base_with_no_message_at_all(tmp_path):
    """Case A base, each agent's load state from its own kinematics: the agents send each
    other nothing, and the load tracks as in-process (RMS within 1.05x)."""
    common = [*SHORT, "--set", "duration_s=1.0", "--set", "controller.kind=framework",
              "--no-adaptive"]  # fmt: skip
    r = _cli("run", "paper", "--out", str(tmp_path / "in"), *common)
    assert r.returncode == 0, r.stderr
    r = _cli(
        "agents", "paper", "--out", str(tmp_path / "ag"), *common, "--load-source", "kinematics"
    )
    assert r.returncode == 0, r.stdout + r.stderr
    a = json.loads((tmp_path / "in" / "metrics.json").read_text())
    b = json.loads((tmp_path / "ag" / "metrics.json").read_text())
    assert b["agents"]["exchange"] == "none"
    from coopmanip.agents.messages import HEADER_SIZE

    for x in b["agents"]["agents"]:
        assert x["sent_bytes_per_period"] == HEADER_SIZE + 8 * 6  # its commands only
    ra, rb = a["windows"]["all"]["rms_pos_error_m"], b["windows"]["all"]["rms_pos_error_m"]
    assert rb <= 1.05 * ra and rb >= ra / 1.05, (ra, rb)


def test_agents_stop_when_the_plant_server_dies(tmp_path):
    """The plant server killed mid-run: each agent sees its liveliness token go and exits 4
    with one line, within seconds (no agent waits out its timeouts)."""
    with socket.socket() as s_:
        s_.bind(("127.0.0.1", 0))
        ep = f"tcp/127.0.0.1:{s_.getsockname()[1]}"
    common = [*SHORT, "--set", "duration_s=30"]
    log = open(tmp_path / "server.log", "w")  # noqa: SIM115 (closed below)
    server = subprocess.Popen(
        [*CLI, "plant-server", "paper", "--listen", ep, "--out", str(tmp_path), *common],
        stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
        env=dict(os.environ, PYTHONUNBUFFERED="1"),
    )  # fmt: skip
    agents = []
    try:
        deadline = time.monotonic() + 120
        while not (tmp_path / "ready").is_file() and time.monotonic() < deadline:
            time.sleep(0.1)
        for i in range(2):
            agents.append(subprocess.Popen(
                [*CLI, "agent", "paper", "--arm", str(i), "--connect", ep, *common],
                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                stdin=subprocess.DEVNULL,
            ))  # fmt: skip
        while "running:" not in (tmp_path / "server.log").read_text():  # (both connected)
            assert time.monotonic() < deadline and server.poll() is None, "no run started"
            time.sleep(0.1)
        time.sleep(1.0)  # (well into the periods)
        assert all(a.poll() is None for a in agents)
        server.kill()
        t0 = time.monotonic()
        for a in agents:
            _, err = a.communicate(timeout=60)
            assert a.returncode == 4, err
            assert "plant server's connection closed" in err and "Traceback" not in err
        assert time.monotonic() - t0 < 30
    finally:
        log.close()
        for p in [server, *agents]:
            if p.poll() is None:
                p.kill()
