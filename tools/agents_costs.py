"""What running the team as agents costs: the figures of docs/agents.md, measured through the
real command line (`coopmanip agents`: a plant server and one process per arm over zenoh on
loopback) and saved with the command that made them.

    python tools/agents_costs.py --out docs/agents          # about 10 minutes on 2 cores

Writes docs/agents/costs.json (every run's metrics, keyed by what it varies) and
docs/agents/summary.md (the tables). Lockstep runs are deterministic: their RMS figures do not
depend on the machine's load; the latencies do, and are reported as measured.

The sets:
- equality: lockstep against the in-process Python loop on the paper's scene (case A adaptive,
  rigid-chain, rigid-chain + sensed) and the trio (rigid-chain + sensed): the largest relative
  difference over every logged series, and the bytes each agent sent per period.
- delay: rigid-chain + sensed under the paper's saturation (arm 1 joint 3 at 4 N m in [4, 6) s),
  the exchanged data 0, 1, 2, 5 and 10 periods old: RMS over [4, 7) s.
- loss: the same scene, 1, 5 and 20 % of the messages lost (seed 1).
- lost agents: the trio and the quad (rigid-chain + sensed), an agent killed (SIGKILL) or
  frozen (SIGSTOP) at 2 s, each reaction: detection, the drivers' reactions, the load's
  motion and the internal wrench after the loss.
- lab: the laws whose agents need no load measurement (case A base, the decentralized
  baseline, case A adaptive with its 6-vector), each agent's load state from its own arm's
  noisy encoders, on lab arms (the paper's scene), against the same run in-process with the
  plant's load measurement: RMS per window.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np

CLI = [sys.executable, "-m", "coopmanip.cli"]
RC_SENSED = ["--set", "controller.kind=rigid_chain", "--set", "controller.allocation=sensed"]
SETS = ("equality", "delay", "loss", "lost", "lab")
#: the laws whose agents need no load measurement from the plant (theory §16)
OWN_KINEMATICS = [
    ("case A base", ["--set", "controller.adaptive=false"]),
    ("decentralized", ["--set", "controller.kind=decentralized"]),
    ("case A adaptive", ["--set", "controller.adaptive=true"]),
]


def _run(args: list[str], out: Path, expect: tuple[int, ...] = (0,)) -> dict[str, Any]:
    t0 = time.perf_counter()
    r = subprocess.run([*CLI, *args, "--out", str(out)], capture_output=True, text=True)
    if r.returncode not in expect:
        raise SystemExit(f"{' '.join(args)}: exit {r.returncode}\n{r.stdout}\n{r.stderr}")
    m = json.loads((out / "metrics.json").read_text())
    m["_wall_s"] = time.perf_counter() - t0
    m["_args"] = args
    return m


def _rel_diff(a: Path, b: Path) -> float:
    """The largest difference between two logs' series, relative to each series' size; a
    series that is zero to rounding (its size under 1e-9 in its unit, P_G h_c without the
    allocation) is held to 1e-12 absolute instead, as tests/test_agents.py does, and counts
    here as its difference over 1e-3 (so that 1e-12 reads as 1e-9)."""
    from coopmanip.runlog import RunLog

    x, y = RunLog.load(a), RunLog.load(b)
    worst = 0.0
    for key, u in x.data.items():
        v = y[key]
        m = np.isfinite(u) & np.isfinite(v)
        if m.any():
            scale = float(np.abs(u[m]).max())
            gap = float(np.abs(u[m] - v[m]).max())
            worst = max(worst, gap / scale if scale > 1e-9 else gap / 1e-3)
    return worst


def _after_loss(log_path: Path, t_loss: float) -> dict[str, float]:
    from coopmanip.runlog import RunLog

    log = RunLog.load(log_path)
    t = log["t"]
    before, after = t < t_loss, t >= t_loss
    h = np.linalg.norm(log["h_int_cmd"].reshape(len(t), -1, 6)[..., :3], axis=2)
    hm = np.linalg.norm(log["h_meas"].reshape(len(t), -1, 6)[..., :3], axis=2)
    x = log["x_L"][:, :3]
    return {
        "grasp_force_peak_before_n": float(hm[before].max()),
        "grasp_force_peak_after_n": float(hm[after].max()),
        "internal_force_cmd_peak_before_n": float(np.nanmax(h[before])),
        "load_motion_after_mm": float(1e3 * np.abs(x[after] - x[after][0]).max()),
        "joint_speed_end_rad_s": float(np.abs(log["dq"][t > t[-1] - 0.1]).max()),
        "t_end_s": float(t[-1]),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/agents")
    ap.add_argument("--only", choices=[*SETS], action="append")
    ap.add_argument("--work", help="keep the runs' folders here (default: a temporary one)")
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    f = out / "costs.json"
    saved: dict[str, Any] = json.loads(f.read_text()) if f.is_file() else {}
    sets = a.only or list(SETS)
    with tempfile.TemporaryDirectory(prefix="agents-costs-") as tmp:
        work = Path(a.work or tmp)  # (--work keeps every run's folder, for a failed one)
        if "equality" in sets:
            rows = []
            cases = [
                ("paper", ["--set", "controller.kind=framework"], "case A adaptive"),
                ("paper", ["--set", "controller.kind=rigid_chain"], "rigid-chain"),
                ("paper", RC_SENSED, "rigid-chain + sensed"),
                ("trio", RC_SENSED, "rigid-chain + sensed"),
            ]
            for scene, sets_, label in cases:
                common = [*sets_, "--set", "loop=python", "--set", "duration_s=2.0"]
                common += ["--set", "disturbances=[]", "--set", "windows={}"]
                ip = work / f"eq-{scene}-{len(rows)}-in"
                ag = work / f"eq-{scene}-{len(rows)}-ag"
                _run(["run", scene, *common], ip)
                m = _run(["agents", scene, *common, "--torque-rate-limit", "inf"], ag)
                rows.append(
                    {
                        "scene": scene,
                        "controller": label,
                        "duration_s": 2.0,
                        "max_rel_diff": _rel_diff(ip / "log.npz", ag / "log.npz"),
                        "bytes_per_period": [
                            x["sent_bytes_per_period"] for x in m["agents"]["agents"]
                        ],
                        "update_p50_us": [x["update_p50_us"] for x in m["agents"]["agents"]],
                        "update_p99_us": [x["update_p99_us"] for x in m["agents"]["agents"]],
                        "latency_p50_us": m["agents"]["network"]["command_latency_p50_us"],
                        "latency_p99_us": m["agents"]["network"]["command_latency_p99_us"],
                        "wall_s": m["_wall_s"],
                    }
                )
            saved["equality"] = rows
            _save(f, saved)
        base = ["paper", *RC_SENSED]
        if "delay" in sets or "loss" in sets:
            ip = _run(["run", *base], work / "in-process")
            saved["in_process"] = {
                "rms_during_mm": ip["windows"]["during"]["rms_pos_error_m"] * 1e3
            }
        if "delay" in sets:
            rows = []
            for d in (0, 1, 2, 5, 10):
                m = _run(["agents", *base, "--delay-periods", str(d)], work / f"delay-{d}")
                rows.append(_net_row(m, delay_periods=d))
            saved["delay"] = rows
            _save(f, saved)
        if "loss" in sets:
            rows = []
            for p in (0.01, 0.05, 0.2):
                args = ["agents", *base, "--loss", str(p), "--loss-seed", "1"]
                rows.append(_net_row(_run(args, work / f"loss-{p}"), loss=p))
            saved["loss"] = rows
            _save(f, saved)
        if "lost" in sets:
            rows = []
            for scene in ("trio", "quad"):
                for fault in ("kill", "stop"):
                    for reaction in ("brake", "float"):
                        d = work / f"{scene}-{fault}-{reaction}"
                        args = [
                            "agents", scene, *RC_SENSED, "--set", "duration_s=4",
                            "--set", "windows={}", f"--{fault}-agent", "1@2.0",
                            "--reaction", reaction, "--lockstep-timeout-s", "10",
                        ]  # fmt: skip
                        m = _run(args, d, expect=(5,))
                        lost = m["agents"]["lost"][0]
                        rows.append(
                            {
                                "scene": scene,
                                "fault": fault,
                                "reaction": reaction,
                                "detected_at_s": lost["detected_at_s"],
                                "detected_after_wall_s": lost.get("detected_after_wall_s"),
                                "why": lost["why"],
                                "drivers": m["agents"]["drivers"],
                                **_after_loss(d / "log.npz", 2.0),
                            }
                        )
            saved["lost"] = rows
            _save(f, saved)
        if "lab" in sets:
            rows = []
            for label, sets_ in OWN_KINEMATICS:
                common = ["paper", "--set", "plant.realism=lab", *sets_]
                tag = label.replace(" ", "-")
                ip = _run(["run", *common], work / f"lab-{tag}-in")
                ag = _run(["agents", *common, "--load-source", "kinematics"],
                          work / f"lab-{tag}-ag")  # fmt: skip
                rows.append(
                    {
                        "controller": label,
                        "windows": {
                            w: {
                                q: [ip["windows"][w][q], ag["windows"][w][q]]
                                for q in ("rms_pos_error_m", "rms_att_error_rad")
                            }
                            for w in ip["windows"]
                        },
                        "bytes_per_period": [
                            x["sent_bytes_per_period"] for x in ag["agents"]["agents"]
                        ],
                    }
                )
            saved["lab"] = rows
    _save(f, saved)
    (out / "summary.md").write_text(summary(saved))
    print(summary(saved))
    return 0


def _save(f: Path, saved: dict[str, Any]) -> None:
    """costs.json as it stands (after each set: an interrupted run keeps what it finished)."""
    from coopmanip.provenance import dependency_versions

    saved["command"] = "python tools/agents_costs.py --out docs/agents"
    saved["versions"] = dependency_versions()
    f.write_text(json.dumps(saved, indent=1, sort_keys=True) + "\n")


def _net_row(m: dict[str, Any], **what: Any) -> dict[str, Any]:
    ag = m["agents"]
    return {
        **what,
        "rms_during_mm": m["windows"]["during"]["rms_pos_error_m"] * 1e3,
        "rms_all_mm": m["windows"]["all"]["rms_pos_error_m"] * 1e3,
        "replica_spread_max": ag["replica_spread_max"],
        "leaked_force_peak_n": ag["leaked_force_peak_n"],
        "leaked_force_rms_n": ag["leaked_force_rms_n"],
        "lost_commands": sum(ag["network"].get("lost_commands", {}).values()),
        "lost_peer_messages": sum(x.get("lost_peer_messages", 0) for x in ag["agents"]),
        "latency_p50_us": ag["network"]["command_latency_p50_us"],
        "latency_p99_us": ag["network"]["command_latency_p99_us"],
    }


def summary(s: dict[str, Any]) -> str:
    lines = ["# The team as agents: what it costs", "", f"Made by `{s['command']}`.", ""]
    if "equality" in s:
        lines += [
            "## Lockstep against the in-process loop (2 s, no disturbance)",
            "",
            "| scene | controller | largest relative difference | bytes sent per period per "
            "agent | agent update p50 / p99 [us] | command latency p50 / p99 [us] |",
            "|---|---|---|---|---|---|",
        ]
        for r in s["equality"]:
            up = ", ".join(
                f"{a:.0f}/{b:.0f}"
                for a, b in zip(r["update_p50_us"], r["update_p99_us"], strict=True)
            )
            lines.append(
                f"| {r['scene']} | {r['controller']} | {r['max_rel_diff']:.1e} | "
                f"{', '.join(f'{b:.0f}' for b in r['bytes_per_period'])} | {up} | "
                f"{r['latency_p50_us']:.0f} / {r['latency_p99_us']:.0f} |"
            )
        lines.append("")
    ip = s.get("in_process", {}).get("rms_during_mm")
    for key, head, col in (
        ("delay", "Delay of the exchanged data", "delay [periods]"),
        ("loss", "Lost messages (seed 1)", "lost"),
    ):
        if key not in s:
            continue
        lines += [
            f"## {head}: rigid-chain + sensed, the paper's saturation",
            "",
            f"In-process (compiled loop): RMS over [4, 7) s {ip:.4f} mm.",
            "",
            f"| {col} | RMS [4, 7) s [mm] | RMS whole run [mm] | copies' largest spread | "
            "leaked force peak / RMS [N] | lost commands | lost peer states |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in s[key]:
            v = r.get("delay_periods", r.get("loss"))
            v = f"{v:.0%}" if key == "loss" else str(v)
            lines.append(
                f"| {v} | {r['rms_during_mm']:.4f} | {r['rms_all_mm']:.4f} | "
                f"{r['replica_spread_max']:.2g} | {r['leaked_force_peak_n']:.3g} / "
                f"{r['leaked_force_rms_n']:.3g} | {r['lost_commands']} | "
                f"{r['lost_peer_messages']} |"
            )
        lines.append("")
    if "lost" in s:
        lines += [
            "## An agent lost at 2 s (arm 1; rigid-chain + sensed)",
            "",
            "| scene | fault | reaction | detected at [s] | wall time to detect [s] | "
            "grasp force peak before / after [N] | load motion after [mm] | joint speed at "
            "the end [rad/s] |",
            "|---|---|---|---|---|---|---|---|",
        ]
        for r in s["lost"]:
            w = r["detected_after_wall_s"]
            lines.append(
                f"| {r['scene']} | {r['fault']} | {r['reaction']} | {r['detected_at_s']:.3f} | "
                f"{'-' if w is None else f'{w:.3f}'} | {r['grasp_force_peak_before_n']:.1f} / "
                f"{r['grasp_force_peak_after_n']:.1f} | {r['load_motion_after_mm']:.2f} | "
                f"{r['joint_speed_end_rad_s']:.1e} |"
            )
        lines.append("")
    if "lab" in s:
        lines += [
            "## Each agent's load state from its own arm, on lab arms (the paper's scene)",
            "",
            "In-process with the plant's load measurement / agents, each from its own noisy "
            "encoders; RMS position [mm] and attitude [mrad] per window, and the ratio.",
            "",
            "| controller | window | position [mm] | ratio | attitude [mrad] | ratio | "
            "bytes per period per agent |",
            "|---|---|---|---|---|---|---|",
        ]
        for r in s["lab"]:
            for w, v in r["windows"].items():
                (pa, pb), (qa, qb) = v["rms_pos_error_m"], v["rms_att_error_rad"]
                lines.append(
                    f"| {r['controller']} | {w} | {pa * 1e3:.3f} / {pb * 1e3:.3f} | "
                    f"{pb / pa:.3f} | {qa * 1e3:.2f} / {qb * 1e3:.2f} | {qb / qa:.3f} | "
                    f"{', '.join(f'{b:.0f}' for b in r['bytes_per_period'])} |"
                )
        lines.append("")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
