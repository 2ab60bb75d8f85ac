"""The messages of a team run as agents: one layout for every kind, read through a guard.

Every message is a 32-byte header and a payload of little-endian float64:

    offset  size  field
    0       4     magic b"CMAG"
    4       1     layout version (LAYOUT_VERSION)
    5       1     kind (Kind)
    6       2     arm index (uint16; the sender's arm, or the arm addressed by the plant)
    8       8     period index k (int64; -1 outside the periods: hello, start, stop)
    16      8     send time, time.time() of the sender [s] (float64)
    24      8     run id (the first 8 bytes of the run's hash: model, reference, settings)
    32      8 m   payload, m float64 (m fixed per kind and team: payload_size)

The period index, not the send time, is what a receiver acts on; the send time gives the
latency. A message of another run, of another layout or of the wrong size is refused
(MessageError), never read as data.
"""

from __future__ import annotations

import enum
import struct
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..errors import CoopmanipError
from ..geometry import Array

MAGIC = b"CMAG"
LAYOUT_VERSION = 1
HEADER = struct.Struct("<4sBBHqd8s")
HEADER_SIZE = HEADER.size  # 32


class MessageError(CoopmanipError):
    """A message that is not of this run's layout (wrong magic, version, run, kind or size)."""


class Kind(enum.IntEnum):
    """What a message is (the header's kind byte)."""

    HELLO = 1  # agent -> plant: arm, the hash of its model and settings (32 bytes as 4 floats)
    START = 2  # plant -> agents: every arm is connected, period 0 follows
    MEASUREMENT = 3  # plant -> agent i: arm i's sensors and the load tracker of period k
    ARM_STATE = 4  # agent i -> agents: arm i's measurement of period k (the exchange)
    COMMAND = 5  # agent i -> plant: arm i's torques for period k
    STOP = 6  # plant -> agents: the run is over (payload: the reason code)
    LOST = 7  # plant -> agents: the arm's agent is lost from period k (payload: reaction code)
    ERROR = 8  # agent -> plant: the agent stopped on an error at period k (payload: code)


@dataclass(frozen=True)
class Message:
    """A decoded message (module docstring): kind, arm, period k, send time [s], payload."""

    kind: Kind
    arm: int
    period: int
    sent_s: float
    payload: Array


def run_id(digest_hex: str) -> bytes:
    """The 8-byte run id of a run hash (hex)."""
    return bytes.fromhex(digest_hex[:16])


def encode(kind: Kind, arm: int, period: int, rid: bytes, payload: Array | None = None) -> bytes:
    """The bytes of one message (module docstring)."""
    head = HEADER.pack(MAGIC, LAYOUT_VERSION, int(kind), arm, period, time.time(), rid)
    if payload is None:
        return head
    return head + np.ascontiguousarray(payload, dtype="<f8").tobytes()


def decode(raw: bytes, rid: bytes | None, size: Callable[[Kind, int], int]) -> Message:
    """Read a message through the guard: this run's magic, layout version and run id, a known
    kind and exactly its payload size (``size(kind, arm)``: its float64 count); MessageError
    else. rid None: any run (a HELLO, whose hash the plant compares itself)."""
    if len(raw) < HEADER_SIZE:
        raise MessageError(f"a message of {len(raw)} bytes (the header alone is {HEADER_SIZE})")
    magic, version, kind, arm, period, sent, got_rid = HEADER.unpack_from(raw)
    if magic != MAGIC:
        raise MessageError(f"not a coopmanip agents message (magic {magic!r})")
    if version != LAYOUT_VERSION:
        raise MessageError(f"message layout {version}, this build reads {LAYOUT_VERSION}")
    if rid is not None and got_rid != rid:
        raise MessageError(f"a message of another run ({got_rid.hex()}, this run {rid.hex()})")
    try:
        k = Kind(kind)
    except ValueError:
        raise MessageError(f"unknown message kind {kind}") from None
    m = (len(raw) - HEADER_SIZE) / 8
    want = size(k, arm)
    if m != want:
        raise MessageError(f"a {k.name} message with {m:g} values, the layout has {want}")
    payload = np.frombuffer(raw, dtype="<f8", offset=HEADER_SIZE).astype(float)
    return Message(k, arm, period, sent, payload)


def hash_payload(digest_hex: str) -> Array:
    """A 32-byte hash as the 4 float64 a HELLO carries (bit-exact, never compared as floats)."""
    return np.frombuffer(bytes.fromhex(digest_hex[:64]), dtype="<f8").copy()


def payload_hash(payload: Array) -> str:
    return np.ascontiguousarray(payload, dtype="<f8").tobytes().hex()
