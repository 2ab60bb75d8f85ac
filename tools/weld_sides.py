"""What each weld's force does to its arm's joints, against what the wrist wrench the plant
measures (MujocoPlant.grasp_wrenches) predicts through the arm's grasp Jacobian, -J_i^T h_i
(MujocoPlant.weld_arm_torques), every 10 ms of a run. The two agree to rounding; where they
do not, the fused mode's joint residual (coopmanip.control.allocation.joint_residual) sees
the difference as a torque the joint did not deliver (how the sensor's pose bug was found:
docs/faults-without-sensors.md).

    python tools/weld_sides.py OUT [--arms 1,2,4] [--window A,B ...]

OUT: a `coopmanip run` folder (its scenario.yaml is run again, to its last window's end).
Prints, per window, the largest |difference| over the arms named (1-based) and the largest
|arm-side torque|. Used for docs/faults-without-sensors.md ("fused under a violent
collision").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", type=Path)
    ap.add_argument("--arms", default="", help="1-based, comma-separated (default: all)")
    ap.add_argument("--window", action="append", default=[], help="A,B in seconds")
    a = ap.parse_args()
    sc = load_scenario(a.out / "scenario.yaml")
    b = build(sc)
    p, team = b.plant, b.team
    d = p.data
    arms = [int(s) - 1 for s in a.arms.split(",") if s] or list(range(team.n))
    windows = [tuple(map(float, w.split(","))) for w in a.window] or [(0.0, sc.duration_s)]
    offs = team.arm_offsets
    rows: list[list[float]] = []

    def sample(t: float) -> None:  # after the step from t: efc and kinematics are of time t
        if d.nefc == 0:
            return
        tau_weld, JTh = p.weld_arm_torques()
        row = [t]
        for i in arms:
            a0, a1 = offs[i], offs[i + 1]
            row += [float(np.abs(tau_weld[a0:a1] + JTh[a0:a1]).max()),
                    float(np.abs(tau_weld[a0:a1]).max())]  # fmt: skip
        rows.append(row)

    t_end = max(hi for _, hi in windows)
    run_closed_loop(p, b.controller, t_end, sc.control_period_s, b.disturbances, progress=sample)
    r = np.array(rows)
    for lo, hi in windows:
        w = (r[:, 0] >= lo) & (r[:, 0] < hi)
        print(
            f"[{lo:.3f}, {hi:.3f}) s: max |arm side + J^T h| {r[w][:, 1::2].max():.2e} N m, "
            f"max |arm side| {r[w][:, 2::2].max():.2f} N m (arms {[i + 1 for i in arms]})"
        )


if __name__ == "__main__":
    main()
