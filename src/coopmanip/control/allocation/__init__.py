"""Fault-aware torque allocation across the team (theory §11): a layer after any controller.

The package: its options (:mod:`.settings`), the QP (:mod:`.qp`), each joint's capacity
(:mod:`.capacity`, with the fault estimator :mod:`.fault_observer` and the joint residual
:mod:`.joint_residual`), the compiled step around any law's kernel (:mod:`.step`) and the
layer as a controller (:mod:`.layer`).

With rigid grasps, tau -> tau + D z, D = J^T N_G (N_G a basis of ker G), changes only the
internal wrench: A D = G N_G = 0, so the load and every joint move exactly as they would
under tau (:mod:`coopmanip.model.rigid_chain`). Each control step, when the controller's command
tau_c breaks a bound, this layer picks

    z* = argmin |D z|^2_W   subject to   lo <= tau_c + D z <= hi,    W = diag(1 / limit^2),

the least change of the joint torques, each measured relative to its actuator's limit (so a
UR5 shoulder and a Jaco2 wrist count alike), and sends tau_c + D z*. Where no z is feasible
it sends the least violation instead: argmin |s|^2_W + 1e-6 |D z|^2_W with
lo <= tau_c + D z - s <= hi, logged (status 2, the largest |s|), never an exception. The QP is
solved by DAQP (a dual active-set solver, ~6 us for these 6(n-1)-variable problems here;
through qpsolvers' generic call it took ~21 us, so the hot path calls daqp directly and the
tests hold the answer to a second solver, ProxQP, through qpsolvers).

Bounds (:func:`update_capacity`): lo = -c, hi = c with c the capacity of each joint. Mode
``limits``: c = the actuator (URDF effort) limits. Mode ``sensed``: the joint torque sensors
show what each joint delivered during the last control period; a joint that delivered less
than commanded by more than its threshold gets c = |what it delivered|; otherwise c grows back
toward its limit at ``recover_nm_per_s``, so that the end of a fault is found (a joint still
clipped shows its shortfall again and is tightened again).

Sensors as a lab has them (theory §12): an offset, noise, a slow drift. The layer trusts its
sensors only once it has learned them: over the first ``calibration_s`` of the run (the team at
rest, then starting slowly; no fault is tested then, and a scenario with a joint fault inside
that time is refused) it estimates each sensor's offset o^ (the mean of sensed - sent) and its
noise s^ (the standard deviation), then tests

    |expected| - |sensed - o^| > detect_nm + n_sigma s^

where the expected torque is what the joint's actuator should have delivered: a motor lags
its command and a loop delays it, so that a healthy joint whose command jumps (as when this
layer moves a torque onto it) shows a shortfall to the command just sent. The layer runs a
set of candidate responses (a delay of 0-3 control periods and a first-order lag of 0-4 ms,
RESPONSE_DELAYS x RESPONSE_LAGS_S) beside its actuators and uses the one whose predictions of
the healthy joints' sensed torques have the least mean squared error (time constant
RESPONSE_MEMORY_S); a shortfall must be one to every response whose error is within
RESPONSE_CONSISTENT of the best's (smooth commands do not tell a delay from a lag; the jump a
fault brings does). With ideal actuators the ideal response is the only one with zero error,
and the test is the one with the command just sent. A healthy joint (capacity at its limit)
whose residual lies inside its threshold teaches the responses their errors and tracks o^
online with time constant ``track_s``, so that a drift is followed (a residual outside the
threshold teaches nothing: a fault must not teach the layer to expect it). False alarms: for
Gaussian noise of std s a healthy sample fires with probability Phi(-n_sigma) (n_sigma = 6:
1e-9; 1.2e-4 per 10 s run of 12 joints at 1 kHz), plus what the residual's other parts add (a
scale error times the torque's change; with noise-free sensors that have a scale error, a
jump of the command can fire); measured: no detection in any undisturbed ``lab`` run
(tests/test_realism.py). With exact sensors o^ = s^ = 0 and the threshold is detect_nm.

No wind-up: when the command cannot be brought inside the bounds (status 2), the load moves
differently from what the controller asked for, so its integrators and adaptive estimates are
not advanced on that step (conditional integration). Inside the bounds the applied torque has
exactly the commanded load-space effect and nothing needs to be frozen.
"""

