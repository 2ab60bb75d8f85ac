"""What every process of a team run as agents agrees on before period 0: the scenario, the
runtime's settings, the run's hash (in every HELLO and every message's run id) and the payload
layout of each message kind (coopmanip.agents.messages)."""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field
from typing import Any

from ..errors import ConfigError
from ..geometry import Array
from .messages import Kind

TIMINGS = ("lockstep", "realtime")
REACTIONS = ("brake", "float")
LOAD_SOURCES = ("tracker", "kinematics")
REACTION_CODE = {"brake": 1.0, "float": 2.0}


@dataclass(frozen=True)
class AgentSettings:
    """The runtime's settings (the CLI's options of ``coopmanip agents``).

    Attributes:
        timing: "lockstep": the plant steps once every live agent's command of the period has
            arrived (deterministic); "realtime": the plant steps on the wall clock at the
            control rate and applies the commands of the period that arrived before the next
            tick (a late command is late, as on hardware; a driver holds the last one).
        watchdog_s: how long a driver holds an arm's last command without a new one before it
            applies its reaction [s] (simulated time).
        reaction: what a driver does with an arm whose commands stopped: "brake" (its joints
            locked) or "float" (gravity compensation of the arm's own links).
        torque_rate_limit_nm_per_s: an agent never sends a command that changes a joint's
            torque faster than this (inf: no limit) [N m/s].
        lockstep_timeout_s: lockstep: wall time the plant waits for an agent's command before
            it counts the agent lost (a frozen process keeps its connection) [s]; long by
            default: lockstep has no deadline, and an agent's first call of a kernel may
            compile it for seconds, in which its peers wait.
        start_timeout_s: wall time the plant waits for every agent's HELLO, and an agent for
            the START, before giving up [s].
        delay_periods: the exchanged data an agent uses is this many periods old: in period k
            it uses its peers' ARM_STATE of period k - D (of period 0 while k < D); its own
            measurement is the current one.
        loss: the probability that a message between processes is lost (ARM_STATE at its
            receiver, COMMAND at the plant), drawn per (receiver, sender, period) from
            ``loss_seed``: the same losses in every run of the same seed. A lost ARM_STATE
            leaves the receiver with the sender's newest older one; a lost COMMAND, the
            driver holding the last one. Period 0's messages are never lost (every agent
            needs one state of each peer to start from).
        exchange: "auto" (the smallest exchange the law allows: case A's 6-vector s, or
            nothing for its base law; each arm's measurement for every other law) or
            "arm_state" (each arm's measurement, the team law replicated, for every law).
        load_source: where an agent's load state comes from: "tracker" (the plant's load
            measurement, as in-process) or "kinematics" (its own arm's forward kinematics
            under the rigid grasp: no shared sensor).
        kill_agent, stop_agent: (arm, t [s]) pairs: the plant server sends the agent's process
            SIGKILL or SIGSTOP when the simulated time reaches t (fault injection, one host).
    """

    timing: str = "lockstep"
    watchdog_s: float = 0.02
    reaction: str = "brake"
    torque_rate_limit_nm_per_s: float = 1000.0
    lockstep_timeout_s: float = 60.0
    start_timeout_s: float = 300.0
    delay_periods: int = 0
    loss: float = 0.0
    loss_seed: int = 0
    exchange: str = "auto"
    load_source: str = "tracker"
    kill_agent: tuple[tuple[int, float], ...] = field(default_factory=tuple)
    stop_agent: tuple[tuple[int, float], ...] = field(default_factory=tuple)

    def check(self, n_arms: int, duration_s: float) -> None:
        """ConfigError naming the option for a value outside what it allows."""
        if self.timing not in TIMINGS:
            raise ConfigError("--timing", self.timing, f"one of {TIMINGS}")
        if self.reaction not in REACTIONS:
            raise ConfigError("--reaction", self.reaction, f"one of {REACTIONS}")
        for name, v, lo in (
            ("--watchdog-s", self.watchdog_s, 0.0),
            ("--lockstep-timeout-s", self.lockstep_timeout_s, 0.0),
            ("--start-timeout-s", self.start_timeout_s, 0.0),
        ):
            if not (math.isfinite(v) and v > lo):
                raise ConfigError(name, v, "a positive, finite time [s]")
        if not self.torque_rate_limit_nm_per_s > 0:  # (inf allowed: no limit; NaN fails)
            raise ConfigError(
                "--torque-rate-limit", self.torque_rate_limit_nm_per_s, "a positive rate [N m/s]"
            )
        if self.load_source not in LOAD_SOURCES:
            raise ConfigError("--load-source", self.load_source, f"one of {LOAD_SOURCES}")
        if self.exchange not in ("auto", "arm_state"):
            raise ConfigError("--exchange", self.exchange, "auto or arm_state")
        if not (isinstance(self.delay_periods, int) and 0 <= self.delay_periods <= 1000):
            raise ConfigError("--delay-periods", self.delay_periods, "a whole number 0..1000")
        if not (math.isfinite(self.loss) and 0.0 <= self.loss < 1.0):
            raise ConfigError("--loss", self.loss, "a probability in [0, 1)")
        if not 0 <= self.loss_seed < 2**63:
            raise ConfigError("--loss-seed", self.loss_seed, "a whole number 0..2^63-1")
        if self.loss_seed != 0 and self.loss == 0.0:
            raise ConfigError("--loss-seed", self.loss_seed, "applies with --loss > 0 only")
        seen: set[int] = set()
        for name, pairs in (("--kill-agent", self.kill_agent), ("--stop-agent", self.stop_agent)):
            for arm, t in pairs:
                if not 0 <= arm < n_arms:
                    raise ConfigError(name, f"{arm}@{t}", f"an arm 0..{n_arms - 1} of this team")
                if not (math.isfinite(t) and 0 < t < duration_s):
                    raise ConfigError(name, f"{arm}@{t}", f"a time inside (0, {duration_s}) s")
                if arm in seen:
                    raise ConfigError(name, f"{arm}@{t}", "one fault per agent")
                seen.add(arm)

    def agreed(self) -> dict[str, Any]:
        """What every process must share (the fault schedule is the plant server's alone)."""
        d = asdict(self)
        for k in ("kill_agent", "stop_agent", "start_timeout_s", "lockstep_timeout_s"):
            d.pop(k)
        return d


