"""Scenario files: one validated description of a whole run (team, load, reference,
disturbances, plant, controller, horizon). YAML on disk; parsed once into frozen pydantic models;
unknown keys, wrong types and out-of-range values fail with the field's dotted path.
"""

from __future__ import annotations

import math
from importlib import resources
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import Field, ValidationError, model_validator

from ..config import Strict, config_error, did_you_mean
from ..control.registry import ControllerConfig
from ..disturbances import DisturbanceConfig
from ..errors import ConfigError, ModelError
from ..io import load_yaml
from ..model.arms import builtin_arm, movable_joint_count
from ..plant.base import EULER_PITCH_LIMIT_RAD  # where the integrating plants stop
from ..plant.mujoco_plant import MujocoSettings
from ..plant.registry import PlantConfig
from ..saved import read_text

Vec3 = Annotated[list[float], Field(min_length=3, max_length=3)]
Vec6 = Annotated[list[float], Field(min_length=6, max_length=6)]


class ArmEntry(Strict):
    """A built-in arm (``arm: jaco2``) or a URDF (``urdf: path``, ``grasp_frame: name``)."""

    arm: str | None = None
    urdf: str | None = None
    grasp_frame: str | None = None
    approach_axis: Vec3 | None = None
    capsule_radius_m: float | None = Field(default=None, gt=0)

    @model_validator(mode="after")
    def _one_source(self) -> ArmEntry:
        if (self.arm is None) == (self.urdf is None):
            raise ValueError("give exactly one of 'arm' (built-in name) or 'urdf' (a path)")
        if self.urdf is not None and self.grasp_frame is None:
            raise ValueError("'urdf' needs 'grasp_frame' (the name of the grasping link)")
        if self.urdf is not None:
            path = Path(self.urdf)
            if not path.is_file():
                raise ValueError(f"urdf: {self.urdf} is not a file")
            try:
                nj = movable_joint_count(str(path))
            except ModelError as exc:
                raise ValueError(f"urdf: {exc}") from None
            if nj == 0:
                raise ValueError(f"urdf: {self.urdf} has no movable joint (an arm needs some)")
        if self.arm is not None and (self.grasp_frame is not None or self.approach_axis):
            raise ValueError(
                "'grasp_frame' and 'approach_axis' apply to a URDF arm only (a built-in arm "
                "has its own)"
            )
        return self


def joint_count_of_entry(e: ArmEntry) -> int:
    """How many joints the arm of a team entry has (from its URDF, no model built)."""
    path = builtin_arm(e.arm).urdf_path if e.arm is not None else Path(str(e.urdf))
    grasp = builtin_arm(e.arm).grasp_frame if e.arm is not None else e.grasp_frame
    return movable_joint_count(str(path), grasp)


class TeamConfig(Strict):
    """Arms on a ring around the load, each facing its centre (coopmanip.model.scenes)."""

    arms: list[ArmEntry] = Field(min_length=2)
    base_radius_m: float = Field(0.75, gt=0)
    load_height_m: float = 0.35
    first_angle_rad: float = 0.0


class LoadConfig(Strict):
    mass_kg: float = Field(gt=0)
    inertia_b_kgm2: list[float] | list[list[float]]
    box_size_m: Vec3 = [0.36, 0.35, 0.22]
    box_offset_b_m: Vec3 = [0.0, 0.0, 0.0]


class SinusoidConfig(Strict):
    kind: Literal["sinusoid"] = "sinusoid"
    amplitude: Vec6 = Field(description="per pose component [m, m, m, rad, rad, rad]")
    period_s: float | Vec6 = 5.0
    phase_rad: float | Vec6 = 0.0
    blend_s: float = Field(1.0, ge=0)


class MinimumJerkConfig(Strict):
    kind: Literal["minimum_jerk"]
    displacement: Vec6 = Field(description="x1 - x0 [m, rad]")
    t0_s: float = Field(0.0, ge=0)
    duration_s: float = Field(2.0, gt=0)

    @model_validator(mode="after")
    def _away_from_singularity(self) -> MinimumJerkConfig:
        if abs(self.displacement[4]) >= EULER_PITCH_LIMIT_RAD:
            raise ValueError(
                f"reference.displacement: its pitch {self.displacement[4]} rad reaches the Euler "
                f"singularity (|theta| < {EULER_PITCH_LIMIT_RAD} rad along the move)"
            )
        return self


