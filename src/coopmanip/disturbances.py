"""Disturbances: they act on the plant side of the loop; the controller never sees them.

Each disturbance has a time window [t_start_s, t_end_s) and maps the commanded plant input to
the applied one (``apply``), may act on the plant itself before each step (``before_step``:
a joint brake, a moving obstacle), and may need the plant built a certain way
(``plant_requirements``: lockable joints, obstacles, a different payload). What it did is
reported as ``effect`` (the joint torque it removed or added, (N,)), which the runner logs;
external wrenches and contact forces are logged as their own series. The joint-torque
disturbances also give their ``apply`` as a compiled rule (``torque_rule``) for the compiled
closed loop (coopmanip.sim.compiled); a test holds the two forms equal.

Each class is a frozen pydantic model: the one definition of its kind's options, which the
scenario schema uses as they are (``DISTURBANCE_KINDS``, ``DisturbanceConfig``). Checks that
need the team (an arm index, a joint index within its arm) run when a scenario is loaded
(coopmanip.scenario.schema) and again in ``validate(team)`` for objects made in Python.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
from pydantic import ConfigDict, Field, model_validator

from .config import Strict
from .errors import ConfigError
from .geometry import Array
from .model.team import TeamModel
from .plant.base import PlantInput
from .torque_rules import RULE_BIAS, RULE_RECORD, RULE_SATURATE, RULE_ZERO


def _window(name: str, t0: float, t1: float) -> None:
    if not (np.isfinite(t0) and np.isfinite(t1) and 0 <= t0 < t1):
        raise ConfigError(f"{name}.window", (t0, t1), "0 <= t_start_s < t_end_s, finite [s]")


class _Windowed(Strict):
    """A disturbance active for t in [t_start_s, t_end_s)."""

    t_start_s: float = Field(ge=0, allow_inf_nan=False, description="start of the window [s]")
    t_end_s: float = Field(gt=0, allow_inf_nan=False, description="end of the window [s]")

    @model_validator(mode="after")
    def _window_order(self) -> _Windowed:
        if not self.t_start_s < self.t_end_s:
            raise ValueError(
                f"t_start_s: must be before t_end_s (got [{self.t_start_s}, {self.t_end_s}])"
            )
        return self


class _OnJoint(_Windowed):
    """A disturbance of one joint of one arm (its ``index(team)`` is the team's joint index)."""

    arm: int = Field(ge=0, strict=True, description="0-based arm index")
    joint: int = Field(ge=0, strict=True, description="0-based joint index within the arm")


class TorqueSaturation(_OnJoint):
    """Joint ``joint`` (0-based) of arm ``arm`` (0-based) cannot exceed ``limit_nm`` in magnitude
    for t in [t_start_s, t_end_s). effect: the torque removed, (N,)."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {
        "arm": 0,
        "joint": 2,
        "limit_nm": 2.0,
        "t_start_s": 0.05,
        "t_end_s": 0.15,
    }

    kind: Literal["torque_saturation"] = "torque_saturation"
    limit_nm: float = Field(ge=0, allow_inf_nan=False)

    def check_team(self, team: TeamModel) -> None:
        if not (0 <= self.arm < team.n):
            raise ConfigError("disturbance.arm", self.arm, f"an arm index in 0..{team.n - 1}")
        nj = team.arm_slices[self.arm].stop - team.arm_slices[self.arm].start
        if not (0 <= self.joint < nj):
            raise ConfigError(
                "disturbance.joint", self.joint, f"a joint index in 0..{nj - 1} for arm {self.arm}"
            )
        if not (np.isfinite(self.limit_nm) and self.limit_nm >= 0):
            raise ConfigError("disturbance.limit_nm", self.limit_nm, "a non-negative torque")
        _window("disturbance", self.t_start_s, self.t_end_s)

    def index(self, team: TeamModel) -> int:
        return team.arm_slices[self.arm].start + self.joint

    def torque_rule(self, team: TeamModel) -> tuple[float, ...]:
        """This disturbance as a compiled rule (coopmanip.torque_rules.apply_torque_rules)."""
        return (RULE_SATURATE, self.index(team), self.t_start_s, self.t_end_s, self.limit_nm)

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        effect = np.zeros(team.N)
        if not (self.t_start_s <= t < self.t_end_s):
            return u, effect
        k = self.index(team)
        out = u.copy()
        out.tau[k] = np.clip(u.tau[k], -self.limit_nm, self.limit_nm)
        effect[k] = u.tau[k] - out.tau[k]
        return out, effect


class ConstantInputDisturbance(Strict):
    """The paper's model u = u_c + u_d with u_d = [d; delta] constant in the window (ideal plant
    only: in the physical plant h is a constraint force). effect: delta, (N,). Python API only
    (not a scenario kind)."""

    model_config = ConfigDict(allow_inf_nan=True)  # (an open-ended window)
    u_d: tuple[float, ...]
    t_start_s: float = 0.0
    t_end_s: float = float("inf")
    kind: Literal["constant_input"] = "constant_input"

    def check_team(self, team: TeamModel) -> None:
        if len(self.u_d) != 6 * team.n + team.N:
            raise ConfigError("disturbance.u_d", len(self.u_d), f"{6 * team.n + team.N} values")
        if not (0 <= self.t_start_s < self.t_end_s):
            raise ConfigError(
                "disturbance.window", (self.t_start_s, self.t_end_s), "0 <= t_start_s < t_end_s"
            )

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        if not (self.t_start_s <= t < self.t_end_s):
            return u, np.zeros(team.N)
        n6 = 6 * team.n
        ud = np.asarray(self.u_d, float)
        out = u.copy()
        out.tau = out.tau + ud[n6:]
        out.h = (np.zeros(n6) if out.h is None else out.h) + ud[:n6]
        return out, ud[n6:].copy()


def _joint(team: TeamModel, arm: int, joint: int) -> None:
    if not (0 <= arm < team.n):
        raise ConfigError("disturbance.arm", arm, f"an arm index in 0..{team.n - 1}")
    nj = team.arm_slices[arm].stop - team.arm_slices[arm].start
    if not (0 <= joint < nj):
        raise ConfigError("disturbance.joint", joint, f"a joint index in 0..{nj - 1} for arm {arm}")


def _active(d: Any, t: float) -> bool:
    return bool(d.t_start_s <= t < d.t_end_s)


class JointFailure(_OnJoint):
    """Joint ``joint`` of arm ``arm`` fails in [t_start_s, t_end_s): mode "free" (its motor
    gives no torque: tau = 0) or "locked" (its brake holds it at the angle it had when the
    failure began: a joint equality in MuJoCo). effect: the commanded torque that did not act."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {
        "arm": 1,
        "joint": 1,
        "mode": "locked",
        "t_start_s": 0.05,
        "t_end_s": 0.15,
    }

    kind: Literal["joint_failure"] = "joint_failure"
    mode: Literal["free", "locked"]

    def check_team(self, team: TeamModel) -> None:
        _joint(team, self.arm, self.joint)
        if self.mode not in ("free", "locked"):
            raise ConfigError("disturbance.mode", self.mode, "'free' or 'locked'")
        _window("disturbance", self.t_start_s, self.t_end_s)

    def index(self, team: TeamModel) -> int:
        return team.arm_slices[self.arm].start + self.joint

    def plant_requirements(self, team: TeamModel) -> dict[str, Any]:
        return {"lockable_joints": [self.index(team)]} if self.mode == "locked" else {}

    def torque_rule(self, team: TeamModel) -> tuple[float, ...]:
        kind = RULE_ZERO if self.mode == "free" else RULE_RECORD
        return (kind, self.index(team), self.t_start_s, self.t_end_s, 0.0)

    def before_step(self, t: float, plant: Any, team: TeamModel) -> None:
        if self.mode == "locked":
            plant.set_joint_lock(self.index(team), _active(self, t))

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        effect = np.zeros(team.N)
        if not _active(self, t):
            return u, effect
        k = self.index(team)
        effect[k] = u.tau[k]
        if self.mode == "free":
            out = u.copy()
            out.tau[k] = 0.0
            return out, effect
        return u, effect  # locked: the torque acts against the brake


