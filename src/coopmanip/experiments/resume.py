"""The one resume rule of reproduce, compare and sweep: a finished run is known by its key, a
hash of its resolved scenario (every field, defaults included, as the schema resolved them), of
the code that computed it and of the versions of the libraries it ran on (coopmanip.provenance).
A resume keeps a saved result only when its key is the key of a run it is asked for now;
anything else (other settings, other code, other library versions, a torn row) is discarded and
recomputed, never reported as new.

Tables (results.csv) are appended row by row and fsynced (coopmanip.io.append_csv_row); a row
cut by a kill or a full disk has no line end, and :func:`read_rows` drops it (and any row with
the wrong number of cells) before anything is appended after it. Killed atomic writes leave
``*.part`` files: :func:`clean_partials` removes them when the work resumes.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
from pathlib import Path
from typing import Any

from ..codehash import source_hash
from ..io import write_text_atomic
from ..provenance import versions_hash

KEY_FIELD = "run_key"


def code_version() -> str:
    """The package's source hash and the hash of the versions of the libraries that compute a
    run (coopmanip.provenance): any change to the code, or another install of the libraries,
    changes every key."""
    return f"{source_hash()}-{versions_hash()}"


def run_key(sc: Any) -> str:
    """The key of one run: its resolved scenario (``sc.model_dump``) and the code version."""
    text = json.dumps(sc.model_dump(mode="json"), sort_keys=True, allow_nan=True)
    return hashlib.sha256((text + code_version()).encode()).hexdigest()[:20]


def clean_partials(out_dir: str | Path) -> int:
    """Remove the ``*.part`` files that killed atomic writes left below out_dir; how many."""
    out = Path(out_dir)
    if not out.is_dir():
        return 0
    n = 0
    for p in out.rglob("*.part"):
        if p.is_file():
            p.unlink()
            n += 1
    return n


def read_rows(table: str | Path, fieldnames: list[str]) -> tuple[list[dict[str, str]], int]:
    """(the whole rows of a table, how many were dropped). A row without its line end (the
    last one, cut by a kill) or with the wrong number of cells is dropped, and the table is
    rewritten without it (atomically), so that the next append starts on a fresh line."""
    path = Path(table)
    if not path.is_file() or path.stat().st_size == 0:
        return [], 0
    text = path.read_text(errors="replace")
    lines = text.splitlines(keepends=True)
    dropped = 0
    if lines and not lines[-1].endswith("\n"):
        lines.pop()
        dropped += 1
    if not lines:
        path.unlink()
        return [], dropped
    header = next(csv.reader([lines[0]]))
    if header != fieldnames:
        from ..errors import ConfigError

        raise ConfigError(
            "--out", str(path), "a table of this same grid (its columns differ: a new folder?)"
        )
    rows: list[dict[str, str]] = []
    for line in lines[1:]:
        cells = next(csv.reader([line]), [])
        if len(cells) != len(fieldnames):
            dropped += 1
            continue
        rows.append(dict(zip(fieldnames, cells, strict=True)))
    if dropped:
        write_rows(path, fieldnames, rows)
    return rows, dropped


def write_rows(table: str | Path, fieldnames: list[str], rows: list[dict[str, Any]]) -> None:
    """Rewrite a table atomically with exactly these rows."""
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=fieldnames, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in fieldnames})
    write_text_atomic(table, buf.getvalue())


def keep_current(
    table: str | Path, fieldnames: list[str], wanted: set[str]
) -> tuple[set[str], int]:
    """Drop every row of the table whose key is not one of ``wanted`` (computed under other
    settings or other code); return (the keys that are done, how many rows were dropped,
    torn ones included)."""
    rows, torn = read_rows(table, fieldnames)
    keep = [r for r in rows if r.get(KEY_FIELD) in wanted]
    seen: set[str] = set()
    unique = []
    for r in keep:  # one row per key (a duplicate from a crash between append and mark)
        if r[KEY_FIELD] not in seen:
            seen.add(r[KEY_FIELD])
            unique.append(r)
    stale = len(rows) - len(unique)
    if stale:
        write_rows(table, fieldnames, unique)
    return seen, stale + torn
