"""The fused mode's joint residual recomputed from a run's saved log, unfiltered, per period
(coopmanip.control.allocation.joint_residual.joint_residual_sample):

    r_k = B (dq_k - dq_{k-1}) / T_c + b + J^T h - tau_applied_{k-1}

with B, b, J of the model (coopmanip.model.team) at the period's start (row k-1) and h the
wrist wrenches measured over the period (the log's h_meas of row k-1: the compiled loop logs
the wrench of the step that follows the row's state). tau_applied is what the plant applied,
so r is what the model and the sensed wrench do not account for (the fault, on exact arms
nothing but the residual's own error). Prints the largest |r| per arm over time windows and
how it goes with each arm's joint speed and wrist wrench.

    python tools/residual_offline.py OUT [--window A,B ...]

OUT: a `coopmanip run` folder of a scene with `plant.wrist_force_torque=true` (log.npz and
scenario.yaml). Used for docs/faults-without-sensors.md ("fused under a violent collision").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from coopmanip.control.allocation.joint_residual import joint_residual_sample
from coopmanip.model.team import TeamState
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build_team


def residuals(out: Path) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """(t (K-1,), r (K-1, N), the log) for every period of the run in ``out``."""
    d = dict(np.load(out / "log.npz"))
    team, _ = build_team(load_scenario(out / "scenario.yaml"))
    t, q, dq, h, tau = d["t"], d["q"], d["dq"], d["h_meas"], d["tau_applied"]
    dt = float(t[1] - t[0])
    r = np.zeros((len(t) - 1, team.N))
    for k in range(1, len(t)):
        s = TeamState(q=q[k - 1], dq=dq[k - 1], p_L=d["x_L"][k - 1, :3],
                      eta_L=d["x_L"][k - 1, 3:], v_L=np.zeros(6))  # fmt: skip
        m = team.update(s)  # B, b_R and J depend on the joints alone
        r[k - 1] = joint_residual_sample(
            m.B, m.b_R, m.J, dq[k - 1], dq[k], h[k - 1], tau[k - 1], dt
        )
    return t[1:], r, d


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--window", action="append", default=[],
                    help="A,B in seconds (repeatable; default: the whole run)")  # fmt: skip
    a = ap.parse_args()
    t, r, d = residuals(a.out)
    offs = np.concatenate([[0], np.cumsum([6] * (d["h_meas"].shape[1] // 6))])
    windows = [tuple(map(float, w.split(","))) for w in a.window] or [(t[0], t[-1] + 1)]
    dq = d["dq"][1:]
    h = d["h_meas"][:-1]
    for lo, hi in windows:
        w = (t >= lo) & (t < hi)
        print(f"[{lo:.3f}, {hi:.3f}) s, {w.sum()} periods")
        for i in range(len(offs) - 1):
            a0, a1 = offs[i], offs[i + 1]
            ri = np.abs(r[w, a0:a1]).max(1)
            speed = np.linalg.norm(dq[w, a0:a1], axis=1)
            wrench = np.linalg.norm(h[w, 6 * i : 6 * i + 6], axis=1)
            line = f"  arm {i + 1}: max |r| {ri.max():.2e} N m, median {np.median(ri):.2e}"
            if w.sum() > 2 and ri.std() > 0:
                cs = np.corrcoef(ri, speed)[0, 1]
                cw = np.corrcoef(ri, wrench)[0, 1]
                line += f"; correlation with |dq_i| {cs:.2f}, with |h_i| {cw:.2f}"
            print(line)


if __name__ == "__main__":
    main()