class TorqueBias(_OnJoint):
    """An uncalibrated torque sensor: joint ``joint`` of arm ``arm`` applies tau + bias_nm in
    [t_start_s, t_end_s). effect: the bias, (N,)."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {
        "arm": 0,
        "joint": 3,
        "bias_nm": 1.0,
        "t_start_s": 0.05,
        "t_end_s": 0.15,
    }

    kind: Literal["torque_bias"] = "torque_bias"
    bias_nm: float = Field(allow_inf_nan=False)

    def check_team(self, team: TeamModel) -> None:
        _joint(team, self.arm, self.joint)
        if not np.isfinite(self.bias_nm):
            raise ConfigError("disturbance.bias_nm", self.bias_nm, "a finite torque [N m]")
        _window("disturbance", self.t_start_s, self.t_end_s)

    def torque_rule(self, team: TeamModel) -> tuple[float, ...]:
        k = team.arm_slices[self.arm].start + self.joint
        return (RULE_BIAS, k, self.t_start_s, self.t_end_s, self.bias_nm)

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        effect = np.zeros(team.N)
        if not _active(self, t):
            return u, effect
        k = team.arm_slices[self.arm].start + self.joint
        out = u.copy()
        out.tau[k] += self.bias_nm
        effect[k] = self.bias_nm
        return out, effect


class LoadWrench(_Windowed):
    """An external wrench [force; moment about the CoM] (world) on the load in
    [t_start_s, t_end_s): constant (pulse_period_s = 0), or on for the first ``duty`` fraction
    of every pulse period."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {
        "wrench_w": [2, 0, -3, 0, 0.1, 0],
        "t_start_s": 0.05,
        "t_end_s": 0.15,
        "pulse_period_s": 0.04,
    }

    kind: Literal["load_wrench"] = "load_wrench"
    wrench_w: Annotated[list[float], Field(min_length=6, max_length=6)] = Field(
        description="[force (N); moment about the CoM (N m)], world"
    )
    pulse_period_s: float = Field(0.0, ge=0, allow_inf_nan=False)
    duty: float = Field(0.5, gt=0, le=1)

    def check_team(self, team: TeamModel) -> None:
        w = np.asarray(self.wrench_w, float)
        if w.shape != (6,) or not np.isfinite(w).all():
            raise ConfigError("disturbance.wrench_w", self.wrench_w, "6 finite numbers [N, N m]")
        if not (self.pulse_period_s >= 0 and 0 < self.duty <= 1):
            raise ConfigError(
                "disturbance.pulse_period_s/duty",
                (self.pulse_period_s, self.duty),
                "pulse_period_s >= 0 and 0 < duty <= 1",
            )
        _window("disturbance", self.t_start_s, self.t_end_s)

    def wrench_at(self, t: float) -> Array:
        if not _active(self, t):
            return np.zeros(6)
        if self.pulse_period_s > 0:
            phase = ((t - self.t_start_s) % self.pulse_period_s) / self.pulse_period_s
            if phase >= self.duty:
                return np.zeros(6)
        return np.asarray(self.wrench_w, float)

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        w = self.wrench_at(t)
        if not w.any():
            return u, np.zeros(team.N)
        out = u.copy()
        out.load_wrench_w = w if out.load_wrench_w is None else out.load_wrench_w + w
        return out, np.zeros(team.N)


