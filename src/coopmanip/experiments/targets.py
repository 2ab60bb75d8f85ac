"""``coopmanip targets``: a controller against its own other version, scene by scene, each
comparison with a bound that passes or fails.

A targets file (YAML; built-ins in ``experiments/targets/``) names two variants (``test`` and
``reference``: lists of ``--set`` overrides, e.g. ``controller.adaptive=true`` / ``false``),
overrides common to every run, and rows. A row is one claim: its scenes (built-in scenarios
or paths, each optionally with its own overrides, or a grid of field values over one
scenario), the overrides of that row (its disturbance), the windows it is scored over and the
bound ``max_ratio``: RMS of ``test`` over RMS of ``reference`` (position and attitude, each
window) must be at most that in every window, and no run may diverge. (``min_ratio`` is the
same claim read the other way, e.g. ">= 3 x better" is max_ratio 1/3.) A row may also bound
the test variant's RMS in absolute terms (``max_pos_m``, ``max_att_rad``, every scored window),
so that a claim cannot hold by a reference that got worse; and give a noise floor
(``floor_pos_m``, ``floor_att_rad``): each error is raised to the floor before the ratio, so
that two errors at noise level compare as equal instead of as a ratio of noise. A value that
is missing or not finite (a run without that window, a zero reference) fails the claim and is
named in it: it never passes.

Every run is one row of ``results.csv`` (fsynced as it finishes, keyed as every resumable
experiment here, coopmanip.experiments.resume: a kill loses at most the runs in flight, a
resume redoes only what is missing or was computed under other settings). Every scene of
every row is validated before the first run. ``summary.md`` (the ratios, each marked pass or
fail, the absolute errors beside them) and ``targets.json`` (the same, machine-read) are made
from the table alone (:func:`summarize`), so ``coopmanip targets FILE --out DIR`` on a
finished folder redraws them without simulating.
"""

from __future__ import annotations

import csv
import itertools
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

from pydantic import Field, model_validator

from ..config import Strict
from ..errors import ConfigError
from ..io import write_json_atomic, write_text_atomic
from ..scenario.schema import load_scenario
from .files import builtin_names, load_model_file
from .job import default_windows
from .resume import KEY_FIELD, clean_partials, keep_current, run_key
from .sweep import append_runs, run_cell, run_columns

VARIANTS = ("test", "reference")
ROLES = {
    "selection": "the defaults of the law were chosen on these scenes",
    "held-out": "no default was chosen on these scenes",
}


class Scene(Strict):
    """One scene of a row: a scenario with its own overrides (``label`` names it)."""

    scenario: str
    label: str = ""
    set: list[str] = []
    grid: dict[str, list[Any]] = Field(
        default_factory=dict, description="field -> values: one scene per combination"
    )

    @model_validator(mode="after")
    def _grid(self) -> Scene:
        empty = [k for k, v in self.grid.items() if not v]
        if empty:
            raise ValueError(f"grid: at least one value for each field (none for {empty})")
        return self


class TargetRow(Strict):
    """One claim (module docstring)."""

    label: str = Field(min_length=1)
    scenes: list[Scene] = Field(min_length=1)
    set: list[str] = []
    windows: list[str] = Field(min_length=1, description="window names, or ['every']")
    test: list[str] | None = Field(
        None, description="this row's test variant (default: the file's)"
    )
    reference: list[str] | None = Field(
        None, description="this row's reference variant (default: the file's)"
    )
    max_ratio: float | None = Field(
        None, gt=0, description="bound on RMS test / RMS reference; None: absolute bounds only"
    )
    max_detections: int | None = Field(
        None, ge=0, description="bound on the test run's fault detections (e.g. 0: no false alarm)"
    )
    max_wrong_detections: int | None = Field(
        None,
        ge=0,
        description="bound on the test run's detections not of its joint fault (another "
        "joint, or outside the fault's window; coopmanip.analysis.metrics.fault_diagnosis)",
    )
    max_peak_pos_m: float | None = Field(
        None, gt=0, description="bound on the test variant's peak position error [m], every window"
    )
    max_pos_m: float | None = Field(
        None, gt=0, description="bound on the test variant's RMS position error [m], every window"
    )
    max_att_rad: float | None = Field(
        None, gt=0, description="bound on the test variant's RMS attitude error [rad]"
    )
    floor_pos_m: float = Field(0.0, ge=0, description="noise floor of the position ratio [m]")
    floor_att_rad: float = Field(0.0, ge=0, description="noise floor of the attitude ratio [rad]")
    note: str = ""

    @model_validator(mode="after")
    def _a_bound(self) -> TargetRow:
        if self.max_ratio is None and self.max_pos_m is None and self.max_att_rad is None:
            raise ValueError("give max_ratio, or an absolute bound (max_pos_m / max_att_rad)")
        return self

    def variants(self) -> tuple[str, ...]:
        """The variants this row runs: the reference only when a ratio is claimed."""
        return VARIANTS if self.max_ratio is not None else ("test",)


