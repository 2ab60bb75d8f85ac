"""Saved results read through a guard: a file this package wrote (JSON, Parquet, CSV, Markdown,
a run folder) is read here by every command, and used only if it is whole, well-formed and holds
what its reader needs, each entry of the type it is read as. Anything else raises
:class:`SavedFileError` naming the file and what is wrong (exit 2), never a parser's traceback.

A reader states what it needs as a *shape*: a type (``float`` accepts an int, never a bool), a
tuple of types (``NUM_OR_NONE``), a mapping of required keys to shapes (other keys allowed), or a
one-item list ``[shape]`` (a list whose every item has that shape).
"""

from __future__ import annotations

import csv
import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from .errors import SavedFileError

#: a CSV cell that must read as a number ("" allowed by FLOAT_TEXT_OR_EMPTY: a diverged run)
FLOAT_TEXT, FLOAT_TEXT_OR_EMPTY = "a number", "a number or empty"
NUM = (int, float)
NUM_OR_NONE = (int, float, type(None))
BOOL_OR_NONE = (bool, type(None))
STR_OR_NONE = (str, type(None))


def _type_name(shape: Any) -> str:
    if isinstance(shape, tuple):
        return " or ".join(_type_name(s) for s in shape)
    if shape is type(None):
        return "null"
    names = {int: "an integer", float: "a number", str: "a string", bool: "true/false",
             dict: "a mapping", list: "a list"}  # fmt: skip
    return names.get(shape, getattr(shape, "__name__", str(shape)))


def _is(value: Any, types: Any) -> bool:
    types = types if isinstance(types, tuple) else (types,)
    if isinstance(value, bool):
        return bool in types
    if isinstance(value, int) and float in types:
        return True
    return isinstance(value, types)


def check_shape(value: Any, shape: Any, where: str) -> None:
    """Raise SavedFileError(where...) unless value has the shape (module docstring)."""
    if isinstance(shape, Mapping):
        if not isinstance(value, dict):
            raise SavedFileError(f"{where}: is {type(value).__name__}, expected a mapping")
        for key, sub in shape.items():
            if key not in value:
                raise SavedFileError(f"{where}: has no entry {key!r}")
            check_shape(value[key], sub, f"{where}.{key}")
    elif isinstance(shape, list):
        if not isinstance(value, list):
            raise SavedFileError(f"{where}: is {type(value).__name__}, expected a list")
        for i, item in enumerate(value):
            check_shape(item, shape[0], f"{where}[{i}]")
    elif not _is(value, shape):
        raise SavedFileError(f"{where} = {value!r:.60}: expected {_type_name(shape)}")


def _exists(path: Path, what: str) -> None:
    if not path.is_file():
        raise SavedFileError(f"{path}: no such file ({what})")


def read_text(path: str | Path, what: str = "a saved text") -> str:
    """The file's text, which must be UTF-8."""
    p = Path(path)
    _exists(p, what)
    try:
        return p.read_bytes().decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SavedFileError(
            f"{p}: not UTF-8 text (byte {exc.start}: {exc.reason}); {what} is UTF-8"
        ) from None


def read_json(path: str | Path, shape: Any = dict, what: str = "a saved JSON file") -> Any:
    """The JSON document of the file, checked against shape (a cut or foreign file refused)."""
    p = Path(path)
    text = read_text(p, what)
    try:
        doc = json.loads(text)
    except json.JSONDecodeError as exc:
        raise SavedFileError(
            f"{p}: not whole, well-formed JSON (line {exc.lineno}, column {exc.colno}: "
            f"{exc.msg}); {what} is rewritten by the command that made it"
        ) from None
    check_shape(doc, shape, str(p))
    return doc


def _rows(rows: list[dict[str, Any]], p: Path, shape: Mapping[str, Any], what: str) -> None:
    if not rows:
        raise SavedFileError(f"{p}: holds no rows ({what}: nothing to read)")
    for key, sub in shape.items():
        if key not in rows[0]:
            raise SavedFileError(f"{p}: has no column {key!r} ({what})")
        for i, r in enumerate(rows):
            check_shape(r[key], sub, f"{p}: row {i} column {key!r}")


def read_parquet(
    path: str | Path, shape: Mapping[str, Any], what: str = "a saved results table"
) -> list[dict[str, Any]]:
    """The rows of a Parquet table (at least one), each column of shape[column] present.
    Page checksums are verified where the writer stored them (campaign tables do): without
    them a flipped byte in a page reads back as another number."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    p = Path(path)
    _exists(p, what)
    try:
        table = pq.read_table(p, page_checksum_verification=True)
        rows: list[dict[str, Any]] = table.to_pylist()
    except (pa.ArrowException, OSError, UnicodeDecodeError) as exc:
        raise SavedFileError(f"{p}: not a readable Parquet table ({exc}); {what}") from None
    _rows(rows, p, shape, what)
    return rows


def _float_text(value: str, shape: str) -> bool:
    if value == "" and shape == FLOAT_TEXT_OR_EMPTY:
        return True
    try:
        float(value)
    except ValueError:
        return False
    return True


def read_csv(
    path: str | Path,
    columns: Sequence[str] | Mapping[str, Any],
    what: str = "a saved results table",
) -> list[dict[str, str]]:
    """The rows of a CSV table with a header (at least one row), holding every named column
    (``columns``: names, or names to str / FLOAT_TEXT / FLOAT_TEXT_OR_EMPTY); a row with more or
    fewer cells than the header is refused."""
    p = Path(path)
    text = read_text(p, what)
    reader = csv.DictReader(text.splitlines())
    try:
        rows = list(reader)
    except csv.Error as exc:
        raise SavedFileError(f"{p}: not a well-formed CSV table ({exc})") from None
    for i, r in enumerate(rows):
        if None in r or any(v is None for v in r.values()):
            raise SavedFileError(f"{p}: row {i + 1} has another number of cells than the header")
    shape = dict(columns) if isinstance(columns, Mapping) else dict.fromkeys(columns, str)
    _rows(rows, p, dict.fromkeys(shape, str), what)
    for c, kind in shape.items():
        if kind in (FLOAT_TEXT, FLOAT_TEXT_OR_EMPTY):
            bad = next((i for i, r in enumerate(rows) if not _float_text(r[c], kind)), None)
            if bad is not None:
                raise SavedFileError(
                    f"{p}: row {bad + 1} column {c!r} = {rows[bad][c]!r:.40}: expected {kind}"
                )
    return rows
