"""The middleware of the agents: eclipse-zenoh, on loopback unless told otherwise.

The plant server opens a zenoh *router* that listens on its endpoint; every agent opens a
*client* session connected to it, so every message goes through one TCP connection per agent
(the same code path on one host and across hosts: for agents on other computers the user gives
the endpoints). Multicast scouting and gossip are off, so a session finds nothing it was not
told of and sends nothing beyond its endpoints: on one machine, nothing leaves loopback.

Received samples go from zenoh's threads into one :class:`queue.Queue` per subscriber, read
with a timeout: no wait here is unbounded.
"""

from __future__ import annotations

import json
import queue
import socket
from collections.abc import Callable
from typing import Any

from ..errors import ConfigError

LOOPBACK = "127.0.0.1"
KEY_ROOT = "coopmanip"
LEASE_MS = 120_000


def free_endpoint() -> str:
    """A tcp endpoint on a free loopback port (the OS picks it)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((LOOPBACK, 0))
        return f"tcp/{LOOPBACK}:{s.getsockname()[1]}"


def check_endpoint(endpoint: str, field: str) -> tuple[str, int]:
    """(host, port) of a ``tcp/HOST:PORT`` endpoint; ConfigError naming ``field`` else."""
    allowed = "an endpoint tcp/HOST:PORT (e.g. tcp/127.0.0.1:7447), port 1-65535"
    if not isinstance(endpoint, str) or not endpoint.startswith("tcp/"):
        raise ConfigError(field, endpoint, allowed)
    host, _, port = endpoint[4:].rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ConfigError(field, endpoint, allowed)
    return host, int(port)


def check_listen(endpoint: str, field: str) -> None:
    """ConfigError if nothing can listen on ``endpoint`` here (port in use, not this host)."""
    host, port = check_endpoint(endpoint, field)
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((host, port))
        except OSError as exc:
            raise ConfigError(
                field, endpoint, f"a free port on this host ({exc.strerror})"
            ) from None


def session_config(mode: str, listen: str | None = None, connect: str | None = None) -> Any:
    """A zenoh configuration: ``mode`` router or client, the given endpoints only, no scouting
    (module docstring)."""
    import zenoh

    c = zenoh.Config()
    c.insert_json5("mode", json.dumps(mode))
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("scouting/gossip/enabled", "false")
    c.insert_json5("listen/endpoints", json.dumps([listen] if listen else []))
    c.insert_json5("connect/endpoints", json.dumps([connect] if connect else []))
    # a process whose thread holds the GIL for seconds (numba compiling a kernel at its first
    # call) cannot run zenoh's callbacks; a long lease keeps its session alive meanwhile. A
    # killed process is seen at once (its connection closes), a frozen one by the lockstep
    # timeout or the drivers' watchdog, not by the lease.
    c.insert_json5("transport/link/tx/lease", str(LEASE_MS))
    return c


class Bus:
    """One zenoh session of a run: publishers by key, subscribers into queues.

    Keys are ``coopmanip/<run id>/<name>``: sessions of other runs on the same router never
    see each other's messages (and each message carries the run id too)."""

    def __init__(self, run_hex: str, mode: str, listen: str | None, connect: str | None):
        import zenoh

        self.prefix = f"{KEY_ROOT}/{run_hex[:16]}"
        field = "--listen" if listen else "--connect"
        try:
            self.session = zenoh.open(session_config(mode, listen, connect))
        except zenoh.ZError as exc:
            raise ConfigError(
                field, listen or connect, f"an endpoint zenoh can open ({exc})"
            ) from None
        self._pubs: dict[str, Any] = {}
        self._subs: list[Any] = []

    def key(self, name: str) -> str:
        return f"{self.prefix}/{name}"

    def put(self, name: str, data: bytes) -> None:
        import zenoh

        pub = self._pubs.get(name)
        if pub is None:
            # DROP, not BLOCK: a put that blocks on a full queue while this thread holds the
            # GIL stalls the callbacks that would drain the other way (a hang seen under load
            # on 2 cores); the protocol sends again what is not answered (at least once)
            pub = self.session.declare_publisher(
                self.key(name),
                congestion_control=zenoh.CongestionControl.DROP,
                reliability=zenoh.Reliability.RELIABLE,
                express=True,
            )
            self._pubs[name] = pub
        pub.put(data)

    def put_global(self, name: str, data: bytes) -> None:
        """Publish on ``coopmanip/<name>``, outside the run's keys (the handshake: an agent of
        another run must hear why it is refused)."""
        import zenoh

        self.session.put(
            f"{KEY_ROOT}/{name}", data, congestion_control=zenoh.CongestionControl.DROP
        )

    def subscribe_global(self, name: str, into: queue.Queue | None = None) -> queue.Queue:
        """As :meth:`subscribe`, on ``coopmanip/<name>`` (the handshake's keys)."""
        return self._subscribe(f"{KEY_ROOT}/{name}", into)

    def subscribe(self, name: str, into: queue.Queue | None = None) -> queue.Queue:
        """Every sample on ``name`` (zenoh key expression, wildcards allowed) as bytes into a
        queue (a new one unless ``into``)."""
        return self._subscribe(self.key(name), into)

    def _subscribe(self, key: str, into: queue.Queue | None) -> queue.Queue:
        q: queue.Queue = into if into is not None else queue.Queue()

        def on_sample(sample: Any) -> None:
            q.put(bytes(sample.payload.to_bytes()))

        self._subs.append(self.session.declare_subscriber(key, on_sample))
        return q

    def alive(self, name: str) -> Any:
        """A liveliness token under ``name``: it vanishes with this session (a killed
        process's connection closes), which the others see (:meth:`watch_alive`)."""
        return self.session.liveliness().declare_token(self.key(name))

    def watch_alive(self, name: str, on_change: Callable[[str, bool], None]) -> None:
        """Call on_change(key, alive) as liveliness tokens under ``name`` appear and vanish."""
        import zenoh

        def cb(sample: Any) -> None:
            on_change(str(sample.key_expr), sample.kind == zenoh.SampleKind.PUT)

        self._subs.append(
            self.session.liveliness().declare_subscriber(self.key(name), cb, history=True)
        )

    def close(self) -> None:
        try:
            self.session.close()
        except Exception:  # noqa: BLE001 (closing a broken session must not mask the cause)
            pass
