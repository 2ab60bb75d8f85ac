"""``coopmanip compare``: which controller rejects which disturbance best, for which team.

A grid of controllers x disturbances x teams (x seeds) runs on all local cores. Every finished
run appends one row to ``results.csv`` (flushed and fsynced), so an interrupted comparison
loses at most the runs in flight; a restart reads the table and skips finished rows. Then
``summary.md`` and ``summary.png`` are computed from the table alone.

On exact arms (the default, ``plant.realism: exact``) nothing in these runs is random (the
plant, the references and the disturbances are deterministic), so one seed is the default;
``seeds`` > 1 reruns each cell and the table keeps them apart (the rows must then agree: a
check of determinism). On arms that differ from their model (``--set plant.realism=lab``,
coopmanip.plant.realism) seed s is one set of arms: ``plant.model_error_seed = s`` and the
sensors' noise seeds 3s, 3s + 1, 3s + 2 (seed 0: the defaults).
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

from ..analysis.report import table_cell
from ..errors import ConfigError
from ..io import append_csv_row, write_text_atomic
from ..scenario.schema import load_scenario
from .resume import KEY_FIELD, clean_partials, keep_current, read_rows, run_key

W0, W1 = 4.0, 6.0  # the disturbance window of every grid cell [s]

CONTROLLERS: dict[str, list[str]] = {
    "A-base": ["controller.case=a", "controller.adaptive=false"],
    "A-adaptive": ["controller.case=a", "controller.adaptive=true"],
    "A-adaptive-noPd": [
        "controller.case=a",
        "controller.adaptive=true",
        "controller.disturbance_map=identity",
    ],
    "B-base": ["controller.case=b", "controller.adaptive=false"],
    "B-adaptive": ["controller.case=b", "controller.adaptive=true"],
    "traditional": ["controller.kind=traditional"],
    "decentralized": ["controller.kind=decentralized"],
    # followed by the allocation layer (coopmanip.control.allocation)
    "traditional+sensed": ["controller.kind=traditional", "controller.allocation=sensed"],
    "traditional+limits": ["controller.kind=traditional", "controller.allocation=limits"],
    "A-base+sensed": [
        "controller.case=a",
        "controller.adaptive=false",
        "controller.allocation=sensed",
    ],
    # the rigid-chain law (coopmanip.control.rigid_chain), with and without allocation
    "RC-base": ["controller={kind: rigid_chain, adaptive: false}"],
    "RC-adaptive": ["controller={kind: rigid_chain, adaptive: true}"],
    "RC-base+limits": ["controller={kind: rigid_chain, adaptive: false, allocation: limits}"],
    "RC-adaptive+limits": ["controller={kind: rigid_chain, adaptive: true, allocation: limits}"],
    "RC-adaptive+sensed": ["controller={kind: rigid_chain, adaptive: true, allocation: sensed}"],
}


def controller_rows() -> dict[str, list[str]]:
    """The rows compare can run: CONTROLLERS (the default grid, the saved comparison's), then
    every controller kind of the registry with its defaults under its kind's name (a new kind
    can be compared the day it is registered: ``--controllers pd``)."""
    from ..control.registry import CONTROLLER_KINDS

    rows = dict(CONTROLLERS)
    for kind in CONTROLLER_KINDS:
        rows.setdefault(kind, [f"controller.kind={kind}"])
    return rows


def _d(text: str) -> list[str]:
    return [f"disturbances=[{text}]"] if text else ["disturbances=[]"]


DISTURBANCES: dict[str, list[str]] = {
    "none": _d(""),
    "saturation": _d(
        f"{{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, "
        f"t_start_s: {W0}, t_end_s: {W1}}}"
    ),
    "joint-free": _d(
        f"{{kind: joint_failure, arm: 0, joint: 2, mode: free, t_start_s: {W0}, t_end_s: {W1}}}"
    ),
    "joint-locked": _d(
        f"{{kind: joint_failure, arm: 0, joint: 2, mode: locked, t_start_s: {W0}, t_end_s: {W1}}}"
    ),
    "torque-bias": _d(
        f"{{kind: torque_bias, arm: 0, joint: 2, bias_nm: 3.0, t_start_s: {W0}, t_end_s: {W1}}}"
    ),
    "wrench": _d(
        f"{{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: {W0}, t_end_s: {W1}}}"
    ),
    "wrench-pulsed": _d(
        f"{{kind: load_wrench, wrench_w: [5, 0, -10, 0, 0, 1], t_start_s: {W0}, "
        f"t_end_s: {W1}, pulse_period_s: 0.25, duty: 0.5}}"
    ),
    "payload+50%": _d("{kind: payload_mismatch, mass_scale: 1.5, inertia_scale: 1.5}"),
    "collision": _d(
        f"{{kind: collision, arm: 0, joint: 2, t_start_s: {W0}, t_end_s: {W1}, "
        f"direction: [0, 0, 1], depth_m: 0.01}}"
    ),
}

TEAMS = {
    "paper": "paper-nominal",
    "trio": "trio",
    "quad": "quad",
    "mixed": "mixed",
    "panda": "panda",  # 7-DoF arms (theory §14): not in the default set
    "panda-jaco2": "panda-jaco2",
    "xarm7": "xarm7",
}
# the teams whose scene has a controller of its own: reset to the default before a cell's
# (the controllers' overrides are written against the default controller, case A)
TEAM_BASE = {name: ["controller={}"] for name in ("panda", "panda-jaco2", "xarm7")}

FIELDS = [
    "team",
    "n_arms",
    "controller",
    "disturbance",
    "seed",
    "diverged",
    "diverged_at_s",
    "rms_pos_before_m",
    "rms_pos_during_m",
    "peak_pos_during_m",
    "rms_pos_late_m",
    "rms_att_before_rad",
    "rms_att_during_rad",
    "peak_att_during_rad",
    "rms_att_late_rad",
    "rms_torque_during_nm",
    "rms_internal_wrench_during",
    "alloc_share_corrected_during",
    "wall_time_s",
    "realtime_factor",
    KEY_FIELD,
]
WINDOWS = (
    f"windows={{before: {{t0: 0.0, t1: {W0}}}, during: {{t0: {W0}, t1: {W1 + 1.0}}}, "
    f"late: {{t0: {W1 + 1.0}, t1: 10.0}}, all: {{t0: 0.0, t1: 10.0}}}}"
)


def grid(
    teams: list[str], controllers: list[str], disturbances: list[str], seeds: int
) -> list[dict[str, Any]]:
    for name, table, what in (
        (teams, TEAMS, "team"),
        (controllers, controller_rows(), "controller"),
        (disturbances, DISTURBANCES, "disturbance"),
    ):
        bad = [x for x in name if x not in table]
        if bad:
            raise ConfigError(what, bad, f"known: {sorted(table)}")
    if seeds < 1:
        raise ConfigError("seeds", seeds, "at least 1")
    return [
        {"team": t, "controller": c, "disturbance": d, "seed": s}
        for t in teams
        for d in disturbances
        for c in controllers
        for s in range(seeds)
    ]


def cell_scenario(cell: dict[str, Any], overrides: tuple[str, ...] = ()) -> Any:
    """The resolved scenario of one grid cell."""
    s = int(cell["seed"])
    seeds = [
        f"plant.model_error_seed={s}",
        f"plant.torque_sensor_seed={3 * s}",
        f"plant.twist_sensor_seed={3 * s + 1}",
        f"plant.rate_sensor_seed={3 * s + 2}",
    ]
    return load_scenario(
        TEAMS[cell["team"]],
        [
            *TEAM_BASE.get(cell["team"], []),
            WINDOWS,
            *controller_rows()[cell["controller"]],
            *DISTURBANCES[cell["disturbance"]],
            *seeds,
            *overrides,
        ],
    )


def run_cell(cell: dict[str, Any], overrides: tuple[str, ...] = ()) -> dict[str, Any]:
    """One grid cell: build its scenario, run it, return its table row."""
    from .job import run_scenario

    sc = cell_scenario(cell, overrides)
    _, m = run_scenario(sc, None, figure=False)
    row: dict[str, Any] = {
        **cell,
        KEY_FIELD: f"{run_key(sc)}-{cell['seed']}",
        "n_arms": len(sc.team.arms),
        "diverged": m["diverged"],
        "diverged_at_s": m.get("diverged_at_s"),
        "wall_time_s": m["wall_time_s"],
        "realtime_factor": m["realtime_factor"],
    }
    if not m["diverged"]:
        w = m["windows"]
        row.update(
            rms_pos_before_m=w["before"]["rms_pos_error_m"],
            rms_pos_during_m=w["during"]["rms_pos_error_m"],
            peak_pos_during_m=w["during"]["peak_pos_error_m"],
            rms_pos_late_m=w["late"]["rms_pos_error_m"],
            rms_att_before_rad=w["before"]["rms_att_error_rad"],
            rms_att_during_rad=w["during"]["rms_att_error_rad"],
            peak_att_during_rad=w["during"]["peak_att_error_rad"],
            rms_att_late_rad=w["late"]["rms_att_error_rad"],
            rms_torque_during_nm=w["during"]["rms_torque_nm"],
            rms_internal_wrench_during=w["during"]["rms_internal_wrench_meas"],
            alloc_share_corrected_during=w["during"].get("alloc_share_corrected"),
        )
    return row


def read_table(path: Path) -> list[dict[str, str]]:
    """The whole rows of a comparison table (torn ones dropped: coopmanip.experiments.resume)."""
    return read_rows(path, FIELDS)[0]


def compare(
    out_dir: str | Path,
    teams: list[str],
    controllers: list[str],
    disturbances: list[str],
    seeds: int = 1,
    jobs: int = 2,
    on_done: Callable[[dict[str, Any], int, int], None] | None = None,
    overrides: tuple[str, ...] = (),
    on_discard: Callable[[int], None] | None = None,
) -> dict[str, Path]:
    """Run the grid (skipping rows already in results.csv), then summarize. ``overrides``
    (key=value) apply to every run, after the grid's own settings."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    clean_partials(out)
    table = out / "results.csv"
    cells = grid(teams, controllers, disturbances, seeds)
    # every cell validated (and keyed) before the first run; a saved row counts only under
    # its key (coopmanip.experiments.resume)
    keyed = [(c, f"{run_key(cell_scenario(c, overrides))}-{c['seed']}") for c in cells]
    done_keys, dropped = keep_current(table, FIELDS, {k for _, k in keyed})
    if dropped and on_discard:
        on_discard(dropped)
    todo = [c for c, k in keyed if k not in done_keys]
    done = len(cells) - len(todo)
    if todo:
        if jobs <= 1:
            for c in todo:
                append_csv_row(table, FIELDS, run_cell(c, overrides))
                done += 1
                if on_done:
                    on_done(c, done, len(cells))
        else:
            with ProcessPoolExecutor(max_workers=jobs) as pool:
                futs = {pool.submit(run_cell, c, overrides): c for c in todo}
                for f in as_completed(futs):
                    append_csv_row(table, FIELDS, f.result())
                    done += 1
                    if on_done:
                        on_done(futs[f], done, len(cells))
    return summarize(out)


