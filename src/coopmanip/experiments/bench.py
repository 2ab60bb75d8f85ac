"""``coopmanip bench``: medians and 99th percentiles of the hot paths, measured in one run.

Results (keys kept stable for other tools): ``results`` = list of {name, case, n_arms,
median_us, p99_us} (over all calls of ROUNDS interleaved rounds) with names

- ``model_update``: TeamModel.update (every quantity of theory §1-§2, the Python API);
- ``controller_step``: AdaptiveController.step (model update + law + adaptation, Python API:
  what a hardware loop calling the controller pays);
- ``controller_step_compiled``: the same step inside the compiled loop (three Pinocchio calls
  and one compiled call, coopmanip.sim.compiled.CompiledLoop.controller_step);
- ``plant_step``: one bare mj_step of the scene (the floor no closed loop beats);

and top-level ``realtime_factor`` and ``closed_loop_over_plant`` for the paper scenario end to
end (compiled loop, full logging; median of ``repeats`` runs after a warm-up run), with the
Python loop's figure beside it (``realtime_factor_python_loop``), the same scene with the
sensed allocation (``realtime_factor_allocation``), with the rigid-chain law
(``realtime_factor_rigid_chain``), on ``lab`` arms and sensors (``realtime_factor_lab``,
coopmanip.plant.realism) and with the rigid-chain law and the observed allocation, the fault
estimator without torque sensors (``realtime_factor_observed``) and the fused allocation
(``realtime_factor_fused``), the panda scene (two 7-DoF arms, the rigid-chain law and the
sensed allocation: ``realtime_factor_panda``), and the compiled loop's
real-time factor per team size (``closed_loop_by_n``). Timing is wall-clock (perf_counter_ns)
per call after a warm-up; machines are shared, so compare numbers from one run, not across
runs.
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..control.framework import AdaptiveController
from ..control.reference import Sinusoid
from ..model.arms import builtin_arm
from ..model.ik import solve_initial_configuration
from ..model.scenes import paper_load, ring_team
from ..model.team import TeamModel
from ..plant.base import PlantInput
from ..plant.mujoco_plant import MujocoPlant
from ..provenance import dependency_versions
from ..sim.compiled import CompiledLoop


def _cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _stats(samples_ns: list[int]) -> tuple[float, float]:
    a = np.asarray(samples_ns, float) / 1e3
    return float(np.median(a)), float(np.percentile(a, 99))


ROUNDS = 5


def _time_interleaved(
    benches: list[tuple[dict[str, Any], Any]], reps: int, warmup: int
) -> list[dict[str, Any]]:
    """Time each (row, fn) for ``reps`` calls in ROUNDS rounds that take turns, so that a
    burst of load from elsewhere on this shared machine hits every benchmark a little rather
    than one of them entirely; median and p99 over all the calls."""
    samples: list[list[int]] = [[] for _ in benches]
    for _, fn in benches:
        for _ in range(warmup):
            fn()
    per_round = max(1, reps // ROUNDS)
    for _ in range(ROUNDS):
        for b, (_, fn) in enumerate(benches):
            out = samples[b]
            for _ in range(per_round):
                t0 = time.perf_counter_ns()
                fn()
                out.append(time.perf_counter_ns() - t0)
    rows = []
    for (row, _), out in zip(benches, samples, strict=True):
        med, p99 = _stats(out)
        rows.append({**row, "median_us": med, "p99_us": p99})
    return rows


def _team(n: int) -> tuple[TeamModel, np.ndarray]:
    j = builtin_arm("jaco2")
    tm = TeamModel(ring_team([j] * n, paper_load()))
    return tm, solve_initial_configuration(tm, seeds=2).q


def _bench_team(
    tm: TeamModel, plant: MujocoPlant, ref: Sinusoid, s: Any, n: int, reps: int, warmup: int
) -> list[dict[str, Any]]:
    def row(name: str, case: str | None) -> dict[str, Any]:
        return {"name": name, "case": case, "n_arms": n}

    benches: list[tuple[dict[str, Any], Any]] = [(row("model_update", None), lambda: tm.update(s))]
    for case in ("a", "b"):
        c = AdaptiveController(tm, case, ref, adaptive=True)
        clock = [0.0]

        def step(c: AdaptiveController = c, clock: list[float] = clock) -> None:
            c.step(s, clock[0], 0.001)
            clock[0] += 0.001

        benches.append((row("controller_step", case), step))
    for case in ("a", "b"):
        loop = CompiledLoop(plant, AdaptiveController(tm, case, ref, adaptive=True), 1, 0.001)
        benches.append(
            (row("controller_step_compiled", case), lambda lp=loop: lp.controller_step(0))
        )
    u = PlantInput(tm.update(s).b_R)
    benches.append((row("plant_step", None), lambda: plant.step(u)))
    return _time_interleaved(benches, reps, warmup)


def agents_figures(duration_s: float = 10.0) -> dict[str, Any]:
    """The paper's scene run as agents (``coopmanip agents``: the plant server and two agents,
    three processes over zenoh on loopback) beside the same run in-process, in one sitting:
    lockstep's realtime factor (periods per wall second of the plant's loop; its processes'
    start not counted), each agent's update median and p99 beside the in-process compiled
    loop's time per period, and realtime's missed periods and state-to-command latency. A
    process is started for each (the agents live above this layer: no import)."""
    import json
    import subprocess
    import sys
    import tempfile

    from ..scenario.schema import dump_scenario

    sc = _paper(duration_s)
    out: dict[str, Any] = {}
    with tempfile.TemporaryDirectory(prefix="coopmanip-bench-agents-") as tmp:
        scen = f"{tmp}/paper.yaml"  # (the scene as the in-process runs below have it)
        with open(scen, "w") as f:
            f.write(dump_scenario(sc))
        for timing in ("lockstep", "realtime"):
            d = f"{tmp}/{timing}"
            cmd = [sys.executable, "-m", "coopmanip.cli", "agents", scen]
            r = subprocess.run(
                [*cmd, "--timing", timing, "--out", d], capture_output=True, text=True
            )
            if r.returncode not in (0, 5):  # (realtime on a slow machine may stop the team)
                raise RuntimeError(f"coopmanip agents --timing {timing}: {r.stderr.strip()}")
            with open(f"{d}/metrics.json") as f:
                a = json.load(f)["agents"]
            net = a["network"]
            ups = [x for x in a["agents"] if x.get("update_p50_us") is not None]
            if timing == "lockstep":
                out["realtime_factor_agents"] = a["realtime_factor_loop"]
                out["agents_update_p50_us"] = float(np.median([x["update_p50_us"] for x in ups]))
                out["agents_update_p99_us"] = float(max(x["update_p99_us"] for x in ups))
                out["agents_lockstep_latency_p50_us"] = net["command_latency_p50_us"]
                out["agents_lockstep_latency_p99_us"] = net["command_latency_p99_us"]
                out["agents_bytes_per_period"] = [x["sent_bytes_per_period"] for x in ups]
            else:
                out["agents_latency_p50_us"] = net["command_latency_p50_us"]
                out["agents_latency_p99_us"] = net["command_latency_p99_us"]
                out["agents_missed_periods"] = sum(net["missed_periods"].values())
                out["agents_realtime_periods"] = net["periods"]
                out["agents_realtime_team_stopped"] = r.returncode == 5
    w, n, _ = _timed_run(sc, "compiled")
    out["agents_in_process_realtime_factor"] = n * sc.control_period_s / w
    out["agents_in_process_us_per_period"] = w / n * 1e6
    wp, npy, _ = _timed_run(sc, "python")
    out["agents_in_process_python_realtime_factor"] = npy * sc.control_period_s / wp
    return out


def run_benchmarks(
    arms: tuple[int, ...] = (2, 3, 4, 8),
    reps: int = 2000,
    warmup: int = 200,
    closed_loop_s: float = 10.0,
    repeats: int = 3,
    by_n_s: float = 2.0,
) -> dict[str, Any]:
    results: list[dict[str, Any]] = []
    for n in arms:
        tm, q0 = _team(n)
        plant = MujocoPlant(tm, q0)
        ref = Sinusoid.create(plant.measure().x_L, [0.05] * 3 + [0.1] * 3, 5.0, 0.0, 1.0)
        # a moving state: step the plant a little under gravity hold
        for _ in range(50):
            s = plant.measure()
            q = tm.update(s)
            plant.step(PlantInput(q.b_R + q.J.T @ q.G_pinv @ q.b_L))
        s = plant.measure()
        results += _bench_team(tm, plant, ref, s, n, reps, warmup)
    closed = closed_loop_paper(closed_loop_s, repeats)
    closed.update(agents_figures(closed_loop_s))
    closed["closed_loop_by_n"] = [
        {"n_arms": n, "scenario": name, "realtime_factor": closed_loop_rtf(name, by_n_s, repeats)}
        for n, name in ((2, "paper-nominal"), (3, "trio"), (4, "quad"))
    ]
    return {
        "machine": {
            "cpu": _cpu_model(),
            "cores": os.cpu_count(),
            "python": platform.python_version(),
            "platform": platform.platform(),
        },
        "versions": dependency_versions(),
        "reps": reps,
        "warmup": warmup,
        "results": results,
        **closed,
    }


def _paper(duration_s: float, scene: str = "paper") -> Any:
    """The scene (the paper's, or another with one fault over [4, 6) s) shortened to
    duration_s, its fault moved into it; an allocation layer that learns its sensors
    calibrates before it (the default 0.5 s for 10-s runs; the field is refused without one)."""
    from ..control.allocation.settings import APPLIES_TO
    from ..scenario.schema import load_scenario

    start = min(4.0, duration_s / 2)
    over = [
        f"duration_s={duration_s}",
        "windows={}",
        f"disturbances.0.t_end_s={min(6.0, duration_s)}",
        f"disturbances.0.t_start_s={start}",
    ]
    if (
        getattr(load_scenario(scene).controller, "allocation", "none")
        in APPLIES_TO["allocation_calibration_s"]
    ):
        over.append(f"controller.allocation_calibration_s={min(0.5, start)}")
    return load_scenario(scene, over)


def _with_controller(sc: Any, controller: dict[str, Any], **plant: Any) -> Any:
    """sc with another controller block and plant fields set (validated)."""
    from ..scenario.schema import parse_scenario

    data = sc.model_dump(mode="json")
    data["controller"] = controller
    data["plant"].update(plant)
    return parse_scenario(data, "bench")


def _on_lab_arms(sc: Any) -> Any:
    """sc on the ``lab`` profile's arms and sensors (coopmanip.plant.realism)."""
    return sc.model_copy(update={"plant": sc.plant.model_copy(update={"realism": "lab"})})


def load_scenario_copy(sc: Any, allocation: str) -> Any:
    """sc with the controller's allocation layer set, its calibration ending before the
    first disturbance (as _paper's; validated)."""
    from ..control.allocation.settings import APPLIES_TO
    from ..scenario.schema import parse_scenario

    data = sc.model_dump(mode="json")
    data["controller"]["allocation"] = allocation
    if sc.disturbances and allocation in APPLIES_TO["allocation_calibration_s"]:
        start = getattr(sc.disturbances[0], "t_start_s", 0.5)
        data["controller"]["allocation_calibration_s"] = min(0.5, start)
    return parse_scenario(data, "bench")


def _timed_run(sc: Any, loop: str) -> tuple[float, int, bool]:
    """(wall seconds of the loop alone, control steps, diverged) of one run of sc."""
    from .job import run_scenario

    log, m = run_scenario(sc.model_copy(update={"loop": loop}), None, figure=False)
    return float(m["wall_time_s"]), len(log["t"]), bool(m["diverged"])


def closed_loop_rtf(name: str, duration_s: float, repeats: int = 3) -> float:
    """Real-time factor of a built-in scenario (compiled loop): the median of ``repeats``
    runs after a warm-up run."""
    from ..scenario.schema import load_scenario

    sc = load_scenario(name, [f"duration_s={duration_s}", "windows={}"])
    _timed_run(load_scenario(name, ["duration_s=0.2", "windows={}"]), "compiled")
    rtf = []
    for _ in range(max(1, repeats)):
        wall, steps, _ = _timed_run(sc, "compiled")
        rtf.append(steps * sc.control_period_s / wall)
    return float(np.median(rtf))


def closed_loop_paper(duration_s: float = 10.0, repeats: int = 3) -> dict[str, Any]:
    """The paper scenario (case A, adaptive, the saturation) end to end, full logging, on the
    MuJoCo plant: the compiled loop (median of ``repeats`` runs after a warm-up run) and the
    Python loop (one run), against the same number of bare MuJoCo steps."""
    from ..sim.build import build

    sc = _paper(duration_s)
    variants: dict[str, Callable[[Any], Any]] = {
        "": lambda x: x,
        # the same with the sensed allocation layer: the QP runs at every step of the saturation
        "allocation": lambda x: load_scenario_copy(x, "sensed"),
        # the rigid-chain adaptive law (coopmanip.control.rigid_chain) in its place
        "rigid_chain": lambda x: _with_controller(x, {"kind": "rigid_chain"}),
        # lab arms (coopmanip.plant.realism): friction, lag, delay, sensors through copies
        "lab": _on_lab_arms,
        # the rigid-chain law with the observed allocation (the fault estimator, theory §13);
        # its calibration (0.5 s) ends before the saturation (short runs move it earlier)
        "observed": lambda x: _with_controller(
            x,
            {
                "kind": "rigid_chain",
                "allocation": "observed",
                "allocation_calibration_s": min(0.5, x.disturbances[0].t_start_s),
            },
        ),
        # and the fused allocation (the same, and the joint residual on wrist sensors)
        "fused": lambda x: _with_controller(
            x,
            {
                "kind": "rigid_chain",
                "allocation": "fused",
                "allocation_calibration_s": min(0.5, x.disturbances[0].t_start_s),
            },
            wrist_force_torque=True,
        ),
        # two 7-DoF Pandas (the panda scene: the rigid-chain law, the sensed allocation, its
        # saturation over the same times), redundancy's cost: (13a), the posture task and
        # the null-space torques in the QP
        "panda": lambda x: _paper(x.duration_s, "panda"),
    }
    for make in variants.values():  # warm-up: numba's cache, allocator, branch history
        _timed_run(make(_paper(0.5)), "compiled")
    walls: dict[str, list[float]] = {k: [] for k in variants}
    nsteps: dict[str, int] = {}
    diverged = False
    for _ in range(max(1, repeats)):  # interleaved, so that a slow spell hits all alike
        for key, make in variants.items():
            w, n, div = _timed_run(make(sc), "compiled")
            walls[key].append(w)
            nsteps[key] = n
            diverged |= div
    med = {k: float(np.median(v)) for k, v in walls.items()}
    wall, steps = med[""], nsteps[""]
    wall_py, steps_py, _ = _timed_run(sc, "python")
    # the floor: the same number of bare MuJoCo steps from the same start
    b2 = build(sc)
    u = PlantInput(np.zeros(b2.team.N))
    t1 = time.perf_counter()
    for _ in range(steps):
        b2.plant.step(u, 1)
        if b2.plant.time_s > 0.5:  # keep it from falling for ever: hold still
            b2.plant.reset()
    bare = time.perf_counter() - t1
    return {
        "realtime_factor": steps * sc.control_period_s / wall,
        "closed_loop_over_plant": wall / bare,
        "realtime_factor_python_loop": steps_py * sc.control_period_s / wall_py,
        **{f"realtime_factor_{k}": nsteps[k] * sc.control_period_s / med[k] for k in variants if k},
        "closed_loop": {
            "simulated_s": steps * sc.control_period_s,
            "wall_s": wall,
            "wall_s_runs": walls[""],
            **{f"wall_s_runs_{k}": walls[k] for k in variants if k},
            "us_per_control_step": wall / steps * 1e6,
            "us_per_control_step_python_loop": wall_py / steps_py * 1e6,
            "us_per_bare_plant_step": bare / steps * 1e6,
            "diverged": diverged,
        },
    }


def format_table(res: dict[str, Any]) -> str:
    lines = ["| name | case | n | median [us] | p99 [us] |", "|---|---|---|---|---|"]
    for r in res["results"]:
        lines.append(
            f"| {r['name']} | {r['case'] or '-'} | {r['n_arms']} | "
            f"{r['median_us']:.1f} | {r['p99_us']:.1f} |"
        )
    cl = res["closed_loop"]
    lines.append("")
    lines.append(
        f"paper scenario, case A adaptive, 1 kHz, full logging: real-time factor "
        f"{res['realtime_factor']:.1f} (compiled loop; Python loop "
        f"{res['realtime_factor_python_loop']:.1f}), {cl['us_per_control_step']:.0f} us per "
        f"control step vs {cl['us_per_bare_plant_step']:.0f} us per bare MuJoCo step "
        f"(ratio {res['closed_loop_over_plant']:.1f}); with the sensed allocation layer "
        f"{res['realtime_factor_allocation']:.1f}; the rigid-chain adaptive law "
        f"{res['realtime_factor_rigid_chain']:.1f}; on lab arms (plant.realism=lab) "
        f"{res['realtime_factor_lab']:.1f}; the rigid-chain law with the observed allocation "
        f"{res['realtime_factor_observed']:.1f}, with the fused one "
        f"{res['realtime_factor_fused']:.1f}; two 7-DoF Pandas (the panda scene) "
        f"{res['realtime_factor_panda']:.1f}"
    )
    by_n = ", ".join(
        f"n={r['n_arms']}: {r['realtime_factor']:.1f}" for r in res.get("closed_loop_by_n", [])
    )
    if by_n:
        lines.append(f"real-time factor by team size: {by_n}")
    if "realtime_factor_agents" in res:
        lines.append(
            f"as agents (3 processes, zenoh on loopback): lockstep real-time factor "
            f"{res['realtime_factor_agents']:.2f} (in-process: compiled "
            f"{res['agents_in_process_realtime_factor']:.1f}, Python "
            f"{res['agents_in_process_python_realtime_factor']:.2f}); an agent's update "
            f"{res['agents_update_p50_us']:.0f} us median, {res['agents_update_p99_us']:.0f} "
            f"p99; realtime: {res['agents_missed_periods']} of "
            f"{res['agents_realtime_periods']} periods missed, state-to-command latency "
            f"{res['agents_latency_p50_us']:.0f} us median, {res['agents_latency_p99_us']:.0f} p99"
        )
    return "\n".join(lines)