def parse_arm_at(text: str, field: str) -> tuple[int, float]:
    """ARM@T of --kill-agent / --stop-agent as (arm, t)."""
    arm, sep, t = text.partition("@")
    try:
        if not sep:
            raise ValueError
        return int(arm), float(t)
    except ValueError:
        raise ConfigError(field, text, "ARM@T: an arm index and a time [s], e.g. 1@2.5") from None


def run_hash(scenario: Any, settings: AgentSettings) -> str:
    """sha256 (hex) of the resolved scenario, the agreed settings and the code version: two
    processes of one run have the same; a process with another model, reference or setting, or
    another build of the package, has another."""
    from ..experiments.resume import code_version

    text = json.dumps(
        {"scenario": scenario.model_dump(mode="json"), "agents": settings.agreed()},
        sort_keys=True,
        allow_nan=True,
    )
    return hashlib.sha256((text + code_version()).encode()).hexdigest()


@dataclass(frozen=True)
class Layout:
    """The payload sizes of a team (module docstring of coopmanip.agents.messages).

    dofs: each arm's joint count. tau: the plant has joint torque sensors. wrist: it has wrist
    force/torque sensors. An arm's state is [q_i, dq_i, tau_sensed_i (tau), h_i (wrist)]; the
    plant's measurement for arm i is that and the load tracker [p_L, eta_L, v_L] (12). With
    ``exchange`` "case_a_s" an ARM_STATE carries the 6 numbers of the agent's term of s."""

    dofs: tuple[int, ...]
    tau: bool
    wrist: bool
    exchange: str = "arm_state"  # what an ARM_STATE carries (coopmanip.agents.agent)

    def arm_state(self, i: int) -> int:
        d = self.dofs[i]
        return 2 * d + (d if self.tau else 0) + (6 if self.wrist else 0)

    def size(self, kind: Kind, arm: int) -> int:
        """The payload's float64 count of a message of ``kind`` from or to ``arm`` (-1: no
        payload fits, e.g. an arm the team does not have)."""
        if kind in (Kind.MEASUREMENT, Kind.ARM_STATE, Kind.COMMAND):
            if not 0 <= arm < len(self.dofs):
                return -1
            if kind == Kind.COMMAND:
                return self.dofs[arm]
            if kind == Kind.ARM_STATE and self.exchange != "arm_state":
                return 6  # case A's term G_i d^_i of s
            return self.arm_state(arm) + (12 if kind == Kind.MEASUREMENT else 0)
        return {Kind.HELLO: HELLO_SIZE, Kind.START: 3, Kind.STOP: 1, Kind.LOST: 2}.get(kind, 1)


HELLO_SIZE = 6  # the run hash (32 bytes as 4 float64), the process id and a nonce


def pre_start_size(kind: Kind, arm: int) -> int:
    """Payload sizes of what can arrive before the layout is known (HELLO, START, STOP)."""
    return {Kind.HELLO: HELLO_SIZE, Kind.START: 3, Kind.STOP: 1}.get(kind, -1)


def split_arm_state(layout: Layout, i: int, x: Array) -> dict[str, Array | None]:
    """An arm state payload as its named parts (q, dq, tau_sensed, h_sensed)."""
    d = layout.dofs[i]
    out: dict[str, Array | None] = {"q": x[:d], "dq": x[d : 2 * d], "tau": None, "h": None}
    o = 2 * d
    if layout.tau:
        out["tau"] = x[o : o + d]
        o += d
    if layout.wrist:
        out["h"] = x[o : o + 6]
    return out


def lost_message(settings: AgentSettings, receiver: int, sender: int, period: int) -> bool:
    """Whether the message of ``sender``'s period ``period`` to ``receiver`` is lost (receiver
    -1: the plant), the same in every run of one seed and in any order of arrival."""
    if settings.loss == 0.0 or period == 0:  # (period 0's exchange is the handshake's: kept)
        return False
    import numpy as np

    rng = np.random.default_rng([settings.loss_seed, receiver + 1, sender, period])
    return bool(rng.random() < settings.loss)


EXCHANGE_CODES = {"arm_state": 0.0, "case_a_s": 1.0, "none": 2.0}
