"""One hash of the package's code, and numba's on-disk cache keyed on it.

numba caches each compiled function per source file and misses edits to the kernels it calls
from other files: after an upgrade or an edit, a compiled caller in one file can keep running
an old kernel from another (a green suite against stale kernels). Importing coopmanip
therefore points ``NUMBA_CACHE_DIR`` (unless it is set already) at a folder named by
:func:`source_hash`, the one mechanism that keys the cache (the Makefile relies on it too),
so that any change to the code compiles afresh. It must
happen before numba is first imported; a program that imports numba before coopmanip keeps
numba's default (per-file) cache. :func:`source_hash` is also the code part of every run key
(coopmanip.experiments.resume).
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent


@functools.lru_cache(maxsize=1)
def source_hash() -> str:
    """sha256 over the package's .py files and built-in YAML (paths and bytes), 16 hex."""
    h = hashlib.sha256()
    files = sorted(ROOT.rglob("*.py")) + sorted(ROOT.glob("**/*.yaml"))
    for f in files:
        h.update(f.relative_to(ROOT).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def key_numba_cache() -> str | None:
    """Set NUMBA_CACHE_DIR to <cache home>/coopmanip/numba/<source hash> when it is unset and
    numba is not imported yet; returns the folder in force (None: numba's default)."""
    if "NUMBA_CACHE_DIR" in os.environ or "numba" in sys.modules:
        return os.environ.get("NUMBA_CACHE_DIR")
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = home / "coopmanip" / "numba" / source_hash()
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    return str(folder)
