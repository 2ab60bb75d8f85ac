"""Build the kernel pack a wheel ships (coopmanip.kernelcache.seed): compile, in an empty kernel
cache, the kernels of every built-in scenario's run and of each controller kind and allocation
mode on the paper's team, then copy that cache's folders of today's sources into the package's
``_kernels`` folder (``make wheel`` runs this, then builds the wheel with it inside).

    python tools/kernel_pack.py [--out src/coopmanip/_kernels] [--jobs 2]

A run here lasts 0.05 s: a kernel is compiled for its argument types, not for the scene's
length, so a short run compiles what a full one does. The runs are made two at a time
(``--jobs``): the cache's locks (coopmanip.kernelcache.compile_lock) have one process compile a
kernel's signature while the other waits for it, and keep both signatures of a kernel saved at
once in its index. Prints each command, the modules packed and the pack's size; exits non-zero
if a command fails or nothing was packed.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHORT = ["--duration", "0.05"]

# what the pack covers: the built-in scenes as shipped (their own controllers), and on the
# paper's team the paper's case B, every other controller kind, and every allocation mode
BUILTIN = ("paper", "paper-nominal", "trio", "quad", "mixed", "panda", "panda-jaco2", "xarm7")
ON_PAPER = (
    ["--case", "b"],
    ["--no-adaptive"],
    ["--set", "controller={kind: traditional}"],
    ["--set", "controller={kind: decentralized}"],
    ["--set", "controller={kind: pd}"],
    ["--set", "controller={kind: rigid_chain}"],
    ["--set", "controller={kind: rigid_chain, allocation: limits}"],
    ["--set", "controller={kind: rigid_chain, allocation: sensed}"],
    ["--set", "controller={kind: rigid_chain, allocation: observed}"],
    ["--set", "controller={kind: rigid_chain, allocation: fused}"]
    + ["--set", "plant.wrist_force_torque=true"],
    ["--set", "controller.allocation=sensed"],
)


def commands(scratch: Path) -> list[list[str]]:
    """Every `coopmanip run` the pack compiles for, each writing under ``scratch``."""
    runs = [[name] for name in BUILTIN] + [["paper", *extra] for extra in ON_PAPER]
    cli = [sys.executable, "-m", "coopmanip.cli", "run"]
    return [[*cli, *args, *SHORT, "--out", str(scratch / f"{i}")] for i, args in enumerate(runs)]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "src" / "coopmanip" / "_kernels")
    ap.add_argument("--jobs", type=int, default=2, help="runs at a time")
    args = ap.parse_args()
    from coopmanip.kernelcache import ENV_HOME, ENV_PACK, build_pack

    with tempfile.TemporaryDirectory(prefix="kernel-pack-") as tmp:
        cache = Path(tmp) / "kernels"
        # an empty cache, and no pack to seed it from (it would pack the old pack)
        env = {**os.environ, ENV_HOME: str(cache), ENV_PACK: "", "MUJOCO_GL": "egl"}
        t0 = time.perf_counter()

        def one(cmd: list[str]) -> int:
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=1800,
                               stdin=subprocess.DEVNULL)  # fmt: skip
            status = "ok" if r.returncode == 0 else f"FAILED ({r.returncode})"
            print(f"{status}: coopmanip {' '.join(cmd[3:-2])}", flush=True)
            if r.returncode != 0:
                print(r.stderr[-2000:], file=sys.stderr)
            return r.returncode

        with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            codes = list(pool.map(one, commands(Path(tmp) / "runs")))
        if any(codes):
            print("kernel pack: a command failed; nothing written", file=sys.stderr)
            return 1
        packed = build_pack(args.out, cache)
    size = sum(f.stat().st_size for f in args.out.rglob("*") if f.is_file()) if packed else 0
    print(f"kernel pack: {len(packed)} modules, {size / 1e6:.1f} MB in {args.out} "
          f"({time.perf_counter() - t0:.0f} s)")  # fmt: skip
    return 0 if packed else 1


if __name__ == "__main__":
    raise SystemExit(main())