class PayloadMismatch(Strict):
    """The plant's load has mass and inertia scaled by these factors; the controller keeps the
    nominal model. Acts for the whole run (no window: t_start_s, t_end_s are not options)."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {"mass_scale": 1.3}

    kind: Literal["payload_mismatch"] = "payload_mismatch"
    mass_scale: float = Field(gt=0, allow_inf_nan=False)
    inertia_scale: float = Field(1.0, gt=0, allow_inf_nan=False)

    @property
    def t_start_s(self) -> float:
        return 0.0

    @property
    def t_end_s(self) -> float:
        return float("inf")

    def check_team(self, team: TeamModel) -> None:
        for name, v in (("mass_scale", self.mass_scale), ("inertia_scale", self.inertia_scale)):
            if not (np.isfinite(v) and v > 0):
                raise ConfigError(f"disturbance.{name}", v, "a positive factor")

    def plant_requirements(self, team: TeamModel) -> dict[str, Any]:
        load = team.spec.load
        return {
            "load_mass_kg": load.mass_kg * self.mass_scale,
            "load_inertia_b": np.asarray(load.inertia_b_kgm2) * self.inertia_scale,
        }

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        return u, np.zeros(team.N)


@dataclass(frozen=True)
class ObstacleSpec:
    """A box obstacle that strikes the link after joint ``joint`` of arm ``arm``: it comes from
    ``direction`` (world, unit), moves in over ramp_s to ``depth_m`` beyond first contact at the
    link's initial position, stays until t_end_s and withdraws over ramp_s."""

    arm: int
    joint: int
    direction: tuple[float, float, float]
    depth_m: float
    half_size_m: float
    t_start_s: float
    t_end_s: float
    ramp_s: float = 0.05


