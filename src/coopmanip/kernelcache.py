"""numba's on-disk cache for the package's kernels, keyed per module on the sources it can see.

numba stamps each cached function with its own file alone, so a compiled caller keeps running
an old callee from another file after an edit (the stale-kernel trap). ``ClosureLocator``, put
first among numba's cache locators by :func:`configure` (``import coopmanip`` calls it), files
a kernel of module m under ``<home>/<m>/<closure_hash(m)>`` and stamps it with that hash
(coopmanip.codehash): an edit recompiles the kernels of exactly the modules that import the
edited one, directly or not, and nothing else; a cache shared between checkouts, copies and
versions of the sources never mixes them (the mutants of tools/mutants.py share it with the suite).

``<home>`` is ``$COOPMANIP_KERNEL_CACHE``, else ``<cache home>/coopmanip/kernels``.
A wheel built by ``make wheel`` ships the kernels of the built-in runs (its pack, ``<package>/
_kernels``, laid out as ``<home>``; tools/kernel_pack.py): a module folder the cache lacks is
first copied from the pack when the pack has it under the same closure hash (:func:`seed`), so
that a fresh install's first run loads instead of compiling. numba's own key inside a folder
still holds the machine (CPU name and features) and the Python bytecode: on another machine a
shipped kernel is a miss, and compiled as before.
Processes that need the same kernel at once (the plant server and its agents, campaign workers,
the suite's workers, all on a cold cache) take turns: the compile of a kernel for one signature
holds a lock file beside its cache entry (:func:`compile_lock`), so the others wait and then load
what the first compiled, where each compiled it again on the same cores; and the writes of a
kernel's index hold one for the kernel, since numba's index (every signature of a function in
one file) is read, extended and written back, and two processes saving two signatures at once
could each take the same data file, one kernel's entry then naming the other's code.
Kernels outside the package (a user's own, calling ours) keep numba's own locators; so that
they too are rebuilt when the package changes, ``NUMBA_CACHE_DIR`` is pointed (when unset and
numba not yet imported) at ``<home>/outside/<source_hash()>``.
"""

from __future__ import annotations

import atexit
import contextlib
import fcntl
import functools
import hashlib
import os
import shutil
import sys
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .codehash import ROOT, cache_root, closure_hash, module_name, source_hash

ENV_HOME = "COOPMANIP_KERNEL_CACHE"
ENV_PACK = "COOPMANIP_KERNEL_PACK"  # the shipped kernels' folder ("" for none)
PACK_NAME = "_kernels"
COMPILE_WAIT_S = 600.0  # the longest a process waits for another's compile before its own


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


def pack_home() -> Path | None:
    """The kernels shipped with the package: ``$COOPMANIP_KERNEL_PACK`` ("" for none), else
    ``<package>/_kernels`` (present in a wheel of ``make wheel``); None when there is none."""
    given = os.environ.get(ENV_PACK)
    path = Path(given) if given else ROOT / PACK_NAME
    return path if given != "" and path.is_dir() else None


def seed(where: Path) -> bool:
    """Copy the pack's folder of ``where`` (``<module>/<closure hash>``) into the cache when the
    cache has no such folder yet; True if it did. The copy is made beside it and renamed into
    place, so a process seeding at the same time sees one whole folder or none."""
    pack = pack_home()
    if pack is None or where.exists():
        return False
    shipped = pack / where.parent.name / where.name
    if not shipped.is_dir():
        return False
    where.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{where.name}-", dir=where.parent))
    try:
        shutil.copytree(shipped, staging, dirs_exist_ok=True)
        staging.rename(where)
    except OSError:  # (another process renamed its copy first, or the cache is not writable)
        shutil.rmtree(staging, ignore_errors=True)
        return False
    return True


_LOCKS = shutil.ignore_patterns("*.lock")  # (a cache's lock files: not kernels)


def build_pack(out: Path, cache: Path | None = None) -> list[str]:
    """Copy into ``out`` (emptied first) every module folder of ``cache`` (default home())
    compiled for today's sources, i.e. whose name is the module's closure hash: the pack a
    wheel ships (tools/kernel_pack.py). Returns the modules packed, sorted."""
    cache = home() if cache is None else cache
    if out.exists():
        shutil.rmtree(out)
    packed = []
    for module in sorted(p for p in cache.iterdir() if p.is_dir() and p.name != "outside"):
        try:
            current = closure_hash(module.name)
        except KeyError:  # (a module that no longer exists)
            continue
        src = module / current
        if src.is_dir() and any(src.glob("*.nbi")):
            shutil.copytree(src, out / module.name / current, ignore=_LOCKS)
            packed.append(module.name)
    return packed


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