class Targets(Strict):
    """A targets file (module docstring)."""

    name: str
    description: str = ""
    role: Literal["selection", "held-out"] | None = Field(
        None,
        description="selection: scenes that defaults were chosen on; held-out: scenes never "
        "used to choose anything (so that a claim there measures generalisation)",
    )
    overrides: list[str] = []
    test: list[str] = Field(min_length=1)
    reference: list[str] = Field(min_length=1)
    rows: list[TargetRow] = Field(min_length=1)

    @model_validator(mode="after")
    def _labels(self) -> Targets:
        seen = [r.label for r in self.rows]
        if len(set(seen)) != len(seen):
            raise ValueError(f"rows: each label once (got {seen})")
        return self


def builtin_targets() -> list[str]:
    return builtin_names("targets")


def load_targets(name_or_path: str) -> Targets:
    return load_model_file("targets", name_or_path, "targets", Targets)


def _yaml_value(v: Any) -> str:
    return json.dumps(v) if not isinstance(v, str) else v


def expand_scenes(row: TargetRow) -> list[tuple[str, str, list[str]]]:
    """(label, scenario, overrides) of every scene of the row (grids expanded)."""
    out = []
    for s in row.scenes:
        label = s.label or Path(s.scenario).stem
        if not s.grid:
            out.append((label, s.scenario, list(s.set)))
            continue
        keys = list(s.grid)
        for combo in itertools.product(*(s.grid[k] for k in keys)):
            sets = [f"{k}={_yaml_value(v)}" for k, v in zip(keys, combo, strict=True)]
            tag = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in zip(keys, combo, strict=True))
            out.append((f"{label} {tag}", s.scenario, [*s.set, *sets]))
    return out


def plan(t: Targets) -> list[dict[str, Any]]:
    """Every run of the file: {row, scene, variant, scenario, overrides, key}, each scenario
    loaded (and so validated) now; windows resolved ('every': all of the scenario's)."""
    runs: list[dict[str, Any]] = []
    seen: dict[str, str] = {}
    for row in t.rows:
        for label, scenario, sets in expand_scenes(row):
            for variant in row.variants():
                mine = getattr(row, variant)
                ov = [
                    *t.overrides,
                    *sets,
                    *row.set,
                    *(getattr(t, variant) if mine is None else mine),
                ]
                where = f"rows[{row.label}].scenes[{label}].{variant}"
                try:
                    sc = load_scenario(scenario, ov)
                except ConfigError as exc:
                    raise ConfigError(where, exc.value, f"{exc.field}: {exc.allowed}") from None
                windows = list(default_windows(sc))
                asked = windows if row.windows == ["every"] else row.windows
                missing = [w for w in asked if w not in windows]
                if missing:
                    raise ConfigError(f"rows[{row.label}].windows", missing, f"one of {windows}")
                key = run_key(sc)
                name = f"{row.label} / {label} / {variant}"
                # a test run is one claim's alone; references may be shared (one undisturbed
                # run against several faults), never with a test run of the same scene
                if key in seen and (variant == "test" or seen[key].endswith(
                        f"{row.label} / {label} / test")):  # fmt: skip
                    raise ConfigError(where, name, f"the same run as {seen[key]}")
                seen.setdefault(key, name)
                runs.append({"row": row.label, "scene": label, "variant": variant,
                             "scenario": scenario, "overrides": ov, "key": key,
                             "windows": asked, "all_windows": windows})  # fmt: skip
    first = runs[0]["all_windows"]
    for r in runs:
        if r["all_windows"] != first:
            raise ConfigError(
                f"rows[{r['row']}].scenes[{r['scene']}]",
                r["all_windows"],
                f"the windows of every scene of a file must be the same ({first})",
            )
    return runs


def fields(windows: list[str]) -> list[str]:
    return ["row", "scene", "variant", *run_columns(windows)]


def _run(r: dict[str, Any]) -> dict[str, Any]:
    row = run_cell(r["scenario"], {}, tuple(r["overrides"]))
    return {**row, "row": r["row"], "scene": r["scene"], "variant": r["variant"]}