class Window(Strict):
    t0: float = Field(ge=0)
    t1: float = Field(gt=0)


class Scenario(Strict):
    """A whole run. Every choice the paper leaves open is a field here (theory §9)."""

    name: str
    description: str = ""
    team: TeamConfig
    load: LoadConfig
    reference: SinusoidConfig | MinimumJerkConfig = Field(discriminator="kind")
    disturbances: list[DisturbanceConfig] = []
    duration_s: float = Field(gt=0)
    control_period_s: float = Field(0.001, gt=0)
    plant: PlantConfig = MujocoSettings()
    controller: ControllerConfig = Field(default_factory=lambda: _default_controller())
    windows: dict[str, Window] = {}
    notes: dict[str, str] = {}
    loop: Literal["auto", "compiled", "python"] = Field(
        "auto",
        description="the closed-loop engine (coopmanip.sim.runner.run_closed_loop): auto takes "
        "the compiled loop where it applies; both give the same logs to rounding",
    )

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        ratio = self.control_period_s / self.plant.timestep_s
        if abs(ratio - round(ratio)) > 1e-9 * max(1.0, ratio) or round(ratio) < 1:
            raise ValueError(
                f"control_period_s: must be a whole multiple of plant.timestep_s = "
                f"{self.plant.timestep_s}"
            )
        if not math.isfinite(self.duration_s):
            raise ValueError("duration_s: must be finite")
        steps = self.duration_s / self.control_period_s
        if steps < 1 - 1e-9:
            raise ValueError(f"duration_s: at least one control period ({self.control_period_s} s)")
        if abs(steps - round(steps)) > 1e-9 * max(1.0, steps):
            raise ValueError(
                f"duration_s: a whole number of control periods ({self.control_period_s} s; "
                f"{self.duration_s} s is {steps:.6g} of them)"
            )
        if steps > MAX_CONTROL_STEPS:
            raise ValueError(
                f"duration_s: at most {MAX_CONTROL_STEPS} control steps in one run (the log "
                f"is kept in memory; {self.duration_s} s is {steps:.3g} steps)"
            )
        d: Any
        for i, d in enumerate(self.disturbances):
            if d.kind == "payload_mismatch":
                continue  # acts for the whole run
            if not d.t_start_s < d.t_end_s:
                raise ValueError(f"disturbances.{i}: t_start_s must be before t_end_s")
            if d.t_end_s > self.duration_s:
                raise ValueError(
                    f"disturbances.{i}: window [{d.t_start_s}, {d.t_end_s}] s ends after the "
                    f"run (duration_s = {self.duration_s}; `run --duration T` clips the "
                    "disturbances and windows to a shorter run)"
                )
            if getattr(d, "arm", 0) >= len(self.team.arms):
                raise ValueError(
                    f"disturbances.{i}.arm = {d.arm}: the team has {len(self.team.arms)} arms "
                    f"(0..{len(self.team.arms) - 1})"
                )
            if hasattr(d, "joint"):
                nj = joint_count_of_entry(self.team.arms[d.arm])
                if d.joint >= nj:
                    raise ValueError(
                        f"disturbances.{i}.joint = {d.joint}: arm {d.arm} has {nj} joints "
                        f"(0..{nj - 1})"
                    )
        check = getattr(self.controller, "check_control_period", None)
        if check is not None and (why := check(self.control_period_s)) is not None:
            raise ValueError(why)
        allocation = getattr(self.controller, "allocation", "none")
        if allocation != "none" and self.plant.kind == "ideal":
            raise ValueError(
                f"controller.allocation = {allocation}: 'none' on the ideal plant (internal "
                "wrenches move nothing only on a closed chain; the ideal plant applies h and tau "
                "as given, so a redistributed torque accelerates the arms)"
            )
        if allocation == "fused" and not getattr(self.plant, "wrist_force_torque", False):
            raise ValueError(
                "controller.allocation = fused: needs wrist force/torque sensors on the MuJoCo "
                "plant (set plant.wrist_force_torque: true), or use observed"
            )
        calibration = getattr(self.controller, "allocation_calibration_s", 0.0)
        if allocation in ("sensed", "observed", "fused") and calibration > 0:
            learns = {
                "sensed": "its torque sensors",
                "observed": "its fault estimator's noise",
                "fused": "its fault estimators' noise",
            }
            for i, d in enumerate(self.disturbances):
                if hasattr(d, "joint") and getattr(d, "t_start_s", 0.0) < calibration:
                    raise ValueError(
                        f"disturbances.{i}.t_start_s = {d.t_start_s}: the {allocation} "
                        f"allocation learns {learns[allocation]} over the first {calibration} "
                        "s and tests no fault then; start the fault after it, or set "
                        "controller.allocation_calibration_s below it (0: trust the "
                        "measurements as they are)"
                    )
        joints = [joint_count_of_entry(a) for a in self.team.arms]
        if self.controller.kind == "rigid_chain" and any(nj < 6 for nj in joints):
            raise ValueError(
                f"controller.kind = rigid_chain: arms of at least 6 joints (the rigid-chain "
                f"quantities need each arm's grasp Jacobian of full row rank; the team's arms "
                f"have {joints})"
            )
        if allocation == "fused" and any(nj != 6 for nj in joints):
            raise ValueError(
                f"controller.allocation = {allocation}: arms of 6 joints (the joint residual "
                f"is sized for square arms; the team's arms have {joints}); use observed, "
                "sensed or limits with redundant arms"
            )
        if allocation != "none" and any(nj < 6 for nj in joints):
            raise ValueError(
                f"controller.allocation = {allocation}: arms of at least 6 joints (the "
                f"internal wrenches need grasp Jacobians of full row rank; the team's arms "
                f"have {joints})"
            )
        for name, w in self.windows.items():
            if not (w.t0 < w.t1 <= self.duration_s + 1e-12):
                raise ValueError(
                    f"windows.{name}: need t0 < t1 <= duration_s (`run --duration T` clips "
                    "the windows and disturbances to a shorter run)"
                )
        return self


