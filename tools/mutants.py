"""Semantic mutation testing: ``make mutants`` (also run by ``.ci/run``).

Each mutant of ``tools/mutants.yaml`` is a deliberate bug of a kind that has slipped past this
suite before (a sign flipped, a term dropped, a frame swapped, a window off by one, a changed
default), written as exact text edits of files under ``src/coopmanip``. Where a law has a
readable and a fast form, the mutant edits both, since a bug written twice is the one an
equality test between the forms cannot see. For each mutant this script copies the package
into a temporary folder, applies the edits (each ``old`` text must occur exactly once, so a
catalogue that no longer matches the code is an error, never a silent pass), and runs the
mutant's fast tests against the copy (``PYTHONPATH`` first, its own numba cache). A mutant is
killed when a test fails; it survives when they all pass. Before any mutant, the same tests
run once on the unmutated copy and must pass (else every mutant would look killed).

The copies share the suite's compiled kernels (coopmanip.kernelcache: one cache keyed per
module on the sources it can see), so a mutant compiles only the kernels of the modules that
import the file it edits; everything else is loaded as ``make test`` left it. The baseline runs
first, alone, on every core and at numba's full optimisation, so that every unmutated kernel a
mutant's tests need is in that cache as the suite would make it; the mutants then compile their
own kernels at ``--opt`` (numba's NUMBA_OPT; 0 by default): LLVM's optimisation level changes
how fast a kernel runs, not what it computes (no fast-math: no reassociation, no contraction),
and a mutant's kernels are keyed on the mutated source, so no other run ever loads them.

Prints one line per mutant and ``mutants: K killed of N``; the exit code is 0 only when every
mutant is killed (1: some survived, 2: the catalogue or a baseline run is broken).

    python tools/mutants.py [--jobs 2] [--only ID ...] [--list]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "src" / "coopmanip"
CATALOGUE = Path(__file__).with_name("mutants.yaml")
TIMEOUT_S = 600


@dataclass
class Mutant:
    id: str
    kind: str
    why: str
    edits: list[dict[str, str]]
    tests: list[str]
    notes: list[str] = field(default_factory=list)


def load(path: Path = CATALOGUE) -> list[Mutant]:
    raw = yaml.safe_load(path.read_text())
    out, seen = [], set()
    for i, m in enumerate(raw):
        missing = {"id", "kind", "why", "edits", "tests"} - set(m)
        if missing:
            raise SystemExit(f"mutants.yaml[{i}]: missing {sorted(missing)}")
        if m["id"] in seen:
            raise SystemExit(f"mutants.yaml[{i}]: id {m['id']!r} twice")
        seen.add(m["id"])
        out.append(Mutant(m["id"], m["kind"], m["why"], m["edits"], m["tests"]))
    return out


def _copy(dest: Path) -> Path:
    src = dest / "src"
    skip = shutil.ignore_patterns("__pycache__", "*.nb?", "_kernels")  # (a wheel's pack)
    shutil.copytree(PACKAGE, src / "coopmanip", ignore=skip)
    return src


def apply(m: Mutant, src: Path, dry_run: bool = False) -> None:
    """The mutant's edits on the copy under src; each old text must occur exactly once
    (dry_run: only check that)."""
    for e in m.edits:
        f = src / "coopmanip" / e["file"]
        if not f.is_file():
            raise ValueError(f"{m.id}: no file {e['file']}")
        text = f.read_text()
        count = text.count(e["old"])
        if count != 1:
            raise ValueError(f"{m.id}: {e['file']}: the old text occurs {count} times (need 1)")
        if e["old"] == e["new"]:
            raise ValueError(f"{m.id}: {e['file']}: an edit that changes nothing")
        if not dry_run:
            f.write_text(text.replace(e["old"], e["new"]))


def _pytest(
    src: Path, tests: list[str], opt: int | None = None, workers: int = 0
) -> tuple[int, str, float]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(src), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    env.setdefault("MUJOCO_GL", "egl")
    if opt is not None:
        env["NUMBA_OPT"] = str(opt)
    parallel = ["-n", str(workers), "--dist", "worksteal"] if workers > 1 else []
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", *parallel, *tests]
    t0 = time.perf_counter()
    try:
        p = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True,
                           timeout=TIMEOUT_S)  # fmt: skip
    except subprocess.TimeoutExpired:
        return -1, "timeout", time.perf_counter() - t0
    tail = (p.stdout + p.stderr).strip().splitlines()[-1:] or [""]
    return p.returncode, tail[0], time.perf_counter() - t0


def _which(src: Path) -> str:
    env = dict(os.environ, PYTHONPATH=str(src))
    code = "import coopmanip, sys; sys.stdout.write(coopmanip.__file__)"
    return subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, cwd=ROOT).stdout  # fmt: skip


def run_one(
    m: Mutant | None,
    tests: list[str],
    opt: int | None = None,
    workers: int = 0,
    touch: Sequence[str] = (),
) -> tuple[str, int, str, float]:
    """(id, pytest exit code, its last line, seconds) of one mutant (None: the baseline), its
    kernels compiled at numba's optimisation level ``opt`` (None: numba's default), its tests
    in ``workers`` processes (0: one); the files ``touch`` (under src/coopmanip) get a comment
    at their end (a change of no meaning that recompiles what imports them)."""
    with tempfile.TemporaryDirectory(prefix="coopmanip-mutant-") as tmp:
        src = _copy(Path(tmp))
        if m is not None:
            apply(m, src)
        for name in touch:
            f = src / "coopmanip" / name
            f.write_text(f.read_text() + "\n# (recompiled: tools/mutants.py)\n")
        where = _which(src)
        if not where.startswith(str(src)):
            return (m.id if m else "baseline", 2, f"imports {where!r}, not the copy", 0.0)
        rc, last, dt = _pytest(src, tests, opt, workers)
        return (m.id if m else "baseline", rc, last, dt)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", nargs="*", default=None, help="mutant ids")
    ap.add_argument("--list", action="store_true", help="list the mutants and exit")
    ap.add_argument("--opt", type=int, default=0, choices=range(4),
                    help="numba's optimisation level for the mutants' own kernels")  # fmt: skip
    args = ap.parse_args(argv)
    mutants = load()
    if args.only:
        unknown = set(args.only) - {m.id for m in mutants}
        if unknown:
            print(f"mutants: unknown ids {sorted(unknown)}", file=sys.stderr)
            return 2
        mutants = [m for m in mutants if m.id in args.only]
    if args.list:
        for m in mutants:
            print(f"{m.id:28s} {m.kind:22s} {m.why}")
        return 0
    for m in mutants:  # every catalogue entry applies to the code as it is, before any run
        try:
            apply(m, PACKAGE.parent, dry_run=True)
        except ValueError as exc:
            print(f"mutants: {exc}", file=sys.stderr)
            return 2
    union = list(dict.fromkeys(t for m in mutants for t in m.tests))
    t0 = time.perf_counter()
    # the baseline alone first (module docstring: its kernels at full optimisation), then the
    # same code with every file the catalogue edits touched by a comment, so that its kernels
    # compile again as a mutant's do, at --opt: it must pass too (else a kill could be the
    # optimisation level's, not the mutant's)
    touched = sorted({e["file"] for m in mutants for e in m.edits})
    phases = (("baseline", None, ()), (f"recompiled at --opt {args.opt}", args.opt, touched))
    for label, opt, touch in phases:
        _, rc, last, dt = run_one(None, union, opt, max(1, args.jobs), touch)
        if rc != 0:
            print(f"mutants: the tests fail on the unmutated code ({label}: {last}): fix that",
                  file=sys.stderr)  # fmt: skip
            return 2
        print(f"{label}: {len(union)} test selections pass on the unmutated copy ({dt:.0f} s)")
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futs = [pool.submit(run_one, m, m.tests, args.opt) for m in mutants]
        killed = 0
        for m, fut in zip(mutants, futs, strict=True):
            _, rc, last, dt = fut.result()
            if rc == 1:
                verdict, killed = "killed", killed + 1
            elif rc == 0:
                verdict = "SURVIVED"
            else:
                verdict = f"ERROR (pytest exit {rc}: {last})"
            print(f"{verdict:9s} {m.id:28s} {dt:5.0f} s  {m.why}")
    print(f"mutants: {killed} killed of {len(mutants)} ({time.perf_counter() - t0:.0f} s)")
    return 0 if killed == len(mutants) else 1


if __name__ == "__main__":
    sys.exit(main())
