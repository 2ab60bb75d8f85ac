"""What both closed loops share (the Python loop of coopmanip.sim.runner and the compiled one
of coopmanip.sim.compiled): the physics substeps per control period, the logged series and
their shapes, a log's initial meta, and the controller's divergence check and its error."""

from __future__ import annotations

from ..control.base import Controller
from ..errors import ConfigError, DivergenceError


def substeps(control_period_s: float, physics_step_s: float) -> int:
    ratio = control_period_s / physics_step_s
    k = int(round(ratio))
    if k < 1 or abs(ratio - k) > 1e-9 * max(1.0, ratio):
        raise ConfigError(
            "control_period_s",
            control_period_s,
            f"a whole multiple of the physics step ({physics_step_s} s)",
        )
    return k


def log_shapes(controller: Controller) -> dict[str, tuple[int, ...]]:
    """The logged series and the shape of one row of each (both loops log exactly these)."""
    n, N = controller.team.n, controller.team.N
    S = controller.integral_size
    return {
        "t": (),
        "x_L": (6,),
        "x_r": (6,),
        "dx_L": (6,),
        "dx_r": (6,),
        "e_P": (S,),
        "e_D": (S,),
        "q": (N,),
        "dq": (N,),
        "tau_cmd": (N,),
        "tau_applied": (N,),
        "dist_effect": (N,),
        "h_c": (6 * n,),
        "h_meas": (6 * n,),
        "u_hat": (controller.estimate_size,),
        "weld_pos_m": (n,),
        "weld_ang_rad": (n,),
        "V": (4,),
        "p": (3 * n,),
        "load_wrench_ext": (6,),
        "contact_force": (),
        # the allocation layer (coopmanip.control.allocation); without it: tau_sent = tau_cmd,
        # the actuator limits as bounds, status 0
        "tau_sent": (N,),
        "tau_lo": (N,),
        "tau_hi": (N,),
        "alloc_status": (),
        "alloc_slack": (),
        "h_int_cmd": (6 * n,),
        "tau_sensed": (N,),
        # the observed mode's estimate f^ of the isolated joint's fault over the last period
        # (it delivered tau_sent + f: negative when it falls short; theory §13,
        # coopmanip.control.allocation.fault_observer), zeros elsewhere and in the other modes
        "fault_estimate": (N,),
    }


LOOPS = ("auto", "compiled", "python")


def run_meta(control_period_s: float, physics_step_s: float, steps: int, loop: str) -> dict:
    """A run log's ``meta`` at the start (both loops): divergence facts are added on failure."""
    return {
        "diverged": False,
        "control_period_s": control_period_s,
        "physics_step_s": physics_step_s,
        "steps": steps,
        "loop": loop,
    }


ESTIMATE_BOUND = 1e6  # |u^_d| or |u_c| beyond this is a diverged run, not a result


def controller_divergence(t: float, code: int, peak: float) -> DivergenceError:
    """The error for a failed controller check: code 1 non-finite output or estimate rate,
    2 |u_c| beyond ESTIMATE_BOUND (the codes of the compiled loop's check too)."""
    if code == 1:
        return DivergenceError(t, "controller output or estimate rate not finite")
    return DivergenceError(t, f"controller command reached {peak:.3g} (bound {ESTIMATE_BOUND:g})")
