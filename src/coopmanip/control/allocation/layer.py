"""The allocation layer as a controller wrapping any other (AllocatedController), and its
compiled form's constants and state for the compiled loop (compiled_layer, store_compiled_layer)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import ConfigError
from ...geometry import Array
from ...model.rigid_chain import internal_wrench_basis, rigid_chain_terms
from ...model.team import TeamModel, TeamQuantities, TeamState
from ..base import Controller, ControllerInternal
from ..compiled_law import CompiledLaw
from .capacity import (
    AC_BASELINE,
    AC_CALIB_STEPS,
    AC_DETECT,
    AC_FRICTION_FRAC,
    AC_FRICTION_SMOOTHING,
    AC_MARGIN,
    AC_MODE,
    AC_N_SIGMA,
    AC_OBSERVER_GAIN,
    AC_RECOVER,
    AC_TRACK_S,
    AC_WINDOW,
    ACONST_HEAD,
    calibration_steps,
    fuse_capacity,
    layer_state_size,
    layer_views,
    observe_capacity,
    update_capacity,
    window_steps,
)
from .qp import (
    STATUS_LEAST_VIOLATION,
    STATUS_NONE,
    allocation_map,
    solve_allocation,
)
from .settings import (
    MODE_CODES,
    MODE_FUSED,
    MODE_LIMITS,
    MODE_NONE,
    MODE_OBSERVED,
    MODE_SENSED,
    AllocationSettings,
)
from .step import (
    accommodate,
    breaks_bounds,
    friction_compensation,
)

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


@dataclass(frozen=True)
class AllocationStep:
    """What the layer did at one control step (carried by the Command).

    tau_c (N,): the controller's command; lo, hi (N,): the bounds in force; status, slack_nm
    as AllocationResult; h_int_cmd (6n,): the commanded internal wrench P_G h_c + N_G z;
    fault_estimate (N,): the observed mode's estimate f^ of the isolated joint's fault over the
    last period (it delivered what was sent + f^), the fused mode's of every bounded or
    accommodated joint; zeros elsewhere and in the other modes."""

    tau_c: Array
    lo: Array
    hi: Array
    status: int
    slack_nm: float
    h_int_cmd: Array
    fault_estimate: Array


class AllocatedController(Controller):
    """Any controller followed by the allocation layer (module docstring), itself a
    :class:`~coopmanip.control.base.Controller`: the command's tau is replaced by the allocated
    torque and :attr:`Command.allocation` filled. ``evaluate`` advances the layer's bound state
    (the loops call it once per control step). Its compiled form is the inner controller's,
    with the layer's constants (:meth:`compiled_allocation`) for the compiled loop's own
    allocation step.

    Args:
        inner: the controller (the framework's cases, the baselines, ...).
        settings: AllocationSettings (mode "none" passes tau_c through, logging the bounds).
        control_period_s: the period at which evaluate is called (the capacity's clock).
    """

    kind = "allocated"

    def __init__(
        self, inner: Controller, settings: AllocationSettings, control_period_s: float
    ) -> None:
        self.inner = inner
        self.settings = settings
        self.team: TeamModel = inner.team
        self.reference = inner.reference
        self.adaptive = inner.adaptive
        self.lyapunov_includes_dq = inner.lyapunov_includes_dq
        self.integrates_error = inner.integrates_error
        self.control_period_s = float(control_period_s)
        self.limits = self.team.torque_limits
        self.capacity: Array = self.limits.copy()
        self.sent_prev: Array | None = None
        self.calib_steps = calibration_steps(settings, self.control_period_s)
        self.window = window_steps(settings, self.control_period_s)
        self.baseline_steps = int(round(settings.baseline_s / self.control_period_s))
        self.coulomb, self.viscous = settings.friction(self.team.N)
        self.compensates = settings.compensates
        self.sensors: Array = np.zeros(layer_state_size(self.team.N, self.window))
        if settings.mode == "fused" and any(sl.stop - sl.start != 6 for sl in self.team.arm_slices):
            raise ConfigError(
                "controller.allocation",
                settings.mode,
                "a team of 6-DoF arms (the joint residual is sized for square arms; observed "
                "runs on redundant arms)",
            )

    # -- the wrapped controller's interface --------------------------------------------
    @property
    def internal(self) -> ControllerInternal:  # type: ignore[override]
        return self.inner.internal

    @internal.setter
    def internal(self, value: ControllerInternal) -> None:
        self.inner.internal = value

    @property
    def name(self) -> str:
        return f"{self.inner.name}+{self.settings.mode}"

    @property
    def integral_size(self) -> int:
        return self.inner.integral_size

    def initial_internal(self) -> ControllerInternal:
        return self.inner.initial_internal()

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        return self.inner.estimate_groups()

    def start(self, s: TeamState) -> None:
        self.inner.start(s)

    def compiled_law(self) -> CompiledLaw | None:
        return self.inner.compiled_law()

    def no_compiled_form(self) -> str:
        return self.inner.no_compiled_form()

    def compiled_allocation(self) -> tuple[list[float], Array | None, Array | None]:
        st = self.settings
        head = [0.0] * ACONST_HEAD
        head[AC_MODE] = float(self.mode_code)
        head[AC_DETECT], head[AC_RECOVER] = st.detect_nm, st.recover_nm_per_s
        head[AC_CALIB_STEPS], head[AC_N_SIGMA] = float(self.calib_steps), st.n_sigma
        head[AC_TRACK_S] = st.track_s
        head[AC_FRICTION_SMOOTHING] = st.friction_smoothing_rad_s if self.compensates else 0.0
        head[AC_WINDOW], head[AC_MARGIN] = float(self.window), st.isolation_margin
        head[AC_BASELINE] = float(self.baseline_steps)
        head[AC_OBSERVER_GAIN], head[AC_FRICTION_FRAC] = st.observer_gain_per_s, st.friction_frac
        return head, self.capacity, self.sensors

    def compiled_friction(self) -> tuple[Array, Array]:
        return self.coulomb, self.viscous

    def store_compiled_allocation(
        self, capacity: Array, sent_prev: Array | None, sensors: Array
    ) -> None:
        self.capacity = capacity
        self.sent_prev = sent_prev
        self.sensors = sensors

    def reset(self) -> None:
        self.inner.reset()
        self.reset_allocation()

    def reset_allocation(self) -> None:
        self.capacity = self.limits.copy()
        self.sent_prev = None
        self.sensors = np.zeros(layer_state_size(self.team.N, self.window))

    @property
    def mode_code(self) -> int:
        return MODE_CODES[self.settings.mode]

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Any, Array, Array]:
        if q is None:
            q = self.team.update(s)
        cmd, de_I, du = self.inner.evaluate(s, t, internal, q)
        tau_c = np.asarray(cmd.tau, float).copy()
        if self.compensates:
            st = self.settings
            friction_compensation(tau_c, s.dq, self.coulomb, self.viscous,
                                  st.friction_smoothing_rad_s)  # fmt: skip
        mode = self.mode_code
        N = self.team.N
        fault = np.zeros(N)
        tau_in = tau_c.copy()  # what the allocation starts from (tau_c: logged as commanded)
        if mode in (MODE_OBSERVED, MODE_FUSED):
            st = self.settings
            A, Mt, bt = rigid_chain_terms(self.team.arm_offsets, q.M, q.b_L, q.G, q.J, q.dJ,
                                          q.B, q.b_R, q.r, s.v_L, s.dq)  # fmt: skip
            sent = np.zeros(N) if self.sent_prev is None else self.sent_prev
            if mode == MODE_OBSERVED:
                k, cancel = observe_capacity(
                    self.capacity, self.limits, layer_views(self.sensors, N, self.window)[1],
                    self.window, A, Mt, bt, s.v_L, sent, q.M, st.detect_nm,
                    st.recover_nm_per_s, self.control_period_s, self.calib_steps, st.n_sigma,
                    st.isolation_margin, self.baseline_steps, fault,
                )  # fmt: skip
            else:
                if s.h_sensed is None:
                    raise ConfigError(
                        "controller.allocation",
                        "fused",
                        "needs wrist force/torque sensors (plant.wrist_force_torque: true)",
                    )
                k, cancel = fuse_capacity(
                    self.capacity, self.limits, self.sensors, self.window, A, Mt, bt, s.v_L,
                    sent, q.M, q.B, q.b_R, q.J, s.dq, s.h_sensed, st.detect_nm,
                    st.recover_nm_per_s, self.control_period_s, self.calib_steps, st.n_sigma,
                    st.isolation_margin, self.baseline_steps, st.observer_gain_per_s,
                    st.friction_frac, fault,
                )  # fmt: skip
            if cancel:  # accommodation: the added torque cancelled, within the joint's limit
                tau_in[k] = accommodate(tau_in[k], fault[k], self.limits[k])
        elif mode == MODE_SENSED:
            if s.tau_sensed is None:
                raise ConfigError(
                    "controller.allocation",
                    "sensed",
                    "needs joint torque sensing from the plant (the MuJoCo plant has it)",
                )
            if self.sent_prev is not None:
                st = self.settings
                update_capacity(
                    self.capacity, self.limits, self.sent_prev, s.tau_sensed,
                    st.detect_nm, st.recover_nm_per_s, self.control_period_s, mode,
                    layer_views(self.sensors, N, self.window)[0], self.calib_steps, st.n_sigma,
                    st.track_s, np.zeros(N),
                )  # fmt: skip
        elif mode == MODE_LIMITS:
            self.capacity[:] = self.limits
        h_int = cmd.h_c - q.G_pinv @ (q.G @ cmd.h_c)  # P_G h_c
        if mode != MODE_NONE and breaks_bounds(tau_in, self.capacity):
            D = allocation_map(q.J, q.B, self.team.arm_offsets, q.r)
            res = solve_allocation(
                tau_in, D, -self.capacity, self.capacity, self.limits, 6 * (self.team.n - 1)
            )
            h_int = h_int + internal_wrench_basis(q.r) @ res.z[: 6 * (self.team.n - 1)]
            tau, status, slack = res.tau, res.status, res.slack_nm
        else:
            tau, status, slack = tau_in, STATUS_NONE, 0.0
        if status == STATUS_LEAST_VIOLATION:  # no wind-up (module docstring)
            de_I = np.zeros_like(de_I)
            du = np.zeros_like(du)
        self.sent_prev = tau.copy()
        cmd.tau = tau
        cmd.u_c = np.concatenate([cmd.h_c, tau])
        cmd.allocation = AllocationStep(
            tau_c, -self.capacity.copy(), self.capacity.copy(), status, slack, h_int, fault
        )
        return cmd, de_I, du


def _no_layer_head() -> list[float]:
    """The compiled loop's view of "no layer": MODE_NONE with neutral values where the state's
    layout needs them (a window of 1 sample; a recovery rate, margin and gain of 1)."""
    head = [0.0] * ACONST_HEAD
    for key in (AC_RECOVER, AC_WINDOW, AC_MARGIN, AC_OBSERVER_GAIN):
        head[key] = 1.0
    return head


NO_LAYER_HEAD = _no_layer_head()


def compiled_layer(
    controller: Controller,
) -> tuple[list[float], Array | None, Array | None, Array, Array]:
    """The allocation layer's part of the compiled loop for any controller: (the ACONST_HEAD
    constants, capacity (N,) or None, the layer's state or None, the friction compensation's
    Coulomb and viscous coefficients (N,)); an AllocatedController's own, for any other
    controller no layer (NO_LAYER_HEAD, no compensation). The layer is this module's: a
    controller kind knows nothing of it."""
    if isinstance(controller, AllocatedController):
        head, cap, state = controller.compiled_allocation()
        coulomb, viscous = controller.compiled_friction()
        return head, cap, state, coulomb, viscous
    N = controller.team.N
    return list(NO_LAYER_HEAD), None, None, np.zeros(N), np.zeros(N)


def store_compiled_layer(
    controller: Controller, capacity: Array, sent_prev: Array | None, state: Array
) -> None:
    """Hand the layer's state back at the end of a compiled run (a controller without a layer
    keeps nothing)."""
    if isinstance(controller, AllocatedController):
        controller.store_compiled_allocation(capacity, sent_prev, state)