from .capacity import (
    AC_MODE,
    AC_WINDOW,
    ACONST_HEAD,
    CALIBRATION_SETTLE,
    CONFIRM,
    FRICTION_LEARN_MARGIN,
    FRICTION_LEARN_S,
    HISTORY,
    RESIDUAL_TRACK_S,
    RESPONSE_CONSISTENT,
    RESPONSE_DELAYS,
    RESPONSE_LAGS_S,
    RESPONSE_MEMORY_S,
    RESPONSES,
    STICK_RAD_S,
    STRUCK_MARGIN,
    _advance_responses,
    _sensor_views,
    calibration_steps,
    compensate,
    friction_allowance,
    fuse_capacity,
    fused_state_size,
    layer_bounds,
    layer_state_size,
    layer_terms,
    layer_views,
    learn_friction,
    observe_capacity,
    sensor_state_size,
    struck_arms,
    update_capacity,
    window_steps,
)
from .layer import (
    NO_LAYER_HEAD,
    AllocatedController,
    AllocationStep,
    compiled_layer,
    store_compiled_layer,
)
from .qp import (
    DAQP_OPTIMAL,
    LEAST_VIOLATION_REG,
    NULL_SPACE_COST,
    STATUS_CORRECTED,
    STATUS_LEAST_VIOLATION,
    STATUS_NONE,
    AllocationResult,
    WarmQP,
    allocation_columns,
    allocation_hessian,
    allocation_map,
    internal_torque_map,
    solve_allocation,
)
from .settings import (
    ALLOCATION_MODES,
    MODE_CODES,
    MODE_FUSED,
    MODE_LIMITS,
    MODE_NONE,
    MODE_OBSERVED,
    MODE_SENSED,
    AllocationSettings,
    WithAllocation,
    _per_joint,
)
from .step import (
    accommodate,
    breaks_bounds,
    friction_compensation,
)

__all__ = [
    "ALLOCATION_MODES",
    "MODE_CODES",
    "MODE_NONE",
    "MODE_LIMITS",
    "MODE_SENSED",
    "MODE_OBSERVED",
    "MODE_FUSED",
    "WithAllocation",
    "_per_joint",
    "AllocationSettings",
    "STATUS_NONE",
    "STATUS_CORRECTED",
    "STATUS_LEAST_VIOLATION",
    "LEAST_VIOLATION_REG",
    "NULL_SPACE_COST",
    "DAQP_OPTIMAL",
    "allocation_columns",
    "allocation_map",
    "internal_torque_map",
    "allocation_hessian",
    "AllocationResult",
    "solve_allocation",
    "WarmQP",
    "friction_compensation",
    "accommodate",
    "breaks_bounds",
    "ACONST_HEAD",
    "AC_MODE",
    "AC_WINDOW",
    "RESPONSE_DELAYS",
    "RESPONSE_LAGS_S",
    "RESPONSES",
    "HISTORY",
    "RESPONSE_MEMORY_S",
    "CALIBRATION_SETTLE",
    "RESPONSE_CONSISTENT",
    "calibration_steps",
    "window_steps",
    "layer_state_size",
    "layer_views",
    "observe_capacity",
    "RESIDUAL_TRACK_S",
    "STICK_RAD_S",
    "FRICTION_LEARN_S",
    "FRICTION_LEARN_MARGIN",
    "friction_allowance",
    "learn_friction",
    "STRUCK_MARGIN",
    "struck_arms",
    "CONFIRM",
    "fused_state_size",
    "fuse_capacity",
    "sensor_state_size",
    "_sensor_views",
    "_advance_responses",
    "update_capacity",
    "compensate",
    "layer_bounds",
    "layer_terms",
    "AllocationStep",
    "AllocatedController",
    "NO_LAYER_HEAD",
    "compiled_layer",
    "store_compiled_layer",
]