def targets(
    t: Targets,
    out_dir: str | Path,
    jobs: int = 2,
    on_done: Callable[[dict[str, Any], int, int], None] | None = None,
    runs: list[dict[str, Any]] | None = None,
) -> dict[str, Path]:
    """Run every run of the file not yet in ``out_dir/results.csv`` (module docstring), then
    summarize; returns the paths written. ``runs``: plan(t), when the caller has it."""
    runs = plan(t) if runs is None else runs
    names = fields(runs[0]["all_windows"])
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clean_partials(out)
    table = out / "results.csv"
    done_keys, _ = keep_current(table, names, {r["key"] for r in runs})
    todo = list({r["key"]: r for r in runs if r["key"] not in done_keys}.values())
    total = len({r["key"] for r in runs})
    append_runs(table, names, _run, todo, jobs, on_done, total - len(todo), total)
    return summarize(t, out, runs)


def _finite_or_none(obj: Any) -> Any:
    """JSON-ready: NaN and inf (a missing or unscorable value) as null."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite_or_none(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [_finite_or_none(v) for v in obj]
    return obj


def _f(text: str | None) -> float:
    try:
        return float(text) if text not in (None, "") else math.nan
    except ValueError:
        return math.nan


def score(t: Targets, rows: list[dict[str, str]], runs: list[dict[str, Any]]) -> list[dict]:
    """Per (row, scene): the ratios test / reference per window (position, attitude; each
    error raised to the row's floor first), the absolute RMS of both, and whether the claim
    holds there (None: a run is missing). It holds when no run diverged, every value is there
    and finite (``missing`` names those that are not), every ratio is at most the bound and
    the test variant's RMS is within the row's absolute bounds (``over`` names those that
    are not)."""
    saved = {r.get(KEY_FIELD): r for r in rows}  # by run key: a renamed row keeps its runs
    key_of = {(r["row"], r["scene"], r["variant"]): r["key"] for r in runs}
    spec = {r.label: r for r in t.rows}
    out = []
    for plan_row in runs:
        if plan_row["variant"] != "test":
            continue
        k = (plan_row["row"], plan_row["scene"])
        row = spec[k[0]]
        ratio_row = row.max_ratio is not None
        a = saved.get(key_of[(*k, "test")])
        b = saved.get(key_of[(*k, "reference")]) if ratio_row else {}
        cell: dict[str, Any] = {"row": k[0], "scene": k[1], "max_ratio": row.max_ratio}
        if a is None or b is None:
            cell["holds"] = None
            out.append(cell)
            continue
        runs_of = (("test", a), ("reference", b)) if ratio_row else (("test", a),)
        div = [v for v, r in runs_of if r["diverged"] == "True"]
        cell["diverged"] = div
        ratios, missing, over = {}, [], []
        for w in plan_row["windows"]:
            for q, col, floor, limit in (
                ("pos", f"rms_pos_{w}_m", row.floor_pos_m, row.max_pos_m),
                ("att", f"rms_att_{w}_rad", row.floor_att_rad, row.max_att_rad),
            ):
                x = _f(a.get(col))
                y = _f(b.get(col)) if ratio_row else math.nan
                den = max(y, floor)
                ratio = max(x, floor) / den if ratio_row and den > 0 else math.nan
                name = f"{w}_{q}"
                ratios[name] = {"test": x, "reference": y, "ratio": ratio}
                scored = (x, y, ratio) if ratio_row else (x,)
                if not all(math.isfinite(v) for v in scored):
                    missing.append(name)
                elif limit is not None and not x <= limit:
                    over.append(name)
            if row.max_peak_pos_m is not None:
                peak = _f(a.get(f"peak_pos_{w}_m"))
                if not math.isfinite(peak):
                    missing.append(f"{w}_peak_pos")
                elif not peak <= row.max_peak_pos_m:
                    over.append(f"{w}_peak_pos")
        for col, limit in (("fault_detections", row.max_detections),
                           ("wrong_detections", row.max_wrong_detections)):  # fmt: skip
            value = _f(a.get(col))
            cell[col] = value
            if limit is not None:
                if not math.isfinite(value):
                    missing.append(col)
                elif value > limit:
                    over.append(col)
        cell["ratios"] = ratios
        cell["missing"] = missing
        cell["over"] = over
        finite = [v["ratio"] for v in ratios.values() if math.isfinite(v["ratio"])]
        worst = max(finite) if finite and not missing else math.nan
        cell["worst_ratio"] = worst
        within = (worst <= row.max_ratio) if row.max_ratio is not None else True
        cell["holds"] = not div and not missing and not over and bool(ratios) and within
        out.append(cell)
    return out


def _bounds(row: TargetRow) -> str:
    """A row's bounds as its heading states them."""
    parts = [f"ratio <= {row.max_ratio:.3g}"] if row.max_ratio is not None else []
    if row.max_pos_m is not None or row.max_att_rad is not None:
        pos = "-" if row.max_pos_m is None else f"{1e3 * row.max_pos_m:.3g}"
        att = "-" if row.max_att_rad is None else f"{1e3 * row.max_att_rad:.3g}"
        parts.append(f"test RMS <= {pos} mm / {att} mrad")
    if row.floor_pos_m or row.floor_att_rad:
        parts.append(f"floor {1e3 * row.floor_pos_m:.3g} mm / {1e3 * row.floor_att_rad:.3g} mrad")
    if row.max_peak_pos_m is not None:
        parts.append(f"test peak <= {1e3 * row.max_peak_pos_m:.3g} mm")
    if row.max_detections is not None:
        parts.append(f"fault detections <= {row.max_detections}")
    if row.max_wrong_detections is not None:
        parts.append(f"detections not of the fault <= {row.max_wrong_detections}")
    return "; ".join(parts)


def _mm(rs: dict, w: str, variant: str) -> str:
    """'pos / att' RMS of one variant in window w, in mm / mrad ('-' where it was not run)."""
    p, a = rs[w + "_pos"][variant], rs[w + "_att"][variant]
    if not (math.isfinite(p) or math.isfinite(a)):
        return "-"
    return f"{1e3 * p:.3g} / {1e3 * a:.3g}"


def summarize(t: Targets, out: Path, runs: list[dict[str, Any]] | None = None) -> dict[str, Path]:
    """summary.md and targets.json from results.csv alone (module docstring)."""
    runs = runs if runs is not None else plan(t)
    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cells = score(t, rows, runs)
    lines = [f"# Targets: {t.name}", ""]
    if t.description:
        lines += [t.description.strip(), ""]
    if t.role:
        lines += [f"Scene set: **{t.role}** ({ROLES[t.role]}).", ""]
    lines += [
        f"test = `{' '.join(t.test)}`, reference = `{' '.join(t.reference)}`, common: "
        f"`{' '.join(t.overrides) or '-'}`. Ratio = RMS test / RMS reference (position / "
        "attitude) per window; a claim holds where every ratio is at most its bound and no "
        "run diverged. Absolute RMS in mm / mrad (test; reference).",
        "",
    ]
    held = sum(1 for c in cells if c["holds"])
    scored = sum(1 for c in cells if c["holds"] is not None)
    lines += [f"**{held} of {scored} scene claims hold** ({len(cells) - scored} not run yet).", ""]
    for row in t.rows:
        mine = [c for c in cells if c["row"] == row.label]
        lines += [f"## {row.label} ({_bounds(row)})", ""]
        if row.note:
            lines += [row.note.strip(), ""]
        head = "| scene | worst ratio | holds | ratios (window: pos / att) | RMS test; reference |"
        lines += [head, "|---|---|---|---|---|"]
        for c in mine:
            if c["holds"] is None:
                lines.append(f"| {c['scene']} | - | not run | | |")
                continue
            rs = c["ratios"]
            wins = list(dict.fromkeys(k.rsplit("_", 1)[0] for k in rs))
            ratio_txt = "; ".join(
                f"{w}: {rs[w + '_pos']['ratio']:.2f} / {rs[w + '_att']['ratio']:.2f}" for w in wins
            ) if row.max_ratio is not None else "-"  # fmt: skip
            if row.max_detections is not None or row.max_wrong_detections is not None:
                ratio_txt += f" (detections: {c['fault_detections']:.0f})"
            abs_txt = "; ".join(
                f"{w}: {_mm(rs, w, 'test')}; {_mm(rs, w, 'reference')}"
                if row.max_ratio is not None
                else f"{w}: {_mm(rs, w, 'test')}"
                for w in wins
            )
            verdict = "yes" if c["holds"] else "**no**"
            for why in ("diverged", "missing", "over"):
                if c[why]:
                    verdict += f" ({why}: {', '.join(c[why])})"
            worst = f"{c['worst_ratio']:.2f}" if math.isfinite(c["worst_ratio"]) else "-"
            lines.append(f"| {c['scene']} | {worst} | {verdict} | {ratio_txt} | {abs_txt} |")
        lines.append("")
    paths = {
        "summary.md": write_text_atomic(out / "summary.md", "\n".join(lines)),
        "targets.json": write_json_atomic(
            out / "targets.json",
            _finite_or_none({"name": t.name, "held": held, "scored": scored, "cells": cells}),
        ),
    }
    return paths
