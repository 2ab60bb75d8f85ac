"""From a validated :class:`~coopmanip.scenario.schema.Scenario` to the objects of one run."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from ..control.base import Controller
from ..control.reference import MinimumJerk, Sinusoid
from ..control.registry import build_controller
from ..disturbances import plant_requirements
from ..errors import ConfigError, IKError
from ..geometry import Array, rpy_to_matrix
from ..model.arms import ArmDescription, builtin_arm, custom_arm
from ..model.ik import IKResult, solve_initial_configuration
from ..model.load import LoadSpec
from ..model.scenes import ring_team
from ..model.team import TeamModel, TeamState
from ..plant.registry import config_model as plant_config_model
from ..scenario.schema import ArmEntry, Scenario


@dataclass
class Built:
    scenario: Scenario
    team: TeamModel
    ik: IKResult
    plant: Any
    controller: Controller
    disturbances: list[Any]


def arm_description(e: ArmEntry, i: int) -> ArmDescription:
    if e.arm is not None:
        d = builtin_arm(e.arm)
        if e.capsule_radius_m is not None:
            d = dataclasses.replace(d, capsule_radius_m=e.capsule_radius_m)
        return d
    assert e.urdf is not None and e.grasp_frame is not None  # ensured by the schema
    return custom_arm(
        e.urdf,
        e.grasp_frame,
        approach_axis=tuple(e.approach_axis or (0.0, 0.0, 1.0)),  # type: ignore
        capsule_radius_m=e.capsule_radius_m or 0.04,
    )


def build_team(sc: Scenario) -> tuple[TeamModel, IKResult]:
    arms = [arm_description(e, i) for i, e in enumerate(sc.team.arms)]
    load = LoadSpec.create(
        sc.load.mass_kg, sc.load.inertia_b_kgm2, sc.load.box_size_m, sc.load.box_offset_b_m
    )
    spec = ring_team(
        arms,
        load,
        base_radius_m=sc.team.base_radius_m,
        load_height_m=sc.team.load_height_m,
        first_angle_rad=sc.team.first_angle_rad,
    )
    team = TeamModel(spec)
    key = ik_key(sc)
    ik = _IK_CACHE.get(key)
    if ik is None:
        ref = reference_of(sc, team)
        times = np.linspace(0.0, sc.duration_s, int(round(sc.duration_s / PATH_STEP_S)) + 1)
        path = [(float(t), load_pose(ref(float(t))[0])) for t in times]
        try:
            ik = solve_initial_configuration(team, path=path)
        except IKError as exc:
            raise ConfigError(
                "team.base_radius_m / team.load_height_m",
                (sc.team.base_radius_m, sc.team.load_height_m),
                f"a placement the arms can reach along the reference path: {exc}",
            ) from None
        if len(_IK_CACHE) >= 32:
            _IK_CACHE.pop(next(iter(_IK_CACHE)))
        _IK_CACHE[key] = ik
    team.q_nominal = ik.q.copy()  # the posture of a redundant arm's null-space task
    return team, dataclasses.replace(ik, q=ik.q.copy(), sigma_min=ik.sigma_min.copy())


PATH_STEP_S = 0.05  # the reference path's sampling for the IK's joint-limit margin


def ik_key(sc: Scenario) -> str:
    """What the initial configuration depends on: the team, the load, and the reference path
    it must keep joint-limit margin along (its kind, parameters and duration)."""
    return (
        sc.team.model_dump_json()
        + sc.load.model_dump_json()
        + sc.reference.model_dump_json()
        + repr(sc.duration_s)
    )


def load_pose(x: Array) -> pin.SE3:
    return pin.SE3(rpy_to_matrix(x[3:6]), np.asarray(x[:3], float).copy())


def reference_of(sc: Scenario, team: TeamModel) -> Any:
    """The scenario's reference, starting at the team's initial load pose."""
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    r = sc.reference
    if r.kind == "sinusoid":
        return Sinusoid.create(x0, r.amplitude, r.period_s, r.phase_rad, r.blend_s)
    return MinimumJerk.create(x0, x0 + np.asarray(r.displacement), r.t0_s, r.duration_s)


# IK is deterministic and a sweep builds the same team for every run: solve it once per
# process (keyed on the team and load configuration, the only inputs of the IK).
_IK_CACHE: dict[str, IKResult] = {}


def build_controller_side(sc: Scenario, team: TeamModel, ik: IKResult) -> Controller:
    """The scenario's controller on its model, started from the state every plant starts from
    (at rest at the IK solution): what a controller may fix from it is fixed now
    (Controller.start), before any loop packs its constants. What an agent builds: no plant."""
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    ref = reference_of(sc, team)
    ctrl = build_controller(sc.controller, team, ref, sc.control_period_s)
    ctrl.start(
        TeamState(
            q=np.asarray(ik.q, float), dq=np.zeros(team.N), p_L=np.asarray(x0[:3], float),
            eta_L=np.asarray(x0[3:], float), v_L=np.zeros(6),
        )
    )  # fmt: skip
    return ctrl


def build(sc: Scenario, team_ik: tuple[TeamModel, IKResult] | None = None) -> Built:
    """Everything one run needs; fails (ConfigError, IKError) before any simulation."""
    team, ik = team_ik or build_team(sc)
    ctrl = build_controller_side(sc, team, ik)
    dist = list(sc.disturbances)  # the scenario's disturbance models are the objects
    for d in dist:
        d.check_team(team)
    req = plant_requirements(dist, team)
    plant = plant_config_model(sc.plant.kind).build(sc.plant, team, ik.q, req)
    return Built(sc, team, ik, plant, ctrl, dist)
