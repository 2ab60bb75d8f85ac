"""The closed loop: a controller and a plant at a fixed control period, disturbances on the
plant side, everything the analysis needs logged into preallocated arrays.

Per control step k (t_k = k T_c): measure -> controller.step -> disturbances -> plant.step for
T_c / dt physics steps (zero-order hold) -> log. The control period must be a whole multiple of
the physics step.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ..control.base import Controller
from ..errors import ConfigError, DivergenceError
from ..geometry import Array
from ..model.team import TeamQuantities, TeamState
from ..plant.base import Plant, PlantInput
from ..runlog import RunLog
from .compiled import run_compiled, unsupported
from .loop import (
    ESTIMATE_BOUND,
    LOOPS,
    controller_divergence,
    log_shapes,
    run_meta,
    substeps,
)


def _check_controller(t: float, u_c: Array, du: Array) -> None:
    peak = float(np.abs(u_c).max())
    if not (peak <= ESTIMATE_BOUND and math.isfinite(float(du.sum()))):  # NaN fails both
        finite = np.isfinite(u_c).all() and np.isfinite(du).all()
        raise controller_divergence(t, 2 if finite else 1, peak)


def run_closed_loop(
    plant: Plant,
    controller: Controller,
    t_end_s: float,
    control_period_s: float,
    disturbances: Sequence[Any] = (),
    *,
    progress: Callable[[float], None] | None = None,
    stop_on_divergence: bool = True,
    loop: str = "auto",
) -> RunLog:
    """Run the loop for t in [0, t_end_s). Raises DivergenceError, unless stop_on_divergence is
    False, in which case the log is truncated at the failure and ``meta['diverged']`` is set.

    loop: "python" runs the loop below (any plant, controller and disturbance); "compiled"
    runs :func:`coopmanip.sim.compiled.run_compiled` (any controller with a compiled law, with
    or without the allocation layer, on the MuJoCo plant: the same logs to rounding, several
    times faster) and raises ConfigError naming what it does not support; "auto" (default)
    takes the compiled loop where it applies.
    ``meta['loop']`` says which one ran."""
    if not (np.isfinite(t_end_s) and t_end_s > 0):
        raise ConfigError("t_end_s", t_end_s, "a positive duration [s]")
    if loop not in LOOPS:
        raise ConfigError("loop", loop, f"one of {LOOPS}")
    nsub = substeps(control_period_s, plant.timestep_s)
    team = controller.team
    for d in disturbances:
        d.check_team(team)
    if loop != "python":
        reason = unsupported(plant, controller, disturbances)
        if reason is None:
            return run_compiled(
                plant,
                controller,
                t_end_s,
                control_period_s,
                disturbances,
                progress=progress,
                stop_on_divergence=stop_on_divergence,
            )
        if loop == "compiled":
            raise ConfigError("loop", loop, f"'python' here: the compiled loop {reason}")
    K = int(round(t_end_s / control_period_s))
    shapes = log_shapes(controller)
    data = {k: np.full((K, *shape), np.nan) for k, shape in shapes.items()}
    has_wrench = hasattr(plant, "grasp_wrenches")
    limits = team.torque_limits
    has_obstacles = bool(getattr(plant, "obstacles", None))
    meta = run_meta(control_period_s, plant.timestep_s, K, "python")
    # (asked once: hasattr on a pydantic model that lacks the name costs ~3 us per call)
    hooks = [(d, hasattr(d, "before_step")) for d in disturbances]
    k = 0
    try:
        for k in range(K):
            t = k * control_period_s
            s = plant.measure()
            cmd, q = controller_period(controller, s, t, control_period_s)
            u = PlantInput(tau=cmd.tau.copy(), h=cmd.h_c.copy())
            effect = np.zeros(team.N)
            for d, hook in hooks:
                u, eff = d.apply(t, u, team)
                effect += eff
                if hook:
                    d.before_step(t, plant, team)
            plant.step(u, nsub)
            log_controller_row(data, k, s, q, cmd, limits, controller.integral_size)
            log_plant_row(data, k, t, s, plant, u, effect, cmd.tau, has_wrench, has_obstacles)
            if progress is not None:
                progress(t)
    except DivergenceError as exc:
        if stop_on_divergence:
            raise
        meta.update(diverged=True, diverged_at_s=exc.time_s, diverged_where=exc.where)
        data = {key: v[:k] for key, v in data.items()}
    return RunLog(data, meta)


def controller_period(
    controller: Controller, s: TeamState, t: float, dt: float
) -> tuple[Any, TeamQuantities]:
    """One control period of the controller (the Python loop's, and every agent's,
    coopmanip.agents): its model at s, its command, its divergence check, and e_I and u^
    advanced by forward Euler over dt. Returns (command, model quantities)."""
    q = controller.team.update(s)
    with np.errstate(over="ignore", invalid="ignore"):
        cmd, de_I, du = controller.evaluate(s, t, controller.internal, q)
    _check_controller(t, cmd.u_c, du)
    if controller.integrates_error:
        controller.internal.e_I = controller.internal.e_I + dt * de_I
    controller.internal.u_hat = controller.internal.u_hat + dt * du
    return cmd, q


#: the logged series the controller side writes (log_controller_row); the others are the
#: plant side's (log_plant_row)
CONTROLLER_SERIES = (
    "x_r", "dx_L", "dx_r", "e_P", "e_D", "tau_cmd", "tau_lo", "tau_hi", "alloc_status",
    "alloc_slack", "h_int_cmd", "fault_estimate", "h_c", "u_hat", "V", "p",
)  # fmt: skip


def log_controller_row(
    data: dict[str, Array],
    k: int,
    s: TeamState,
    q: TeamQuantities,
    cmd: Any,
    limits: Array,
    integral_size: int,
) -> None:
    """Row k of the controller's series (CONTROLLER_SERIES) from its command."""
    data["x_r"][k] = cmd.x_r
    data["dx_L"][k, :3] = s.v_L[:3]
    data["dx_L"][k, 3:] = q.deta
    data["dx_r"][k] = cmd.dx_r
    data["e_P"][k] = cmd.terms.e_P
    data["e_D"][k] = cmd.terms.e_D[:integral_size]
    al = cmd.allocation
    if al is None:
        data["tau_cmd"][k] = cmd.tau
        data["tau_lo"][k] = -limits
        data["tau_hi"][k] = limits
        data["alloc_status"][k] = 0
        data["alloc_slack"][k] = 0.0
        data["h_int_cmd"][k] = cmd.h_c - q.G_pinv @ (q.G @ cmd.h_c)
        data["fault_estimate"][k] = 0.0
    else:
        data["tau_cmd"][k] = al.tau_c
        data["tau_lo"][k] = al.lo
        data["tau_hi"][k] = al.hi
        data["alloc_status"][k] = al.status
        data["alloc_slack"][k] = al.slack_nm
        data["h_int_cmd"][k] = al.h_int_cmd
        data["fault_estimate"][k] = al.fault_estimate
    data["h_c"][k] = cmd.h_c
    data["u_hat"][k] = cmd.u_hat
    ly = cmd.lyapunov
    data["V"][k] = (ly["V_eI"], ly["V_z1"], ly["V_z2"], ly["V_dq"])
    data["p"][k] = q.p


