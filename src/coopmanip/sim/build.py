"""From a validated :class:`~coopmanip.scenario.schema.Scenario` to the objects of one run."""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.allocation import AllocatedController, AllocationSettings
from ..control.baselines import TraditionalController
from ..control.controller import AdaptiveController
from ..control.decentralized import DecentralizedAdaptiveController
from ..control.gains import TABLE_I_A, TABLE_I_B, GainsA, GainsB
from ..control.reference import MinimumJerk, Sinusoid
from ..disturbances import (
    Collision,
    JointFailure,
    LoadWrench,
    PayloadMismatch,
    TorqueBias,
    TorqueSaturation,
    plant_requirements,
)
from ..errors import ConfigError
from ..model.arms import ArmDescription, builtin_arm, custom_arm
from ..model.ik import IKResult, solve_initial_configuration
from ..model.load import LoadSpec
from ..model.scenes import ring_team
from ..model.team import TeamModel, TeamState
from ..plant.ideal import IdealPlant
from ..plant.mujoco_plant import MujocoPlant, MujocoSettings
from ..scenario.schema import ArmEntry, Scenario


@dataclass
class Built:
    scenario: Scenario
    team: TeamModel
    ik: IKResult
    plant: Any
    controller: AdaptiveController
    disturbances: list[Any]


def arm_description(e: ArmEntry, i: int) -> ArmDescription:
    if e.arm is not None:
        d = builtin_arm(e.arm)
        if e.capsule_radius_m is not None:
            d = ArmDescription(
                d.name, d.urdf_path, d.grasp_frame, d.approach_axis, e.capsule_radius_m, d.nominal_q
            )
        return d
    assert e.urdf is not None and e.grasp_frame is not None  # ensured by the schema
    return custom_arm(
        e.urdf,
        e.grasp_frame,
        approach_axis=tuple(e.approach_axis or (0.0, 0.0, 1.0)),  # type: ignore
        capsule_radius_m=e.capsule_radius_m or 0.04,
    )


def _merged(
    table: dict[str, dict[str, Any]], user: dict[str, dict[str, Any]] | None
) -> dict[str, dict[str, Any]]:
    out = copy.deepcopy(table)
    for k, v in (user or {}).items():
        out[k] = {**out.get(k, {}), **v}
    return out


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
    key = sc.team.model_dump_json() + sc.load.model_dump_json()
    ik = _IK_CACHE.get(key)
    if ik is None:
        ik = solve_initial_configuration(team)
        if len(_IK_CACHE) >= 32:
            _IK_CACHE.pop(next(iter(_IK_CACHE)))
        _IK_CACHE[key] = ik
    return team, dataclasses.replace(ik, q=ik.q.copy(), sigma_min=ik.sigma_min.copy())


# IK is deterministic and a sweep builds the same team for every run: solve it once per
# process (keyed on the team and load configuration, the only inputs of the IK).
_IK_CACHE: dict[str, IKResult] = {}


def disturbance(d: Any) -> Any:
    """The disturbance object of one scenario entry."""
    if d.kind == "torque_saturation":
        return TorqueSaturation(d.arm, d.joint, d.limit_nm, d.t_start_s, d.t_end_s)
    if d.kind == "joint_failure":
        return JointFailure(d.arm, d.joint, d.mode, d.t_start_s, d.t_end_s)
    if d.kind == "torque_bias":
        return TorqueBias(d.arm, d.joint, d.bias_nm, d.t_start_s, d.t_end_s)
    if d.kind == "load_wrench":
        return LoadWrench(
            tuple(d.wrench_w),
            d.t_start_s,
            d.t_end_s,  # type: ignore[arg-type]
            d.pulse_period_s,
            d.duty,
        )
    if d.kind == "payload_mismatch":
        return PayloadMismatch(d.mass_scale, d.inertia_scale)
    if d.kind == "collision":
        return Collision(
            d.arm,
            d.joint,
            d.t_start_s,
            d.t_end_s,
            tuple(d.direction),
            d.depth_m,
            d.half_size_m,
            d.ramp_s,
        )  # type: ignore
    raise ConfigError("disturbance.kind", d.kind, "a known disturbance kind")


