"""The allocation layer's options: the scenario keys every controller kind's configuration has
(WithAllocation) and the settings the layer runs with (AllocationSettings)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from ...config import Strict, config_error
from ...errors import ConfigError
from ...geometry import Array

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)


#: the allocation modes, written once: the scenario's choices, the codes the loops dispatch on
ALLOCATION_MODES = ("none", "limits", "sensed", "observed", "fused")
MODE_NONE, MODE_LIMITS, MODE_SENSED, MODE_OBSERVED, MODE_FUSED = range(len(ALLOCATION_MODES))
MODE_CODES = {mode: code for code, mode in enumerate(ALLOCATION_MODES)}
AllocationMode = Literal[ALLOCATION_MODES]  # type: ignore[valid-type]


#: the allocation modes that read each of the layer's settings (the layer's step, layer.py)
_TESTED = ("sensed", "observed", "fused")
APPLIES_TO: dict[str, tuple[str, ...]] = {
    "allocation_detect_nm": _TESTED,
    "allocation_recover_nm_per_s": _TESTED,
    "allocation_calibration_s": _TESTED,
    "allocation_n_sigma": _TESTED,
    "allocation_track_s": ("sensed",),
    "allocation_window_s": ("observed", "fused"),
    "allocation_baseline_s": ("observed", "fused"),
    "allocation_isolation_margin": ("observed", "fused"),
    "allocation_observer_gain_per_s": ("fused",),
    "allocation_friction_frac": ("fused",),
}


class WithAllocation(Strict):
    """The allocation layer's keys, common to every controller kind's configuration."""

    allocation: AllocationMode = Field(
        "none",
        description="torque allocation after the controller (coopmanip.control.allocation): "
        "none; limits (the actuator limits as bounds); sensed (bounds from the joint torque "
        "sensors); observed (bounds from the fault estimator on the load's motion, no torque "
        "sensors: coopmanip.control.allocation.fault_observer); fused (observed, and a "
        "per-joint residual from wrist force/torque sensors: "
        "coopmanip.control.allocation.joint_residual; needs plant.wrist_force_torque)",
    )
    allocation_detect_nm: float = Field(
        0.02,
        ge=0,
        description="shortfall [N m] that marks a joint as unable to deliver (observed and "
        "fused modes: and at least a thousandth of the joint's effort limit, the fault "
        "estimator's floor, coopmanip.control.allocation.fault_observer.FLOOR)",
    )
    allocation_recover_nm_per_s: float = Field(
        10.0, gt=0, description="rate [N m/s] at which a tightened bound grows back"
    )
    allocation_calibration_s: float = Field(
        0.5,
        ge=0,
        allow_inf_nan=False,
        description="time [s] at the start over which the torque sensors' offsets and noise "
        "(sensed) or the fault estimator's noise (observed) are learned before a fault is "
        "tested; a joint fault inside it is refused (0: trust the measurements as they are)",
    )
    allocation_n_sigma: float = Field(
        6.0, ge=0, allow_inf_nan=False, description="fault threshold in learned noise stds"
    )
    allocation_track_s: float = Field(
        5.0,
        ge=0,
        allow_inf_nan=False,
        description="time constant [s] of the online offset tracking on healthy joints (0: off)",
    )
    allocation_window_s: float = Field(
        0.01,
        gt=0,
        le=1.0,
        allow_inf_nan=False,
        description="observed mode: the fault estimator's window [s] (onsets within it are tested)",
    )
    allocation_baseline_s: float = Field(
        0.05,
        ge=0,
        le=10.0,
        allow_inf_nan=False,
        description="observed and fused modes: time constant [s] of the residual's baseline "
        "(the model's slowly varying error, learned from the samples leaving the window while "
        "no joint is isolated, the team is not struck and the bank is quiet; 0: none). It "
        "also learns a fault too small to be loud, whose end is then seen as one",
    )
    allocation_isolation_margin: float = Field(
        3.0,
        ge=1,
        allow_inf_nan=False,
        description="observed mode: the second-best joint hypothesis must leave this many times "
        "the unexplained energy of the best",
    )
    allocation_observer_gain_per_s: float = Field(
        200.0,
        gt=0,
        le=1e4,
        allow_inf_nan=False,
        description="fused mode: gain K [1/s] of the per-joint momentum residual (its low-pass: "
        "delay 1/K against the differentiated rate noise)",
    )
    allocation_friction_frac: float = Field(
        0.02,
        ge=0,
        le=0.2,
        allow_inf_nan=False,
        description="fused mode: the Coulomb friction each joint may have, as a fraction of its "
        "effort limit (harmonic-drive arms: a few % of the rated torque); the residual, which "
        "sees the net torque, allows twice it where a joint sticks or has just reversed",
    )

    friction_coulomb_nm: float | list[float] = Field(
        0.0,
        description="friction compensation: Coulomb level per joint (or one for all) [N m], "
        "e.g. from coopmanip identify-friction; 0: off",
    )
    friction_viscous_nms: float | list[float] = Field(
        0.0, description="friction compensation: viscous coefficient per joint [N m s/rad]"
    )
    friction_smoothing_rad_s: float = Field(
        0.05, gt=0, allow_inf_nan=False, description="joint rate of the tanh that smooths sign"
    )

    @model_validator(mode="after")
    def _applies(self) -> WithAllocation:
        """An allocation setting given another value than its default under a mode that does
        not read it is an error (it would be ignored without a word)."""
        for name, modes in APPLIES_TO.items():
            f = type(self).model_fields[name]
            if self.allocation not in modes and getattr(self, name) != f.default:
                raise ValueError(
                    f"{name} = {getattr(self, name)!r} does not apply under allocation "
                    f"{self.allocation!r}: it is read by allocation {' / '.join(modes)} only"
                )
        return self

    @field_validator("friction_coulomb_nm", "friction_viscous_nms")
    @classmethod
    def _friction_physical(cls, v: float | list[float]) -> float | list[float]:
        vals = v if isinstance(v, list) else [v]
        if not all(np.isfinite(x) and x >= 0 for x in vals):
            raise ValueError(
                "finite values >= 0 (friction opposes motion: a negative compensation would "
                "push the joints along it)"
            )
        return v

    def allocation_settings(self) -> AllocationSettings:
        return AllocationSettings(
            self.allocation,
            self.allocation_detect_nm,
            self.allocation_recover_nm_per_s,
            self.allocation_calibration_s,
            self.allocation_n_sigma,
            self.allocation_track_s,
            self.allocation_window_s,
            self.allocation_isolation_margin,
            self.allocation_baseline_s,
            self.allocation_observer_gain_per_s,
            self.allocation_friction_frac,
            _per_joint(self.friction_coulomb_nm),
            _per_joint(self.friction_viscous_nms),
            self.friction_smoothing_rad_s,
        )

    @property
    def compensates_friction(self) -> bool:
        return self.allocation_settings().compensates


def _per_joint(v: float | list[float]) -> tuple[float, ...]:
    return tuple(float(x) for x in (v if isinstance(v, list) else [v]))


@dataclass(frozen=True)
class AllocationSettings:
    """The allocation layer's configuration as the layer reads it. Built from the scenario's
    validated keys (WithAllocation.allocation_settings, or AllocationSettings.of), so its
    defaults and bounds are WithAllocation's, written once.

    Attributes (WithAllocation's keys without their ``allocation_`` prefix; mode is
    ``allocation``):
        mode: one of ALLOCATION_MODES.
        detect_nm: a joint that delivered less than commanded by more than this [N m] is taken
            as unable to deliver more (keep it above the sensor noise).
        recover_nm_per_s: rate [N m/s] at which a tightened capacity grows back to its limit.
        calibration_s / n_sigma / track_s: the sensors' calibration (module docstring);
            observed: calibration_s and n_sigma are the fault estimator's noise calibration.
        window_s / isolation_margin / baseline_s: the observed mode's fault estimator
            (coopmanip.control.allocation.fault_observer); also the fused mode's.
        observer_gain_per_s: the fused mode's per-joint momentum residual's gain K [1/s]
            (coopmanip.control.allocation.joint_residual).
        friction_frac: the fused mode's friction allowance: the Coulomb friction a joint may
            have, as a fraction of its effort limit (:func:`friction_allowance`).
        friction_coulomb_nm / friction_viscous_nms / friction_smoothing_rad_s: the friction
            compensation added to the controller's command before the allocation, c tanh(dq /
            eps) + v dq per joint at the measured rates (one value: every joint).
    """

    mode: str
    detect_nm: float
    recover_nm_per_s: float
    calibration_s: float
    n_sigma: float
    track_s: float
    window_s: float
    isolation_margin: float
    baseline_s: float
    observer_gain_per_s: float
    friction_frac: float
    friction_coulomb_nm: tuple[float, ...]
    friction_viscous_nms: tuple[float, ...]
    friction_smoothing_rad_s: float

    @classmethod
    def of(cls, mode: str = "none", **keys: Any) -> AllocationSettings:
        """WithAllocation's defaults but for ``mode`` and ``keys`` (the attributes' names:
        detect_nm for allocation_detect_nm); ConfigError naming the field for a value it
        refuses."""
        data: dict[str, Any] = {"allocation": mode}
        for k, v in keys.items():  # (the friction compensation's keys have no prefix)
            data[f"allocation_{k}" if f"allocation_{k}" in WithAllocation.model_fields else k] = v
        try:
            return WithAllocation(**data).allocation_settings()
        except ValidationError as exc:
            raise config_error(exc, data, "controller") from None

    @property
    def compensates(self) -> bool:
        """Whether the friction compensation is on (a coefficient not zero)."""
        return any(v != 0 for v in (*self.friction_coulomb_nm, *self.friction_viscous_nms))

    def friction(self, N: int) -> tuple[Array, Array]:
        """(c, v) per joint for a team of N joints; ConfigError when a list is not N long."""
        out = []
        for name, vals in (("friction_coulomb_nm", self.friction_coulomb_nm),
                           ("friction_viscous_nms", self.friction_viscous_nms)):  # fmt: skip
            if len(vals) not in (1, N):
                raise ConfigError(
                    f"controller.{name}", list(vals), f"one value or one per joint ({N})"
                )
            # (finite and >= 0: WithAllocation's validator, which every instance comes through)
            out.append(np.full(N, vals[0]) if len(vals) == 1 else np.asarray(vals, float))
        return out[0], out[1]
