"""An agents run as an MCAP file that Foxglove opens (JSON messages with JSON schemas).

Topics (log time = simulated time):
    /load/pose, /load/reference     foxglove.PoseInFrame, frame "world"
    /arm<i>/joints                  each arm's joint angles, rates, commanded and applied torques
    /arm<i>/command                 the COMMAND message of each period: torques, its latency
                                    (the plant's measurement sent -> this command received, wall
                                    clock [us]) and size [bytes]
    /team/estimate                  the controller's estimate u^ (the first agent's copy)
    /team/grasp_wrenches            the measured grasp wrenches h (6n) [N, N m]
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import Array, rpy_to_matrix

_TIME = {
    "type": "object",
    "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}},
}
_VEC3 = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyz"},
}
_QUAT = {
    "type": "object",
    "properties": {k: {"type": "number"} for k in "xyzw"},
}
POSE_SCHEMA = {
    "title": "foxglove.PoseInFrame",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "frame_id": {"type": "string"},
        "pose": {"type": "object", "properties": {"position": _VEC3, "orientation": _QUAT}},
    },
}
_ARRAY = {"type": "array", "items": {"type": "number"}}
JOINTS_SCHEMA = {
    "title": "coopmanip.ArmJoints",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "name": {"type": "array", "items": {"type": "string"}},
        "position": _ARRAY,
        "velocity": _ARRAY,
        "effort_command": _ARRAY,
        "effort_applied": _ARRAY,
    },
}
COMMAND_SCHEMA = {
    "title": "coopmanip.Command",
    "type": "object",
    "properties": {
        "timestamp": _TIME,
        "period": {"type": "integer"},
        "torques": _ARRAY,
        "latency_us": {"type": "number"},
        "bytes": {"type": "integer"},
    },
}
VECTOR_SCHEMA = {
    "title": "coopmanip.Vector",
    "type": "object",
    "properties": {"timestamp": _TIME, "values": _ARRAY},
}


def quaternion_xyzw(rpy: Array) -> Array:
    """The unit quaternion [x, y, z, w] of a roll-pitch-yaw attitude (the package's convention,
    coopmanip.geometry.rpy_to_matrix)."""
    from scipy.spatial.transform import Rotation

    return np.asarray(Rotation.from_matrix(rpy_to_matrix(rpy)).as_quat(), float)


def _stamp(t: float) -> dict[str, int]:
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(t: float, x: Array) -> dict[str, Any]:
    q = quaternion_xyzw(x[3:6])
    return {
        "timestamp": _stamp(t),
        "frame_id": "world",
        "pose": {
            "position": dict(zip("xyz", map(float, x[:3]), strict=True)),
            "orientation": dict(zip("xyzw", map(float, q), strict=True)),
        },
    }


def _finite(a: Array) -> list[float | None]:
    return [float(v) if np.isfinite(v) else None for v in a]


def write_mcap(
    path: str | Path,
    data: dict[str, Array],
    arm_starts: list[int],
    latency_s: Array | None,
    command_bytes: int,
) -> Path:
    """Write the merged log ``data`` of an agents run (module docstring) to ``path``;
    ``latency_s`` (K, n) is each period's command latency (NaN: none arrived)."""
    from mcap.writer import Writer

    path = Path(path)
    tmp = path.with_suffix(path.suffix + ".part")
    t = data["t"]
    K = len(t)
    N = data["q"].shape[1]
    bounds = [*arm_starts, N]
    n = len(arm_starts)
    with open(tmp, "wb") as f:
        w = Writer(f)
        w.start(profile="", library="coopmanip")

        def channel(topic: str, schema: dict[str, Any]) -> int:
            sid = w.register_schema(schema["title"], "jsonschema", json.dumps(schema).encode())
            return w.register_channel(topic, "json", sid)

        pose = channel("/load/pose", POSE_SCHEMA)
        ref = channel("/load/reference", POSE_SCHEMA)
        joints = [channel(f"/arm{i}/joints", JOINTS_SCHEMA) for i in range(n)]
        cmds = [channel(f"/arm{i}/command", COMMAND_SCHEMA) for i in range(n)]
        est = channel("/team/estimate", VECTOR_SCHEMA)
        wrench = channel("/team/grasp_wrenches", VECTOR_SCHEMA)

        def put(ch: int, ns: int, msg: dict[str, Any]) -> None:
            w.add_message(ch, ns, json.dumps(msg).encode(), ns)

        for k in range(K):
            tk = float(t[k])
            ns = int(round(tk * 1e9))
            put(pose, ns, _pose(tk, data["x_L"][k]))
            if np.isfinite(data["x_r"][k]).all():
                put(ref, ns, _pose(tk, data["x_r"][k]))
            for i in range(n):
                sl = slice(bounds[i], bounds[i + 1])
                put(
                    joints[i],
                    ns,
                    {
                        "timestamp": _stamp(tk),
                        "name": [f"arm{i}/j{j}" for j in range(sl.stop - sl.start)],
                        "position": _finite(data["q"][k, sl]),
                        "velocity": _finite(data["dq"][k, sl]),
                        "effort_command": _finite(data["tau_sent"][k, sl]),
                        "effort_applied": _finite(data["tau_applied"][k, sl]),
                    },
                )
                if latency_s is not None and np.isfinite(latency_s[k, i]):
                    put(
                        cmds[i],
                        ns,
                        {
                            "timestamp": _stamp(tk),
                            "period": k,
                            "torques": _finite(data["tau_sent"][k, sl]),
                            "latency_us": float(latency_s[k, i] * 1e6),
                            "bytes": command_bytes + 8 * (sl.stop - sl.start),
                        },
                    )
            put(est, ns, {"timestamp": _stamp(tk), "values": _finite(data["u_hat"][k])})
            put(wrench, ns, {"timestamp": _stamp(tk), "values": _finite(data["h_meas"][k])})
        w.finish()
    tmp.replace(path)
    return path
