"""A/B of the compiled loop's speed between two commits, alternating, on this machine.

    python tools/ab.py [REV_A] [REV_B] [--rounds 3] [--scenes paper,paper+sensed,panda]

Each commit is checked out into a temporary git worktree and timed by a child process of this
venv's Python with that worktree's sources first on the path; the rounds alternate A, B, A, B,
... so that a slow spell of a shared machine (seen here: 3x within minutes) hits both alike.
Each child warms numba's cache and the scenes up, then times one 10-s run of each scene
(coopmanip.experiments.bench's ``_paper`` scenes: the fault over [4, 6) s, the allocation
calibrated before it; ``paper+sensed`` is the paper's scene with the sensed allocation,
``paper+observed`` and ``paper+fused`` the bench's rigid-chain law with that layer, the
fused one on wrist sensors).
Prints every run's real-time factor and the medians, and the ratio B / A per scene.
Defaults: REV_A = HEAD~1, REV_B = HEAD, 3 rounds, the three scenes above.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

CHILD = r"""
import json, sys
from coopmanip.experiments.bench import _paper, _timed_run, _with_controller, load_scenario_copy
def scene(name, duration):
    base, _, mode = name.partition("+")
    sc = _paper(duration, base)
    if mode in ("observed", "fused"):  # as the bench's: the rigid-chain law with that layer
        ctrl = {"kind": "rigid_chain", "allocation": mode,
                "allocation_calibration_s": min(0.5, sc.disturbances[0].t_start_s)}
        plant = {"wrist_force_torque": True} if mode == "fused" else {}
        return _with_controller(sc, ctrl, **plant)
    return load_scenario_copy(sc, mode) if mode else sc
names = sys.argv[1].split(",")
for name in names:
    _timed_run(scene(name, 0.5), "compiled")
out = {}
for name in names:
    sc = scene(name, 10.0)
    wall, steps, diverged = _timed_run(sc, "compiled")
    out[name] = None if diverged else steps * sc.control_period_s / wall
print(json.dumps(out))
"""


def _git(*args: str, cwd: Path | None = None) -> str:
    return subprocess.run(
        ["git", *args], cwd=cwd, check=True, capture_output=True, text=True
    ).stdout.strip()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rev_a", nargs="?", default="HEAD~1")
    ap.add_argument("rev_b", nargs="?", default="HEAD")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--scenes", default="paper,paper+sensed,panda")
    args = ap.parse_args()
    if args.rounds < 1:
        print("error: --rounds must be >= 1", file=sys.stderr)
        return 2
    root = Path(_git("rev-parse", "--show-toplevel"))
    revs = {"A": args.rev_a, "B": args.rev_b}
    shas = {}
    for k, rev in revs.items():
        try:
            shas[k] = _git("rev-parse", "--verify", f"{rev}^{{commit}}", cwd=root)
        except subprocess.CalledProcessError:
            print(f"error: {rev!r} is not a commit of {root}", file=sys.stderr)
            return 2
    runs: dict[str, dict[str, list[float]]] = {k: {} for k in revs}
    with tempfile.TemporaryDirectory(prefix="coopmanip-ab-") as tmp:
        trees = {}
        for k, sha in shas.items():
            trees[k] = Path(tmp) / k
            _git("worktree", "add", "--detach", "-f", str(trees[k]), sha, cwd=root)
        try:
            for r in range(args.rounds):
                for k in revs:
                    res = subprocess.run(
                        [sys.executable, "-c", CHILD, args.scenes],
                        env={**os.environ, "PYTHONPATH": str(trees[k] / "src"),
                             "MUJOCO_GL": "egl"},
                        capture_output=True, text=True,
                    )  # fmt: skip
                    if res.returncode != 0:  # (a scene that commit cannot run, say)
                        last = (res.stderr.strip().splitlines() or ["(no output)"])[-1]
                        print(f"error: {revs[k]} on --scenes {args.scenes}: {last}",
                              file=sys.stderr)  # fmt: skip
                        return 2
                    got = json.loads(res.stdout.strip().splitlines()[-1])
                    line = " | ".join(f"{n} {v:.1f}" if v else f"{n} div" for n, v in got.items())
                    print(f"round {r + 1} {k} ({revs[k]}): {line}", flush=True)
                    for n, v in got.items():
                        if v:
                            runs[k].setdefault(n, []).append(v)
        finally:
            for k in trees:
                _git("worktree", "remove", "--force", str(trees[k]), cwd=root)
    print("\nmedian real-time factor:")
    for n in args.scenes.split(","):
        a, b = runs["A"].get(n), runs["B"].get(n)
        if not a or not b:
            print(f"  {n}: diverged")
            continue
        ma, mb = statistics.median(a), statistics.median(b)
        print(f"  {n}: A {ma:.1f}  B {mb:.1f}  B/A {mb / ma:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
