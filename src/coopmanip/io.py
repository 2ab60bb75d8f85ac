"""Atomic writes: a file either appears whole or not at all (temp file + rename); YAML read
strictly (a key given twice in one mapping is an error, not the last one winning)."""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import yaml


class _UniqueKeyLoader(yaml.SafeLoader):
    """yaml's SafeLoader, refusing a key given twice in one mapping (the last would win)."""

    def construct_mapping(self, node: Any, deep: bool = False) -> Any:
        seen = set()
        for key_node, _ in node.value:
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"the key {key!r} is given twice", key_node.start_mark
                )
            seen.add(key)
        return super().construct_mapping(node, deep=deep)


def load_yaml(text: str) -> Any:
    """YAML as yaml.safe_load reads it, but a key given twice in one mapping raises
    yaml.YAMLError (every file this package reads: scenarios, experiment and gains files)."""
    return yaml.load(text, Loader=_UniqueKeyLoader)  # noqa: S506 (a SafeLoader)


@contextlib.contextmanager
def atomic_output(path: str | Path) -> Iterator[str]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path`` with the
    usual umask-based mode (mkstemp creates files 0600); on failure it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(
        dir=path.parent, prefix=path.stem + ".", suffix=path.suffix + ".part"
    )
    os.close(fd)
    try:
        yield tmp
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text_atomic(path: str | Path, text: str) -> Path:
    with atomic_output(path) as tmp, open(tmp, "w") as f:
        f.write(text)
    return Path(path)


def write_json_atomic(path: str | Path, obj: Any) -> Path:
    return write_text_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def savefig_atomic(fig: Any, path: str | Path, **kw: Any) -> Path:
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=Path(path).suffix.lstrip(".") or "png", **kw)
    return Path(path)


def append_csv_row(path: str | Path, fieldnames: list[str], row: dict[str, Any]) -> None:
    """Append one row to a CSV table (header first if the file is new or empty), flushed and
    fsynced: a table that a kill interrupts keeps every row written before it. Missing values
    are written empty."""
    import csv

    path = Path(path)
    new = not path.is_file() or path.stat().st_size == 0
    with open(path, "a", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fieldnames, extrasaction="ignore")
        if new:
            w.writeheader()
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in fieldnames})
        f.flush()
        os.fsync(f.fileno())


def ensure_output_dir(path: str | Path, field: str = "--out") -> Path:
    """The folder ``path``, made if needed, checked writable before any work starts; a
    ConfigError naming ``field`` otherwise (an empty name, an existing file, no permission, a
    full disk)."""
    from .errors import ConfigError

    text = str(path)
    if not text.strip():
        raise ConfigError(field, text, "a folder name (it is empty)")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ConfigError(field, text, "a folder (this is an existing file)")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".write-check.", suffix=".part")
        try:
            os.write(fd, b"x" * 4096)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise ConfigError(field, text, f"a writable folder ({exc.strerror or exc})") from None
    return p


def ensure_output_file(path: str | Path, field: str = "--out") -> Path:
    """A file path whose folder is writable and that is not an existing folder."""
    from .errors import ConfigError

    text = str(path)
    p = Path(path)
    if not text.strip():
        raise ConfigError(field, text, "a file name (it is empty)")
    if p.is_dir():
        raise ConfigError(field, text, "a file name (this is an existing folder)")
    ensure_output_dir(p.parent if str(p.parent) else ".", field)
    return p
