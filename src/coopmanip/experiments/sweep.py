"""``coopmanip sweep``: one scenario, any fields varied over a grid of values.

Outputs: results.csv (described below), then summary.md (a row per combination) and, when the
first varied field is numeric, summary.png (errors against it), both from the table alone.

``--vary disturbances.0.limit_nm=4,5,6 --vary controller.case=a,b`` runs the 6 combinations of
the scenario (values parsed as YAML, as ``--set`` does). Each finished run appends one row to
``results.csv`` (flushed and fsynced): the varied values, whether it diverged (and when), the
RMS and peak position and attitude errors of every window of the scenario, the RMS applied
torque, wall time and real-time factor. An interrupted sweep loses at most the runs in flight
and a restart skips the rows already in the table whose run key (the resolved scenario and the
code, coopmanip.experiments.resume) is the key of a combination asked for now.
"""

from __future__ import annotations

import csv
import functools
import itertools
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from ..errors import ConfigError
from ..io import append_csv_row
from ..scenario.schema import load_scenario
from .job import default_windows
from .resume import KEY_FIELD, clean_partials, keep_current, run_key

MAX_RUNS = 100_000


def split_values(text: str) -> list[str]:
    """Split "a,b,[1, 2],{k: v}" at the commas outside brackets and braces."""
    out, depth, cur = [], 0, ""
    for ch in text:
        if ch in "[{":
            depth += 1
        elif ch in "]}":
            depth -= 1
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    return out


def parse_vary(specs: list[str] | tuple[str, ...]) -> list[tuple[str, list[str]]]:
    """["key=v1,v2", ...] -> [(key, [v1, v2]), ...], each key once, each value non-empty."""
    axes: list[tuple[str, list[str]]] = []
    for spec in specs:
        key, sep, values = spec.partition("=")
        key = key.strip()
        vals = split_values(values) if sep else []
        if not key or not vals or any(v == "" for v in vals):
            raise ConfigError("--vary", spec, "key=v1,v2,... e.g. disturbances.0.limit_nm=4,6,8")
        if len(set(vals)) != len(vals):
            raise ConfigError("--vary", spec, "each value once")
        if any(key == k for k, _ in axes):
            raise ConfigError("--vary", spec, f"{key} is varied twice: give its values once")
        axes.append((key, vals))
    if not axes:
        raise ConfigError("--vary", specs, "at least one key=v1,v2,...")
    return axes


def cells(axes: list[tuple[str, list[str]]]) -> list[dict[str, str]]:
    """Every combination of the values, first axis slowest."""
    n = 1
    for _, vals in axes:
        n *= len(vals)
    if n > MAX_RUNS:
        raise ConfigError("--vary", n, f"at most {MAX_RUNS} runs in one sweep")
    keys = [k for k, _ in axes]
    return [
        dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(v for _, v in axes))
    ]


def fields(
    scenario: str, axes: list[tuple[str, list[str]]], overrides: tuple[str, ...]
) -> list[str]:
    """The table's columns (the windows are those of the scenario's first cell)."""
    first = cells(axes)[0]
    sc = load_scenario(scenario, [*overrides, *(f"{k}={v}" for k, v in first.items())])
    # a scenario without windows is scored over all of it
    return [k for k, _ in axes] + run_columns(list(default_windows(sc)))


def run_columns(windows: list[str]) -> list[str]:
    """The columns of run_cell's row after the varied values, for these windows."""
    out = ["diverged", "diverged_at_s", "diverged_where"]
    for w in windows:
        out += [f"rms_pos_{w}_m", f"peak_pos_{w}_m", f"rms_att_{w}_rad", f"peak_att_{w}_rad"]
        out += [f"rms_torque_{w}_nm"]
    return out + ["fault_detections", "wrong_detections", "wall_time_s", "realtime_factor",
                  "loop", KEY_FIELD]  # fmt: skip


def append_runs(
    table: Path,
    names: list[str],
    fn: Callable[[Any], dict[str, Any]],
    items: list[Any],
    jobs: int,
    on_done: Callable[[Any, int, int], None] | None,
    done: int,
    total: int,
) -> None:
    """fn(item) for every item, one fsynced row of ``table`` as each finishes (in a pool of
    ``jobs`` processes, or in this one), ``on_done(item, finished, total)`` after each."""
    if jobs <= 1:
        for item in items:
            append_csv_row(table, names, fn(item))
            done += 1
            if on_done:
                on_done(item, done, total)
    elif items:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            futs = {pool.submit(fn, item): item for item in items}
            for fut in as_completed(futs):
                append_csv_row(table, names, fut.result())
                done += 1
                if on_done:
                    on_done(futs[fut], done, total)


