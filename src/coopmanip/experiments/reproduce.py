"""``coopmanip reproduce``: the paper's Section IV from one command.

Runs the four configurations of Fig. 3 (case A and B, base and adaptive) on the saturated
scenario and on the nominal one, each adaptive run under both readings of Gamma_d (theory
§9), in parallel; every run writes its own folder, and finished runs (a metrics.json)
are kept and skipped on a restart. Then claims.json, fig3.png and REPORT.md are computed from
the saved outputs only (``coopmanip reproduce --report-only`` redoes just that).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from ..analysis.claims import evaluate_claims
from ..analysis.metrics import ERROR_SERIES
from ..analysis.report import render_report
from ..analysis.runfolder import METRICS, read_run
from ..errors import IncompleteError
from ..io import write_json_atomic, write_text_atomic
from ..saved import read_json
from ..scenario.schema import Scenario, load_scenario
from .job import METRICS_NAME, finished, run_scenario
from .resume import clean_partials, run_key

SCENARIOS = ("paper", "paper-nominal")
MODES = {  # folder suffix: (adaptive, reading of Gamma_d, allocation)
    "base": (False, "literal", "none"),
    "adaptive": (True, "literal", "none"),
    "adaptive-inverse": (True, "inverse", "none"),
    # the paper's law followed by the sensed allocation (coopmanip.control.allocation): the
    # saturated scene only (claims_with_allocation)
    "base-sensed": (False, "literal", "sensed"),
    "adaptive-sensed": (True, "literal", "sensed"),
}


def run_matrix(
    overrides: tuple[str, ...] = (),
    scenarios: tuple[str, str] = SCENARIOS,
    saturated_overrides: tuple[str, ...] = (),
) -> list[tuple[str, Scenario]]:
    """(folder, scenario) of every run. ``scenarios`` = (saturated, nominal): built-in names or
    YAML paths; their folders are always "paper" and "paper-nominal"."""
    out = []
    for folder, scen in zip(SCENARIOS, scenarios, strict=True):
        for case in ("a", "b"):
            for mode, (adaptive, reading, allocation) in MODES.items():
                if allocation != "none" and folder != "paper":
                    continue
                extra = saturated_overrides if folder == "paper" else ()
                sc = load_scenario(
                    scen,
                    (
                        *overrides,
                        *extra,
                        f"controller.case={case}",
                        f"controller.adaptive={str(adaptive).lower()}",
                        f"controller.gamma_d_reading={reading}",
                        f"controller.allocation={allocation}",
                    ),
                )
                out.append((f"{folder}/{case}-{mode}", sc))
    return out


def _one(args: tuple[Scenario, str]) -> str:
    sc, out = args
    run_scenario(sc, out)
    return out


def reproduce(
    out_dir: str | Path,
    jobs: int = 2,
    overrides: tuple[str, ...] = (),
    force: bool = False,
    report_only: bool = False,
    on_done: Callable[[str, int, int], None] | None = None,
    scenarios: tuple[str, str] = SCENARIOS,
    saturated_overrides: tuple[str, ...] = (),
) -> dict[str, Path]:
    out = Path(out_dir)
    matrix = run_matrix(overrides, scenarios, saturated_overrides)
    clean_partials(out)
    # a run folder counts as done only for the scenario asked for now (its run key): one run
    # under other settings is rerun, never reported as new (coopmanip.experiments.resume)
    todo = [(sc, str(out / key)) for key, sc in matrix if force or not finished(out / key, sc)]
    if not report_only and todo:
        done = len(matrix) - len(todo)
        if jobs <= 1:
            for item in todo:
                _one(item)
                done += 1
                if on_done:
                    on_done(item[1], done, len(matrix))
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futs = [pool.submit(_one, item) for item in todo]
                for f in as_completed(futs):
                    path = f.result()
                    done += 1
                    if on_done:
                        on_done(path, done, len(matrix))
    return summarize(out, matrix)


#: what fig3 draws of each log (beside error_series's)
FIG3_SERIES = (*ERROR_SERIES, "u_hat", "tau_cmd")


def _current(m: dict[str, Any] | None, sc: Scenario) -> dict[str, Any] | None:
    return m if m is not None and m.get("run_key") == run_key(sc) else None


def _metrics(path: Path) -> dict[str, Any] | None:
    f = path / METRICS_NAME
    return read_json(f, METRICS, "a reproduction run's metrics") if f.is_file() else None


def summarize(out: Path, matrix: list[tuple[str, Scenario]] | None = None) -> dict[str, Path]:
    from ..analysis.figures import fig3

    matrix = matrix or run_matrix()
    # a saved run under other settings or other code is not this reproduction's
    metrics = {key: _current(_metrics(out / key), sc) for key, sc in matrix}
    if not any(metrics.values()):
        raise IncompleteError(
            f"{out}: no finished run of this reproduction to report on (run it without "
            "--report-only first)"
        )
    sat_sc = dict(matrix)["paper/a-base"]
    claims: dict[str, Any] = {"gamma_d_reading": "literal"}
    for reading, suffix in (("literal", "adaptive"), ("inverse", "adaptive-inverse")):
        runs = {f"{c}-base": metrics[f"paper/{c}-base"] for c in "ab"}
        runs.update({f"{c}-adaptive": metrics[f"paper/{c}-{suffix}"] for c in "ab"})
        key = "claims" if reading == "literal" else "claims_inverse"
        claims[key] = evaluate_claims(runs)
    claims["claims_with_allocation"] = evaluate_claims(
        {
            f"{c}-{m}": metrics.get(f"paper/{c}-{m}-sensed")
            for c in "ab"
            for m in ("base", "adaptive")
        }
    )
    claims["gamma_d_effect"] = _gamma_d_effect(metrics)
    claims["saturation"] = _saturation_facts(out, sat_sc)
    paths = {"claims": write_json_atomic(out / "claims.json", claims)}
    for reading, suffix in (("literal", "adaptive"), ("inverse", "adaptive-inverse")):
        logs = {}
        for c in "ab":
            for mode, key in (("base", f"paper/{c}-base"), ("adaptive", f"paper/{c}-{suffix}")):
                if (out / key / "log.npz").is_file():
                    logs[f"{c}-{mode}"] = read_run(out / key, FIG3_SERIES, "fig3").log
        name = "fig3.png" if reading == "literal" else "fig3-inverse.png"
        if logs:
            paths[name] = fig3(logs, out / name)
    paths["report"] = write_text_atomic(out / "REPORT.md", render_report(metrics, claims, matrix))
    return paths


def _gamma_d_effect(metrics: dict[str, Any]) -> dict[str, Any]:
    """How much the adaptive law changes the run, per reading: RMS during [4,7) adaptive/base."""
    out: dict[str, Any] = {}
    for reading, suffix in (("literal", "adaptive"), ("inverse", "adaptive-inverse")):
        for c in "ab":
            b, a = metrics.get(f"paper/{c}-base"), metrics.get(f"paper/{c}-{suffix}")
            entry: dict[str, Any] = {}
            if b and a and not b["diverged"] and not a["diverged"]:
                for q in ("pos", "att"):
                    k = f"rms_{q}_error_{'m' if q == 'pos' else 'rad'}"
                    entry[f"{q}_during_ratio"] = (
                        a["windows"]["during"][k] / b["windows"]["during"][k]
                    )
            else:
                entry["diverged"] = bool(a and a["diverged"]) or bool(b and b["diverged"])
            out[f"{reading}/{c}"] = entry
    return out


def _saturation_facts(out: Path, sc: Scenario) -> dict[str, Any]:
    import numpy as np

    if not sc.disturbances:
        return {}
    d: Any = sc.disturbances[0]
    facts: dict[str, Any] = {"limit_nm": d.limit_nm, "window_s": [d.t_start_s, d.t_end_s]}
    for c in "ab":
        f = out / f"paper-nominal/{c}-base/log.npz"
        if not f.is_file():
            continue
        log = read_run(f.parent, ("t", "tau_cmd"), "the saturation facts").log
        k = log.meta["arm_starts"][d.arm] + d.joint  # the saturated joint, in gamma
        t = log["t"]
        m = (t >= d.t_start_s) & (t < d.t_end_s)
        demand = np.abs(log["tau_cmd"][m, k])
        facts[f"undisturbed_demand_case_{c}_nm"] = {
            "min": float(demand.min()),
            "max": float(demand.max()),
            "mean": float(demand.mean()),
            "limit_below_min_percent": float(100 * (1 - d.limit_nm / demand.min())),
        }
    return facts
