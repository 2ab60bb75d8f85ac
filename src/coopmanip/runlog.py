"""The log of one closed-loop run: time series (row k at t_k) and run-level facts (``meta``).

Saved as one .npz: every series an array, ``meta`` as JSON text (numbers, strings, lists,
dicts; numpy scalars and arrays become plain numbers and lists, non-finite floats are kept as
``NaN`` / ``Infinity``), written atomically (temp file + rename: never a half-written log).
A file that is not such a log (truncated, corrupted, foreign) raises :class:`LogError`
naming the file, never a zip, CRC or pickle error.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import SavedFileError
from .geometry import Array
from .io import atomic_output

META_KEY = "__meta_json__"


class LogError(SavedFileError):
    """A saved run log cannot be read (missing, truncated, corrupted, or not a run log)."""


def _plain(obj: Any) -> Any:
    """JSON-ready copy of meta values: numpy scalars and arrays to Python numbers and lists."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


@dataclass
class RunLog:
    """Time series of one closed-loop run (row k at t_k), plus run-level facts in ``meta``."""

    data: dict[str, Array]
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> Array:
        return self.data[key]

    def save(self, path: str | Path) -> Path:
        """Write an .npz atomically (temp file + rename): never a half-written log."""
        path = Path(path)
        text = json.dumps(_plain(self.meta), allow_nan=True)
        with atomic_output(path) as tmp, open(tmp, "wb") as f:
            arrays: dict[str, Any] = {META_KEY: np.array(text), **self.data}
            np.savez_compressed(f, **arrays)
        return path

    @staticmethod
    def load(path: str | Path) -> RunLog:
        """Read a log written by :meth:`save`; LogError for anything else."""
        path = Path(path)
        if not path.is_file():
            raise LogError(f"{path}: no such run log")
        try:
            with np.load(path, allow_pickle=False) as z:
                if META_KEY not in z.files or "t" not in z.files:
                    raise LogError(f"{path}: not a coopmanip run log (no meta or time series)")
                data = {k: z[k] for k in z.files if k != META_KEY}
                meta = json.loads(str(z[META_KEY]))
        except LogError:
            raise
        except Exception as exc:  # noqa: BLE001 - the block only decodes the file's bytes
            # A flipped byte surfaces as BadZipFile, zlib.error, a header's SyntaxError or
            # TokenError, ValueError, KeyError... (tests/test_saved_files.py flips 300 places).
            raise LogError(f"{path}: cannot be read as a run log ({exc})") from None
        if not isinstance(meta, dict):
            raise LogError(f"{path}: its meta is not a mapping")
        log = RunLog(data, meta)
        log.check(path)
        return log

    def check(self, path: str | Path) -> None:
        """LogError unless the series agree with each other and with meta: ``t`` is 1-D and
        increasing where it is finite (an agent's log has NaN rows), every series has one row
        per step, and the per-joint and per-arm series are as wide as meta's n_joints and
        n_arms say (a log cut or mixed from two runs)."""
        t = self.data["t"]
        kept = t[np.isfinite(t)] if t.ndim == 1 else t  # (NaN: a period an agent skipped)
        if t.ndim != 1 or (len(kept) > 1 and not np.all(np.diff(kept) > 0)):
            raise LogError(f"{path}: its time series t is not one increasing column")
        for k, v in self.data.items():
            if v.ndim == 0 or v.shape[0] != len(t):
                raise LogError(
                    f"{path}: series {k!r} has {v.shape[0] if v.ndim else 0} rows for "
                    f"{len(t)} steps (a log cut or mixed from two runs)"
                )
        widths = {"n_joints": ("q", "dq", "tau_cmd", "tau_applied"), "n_arms": ("p",)}
        per = {"n_joints": 1, "n_arms": 3}
        for key, series in widths.items():
            n = self.meta.get(key)
            if not isinstance(n, int):
                continue
            for k in series:
                if k in self.data and self.data[k].shape[1:] != (per[key] * n,):
                    raise LogError(
                        f"{path}: series {k!r} is {self.data[k].shape[1:]} wide, its meta "
                        f"says {key} = {n}"
                    )

    def require(self, names: tuple[str, ...] | list[str], reader: str, path: str | Path) -> None:
        """LogError unless every named series is in the log (what ``reader`` draws from)."""
        missing = [k for k in dict.fromkeys(names) if k not in self.data]
        if missing:
            raise LogError(f"{path}: has no series {', '.join(missing)} ({reader} needs them)")