def log_plant_row(
    data: dict[str, Array],
    k: int,
    t: float,
    s: TeamState,
    plant: Plant,
    u: PlantInput,
    effect: Array,
    tau_sent: Array,
    has_wrench: bool,
    has_obstacles: bool,
) -> None:
    """Row k of the plant side's series after its step: what it measured (s), what it was
    sent (tau_sent, (N,)), what acted on it (u after the disturbances, their effect)."""
    data["t"][k] = t
    data["x_L"][k] = s.x_L
    data["q"][k] = s.q
    data["dq"][k] = s.dq
    data["tau_sent"][k] = tau_sent
    if s.tau_sensed is not None:
        data["tau_sensed"][k] = s.tau_sensed
    data["tau_applied"][k] = plant.applied_torque()
    data["dist_effect"][k] = effect
    data["load_wrench_ext"][k] = 0.0 if u.load_wrench_w is None else u.load_wrench_w
    if has_obstacles:
        data["contact_force"][k] = plant.obstacle_contact_force()  # type: ignore
    if has_wrench:
        data["h_meas"][k] = plant.grasp_wrenches()  # type: ignore[attr-defined]
        pos, ang = plant.weld_violation()  # type: ignore[attr-defined]
        data["weld_pos_m"][k] = pos
        data["weld_ang_rad"][k] = ang