BUILTIN = ("paper", "paper-nominal")
MAX_CONTROL_STEPS = 2_000_000  # 2000 s at 1 kHz: a log of ~250 series x 8 B per step fits


def builtin_names() -> list[str]:
    return sorted(
        p.name[: -len(".yaml")]
        for p in resources.files(__package__).joinpath("builtin").iterdir()
        if p.name.endswith(".yaml")
    )


def _raw(name_or_path: str | Path) -> dict[str, Any]:
    p = Path(name_or_path)
    if p.suffix in (".yaml", ".yml") or p.exists():
        if not p.is_file():
            raise ConfigError("scenario", str(name_or_path), "no such file")
        text = read_text(p, "a scenario file")
    else:
        res = resources.files(__package__).joinpath("builtin", f"{name_or_path}.yaml")
        if not res.is_file():
            raise ConfigError(
                "scenario",
                str(name_or_path),
                f"not a file and not a built-in scenario; built-ins: {builtin_names()}",
            )
        text = res.read_text()
    try:
        data = load_yaml(text)
    except yaml.YAMLError as exc:
        raise ConfigError("scenario", str(name_or_path), f"not valid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError("scenario", str(name_or_path), "a YAML mapping at the top level")
    return data


def apply_override(data: dict[str, Any], assignment: str) -> None:
    """Apply ``key.sub=value`` (value parsed as YAML; list items by index: ``disturbances.0``).
    Setting a block's ``kind`` to another kind (``controller.kind=traditional``) starts that
    block afresh: the options of the old kind are not options of the new one."""
    if "=" not in assignment:
        raise ConfigError("--set", assignment, "key=value, e.g. load.mass_kg=3.0")
    key, raw = assignment.split("=", 1)
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError:
        value = raw
    parts = key.strip().split(".")
    node: Any = data
    for i, part in enumerate(parts[:-1]):
        nxt: Any
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ConfigError("--set", key, f"'{'.'.join(parts[: i + 1])}': no such item")
            nxt = node[int(part)]
        else:
            if part not in node or node[part] is None:
                node[part] = {}
            nxt = node[part]
        node = nxt
    last = parts[-1]
    if isinstance(node, list):
        if not last.isdigit() or int(last) >= len(node):
            raise ConfigError("--set", key, "no such list item")
        node[int(last)] = value
    elif isinstance(node, dict):
        default = {"controller": "framework", "plant": "mujoco"}.get(".".join(parts[:-1]))
        if last == "kind" and node.get("kind", default) not in (None, value):
            # a new kind starts its block afresh: the old kind's options are not the new one's
            node.clear()
        node[last] = value
    else:
        raise ConfigError("--set", key, "the parent is not a mapping")


def parse_scenario(data: dict[str, Any], source: str = "scenario") -> Scenario:
    try:
        return Scenario.model_validate(data)
    except ValidationError as exc:
        err = config_error(exc, data, source)
        first = exc.errors()[0]
        if first["type"] == "extra_forbidden":  # a misspelt field: name the ones it may be
            from .fields import allowed_at

            names = allowed_at(tuple(first["loc"][:-1]), data)
            err = ConfigError(
                err.field, err.value, f"{err.allowed}{did_you_mean(str(first['loc'][-1]), names)}"
            )
        raise err from None


def load_scenario(
    name_or_path: str | Path, overrides: list[str] | tuple[str, ...] = ()
) -> Scenario:
    """A built-in scenario by name, or a YAML file by path, with ``key=value`` overrides."""
    return parse_scenario(_with_overrides(name_or_path, overrides), source=str(name_or_path))


def _with_overrides(name_or_path: str | Path, overrides: list[str] | tuple[str, ...]) -> Any:
    """The scenario's raw data with the overrides applied (ordered_overrides), unvalidated."""
    data = _raw(name_or_path)
    for o in ordered_overrides(overrides):
        apply_override(data, o)
    return data


def load_scenario_clipped(
    name_or_path: str | Path, overrides: list[str] | tuple[str, ...], duration_s: float
) -> tuple[Scenario, list[str]]:
    """The scenario run for ``duration_s`` (``run --duration``): its disturbances that start at
    or after the end dropped, the others ended by it, its result windows likewise; returns the
    scenario and one note per change (a short run refused for its windows is the usual
    stumble)."""
    import math

    if not (math.isfinite(duration_s) and duration_s > 0):
        raise ConfigError("--duration", duration_s, "a positive number of seconds")
    data = _with_overrides(name_or_path, overrides)
    notes: list[str] = []
    T = float(duration_s)
    data["duration_s"] = T
    kept = []
    for i, d in enumerate(data.get("disturbances") or []):
        t0 = float(d.get("t_start_s", 0.0)) if isinstance(d, dict) else 0.0
        t1 = float(d.get("t_end_s", math.inf)) if isinstance(d, dict) else math.inf
        kind = d.get("kind", "?") if isinstance(d, dict) else "?"
        if isinstance(d, dict) and "t_start_s" in d and t0 >= T:
            notes.append(
                f"disturbances.{i} ({kind}, from {t0:g} s) dropped: it starts after the end"
            )
            continue
        if isinstance(d, dict) and "t_end_s" in d and t1 > T:
            d = {**d, "t_end_s": T}
            notes.append(f"disturbances.{i} ({kind}) ended at {T:g} s instead of {t1:g} s")
        kept.append(d)
    if "disturbances" in data:
        data["disturbances"] = kept
    wins = {}
    for name, w in (data.get("windows") or {}).items():
        t0, t1 = float(w.get("t0", 0.0)), float(w.get("t1", math.inf))
        if t0 >= T:
            notes.append(f"windows.{name} [{t0:g}, {t1:g}) dropped: it starts after the end")
            continue
        if t1 > T:
            notes.append(f"windows.{name} ends at {T:g} s instead of {t1:g} s")
            w = {**w, "t1": T}
        wins[name] = w
    if "windows" in data:
        data["windows"] = wins
    return parse_scenario(data, source=str(name_or_path)), notes


def ordered_overrides(overrides: list[str] | tuple[str, ...]) -> list[str]:
    """The overrides in the order they are applied: a whole block before the fields inside
    it, and a block's ``kind`` before its other fields (stable otherwise). A kind that starts
    its block afresh (apply_override) then clears only what the scenario file had there, never
    an option given beside it (``--set plant.x=... --plant ideal``: plant.x is kept, and refused
    by the new kind if it is not one of its options, rather than dropped without a word)."""

    def key(o: str) -> tuple[int, int]:
        path = o.split("=", 1)[0].strip().split(".")
        return (len(path), 0 if path[-1] == "kind" else 1)

    return sorted(overrides, key=key)


def dump_scenario(sc: Scenario) -> str:
    return yaml.safe_dump(sc.model_dump(mode="json"), sort_keys=False)


def _default_controller() -> Any:
    from ..control.framework import FrameworkConfig

    return FrameworkConfig()