_HELD = threading.local()  # .paths: the lock files this thread holds (re-entrant: recursion)


@contextlib.contextmanager
def compile_lock(path: Path, wait_s: float = COMPILE_WAIT_S) -> Iterator[bool]:
    """Hold an exclusive lock on the file ``path`` (made if absent) for the block; yields
    whether it is held. Re-entrant in a thread; after ``wait_s`` s, or when the file cannot be
    made, the block runs without it (a stuck holder, e.g. a process stopped with SIGSTOP, costs
    that wait and a second compile, never a hang). The kernel releases it when its process
    dies, however it dies."""
    held: set[str] = _HELD.__dict__.setdefault("paths", set())
    key = str(path)
    if key in held:
        yield True
        return
    try:
        fd: int | None = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        fd = None
    deadline = time.monotonic() + wait_s
    while fd is not None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except BlockingIOError:
            if time.monotonic() > deadline:
                os.close(fd)
                fd = None
            else:
                time.sleep(0.02)
    held.add(key)
    try:
        yield fd is not None
    finally:
        held.discard(key)
        if fd is not None:
            os.close(fd)  # (releases the lock)


def _lock_compiles(locator: type) -> None:
    """Make numba's ``Dispatcher.compile`` (a lookup in memory, then the disk cache, then a
    compile and its save) hold the :func:`compile_lock` of the kernel and signature, and its
    cache's ``save_overload`` the kernel's index lock, when the cache is ``locator``'s (module
    docstring). The compile lock is taken inside numba's own compiler lock (one thread of a
    process compiles at a time, so locks are waited on only across processes) and nests along
    the call graph (a caller's compile waits for its callee's, never the reverse), and the
    index lock is taken last and holds nothing else: no two processes wait on each other."""
    from numba.core import sigutils
    from numba.core.caching import Cache
    from numba.core.compiler_lock import global_compiler_lock
    from numba.core.dispatcher import Dispatcher

    plain, plain_save = Dispatcher.compile, Cache.save_overload
    if getattr(plain, "locked_by", None) == __name__:
        return

    def ours(cache: Any) -> Any:
        impl = getattr(cache, "_impl", None)
        return impl if isinstance(getattr(impl, "locator", None), locator) else None

    def compile(self: Any, sig: Any) -> Any:
        impl = ours(self._cache)
        if impl is None:
            return plain(self, sig)
        args, _ = sigutils.normalize_signature(sig)
        key = hashlib.sha256(str(tuple(args)).encode()).hexdigest()[:16]
        where = Path(impl.locator.get_cache_path()) / f"{impl.filename_base}.{key}.lock"
        with global_compiler_lock, compile_lock(where):
            return plain(self, sig)

    def save_overload(self: Any, sig: Any, data: Any) -> Any:
        impl = ours(self)
        if impl is None:
            return plain_save(self, sig, data)
        with compile_lock(Path(impl.locator.get_cache_path()) / f"{impl.filename_base}.lock"):
            return plain_save(self, sig, data)

    for fn, was in ((compile, plain), (save_overload, plain_save)):
        functools.update_wrapper(fn, was)
        fn.locked_by = __name__  # type: ignore[union-attr]
    setattr(Dispatcher, "compile", compile)  # noqa: B010 (mypy: assigning to a method)
    setattr(Cache, "save_overload", save_overload)  # noqa: B010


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
            seed(where)
            self = cls(py_func, py_file, where)
            try:
                self.ensure_cache_path()
            except OSError:  # not writable: numba's next locator, or no cache
                return None
            return self

    ClosureLocator.__module__ = __name__
    _lock_compiles(ClosureLocator)
    return ClosureLocator


def __getattr__(name: str) -> Any:
    """``ClosureLocator``, made on first use (numba imports it by name from the locator list;
    defining it at import would import numba with ``import coopmanip``)."""
    if name == "ClosureLocator":
        return _locator_class()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
