"""numba's on-disk cache for the package's kernels, keyed per module on the sources it can see.

numba stamps each cached function with its own file alone, so a compiled caller keeps running
an old callee from another file after an edit (the stale-kernel trap). ``ClosureLocator``, put
first among numba's cache locators by :func:`configure` (``import coopmanip`` calls it), files
a kernel of module m under ``<home>/<m>/<closure_hash(m)>`` and stamps it with that hash
(coopmanip.codehash): an edit recompiles the kernels of exactly the modules that import the
edited one, directly or not, and nothing else; a cache shared between checkouts, copies and
versions of the sources never mixes them (the mutants of tools/mutants.py share it with the suite).

``<home>`` is ``$COOPMANIP_KERNEL_CACHE``, else ``<cache home>/coopmanip/kernels``.
Kernels outside the package (a user's own, calling ours) keep numba's own locators; so that
they too are rebuilt when the package changes, ``NUMBA_CACHE_DIR`` is pointed (when unset and
numba not yet imported) at ``<home>/outside/<source_hash()>``.
"""

from __future__ import annotations

import atexit
import functools
import os
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .codehash import ROOT, cache_root, closure_hash, module_name, source_hash

ENV_HOME = "COOPMANIP_KERNEL_CACHE"


def home() -> Path:
    """The folder of the package's compiled kernels (module docstring)."""
    given = os.environ.get(ENV_HOME)
    return Path(given) if given else cache_root() / "kernels"


def folder(py_file: str | Path) -> Path | None:
    """Where the kernels of the package's file ``py_file`` are cached (None: not the package's)."""
    path = Path(py_file).resolve()
    if path.suffix != ".py" or not path.is_relative_to(ROOT):
        return None
    name = module_name(path)
    return home() / name / closure_hash(name)


NUMBA_DEFAULT_LOCATORS = (
    "UserProvidedCacheLocator",
    "InTreeCacheLocator",
    "UserWideCacheLocator",
    "IPythonCacheLocator",
    "ZipCacheLocator",
)
LOCATOR = f"{__name__}.ClosureLocator"


def configure() -> str:
    """Make numba use ClosureLocator first (``NUMBA_CACHE_LOCATOR_CLASSES``, read when numba
    is imported; numba's config itself when it is imported already) and key NUMBA_CACHE_DIR for
    kernels outside the package (module docstring). Light: imports nothing of numba. Returns
    the locator list in force."""
    if "NUMBA_CACHE_DIR" not in os.environ and "numba" not in sys.modules:
        os.environ["NUMBA_CACHE_DIR"] = str(home() / "outside" / source_hash())
    given = os.environ.get("NUMBA_CACHE_LOCATOR_CLASSES", "")
    rest = [c.strip() for c in given.split(",") if c.strip() and c.strip() != LOCATOR]
    classes = ",".join([LOCATOR, *(rest or NUMBA_DEFAULT_LOCATORS)])
    os.environ["NUMBA_CACHE_LOCATOR_CLASSES"] = classes
    if "numba.core.config" in sys.modules:
        config: Any = sys.modules["numba.core.config"]
        config.CACHE_LOCATOR_CLASSES = classes
    return classes


_ANNOUNCE: list[Callable[[str], None]] = []


def announce_compiles(echo: Callable[[str], None]) -> None:
    """Say through ``echo`` when numba starts compiling a kernel it did not find in the cache
    (the first run of a version of the code on a machine takes minutes, which must not look
    like a hang) and, at exit, how long it compiled. Light: the listener is registered when
    numba is imported (now, if it is already)."""
    _ANNOUNCE[:] = [echo]
    if "numba.core.event" in sys.modules:
        _listen()


class _CompileNotice:
    """numba's "numba:compile" event (a cache miss) -> one line at the first, the total at exit."""

    def __init__(self) -> None:
        self.depth, self.t0, self.total, self.count = 0, 0.0, 0.0, 0

    def on_start(self, event: Any) -> None:
        if self.depth == 0:
            if self.count == 0:
                self.say(
                    "compiling the kernels this run needs (once per version of the code on this "
                    f"machine, a minute or two; cached in {home()}) ..."
                )
                atexit.register(self.close)
            self.t0 = time.perf_counter()
        self.depth += 1
        self.count += 1

    def on_end(self, event: Any) -> None:
        self.depth -= 1
        if self.depth == 0:
            self.total += time.perf_counter() - self.t0

    def close(self) -> None:
        self.say(f"compiled {self.count} kernel(s) in {self.total:.0f} s; later runs load them")

    def say(self, text: str) -> None:
        for echo in _ANNOUNCE:
            echo(text)


@functools.lru_cache(maxsize=1)
def _listen() -> None:
    """Register the _CompileNotice with numba (once; imports numba's event module)."""
    from numba.core import event

    notice = _CompileNotice()
    listener = type("CompileListener", (event.Listener,), {
        "on_start": lambda self, ev: notice.on_start(ev),
        "on_end": lambda self, ev: notice.on_end(ev),
    })()  # fmt: skip
    event.register("numba:compile", listener)


@functools.lru_cache(maxsize=1)
def _locator_class() -> type:
    from numba.core.caching import _CacheLocator

    if _ANNOUNCE:
        _listen()

    class ClosureLocator(_CacheLocator):  # type: ignore[misc]
        """A numba cache locator for the package's files (module docstring)."""

        def __init__(self, py_func: Any, py_file: str, path: Path) -> None:
            self._lineno = py_func.__code__.co_firstlineno
            self._py_file = py_file  # (numba names it in its warning of an uncachable kernel)
            self._path = path

        def get_cache_path(self) -> str:
            return str(self._path)

        def get_source_stamp(self) -> str:
            return self._path.name  # (the closure hash)

        def get_disambiguator(self) -> str:
            return str(self._lineno)

        @classmethod
        def from_function(cls, py_func: Any, py_file: str) -> Any:
            where = folder(py_file)
            if where is None:
                return None
            self = cls(py_func, py_file, where)
            try:
                self.ensure_cache_path()
            except OSError:  # not writable: numba's next locator, or no cache
                return None
            return self

    ClosureLocator.__module__ = __name__
    return ClosureLocator


def __getattr__(name: str) -> Any:
    """``ClosureLocator``, made on first use (numba imports it by name from the locator list;
    defining it at import would import numba with ``import coopmanip``)."""
    if name == "ClosureLocator":
        return _locator_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