#: every disturbance that names an arm and a joint (the kinds a fault diagnosis can score are
#: coopmanip.analysis.metrics.FAULT_SIGN's)
OnJoint = _OnJoint


class Collision(_OnJoint):
    """A real internal collision: a second body (a mocap box in MuJoCo) strikes one arm; the
    contact forces are MuJoCo's, not scripted. Logged: the total contact normal force [N]."""

    #: a valid instance's options (the registry's test runs every kind from it)
    example: ClassVar[dict[str, Any]] = {
        "arm": 0,
        "joint": 2,
        "t_start_s": 0.05,
        "t_end_s": 0.15,
        "ramp_s": 0.03,
    }

    kind: Literal["collision"] = "collision"
    direction: Annotated[list[float], Field(min_length=3, max_length=3)] = [0.0, 0.0, 1.0]
    depth_m: float = Field(0.01, gt=0, lt=0.2)
    half_size_m: float = Field(0.05, gt=0, lt=0.5)
    ramp_s: float = Field(0.1, gt=0, allow_inf_nan=False)

    def check_team(self, team: TeamModel) -> None:
        _joint(team, self.arm, self.joint)
        d = np.asarray(self.direction, float)
        if d.shape != (3,) or not np.isfinite(d).all() or np.linalg.norm(d) < 1e-9:
            raise ConfigError("disturbance.direction", self.direction, "a non-zero 3-vector")
        if not (0 < self.depth_m < 0.2 and 0 < self.half_size_m < 0.5 and self.ramp_s > 0):
            raise ConfigError(
                "disturbance.depth_m/half_size_m/ramp_s",
                (self.depth_m, self.half_size_m, self.ramp_s),
                "0 < depth_m < 0.2 m, 0 < half_size_m < 0.5 m, ramp_s > 0",
            )
        _window("disturbance", self.t_start_s, self.t_end_s)

    def spec(self) -> ObstacleSpec:
        d = np.asarray(self.direction, float)
        d = d / np.linalg.norm(d)
        return ObstacleSpec(
            self.arm,
            self.joint,
            tuple(d),
            self.depth_m,  # type: ignore[arg-type]
            self.half_size_m,
            self.t_start_s,
            self.t_end_s,
            self.ramp_s,
        )

    def plant_requirements(self, team: TeamModel) -> dict[str, Any]:
        return {"obstacles": [self.spec()]}

    def before_step(self, t: float, plant: Any, team: TeamModel) -> None:
        plant.place_obstacles(t)

    def apply(self, t: float, u: PlantInput, team: TeamModel) -> tuple[PlantInput, Array]:
        return u, np.zeros(team.N)


def plant_requirements(disturbances: list[Any], team: TeamModel) -> dict[str, Any]:
    """Merge what the disturbances need of the plant's construction."""
    out: dict[str, Any] = {"lockable_joints": [], "obstacles": []}
    for d in disturbances:
        req = d.plant_requirements(team) if hasattr(d, "plant_requirements") else {}
        for k, v in req.items():
            if k in ("lockable_joints", "obstacles"):
                out[k] += v
            elif k in out:
                raise ConfigError("disturbances", d.kind, f"two disturbances both set {k}")
            else:
                out[k] = v
    return out


DISTURBANCE_KINDS: dict[str, Any] = {
    c.model_fields["kind"].default: c
    for c in (TorqueSaturation, JointFailure, TorqueBias, LoadWrench, PayloadMismatch, Collision)
}

DisturbanceConfig = Annotated[
    TorqueSaturation | JointFailure | TorqueBias | LoadWrench | PayloadMismatch | Collision,
    Field(discriminator="kind"),
]