def run_cell(scenario: str, cell: dict[str, str], overrides: tuple[str, ...]) -> dict[str, Any]:
    """One combination: build, run, return its row (a diverged run has no error columns)."""
    from .job import run_scenario

    sc = load_scenario(scenario, [*overrides, *(f"{k}={v}" for k, v in cell.items())])
    _, m = run_scenario(sc, None, figure=False)
    row: dict[str, Any] = {
        **cell,
        KEY_FIELD: run_key(sc),
        "diverged": m["diverged"],
        "diverged_at_s": m.get("diverged_at_s"),
        "diverged_where": m.get("diverged_where"),
        "wall_time_s": m["wall_time_s"],
        "realtime_factor": m["realtime_factor"],
        "loop": m.get("loop"),
        # the allocation layer's detection events (coopmanip.analysis.metrics.fault_detections)
        "fault_detections": len(m.get("fault_detections", [])),
        # those not of the run's joint fault (coopmanip.analysis.metrics.fault_diagnosis)
        "wrong_detections": (m.get("fault_diagnosis") or {}).get("wrong_detections"),
    }
    for w, v in m.get("windows", {}).items():
        row[f"rms_pos_{w}_m"] = v["rms_pos_error_m"]
        row[f"peak_pos_{w}_m"] = v["peak_pos_error_m"]
        row[f"rms_att_{w}_rad"] = v["rms_att_error_rad"]
        row[f"peak_att_{w}_rad"] = v["peak_att_error_rad"]
        row[f"rms_torque_{w}_nm"] = v["rms_torque_nm"]
    return row


def _run_cell_of(scenario: str, overrides: tuple[str, ...], cell: dict[str, str]) -> dict:
    return run_cell(scenario, cell, overrides)


def sweep(
    scenario: str,
    out_dir: str | Path,
    vary: list[str] | tuple[str, ...],
    overrides: tuple[str, ...] = (),
    jobs: int = 2,
    on_done: Callable[[dict[str, str], int, int], None] | None = None,
    on_discard: Callable[[int], None] | None = None,
) -> Path:
    """Run every combination not yet in ``out_dir/results.csv``; return the table's path.
    Every combination's scenario is validated before the first run starts; a saved row counts
    as done only when its run key is that of a combination asked for now (coopmanip.
    experiments.resume), and every other row is discarded (``on_discard(count)``)."""
    axes = parse_vary(vary)
    todo_all = cells(axes)
    keys: dict[str, str] = {}  # run key -> the cell's values, as given
    cell_keys = []
    for cell in todo_all:  # fail on a bad value now, not after hours of runs
        values = [f"{k}={v}" for k, v in cell.items()]
        key = run_key(load_scenario(scenario, [*overrides, *values]))
        if key in keys:
            raise ConfigError(
                "--vary",
                ", ".join(values),
                f"the same scenario as {keys[key]}: give each value once",
            )
        keys[key] = ", ".join(values)
        cell_keys.append(key)
    names = fields(scenario, axes, overrides)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clean_partials(out)
    table = out / "results.csv"
    done_keys, dropped = keep_current(table, names, set(cell_keys))
    if dropped and on_discard:
        on_discard(dropped)
    todo = [c for c, k in zip(todo_all, cell_keys, strict=True) if k not in done_keys]
    append_runs(
        table, names, functools.partial(_run_cell_of, scenario, overrides), todo, jobs,
        on_done, len(todo_all) - len(todo), len(todo_all),
    )  # fmt: skip
    summarize(out, axes, todo_all)
    return table


def _mm(text: str) -> str:
    """A value in m or rad shown in mm or mrad; a cell that is not a number shown as it is."""
    return f"{1e3 * float(text):.3g}" if _is_number(text) else text


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def summarize(out: Path, axes: list[tuple[str, list[str]]], grid: list[dict[str, str]]) -> dict:
    """summary.md (one row per combination, in grid order) and, when the first varied field
    is numeric and the others give at most 8 lines, summary.png; both from results.csv only."""
    from ..io import write_text_atomic

    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    keys = [k for k, _ in axes]
    by_key = {tuple(r[k] for k in keys): r for r in rows}
    windows = [c[len("rms_pos_") : -len("_m")] for c in rows[0] if c.startswith("rms_pos_")]
    head = keys + [f"{w}: pos [mm] / att [mrad]" for w in windows]
    lines = [
        "# Sweep",
        "",
        "RMS load position / attitude error per window; `div at t` = diverged (not scored).",
        "",
        "| " + " | ".join(head) + " |",
        "|---" * len(head) + "|",
    ]
    for cell in grid:
        r = by_key.get(tuple(cell[k] for k in keys))
        if r is None:
            continue
        if r["diverged"] == "True":
            vals = [f"div at {float(r['diverged_at_s']):.3g} s"] * len(windows)
        else:
            vals = [f"{_mm(r[f'rms_pos_{w}_m'])} / {_mm(r[f'rms_att_{w}_rad'])}" for w in windows]
        lines.append("| " + " | ".join([cell[k] for k in keys] + vals) + " |")
    paths = {"summary.md": write_text_atomic(out / "summary.md", "\n".join(lines) + "\n")}
    x_key, x_vals = axes[0]
    n_lines = 1
    for _, vals in axes[1:]:
        n_lines *= len(vals)
    if windows and len(x_vals) > 1 and all(_is_number(v) for v in x_vals) and n_lines <= 8:
        from ..analysis.figures import sweep_figure

        window = next((w for w in ("during", "all") if w in windows), windows[0])
        paths["summary.png"] = sweep_figure(rows, x_key, keys[1:], window, out / "summary.png")
    return paths