def build(sc: Scenario, team_ik: tuple[TeamModel, IKResult] | None = None) -> Built:
    """Everything one run needs; fails (ConfigError, IKError) before any simulation."""
    team, ik = team_ik or build_team(sc)
    x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
    r = sc.reference
    if r.kind == "sinusoid":
        ref: Any = Sinusoid.create(x0, r.amplitude, r.period_s, r.phase_rad, r.blend_s)
    else:
        ref = MinimumJerk.create(x0, x0 + np.asarray(r.displacement), r.t0_s, r.duration_s)
    c = sc.controller
    dofs = [sl.stop - sl.start for sl in team.arm_slices]
    gains = (
        GainsA.from_kinds(_merged(TABLE_I_A, c.gains_a), team.n, team.N)
        if c.case == "a"
        else GainsB.from_kinds(_merged(TABLE_I_B, c.gains_b), team.n, dofs)
    )
    if c.kind == "decentralized":
        ctrl: Any = DecentralizedAdaptiveController(team, ref)
    elif c.kind == "traditional":
        gb = GainsB.from_kinds(_merged(TABLE_I_B, c.gains_b), team.n, dofs)
        ctrl = TraditionalController(team, ref, gb)
    else:
        ctrl = AdaptiveController(
            team,
            c.case,
            ref,
            gains,
            adaptive=c.adaptive,
            feedforward=c.feedforward,
            gamma_d_reading=c.gamma_d_reading,
            null_space_damping=c.null_space_damping,
            disturbance_map=c.disturbance_map,
        )
    if c.allocation != "none":
        ctrl = AllocatedController(
            ctrl,
            AllocationSettings(c.allocation, c.allocation_detect_nm, c.allocation_recover_nm_per_s),
            sc.control_period_s,
        )
    dist = [disturbance(d) for d in sc.disturbances]
    for d in dist:
        d.validate(team)
    req = plant_requirements(dist, team)
    p = sc.plant
    if p.kind == "mujoco":
        settings = MujocoSettings(
            timestep_s=p.timestep_s,
            integrator=p.integrator,
            weld_timeconst_s=p.weld_timeconst_s,
            weld_dampratio=p.weld_dampratio,
            collisions=p.collisions,
            torque_noise_nm=p.torque_noise_nm,
            torque_bias_nm=p.torque_bias_nm,
            torque_sensor_seed=p.torque_sensor_seed,
        )
        plant: Any = MujocoPlant(
            team,
            ik.q,
            settings,
            load_mass_kg=req.get("load_mass_kg"),
            load_inertia_b=req.get("load_inertia_b"),
            lockable_joints=req["lockable_joints"],
            obstacles=req["obstacles"],
        )
    else:
        if req["lockable_joints"] or req["obstacles"]:
            raise ConfigError(
                "plant.kind",
                "ideal",
                "locked joints and collisions need the MuJoCo plant (plant.kind: mujoco)",
            )
        s0 = TeamState(
            ik.q.copy(),
            np.zeros(team.N),
            np.asarray(team.spec.load_position0_m),
            np.asarray(team.spec.load_rpy0_rad, float).copy(),
            np.zeros(6),
        )
        plant_team = team
        if "load_mass_kg" in req:  # the ideal plant integrates a model with the other payload
            load = team.spec.load
            other = LoadSpec.create(
                req["load_mass_kg"], req["load_inertia_b"], load.box_size_m, load.box_offset_b_m
            )
            plant_team = TeamModel(dataclasses.replace(team.spec, load=other))
        plant = IdealPlant(plant_team, s0, p.timestep_s)
    return Built(sc, team, ik, plant, ctrl, dist)
