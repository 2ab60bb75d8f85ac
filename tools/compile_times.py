"""Where a cold run's time goes: the wall time numba spends compiling each function, nested
compiles subtracted (its own time), for any coopmanip command.

    XDG_CACHE_HOME=$(mktemp -d) python tools/compile_times.py run paper --out out/run

(an empty cache, so that every kernel compiles; docs/speed.md has what it printed). Prints the
run's wall time, the time inside numba's compile and the 30 largest items to stderr.
"""

from __future__ import annotations

import collections
import sys
import time

from numba.core import dispatcher

import coopmanip  # noqa: F401  (its kernel cache: numba imported first is fine, kernelcache)


def main(argv: list[str]) -> int:
    own: collections.Counter[str] = collections.Counter()
    calls: collections.Counter[str] = collections.Counter()
    stack: list[float] = []
    original = dispatcher.Dispatcher.compile

    def compile(self, sig):  # type: ignore[no-untyped-def]
        t0 = time.perf_counter()
        stack.append(0.0)
        try:
            return original(self, sig)
        finally:
            dt = time.perf_counter() - t0
            nested = stack.pop()
            name = f"{self.py_func.__module__}.{self.py_func.__qualname__}"
            own[name] += dt - nested
            calls[name] += 1
            if stack:
                stack[-1] += dt

    dispatcher.Dispatcher.compile = compile  # type: ignore[method-assign]
    from coopmanip.cli import main as cli

    sys.argv = ["coopmanip", *argv]
    t0 = time.perf_counter()
    code = 0
    try:
        cli()
    except SystemExit as exc:
        code = int(exc.code or 0)
    wall = time.perf_counter() - t0
    print(f"wall {wall:.1f} s, inside numba's compile {sum(own.values()):.1f} s", file=sys.stderr)
    for name, seconds in own.most_common(30):
        print(f"{seconds:7.2f} s  x{calls[name]:<3d} {name}", file=sys.stderr)
    return code


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
