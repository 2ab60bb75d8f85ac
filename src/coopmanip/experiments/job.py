"""One scenario run with its outputs: log.npz, scenario.yaml, metrics.json and run.png."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..analysis.metrics import FAULT_SIGN, fault_detections, fault_diagnosis, window_metrics
from ..disturbances import OnJoint
from ..io import write_json_atomic, write_text_atomic
from ..provenance import dependency_versions
from ..runlog import RunLog
from ..scenario.schema import Scenario, dump_scenario
from ..sim.build import build
from ..sim.runner import run_closed_loop
from .resume import code_version, run_key

LOG_NAME, METRICS_NAME, SCENARIO_NAME, FIGURE_NAME = (
    "log.npz",
    "metrics.json",
    "scenario.yaml",
    "run.png",
)


def default_windows(sc: Scenario) -> dict[str, tuple[float, float]]:
    if sc.windows:
        return {k: (w.t0, w.t1) for k, w in sc.windows.items()}
    return {"all": (0.0, sc.duration_s)}


#: a reference that moves the load at least this far [m] / turns it this much [rad] ...
STALL_MIN_PATH = (0.02, 0.05)
#: ... along which the load moves less than this share of it: a stalled plant
STALL_SHARE = 0.1


def stalled(log: RunLog) -> dict[str, Any] | None:
    """The path of the load and of its reference (position [m] or attitude [rad], ``unit``)
    when the load did not follow a
    reference that moved (less than STALL_SHARE of its path), else None: a frozen plant is not
    a run that tracks (its error is the reference's own motion, not the controller's)."""
    x, xr = log["x_L"], log["x_r"]
    if len(x) < 2:
        return None
    for sl, floor, unit in ((slice(0, 3), STALL_MIN_PATH[0], "m"),
                            (slice(3, 6), STALL_MIN_PATH[1], "rad")):  # fmt: skip
        ref = float(np.linalg.norm(np.diff(xr[:, sl], axis=0), axis=1).sum())
        load = float(np.linalg.norm(np.diff(x[:, sl], axis=0), axis=1).sum())
        if ref >= floor and load < STALL_SHARE * ref:
            return {"load_path": load, "reference_path": ref, "unit": unit}
    return None


def metrics_from_log(log: RunLog, sc: Scenario) -> dict[str, Any]:
    meta = log.meta
    out: dict[str, Any] = {
        "scenario": sc.name,
        "controller": sc.controller.kind,
        "case": getattr(sc.controller, "case", None),
        "adaptive": getattr(sc.controller, "adaptive", None),
        "plant": sc.plant.kind,
        "diverged": bool(meta.get("diverged", False)),
        "gamma_d_reading": getattr(sc.controller, "gamma_d_reading", None),
        "feedforward": getattr(sc.controller, "feedforward", None),
        "wall_time_s": meta.get("wall_time_s"),
        "realtime_factor": meta.get("realtime_factor"),
        "loop": meta.get("loop"),
        "realism": meta.get("realism"),
        # the allocation layer's detection events (coopmanip.analysis.metrics.fault_detections)
        "fault_detections": fault_detections(log),
    }
    # how the detection did against the run's joint fault (coopmanip.analysis.metrics)
    starts = list(meta.get("arm_starts", [0]))
    faults: list[tuple[str, int, float, float]] = [
        (str(d.kind), starts[d.arm] + d.joint, d.t_start_s, d.t_end_s)
        for d in sc.disturbances
        if isinstance(d, OnJoint) and d.kind in FAULT_SIGN and d.arm < len(starts)
    ]
    out["fault_diagnosis"] = fault_diagnosis(log, out["fault_detections"], faults)
    stopped = meta.get("team_stopped")
    stall = stalled(log)
    if stall and not out["diverged"]:
        # arms that cannot move (a friction or a lock beyond what the controller can drive):
        # not tracking, so not scored; a diverged run in every table
        out.update(diverged=True, diverged_at_s=float(log["t"][-1]), stalled=stall,
                   diverged_where=f"the plant stalled: the load moved {stall['load_path']:.3g} "
                   f"{stall['unit']} along a reference of {stall['reference_path']:.3g} "
                   f"{stall['unit']}")  # fmt: skip
    if stopped:
        # the team stopped on a lost agent (coopmanip.agents): held, not tracking; not scored
        out.update(team_stopped=stopped, windows={})
    elif out["diverged"]:
        out.update(
            diverged_at_s=meta.get("diverged_at_s"),
            diverged_where=meta.get("diverged_where"),
            windows={},
        )  # a diverged run is never scored
    else:
        out["windows"] = window_metrics(log, default_windows(sc))
    return out


def _plant_load_mass(b: Any) -> float:
    """The payload the plant actually simulates (differs from the model's under a mismatch)."""
    plant = b.plant
    if hasattr(plant, "load_body"):
        return float(plant.model.body_mass[plant.load_body])
    return float(plant.team.mass_kg)


def _plant_realism(plant: Any) -> dict[str, Any]:
    """What the run log records of the plant's realism (coopmanip.plant.realism): the resolved
    values and the drawn errors (the plant's truth, for analysis; no controller reads it)."""
    r = getattr(plant, "realism", None)
    if r is None:
        return {}
    return {
        "realism": plant.settings.realism,
        "realism_values": r.as_dict(),
        "model_error": plant.model_error.summary(),
    }


def run_scenario(
    sc: Scenario,
    out_dir: str | Path | None = None,
    progress: Callable[[float], None] | None = None,
    figure: bool = True,
) -> tuple[RunLog, dict[str, Any]]:
    """Build and run ``sc``; write its outputs into out_dir (each file atomically), metrics.json
    last, so that a folder with a metrics.json holds a finished run."""
    b = build(sc)
    t0 = time.perf_counter()
    log = run_closed_loop(
        b.plant,
        b.controller,
        sc.duration_s,
        sc.control_period_s,
        b.disturbances,
        progress=progress,
        stop_on_divergence=False,
        loop=sc.loop,
    )
    wall = time.perf_counter() - t0
    return finish_run(log, b, sc, out_dir, wall, figure)


def finish_run(
    log: RunLog,
    b: Any,
    sc: Scenario,
    out_dir: str | Path | None,
    wall: float,
    figure: bool,
    extra: dict[str, Any] | None = None,
) -> tuple[RunLog, dict[str, Any]]:
    """A run's log meta, metrics and outputs (run_scenario's, and coopmanip.agents' for a team
    run as agents, whose figures come in ``extra``), from its log, its built objects and its
    wall time [s]."""
    sat = [
        (d.index(b.team), d.limit_nm, d.t_start_s, d.t_end_s)
        for d in b.disturbances
        if d.kind == "torque_saturation"
    ]
    windows = [(d.kind, d.t_start_s, d.t_end_s) for d in b.disturbances if np.isfinite(d.t_end_s)]
    log.meta.update(
        scenario=sc.name,
        controller=sc.controller.kind,
        case=getattr(sc.controller, "case", None),
        adaptive=getattr(sc.controller, "adaptive", None),
        plant=sc.plant.kind,
        gamma_d_reading=getattr(sc.controller, "gamma_d_reading", None),
        r_b=b.team.r_b.tolist(),
        n_arms=b.team.n,
        n_joints=b.team.N,
        saturations=sat,
        arm_starts=[sl.start for sl in b.team.arm_slices],
        disturbance_windows=windows,
        controller_name=b.controller.name,
        allocation=getattr(sc.controller, "allocation", "none"),
        estimate_groups=[list(g) for g in b.controller.estimate_groups()],
        fault_joints=[d.index(b.team) for d in b.disturbances if hasattr(d, "index")],
        plant_load_mass_kg=_plant_load_mass(b),
        wall_time_s=wall,
        realtime_factor=(len(log["t"]) * sc.control_period_s) / wall,
        sigma_min_initial=b.ik.sigma_min.tolist(),
        joint_limit_margin_initial_rad=b.ik.limit_margin_rad,
        joint_limit_margin_path_rad=b.ik.path_margin_rad,
        joint_limit_margin_path_joint=b.ik.path_margin_joint,
        joint_limit_margin_path_time_s=b.ik.path_margin_time_s,
        torque_limits=b.team.torque_limits.tolist(),
        **_plant_realism(b.plant),
    )
    metrics = metrics_from_log(log, sc)
    metrics["run_key"] = run_key(sc)
    metrics["code_version"] = code_version()  # (what the key hashes besides the scenario)
    metrics["versions"] = dependency_versions()
    metrics.update(extra or {})
    if out_dir is not None:
        out = Path(out_dir)
        log.save(out / LOG_NAME)
        write_text_atomic(out / SCENARIO_NAME, dump_scenario(sc))
        if figure:
            from ..analysis.figures import run_figure

            run_figure(log, out / FIGURE_NAME)
        write_json_atomic(out / METRICS_NAME, metrics)
    return log, metrics


def finished(out_dir: str | Path, sc: Scenario | None = None) -> bool:
    """Whether out_dir holds a finished run (its metrics.json, written last), and, given the
    scenario asked for, a run of that scenario under this code (its run key,
    coopmanip.experiments.resume): a run under other settings is not finished."""
    import json

    f = Path(out_dir) / METRICS_NAME
    if not f.is_file():
        return False
    if sc is None:
        return True
    try:
        saved = json.loads(f.read_text()).get("run_key")
    except (OSError, ValueError, AttributeError):
        return False
    return bool(saved == run_key(sc))