def summarize(out: Path) -> dict[str, Path]:
    from ..analysis.figures import compare_figure

    rows = read_table(out / "results.csv")
    lines = [
        "# Comparison",
        "",
        f"RMS load position error [mm] / attitude error [mrad] over [{W0:g}, {W1 + 1:g}) s "
        "(the disturbance window and 1 s after it); `div` = diverged (not scored).",
        "",
    ]
    teams = sorted({r["team"] for r in rows}, key=lambda t: list(TEAMS).index(t))
    ctrls = [c for c in controller_rows() if any(r["controller"] == c for r in rows)]
    dists = [d for d in DISTURBANCES if any(r["disturbance"] == d for r in rows)]
    for team in teams:
        lines += [
            f"## Team: {team}",
            "",
            "| controller | " + " | ".join(dists) + " |",
            "|---" * (len(dists) + 1) + "|",
        ]
        for c in ctrls:
            cells = []
            for d in dists:
                r = table_cell(rows, team, c, d)
                if r is None:
                    cells.append("")
                elif r["diverged"] == "True":
                    cells.append("div")
                else:
                    cells.append(
                        f"{1e3 * float(r['rms_pos_during_m']):.2g} / "
                        f"{1e3 * float(r['rms_att_during_rad']):.2g}"
                    )
            lines.append(f"| {c} | " + " | ".join(cells) + " |")
        lines.append("")
    paths = {
        "table": out / "results.csv",
        "summary": write_text_atomic(out / "summary.md", "\n".join(lines) + "\n"),
    }
    if rows:
        paths["figure"] = compare_figure(rows, ctrls, dists, teams, out / "summary.png")
    return paths
