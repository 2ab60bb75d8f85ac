"""What each weld's force does to its arm's joints, against what the wrist wrench the plant
measures (MujocoPlant.grasp_wrenches: the load's side of the weld) predicts through the arm's
grasp Jacobian, -J_i^T h_i, every 10 ms of a run. On a rigid grasp the two are one; MuJoCo's
soft weld gives each side its own constraint Jacobian, so they can differ, and the fused
mode's joint residual (coopmanip.control.allocation.joint_residual) sees the difference as a
torque the joint did not deliver.

    python tools/weld_sides.py OUT [--arms 1,2,4] [--window A,B ...]

OUT: a `coopmanip run` folder (its scenario.yaml is run again, to its last window's end).
Prints, per window, the largest |difference| over the arms named (1-based) and the largest
|arm-side torque|. Used for docs/faults-without-sensors.md ("fused under a violent
collision").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import mujoco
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
    m, d = p.model, p.data
    arms = [int(s) - 1 for s in a.arms.split(",") if s] or list(range(team.n))
    windows = [tuple(map(float, w.split(","))) for w in a.window] or [(0.0, sc.duration_s)]
    eq = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    offs = team.arm_offsets
    rows: list[list[float]] = []

    def sample(t: float) -> None:  # after the step from t: efc and kinematics are of time t
        if d.nefc == 0:
            return
        J = d.efc_J.reshape(d.nefc, m.nv)
        h = p.grasp_wrenches()
        row = [t]
        for i in arms:
            dofs = p.dadr[offs[i] : offs[i + 1]]
            weld = (d.efc_type == eq) & (d.efc_id == p.eq_ids[i])
            arm_side = J[weld][:, dofs].T @ d.efc_force[weld]
            jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacSite(m, d, jp, jr, p.arm_sites[i])
            Js = np.vstack([jp, jr])[:, dofs]
            hi = h[6 * i : 6 * i + 6]  # each side's force acts at its own site
            row += [float(np.abs(arm_side + Js.T @ hi).max()), float(np.abs(arm_side).max())]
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
