"""Do two versions of the code log the same runs, bit for bit? (a refactor's check, #41)

    python tools/same_logs.py --save DIR        # run the scenes with this checkout's code
    python tools/same_logs.py --against DIR     # run them again and compare every series

Each scene is a `coopmanip run` (a real OS process, the compiled loop where the scene has
one); --against compares every series of log.npz with np.array_equal (NaN equal to NaN) and
every number of metrics.json exactly, and exits 1 on the first scene that differs, naming the
series and the first step where it does. Run --save on the commit before the change (a git
worktree: ``git worktree add /tmp/base BASE``, then ``PYTHONPATH=/tmp/base/src``).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

DEAD = "[{kind: joint_failure, mode: free, arm: 0, joint: 2, t_start_s: 4.0, t_end_s: 6.0}]"
BIAS = "[{kind: torque_bias, arm: 1, joint: 1, bias_nm: -6.0, t_start_s: 4.0, t_end_s: 6.0}]"
HIT = "[{kind: collision, arm: 0, joint: 3, t_start_s: 4.0, t_end_s: 6.0}]"
RIGID = ["controller.kind=rigid_chain"]
WRIST = ["plant.wrist_force_torque=true"]
LAB = ["plant.realism=lab"]
MODE = "controller.allocation="
PY = ["loop=python"]

#: name -> (scene, --set overrides): the paper's law, the rigid-chain law with each mode of the
#: allocation that reads sensors or the load's motion, on exact and on lab arms, 7-DoF, 3 arms;
#: collisions (the estimator struck) and a bias; in the compiled loop and in the Python one
SCENES: dict[str, tuple[str, list[str]]] = {
    "paper": ("paper", []),
    "rigid-sensed": ("paper", [*RIGID, f"{MODE}sensed"]),
    "rigid-observed-dead": ("paper", [*RIGID, f"{MODE}observed", f"disturbances={DEAD}"]),
    "rigid-fused-bias": ("paper", [*RIGID, *WRIST, f"{MODE}fused", f"disturbances={BIAS}"]),
    "lab-sensed": ("paper", [*RIGID, *LAB, f"{MODE}sensed"]),
    "lab-fused-dead": ("paper", [*RIGID, *LAB, *WRIST, f"{MODE}fused", f"disturbances={DEAD}"]),
    "panda-sensed": ("panda", [*RIGID, f"{MODE}sensed"]),
    "trio-observed-dead": ("trio", [*RIGID, f"{MODE}observed", f"disturbances={DEAD}"]),
    "mixed-observed-collision": ("mixed", [*RIGID, f"{MODE}observed", f"disturbances={HIT}"]),
    "paper-observed-collision": ("paper", [*RIGID, f"{MODE}observed", f"disturbances={HIT}"]),
    "rigid-observed-bias": ("paper", [*RIGID, f"{MODE}observed", f"disturbances={BIAS}"]),
    # the Python loop's layer (layer.py), which the compiled one mirrors
    "python-observed-dead": ("paper", [*PY, *RIGID, f"{MODE}observed", f"disturbances={DEAD}"]),
    "python-fused-bias": ("paper", [*PY, *RIGID, *WRIST, f"{MODE}fused", f"disturbances={BIAS}"]),
    "python-lab-sensed": ("paper", [*PY, *RIGID, *LAB, f"{MODE}sensed"]),
}


def run(name: str, out: Path) -> None:
    scene, sets = SCENES[name]
    args = [sys.executable, "-m", "coopmanip.cli", "run", scene, "--out", str(out / name)]
    for s in sets:
        args += ["--set", s]
    res = subprocess.run(args, capture_output=True, text=True, timeout=1800, env=os.environ)
    if res.returncode not in (0, 3):  # 3: the run diverged (saved, and compared all the same)
        raise SystemExit(f"{name}: coopmanip run exited {res.returncode}\n{res.stderr[-2000:]}")


#: metrics.json's keys that differ between two runs of the same code (time) or two versions
UNSTABLE = {"wall_time_s", "realtime_factor", "run_key", "code_version"}


def differences(a: Path, b: Path) -> list[str]:
    """What differs between two run folders' log.npz and metrics.json (empty: the same)."""
    out = []
    with np.load(a / "log.npz") as za, np.load(b / "log.npz") as zb:
        if set(za.files) != set(zb.files):
            out.append(f"series {sorted(set(za.files) ^ set(zb.files))} in one log only")
        for k in sorted(set(za.files) & set(zb.files) - {"__meta_json__"}):
            x, y = za[k], zb[k]
            if x.shape != y.shape:
                out.append(f"{k}: shape {x.shape} against {y.shape}")
            elif x.dtype.kind in "fc" and not np.array_equal(x, y, equal_nan=True):
                rows = np.flatnonzero(
                    ~np.all((x == y) | (np.isnan(x) & np.isnan(y)), axis=tuple(range(1, x.ndim)))
                )
                out.append(f"{k}: differs from row {rows[0]} on ({len(rows)} rows)")
            elif x.dtype.kind not in "fc" and not np.array_equal(x, y):
                out.append(f"{k}: differs")  # fmt: skip
    ma, mb = (json.loads((d / "metrics.json").read_text()) for d in (a, b))
    with np.load(a / "log.npz") as za, np.load(b / "log.npz") as zb:
        ma["log meta"], mb["log meta"] = (json.loads(str(z["__meta_json__"])) for z in (za, zb))
    for m in (ma["log meta"], mb["log meta"]):
        for k in UNSTABLE:
            m.pop(k, None)
    for k in sorted((set(ma) | set(mb)) - UNSTABLE):
        if json.dumps(ma.get(k), sort_keys=True) != json.dumps(mb.get(k), sort_keys=True):
            out.append(f"metrics.json {k}: {ma.get(k)!r:.80} against {mb.get(k)!r:.80}")
    return out


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    g = p.add_mutually_exclusive_group(required=True)
    g.add_argument("--save", type=Path, help="run the scenes into DIR")
    g.add_argument("--against", type=Path, help="run them into a temporary folder; compare")
    p.add_argument("--only", nargs="*", choices=sorted(SCENES), help="these scenes only")
    a = p.parse_args(argv)
    names = a.only or list(SCENES)
    if a.save:
        for name in names:
            run(name, a.save)
            print(f"{name}: saved", flush=True)
        return 0
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        bad = 0
        for name in names:
            if not (a.against / name / "log.npz").is_file():
                raise SystemExit(f"{a.against / name}: no saved run (run --save first)")
            run(name, Path(tmp))
            diff = differences(a.against / name, Path(tmp) / name)
            print(f"{name}: " + ("the same, bit for bit" if not diff else "; ".join(diff[:6])))
            bad += bool(diff)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
