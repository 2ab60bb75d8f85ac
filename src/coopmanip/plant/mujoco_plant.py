"""The physical plant: the closed kinematic chain simulated by MuJoCo (theory §7).

Built programmatically with MjSpec from the controller's Pinocchio model of the same URDFs, so
that both see the same kinematics and inertias (MuJoCo cannot read the URDFs' .dae meshes, and
its URDF importer would fuse the fixed grasp frames away). What the plant adds:

- the load, a free body with its inertial frame set explicitly at the CoM (``ipos``, ``iquat``);
- one weld equality per arm between a site on the arm's grasp frame and a site on the load at
  the grasp (site-based welds: zero error at t = 0 when IK is exact);
- torque motors with the URDF effort limits as control ranges (MuJoCo clamps);
- capsule collision geometry along each link; arms collide with each other and with the load,
  except each grasping link with the load; links of one arm do not collide with each other;
- a divergence guard: auto-reset disabled, warnings and finite, bounded state checked after
  every step, :class:`~coopmanip.errors.DivergenceError` raised with the time and the cause.

(Over 500 lines on purpose: one class, the plant, whose construction from the Pinocchio model,
disturbance hooks, sensors and constraint-row readings all work on the same MjSpec and MjData;
the compiled decoding is already apart, in coopmanip.plant.mujoco_kernels.)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import mujoco
import numpy as np
import pinocchio as pin
from pydantic import Field, model_validator

from ..config import Strict
from ..errors import DivergenceError, ModelError
from ..geometry import Array, matrix_to_quat, rotation_log
from ..model.team import TeamModel, TeamState
from .base import PlantInput
from .mujoco_kernels import (
    guard_kernel,
    measure_kernel,
    noise_columns,
    sense_joints,
    weld_rows_kernel,
)
from .realism import REALISM_FIELDS, ArmErrors, Realism, draw_model_error, resolve

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
LOAD_BIT = 1 << 30
OBSTACLE_BIT = 1 << 29
PARK = np.array([0.0, 0.0, -5.0])


def _realism(description: str, le: float | None = None) -> Any:
    """A realism field (coopmanip.plant.realism): None takes the profile's value."""
    return Field(None, ge=0, le=le, allow_inf_nan=False, description=description)


class MujocoSettings(Strict):
    """``plant.kind: mujoco``: the physics settings (the one definition: the scenario schema
    uses this model). Defaults chosen by measurement on the paper scene, case A base, 10 s of
    the sinusoid: dt = 1 ms, weld time constant 2 ms give a weld violation of at most 0.61 um
    and 7.9 urad; 0.5 ms and 1 ms constants change the RMS tracking error by < 2 %.

    Attributes:
        timestep_s: physics step [s].
        integrator: "implicitfast", "euler", "rk4" or "implicit".
        weld_timeconst_s: time constant of the weld constraints' reference dynamics (solref[0]),
            at least twice the time step (else MuJoCo's constraint is unstable).
        weld_dampratio: damping ratio of the welds (solref[1]).
        weld_solimp: impedance of the welds (d0, dwidth, width, mid, power).
        solver_iterations / solver_tolerance: Newton solver settings.
        collisions: enable contacts (arm-arm and arm-load).
        max_joint_speed_rad_s / max_load_excursion_m: bounds of the divergence guard.
        realism, model_error_seed and the fields after them: the arms' and sensors' errors
            (coopmanip.plant.realism; None takes the profile's value). The joint torque
            sensors report tau_sensed = (1 + scale error) delivered torque + offset + drift t
            + torque_bias_nm + white Gaussian noise (torque_sensor_seed).
        wrist_force_torque: wrist force/torque sensors: the controller's measurement carries
            the wrench each weld transmits (grasp_wrenches) plus white Gaussian noise
            (wrench_noise_n / wrench_noise_nm, wrench_sensor_seed).
    """

    kind: Literal["mujoco"] = "mujoco"
    timestep_s: float = Field(0.001, gt=0, le=0.01, allow_inf_nan=False)
    integrator: Literal["implicitfast", "euler", "rk4", "implicit"] = "implicitfast"
    weld_timeconst_s: float = Field(0.002, gt=0, allow_inf_nan=False)
    weld_dampratio: float = Field(1.0, gt=0, allow_inf_nan=False)
    weld_solimp: tuple[float, float, float, float, float] = (0.99, 0.999, 0.001, 0.5, 2.0)
    solver_iterations: int = Field(100, ge=1)
    solver_tolerance: float = Field(1e-10, gt=0)
    collisions: bool = True
    max_joint_speed_rad_s: float = Field(50.0, gt=0)
    max_load_excursion_m: float = Field(2.0, gt=0)
    realism: Literal["exact", "lab", "harsh"] = Field(
        "exact",
        description="how far the plant's arms and sensors are from the controller's model "
        "(coopmanip.plant.realism): exact (a perfect twin), lab, harsh; any field below "
        "left unset takes the profile's value",
    )
    model_error_seed: int = Field(
        0, ge=0, description="seed of the arms' errors (masses, inertias, CoMs, sensor offsets)"
    )
    mass_error: float | None = _realism(
        "link masses: bound of the fractional error (at most 0.9: every link keeps a positive "
        "mass)",
        le=0.9,
    )
    inertia_error: float | None = _realism(
        "link inertias: bound of the fractional error (at most 0.9: positive inertias)", le=0.9
    )
    com_error_m: float | None = _realism(
        "link centres of mass: radius of the shift [m] (at most 0.2: inside an arm's link)",
        le=0.2,
    )
    friction_coulomb_frac: float | None = _realism(
        "joint Coulomb friction as a fraction of the effort limit", le=1.0
    )
    friction_viscous_nms: float | None = _realism(
        "joint viscous friction [N m s/rad] (at most 20: at 1 rad/s a quarter of a Franka "
        "joint's 87 N m; harmonic drives have 0.1-1)",
        le=20.0,
    )
    armature_kgm2: float | None = _realism(
        "rotor inertia reflected to each joint [kg m^2] (at most 1; arms have 0.01-0.3)", le=1.0
    )
    actuator_lag_s: float | None = _realism("first-order lag of the motors' torque [s]", le=0.1)
    loop_delay_periods: int | None = Field(
        None, ge=0, le=10, description="control periods between a command and its application"
    )
    encoder_resolution_rad: float | None = _realism("joint encoders' quantisation [rad]", le=0.1)
    rate_noise_rad_s: float | None = _realism(
        "measured joint rates: noise std [rad/s] (at most 1)", le=1.0
    )
    torque_noise_nm: float | None = _realism(
        "joint torque sensors: noise std [N m] (at most 10)", le=10.0
    )
    torque_offset_nm: float | None = _realism(
        "joint torque sensors: bound of each one's offset [N m] (at most 20)", le=20.0
    )
    torque_drift_nm_per_s: float | None = _realism(
        "joint torque sensors: bound of each one's drift rate [N m/s] (at most 1)", le=1.0
    )
    torque_scale_error: float | None = _realism(
        "joint torque sensors: bound of each one's scale error (fraction)", le=0.5
    )
    torque_bias_nm: float = Field(
        0.0, allow_inf_nan=False, description="joint torque sensors: a bias common to all [N m]"
    )
    torque_sensor_seed: int = Field(0, ge=0, description="seed of the sensors' noise")
    twist_noise_m_s: float | None = _realism(
        "measured load twist: linear noise std [m/s] (at most 0.1)", le=0.1
    )
    twist_noise_rad_s: float | None = _realism(
        "measured load twist: angular noise std [rad/s] (at most 1)", le=1.0
    )
    twist_sensor_seed: int = Field(1, ge=0, description="seed of the twist's noise")
    rate_sensor_seed: int = Field(2, ge=0, description="seed of the joint rates' noise")
    wrist_force_torque: bool = Field(
        False,
        description="a 6-axis force/torque sensor at each arm's wrist (the grasp): the "
        "controller measures the wrench each arm applies to the load (the allocation's fused "
        "mode needs it)",
    )
    wrench_noise_n: float | None = _realism(
        "wrist force/torque sensors: force noise std [N] (at most 50)", le=50.0
    )
    wrench_noise_nm: float | None = _realism(
        "wrist force/torque sensors: moment noise std [N m] (at most 5)", le=5.0
    )
    wrench_sensor_seed: int = Field(4, ge=0, description="seed of the wrist wrenches' noise")

    def realism_values(self) -> Realism:
        """The resolved realism: the profile, with every field set here on top."""
        return resolve(self.realism, {k: getattr(self, k) for k in REALISM_FIELDS})

    @model_validator(mode="after")
    def _stable_welds(self) -> MujocoSettings:
        if not self.weld_timeconst_s >= 2 * self.timestep_s:
            raise ValueError(
                f"plant.weld_timeconst_s: must be at least twice the time step "
                f"({2 * self.timestep_s} s), else MuJoCo's constraint is unstable"
            )
        return self

    @model_validator(mode="after")
    def _wrist_settings_need_wrist_sensors(self) -> MujocoSettings:
        """The wrist sensors' noise (other than none) and seed without the sensors would be
        ignored: an error."""
        if not self.wrist_force_torque:
            defaults = type(self).model_fields
            for name in ("wrench_noise_n", "wrench_noise_nm", "wrench_sensor_seed"):
                if getattr(self, name) not in (defaults[name].default, 0.0):
                    raise ValueError(
                        f"{name} = {getattr(self, name)!r} does not apply without wrist "
                        "sensors: it is read with plant.wrist_force_torque: true only"
                    )
        return self

    def build(self, team: TeamModel, q0: Array, requirements: dict[str, Any]) -> MujocoPlant:
        """The plant of this configuration (the registry's factory)."""
        return MujocoPlant(
            team,
            q0,
            self,
            load_mass_kg=requirements.get("load_mass_kg"),
            load_inertia_b=requirements.get("load_inertia_b"),
            lockable_joints=requirements.get("lockable_joints", ()),
            obstacles=requirements.get("obstacles", ()),
        )


@dataclass(frozen=True)
class MujocoViews:
    """See :meth:`MujocoPlant.compiled_views`. index = [q0, q1, d0, d1, load qpos adr, load dof
    adr]: arm joints are qpos[q0:q1], qvel[d0:d1], ctrl[:N]. guard = [max joint speed, max load
    excursion]."""

    qpos: Array
    qvel: Array
    ctrl: Array
    actuator_force: Array
    site_xpos: Array
    load_xpos: Array
    load_xmat: Array
    load_xfrc: Array
    warning_number: Array
    index: Any
    load_sites: Any
    eq_ids: Any
    eq_type: int
    badqacc: int
    load_p0: Array
    guard: Array
    nv: int


def _body_inertial(body: mujoco.MjsBody, mass: float, com: Array, inertia: Array) -> None:
    """Set a body's inertial frame explicitly (pitfall: leaving ipos/iquat unset moves the CoM)."""
    body.explicitinertial = True
    body.mass = float(mass)
    body.ipos = np.asarray(com, float)
    evals, evecs = np.linalg.eigh(0.5 * (inertia + inertia.T))
    if np.linalg.det(evecs) < 0:
        evecs[:, 0] = -evecs[:, 0]
    body.iquat = matrix_to_quat(evecs)
    body.inertia = np.maximum(evals, 1e-12)


class MujocoPlant:
    """MuJoCo closed-chain plant of a team (see module docstring).

    Args:
        team: the team model (its Pinocchio model defines kinematics and inertias).
        q0: initial joint angles, (N,), normally from IK.
        settings: physics settings.
        load_mass_kg / load_inertia_b: override the load's mass and inertia in the plant only
            (a payload mismatch: the controller keeps the nominal values).
    """

    def __init__(
        self,
        team: TeamModel,
        q0: Array,
        settings: MujocoSettings | None = None,
        *,
        load_mass_kg: float | None = None,
        load_inertia_b: Array | None = None,
        lockable_joints: tuple[int, ...] | list[int] = (),
        obstacles: tuple[Any, ...] | list[Any] = (),
    ) -> None:
        self.team = team
        self.settings = s = settings or MujocoSettings()
        self.realism = r = s.realism_values()
        # one draw of the arms' errors (coopmanip.plant.realism); the controller never sees it
        self.model_error: ArmErrors = draw_model_error(r, s.model_error_seed, team.N, team.N)
        # the twist sensor's noise std per row (linear, angular), or None without noise
        noisy = r.twist_noise_m_s > 0 or r.twist_noise_rad_s > 0
        self._twist_scale = (
            np.repeat([r.twist_noise_m_s, r.twist_noise_rad_s], 3) if noisy else None
        )
        # the wrist sensors' noise std per row of h (6n,), or None without noise
        noisy = r.wrench_noise_n > 0 or r.wrench_noise_nm > 0
        self._wrench_scale = (
            np.tile(np.repeat([r.wrench_noise_n, r.wrench_noise_nm], 3), team.n) if noisy else None
        )
        self._q0 = np.asarray(q0, float).copy()
        self.lockable = sorted(set(int(k) for k in lockable_joints))
        self.obstacles = list(obstacles)
        self.spec = self._build_spec(team, q0, load_mass_kg, load_inertia_b)
        try:
            self.model = self.spec.compile()
        except Exception as exc:  # mujoco raises ValueError with the compiler message
            raise ModelError(f"MuJoCo could not compile the team: {exc}") from exc
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.timestep_s = s.timestep_s
        self._arm_jnt = [m.joint(f"j{k}").id for k in range(team.N)]
        self.qadr = np.array([m.jnt_qposadr[j] for j in self._arm_jnt])
        self.dadr = np.array([m.jnt_dofadr[j] for j in self._arm_jnt])
        self.load_body = m.body("load").id
        lj = m.body_jntadr[self.load_body]
        self.load_qadr = m.jnt_qposadr[lj]
        self.load_dadr = m.jnt_dofadr[lj]
        self.arm_sites = [m.site(f"grasp_arm{i}").id for i in range(team.n)]
        self.load_sites = [m.site(f"grasp_load{i}").id for i in range(team.n)]
        self.eq_ids = [m.equality(f"weld{i}").id for i in range(team.n)]
        self._eq_id_arr = np.array(self.eq_ids, dtype=np.int64)
        self.act_ids = np.array([m.actuator(f"motor{k}").id for k in range(team.N)])
        self._load_p0 = np.asarray(team.spec.load_position0_m, float).copy()
        # the arm joints occupy contiguous ranges of qpos / qvel / ctrl (checked)
        self._q0i, self._q1i = int(self.qadr[0]), int(self.qadr[-1]) + 1
        self._d0, self._d1 = int(self.dadr[0]), int(self.dadr[-1]) + 1
        if not (
            (np.diff(self.qadr) == 1).all()
            and (np.diff(self.dadr) == 1).all()
            and (self.act_ids == np.arange(team.N)).all()
        ):
            raise ModelError("arm joints are not contiguous in the MuJoCo model")
        self.lock_eq = {k: m.equality(f"lock{k}").id for k in self.lockable}
        self.obstacle_mocap = [
            m.body_mocapid[m.body(f"obstacle{i}").id] for i in range(len(self.obstacles))
        ]
        self.obstacle_geoms = np.array(
            [m.geom(f"obstacle{i}").id for i in range(len(self.obstacles))], dtype=int
        )
        self._weld_cache: tuple[float, int, tuple] | None = None
        self.reset()

    # -- construction -----------------------------------------------------------------
    def _build_spec(
        self, team: TeamModel, q0: Array, load_mass: float | None, load_inertia: Array | None
    ) -> mujoco.MjSpec:
        s = self.settings
        pm = team.model
        spec = mujoco.MjSpec()
        spec.modelname = "coopmanip_team"
        spec.compiler.degree = False  # MjSpec defaults to degrees: joint ranges here are radians
        spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
        opt = spec.option
        opt.timestep = s.timestep_s
        opt.integrator = {
            "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
            "euler": mujoco.mjtIntegrator.mjINT_EULER,
            "rk4": mujoco.mjtIntegrator.mjINT_RK4,
            "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
        }[s.integrator]
        opt.iterations = s.solver_iterations
        opt.tolerance = s.solver_tolerance
        opt.jacobian = mujoco.mjtJacobian.mjJAC_DENSE
        opt.gravity = np.array([0.0, 0.0, -9.81])
        opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        if not s.collisions:
            opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT

        bodies: dict[int, mujoco.MjsBody] = {0: spec.worldbody}
        arm_of_joint: dict[int, int] = {}
        # Joint index k in gamma <-> Pinocchio joint k+1 (all one-DoF joints, nq == nv).
        for j in range(1, pm.njoints):
            jm = pm.joints[j]
            k = jm.idx_v
            arm = next(i for i, sl in enumerate(team.arm_slices) if sl.start <= k < sl.stop)
            arm_of_joint[j] = arm
            X = pm.jointPlacements[j]
            parent = bodies[pm.parents[j]]
            b = parent.add_body(
                name=f"{pm.names[j]}", pos=X.translation.copy(), quat=matrix_to_quat(X.rotation)
            )
            Y = pm.inertias[j]
            err = self.model_error
            _body_inertial(
                b,
                Y.mass * err.mass_factor[k],
                np.array(Y.lever) + err.com_shift_m[k],
                np.array(Y.inertia) * err.inertia_factor[k],
            )
            short = jm.shortname()
            if short.startswith("JointModelR") and short[-1] in _AXES and "Unaligned" not in short:
                axis = _AXES[short[-1]]
            elif short == "JointModelRevoluteUnaligned":
                axis = tuple(np.asarray(jm.axis, float))
            else:
                raise ModelError(f"joint {pm.names[j]} has unsupported type {short}")
            b.add_joint(
                name=f"j{k}",
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=axis,
                range=[pm.lowerPositionLimit[k], pm.upperPositionLimit[k]],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                frictionloss=self.realism.friction_coulomb_frac * float(team.effort_limit[k]),
                damping=self.realism.friction_viscous_nms,
                armature=self.realism.armature_kgm2,
            )
            bodies[j] = b
        # Grasp sites on the arms.
        grasp_joint = []
        for i, fid in enumerate(team.grasp_frame_ids):
            fr = pm.frames[fid]
            pj = fr.parentJoint
            grasp_joint.append(pj)
            bodies[pj].add_site(
                name=f"grasp_arm{i}",
                pos=fr.placement.translation.copy(),
                quat=matrix_to_quat(fr.placement.rotation),
                size=[0.01, 0, 0],
            )
        # Collision capsules along the links.
        all_arms = (1 << team.n) - 1
        for j in range(1, pm.njoints):
            arm = arm_of_joint[j]
            radius = team.spec.arms[arm].description.capsule_radius_m
            ends = [
                np.array(pm.jointPlacements[c].translation)
                for c in range(1, pm.njoints)
                if pm.parents[c] == j
            ]
            if j in grasp_joint:
                i = grasp_joint.index(j)
                ends.append(np.array(pm.frames[team.grasp_frame_ids[i]].placement.translation))
            contype = 1 << arm
            conaff = (all_arms & ~contype) | LOAD_BIT
            for e in ends or [np.zeros(3)]:
                if np.linalg.norm(e) < 1e-3:
                    bodies[j].add_geom(
                        type=mujoco.mjtGeom.mjGEOM_SPHERE,
                        size=[radius, 0, 0],
                        contype=contype,
                        conaffinity=conaff,
                        mass=0,
                    )
                else:
                    bodies[j].add_geom(
                        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                        size=[radius, 0, 0],
                        fromto=np.concatenate([np.zeros(3), e]),
                        contype=contype,
                        conaffinity=conaff,
                        mass=0,
                    )
        # The load: a free body whose frame is its CoM.
        load = team.spec.load
        T0 = team.spec.T_world_load0
        lb = spec.worldbody.add_body(
            name="load", pos=T0.translation.copy(), quat=matrix_to_quat(T0.rotation)
        )
        lb.add_freejoint(name="load_free")
        mass = load.mass_kg if load_mass is None else float(load_mass)
        inertia = np.asarray(load.inertia_b_kgm2 if load_inertia is None else load_inertia)
        _body_inertial(lb, mass, np.zeros(3), inertia)
        lb.add_geom(
            name="load_box",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=np.asarray(load.box_size_m) / 2.0,
            pos=np.asarray(load.box_offset_b_m),
            contype=LOAD_BIT,
            conaffinity=all_arms,
            mass=0,
            rgba=[0.8, 0.5, 0.2, 1],
        )
        for i, g in enumerate(team.spec.grasps):
            lb.add_site(
                name=f"grasp_load{i}",
                pos=np.asarray(g.r_b_m, float),
                quat=matrix_to_quat(np.asarray(g.R_load_grasp)),
                size=[0.01, 0, 0],
            )
            spec.add_exclude(bodyname1=pm.names[grasp_joint[i]], bodyname2="load")
        for i in range(team.n):
            eq = spec.add_equality(
                name=f"weld{i}",
                type=mujoco.mjtEq.mjEQ_WELD,
                objtype=mujoco.mjtObj.mjOBJ_SITE,
                name1=f"grasp_arm{i}",
                name2=f"grasp_load{i}",
            )
            eq.solref = [s.weld_timeconst_s, s.weld_dampratio]
            eq.solimp = list(s.weld_solimp)
            data = np.array(eq.data, dtype=float)  # length mjNEQDATA (11 or 12 by version)
            data[:10] = [0, 0, 0, 0, 0, 0, 1, 0, 0, 0]  # anchor, relpose (unused by site welds)
            data[10] = 1.0  # torquescale
            eq.data = data
        for k in self.lockable:  # brakes for "locked" joint failures, engaged at run time
            eq = spec.add_equality(
                name=f"lock{k}",
                type=mujoco.mjtEq.mjEQ_JOINT,
                objtype=mujoco.mjtObj.mjOBJ_JOINT,
                name1=f"j{k}",
            )
            eq.active = False
            data = np.zeros(len(eq.data))
            data[0] = float(q0[k])  # polycoef: q_k = data[0] (reset when the lock engages)
            eq.data = data
            eq.solref = [s.weld_timeconst_s, 1.0]
        for i, ob in enumerate(self.obstacles):  # struck bodies of "collision" disturbances
            b = spec.worldbody.add_body(name=f"obstacle{i}", mocap=True, pos=PARK.copy())
            b.add_geom(
                name=f"obstacle{i}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[ob.half_size_m] * 3,
                contype=OBSTACLE_BIT,
                conaffinity=all_arms,
                rgba=[0.6, 0.1, 0.1, 1],
            )
        for k in range(team.N):
            a = spec.add_actuator(
                name=f"motor{k}", target=f"j{k}", trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
            a.set_to_motor()
            if self.realism.actuator_lag_s > 0:  # torque = a filtered command (first order)
                a.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
                prm = np.zeros(len(a.dynprm))
                prm[0] = self.realism.actuator_lag_s
                a.dynprm = prm
            lim = float(team.effort_limit[k])
            if lim > 0:
                a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
                a.ctrlrange = [-lim, lim]
        return spec

    # -- state --------------------------------------------------------------------------
    def reset(self) -> None:
        self._weld_cache = None
        self._sensor_rng = np.random.default_rng(self.settings.torque_sensor_seed)
        self._twist_rng = np.random.default_rng(self.settings.twist_sensor_seed)
        self._rate_rng = np.random.default_rng(self.settings.rate_sensor_seed)
        self._wrench_rng = np.random.default_rng(self.settings.wrench_sensor_seed)
        self._pending: list[Array] = []  # the commands on their way (loop_delay_periods)
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qadr] = self._q0
        mujoco.mj_forward(self.model, self.data)
        self._obstacle_paths = [self._obstacle_path(ob) for ob in self.obstacles]

    # -- disturbance hooks --------------------------------------------------------------
    def set_joint_lock(self, k: int, on: bool) -> None:
        """Engage (at the joint's current angle) or release the brake of joint k."""
        eq = self.lock_eq[k]
        d = self.data
        if on and not d.eq_active[eq]:
            self.model.eq_data[eq, 0] = d.qpos[self.qadr[k]]
        d.eq_active[eq] = 1 if on else 0

    def _obstacle_path(self, ob: Any) -> tuple[Array, Array]:
        """(start, final) centre of an obstacle: final is depth_m inside first contact with the
        midpoint of the struck link's capsule at the initial configuration."""
        pm = self.team.model
        jid = self.team.arm_slices[ob.arm].start + ob.joint + 1
        body = self.model.body(pm.names[jid]).id
        children = [c for c in range(1, pm.njoints) if pm.parents[c] == jid]
        local = (
            np.array(pm.jointPlacements[children[0]].translation) / 2.0 if children else np.zeros(3)
        )
        mid = self.data.xpos[body] + self.data.xmat[body].reshape(3, 3) @ local
        radius = self.team.spec.arms[ob.arm].description.capsule_radius_m
        d = np.asarray(ob.direction, float)
        final = mid + d * (radius + ob.half_size_m - ob.depth_m)
        return final + 0.15 * d, final

    def place_obstacles(self, t: float) -> None:
        for ob, mid, (start, final) in zip(
            self.obstacles, self.obstacle_mocap, self._obstacle_paths, strict=True
        ):
            if t < ob.t_start_s or t >= ob.t_end_s + ob.ramp_s:
                pos = PARK
            elif t < ob.t_start_s + ob.ramp_s:
                a = (t - ob.t_start_s) / ob.ramp_s
                pos = start + a * (final - start)
            elif t < ob.t_end_s:
                pos = final
            else:
                a = (t - ob.t_end_s) / ob.ramp_s
                pos = final + a * (start - final)
            self.data.mocap_pos[mid] = pos

    def obstacle_contact_force(self) -> float:
        """Total normal force [N] of the contacts that involve an obstacle (last solve)."""
        d = self.data
        if d.ncon == 0 or len(self.obstacle_geoms) == 0:
            return 0.0
        total = 0.0
        f6 = np.zeros(6)
        for c in range(d.ncon):
            con = d.contact[c]
            if con.geom1 in self.obstacle_geoms or con.geom2 in self.obstacle_geoms:
                mujoco.mj_contactForce(self.model, d, c, f6)
                total += abs(f6[0])
        return total

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def measure(self) -> TeamState:
        d = self.data
        q, dq, p, eta, v = measure_kernel(
            d.qpos,
            d.qvel,
            self._q0i,
            self._q1i,
            self._d0,
            self._d1,
            int(self.load_qadr),
            int(self.load_dadr),
        )
        if self._twist_scale is not None:
            v = v + self._twist_scale * self._twist_rng.standard_normal(6)
        r = self.realism
        if r.joint_sensors:
            q, dq = sense_joints(q, dq, r.encoder_resolution_rad, self._rate_noise(1)[0])
        h = None
        if self.settings.wrist_force_torque:
            h = self.grasp_wrenches().copy()
            if self._wrench_scale is not None:
                h += self._wrench_scale * self._wrench_rng.standard_normal(h.shape[0])
        return TeamState(
            q=q, dq=dq, p_L=p, eta_L=eta, v_L=v, tau_sensed=self.sense_torque(), h_sensed=h
        )

    def _rate_noise(self, steps: int) -> Array:
        """The joint rates' noise of the next ``steps`` measurements, (steps, N)."""
        sd = self.realism.rate_noise_rad_s
        if sd == 0:
            return np.zeros((steps, self.team.N))
        return sd * self._rate_rng.standard_normal((steps, self.team.N))

    def sense_torque(self) -> Array:
        """What the joint torque sensors read, (N,) [N m]: the torque each motor delivered
        over the last step (MuJoCo's actuator_force: ctrl after every disturbance and the
        effort limits, through the motor's lag), through the sensor's scale, plus its offset,
        drift, the common bias and noise (one draw per call)."""
        gain, add = self._torque_sensor_errors(np.array([self.data.time]), 1)
        return gain * self.data.actuator_force[self.act_ids] + add[0]

    def _torque_sensor_errors(self, times: Array, steps: int) -> tuple[Array, Array]:
        """(gain (N,), additive error (steps, N)) of the torque sensors at ``times``."""
        s, r, err = self.settings, self.realism, self.model_error
        N = self.team.N
        add = np.zeros((steps, N)) + s.torque_bias_nm + err.torque_offset_nm
        add += np.asarray(times, float)[:, None] * err.torque_drift_nm_per_s
        if r.torque_noise_nm > 0:
            add += r.torque_noise_nm * self._sensor_rng.standard_normal((steps, N))
        return err.torque_scale, add

    def sensor_noise_table(self, steps: int, control_period_s: float) -> Array:
        """The sensors' errors for the next ``steps`` calls of :meth:`measure`, one per
        control period, (steps, 3N + 6 + 6n): the torque sensors' additive error (offset,
        drift, bias, noise), the twist's noise, the torque sensors' gain, the joint rates'
        noise, the wrist wrenches' noise (zero without the sensors); the same draws, in the same
        order (the compiled loop reads them from this table)."""
        N, n = self.team.N, self.team.n
        nsub = int(round(control_period_s / self.timestep_s))
        # the times measure() sees: MuJoCo's clock after k periods of nsub steps
        times = self.data.time + np.arange(steps) * (nsub * self.timestep_s)
        gain, add = self._torque_sensor_errors(times, steps)
        c_add, c_twist, c_gain, c_rate, c_wrench = noise_columns(N)
        out = np.zeros((steps, c_wrench + 6 * n))
        out[:, c_add : c_add + N] = add
        if self._twist_scale is not None:
            noise = self._twist_scale * self._twist_rng.standard_normal((steps, 6))
            out[:, c_twist : c_twist + 6] = noise
        out[:, c_gain : c_gain + N] = gain
        out[:, c_rate : c_rate + N] = self._rate_noise(steps)
        if self.settings.wrist_force_torque and self._wrench_scale is not None:
            noise = self._wrench_scale * self._wrench_rng.standard_normal((steps, 6 * n))
            out[:, c_wrench:] = noise
        return out

    def delay_command(self, ctrl: Array) -> None:
        """The loop's delay (``loop_delay_periods``): ctrl (N,) holds the command just sent;
        replace it, in place, by the one sent that many periods ago (the first command
        stands in for those before it)."""
        d = self.realism.loop_delay_periods
        if d == 0:
            return
        if not self._pending:
            self._pending = [ctrl.copy() for _ in range(d)]
        self._pending.append(ctrl.copy())
        ctrl[:] = self._pending.pop(0)

    def load_rotation(self) -> Array:
        a = self.load_qadr
        R = np.empty(9)
        mujoco.mju_quat2Mat(R, self.data.qpos[a + 3 : a + 7])
        return R.reshape(3, 3)

    # -- stepping -----------------------------------------------------------------------
    def step(self, u: PlantInput, n_steps: int = 1) -> None:
        """Hold ``u.tau`` (clipped to the effort limits) and ``u.load_wrench_w`` for n_steps."""
        d = self.data
        d.ctrl[: self.team.N] = u.tau
        self.delay_command(d.ctrl[: self.team.N])
        if u.load_wrench_w is not None:
            d.xfrc_applied[self.load_body] = u.load_wrench_w
        else:
            d.xfrc_applied[self.load_body] = 0.0
        for _ in range(n_steps):
            mujoco.mj_step(self.model, d)
            self.check_state()

    def applied_torque(self) -> Array:
        """Joint torques the motors applied in the last step (ctrl clamped to the effort
        limits by MuJoCo), (N,)."""
        return self.data.actuator_force[self.act_ids]

    def check_state(self) -> None:
        """Raise DivergenceError on a MuJoCo warning, a non-finite state, a joint faster than
        the bound or a load far from its start (compiled check: coopmanip.plant.mujoco_kernels)."""
        d, s = self.data, self.settings
        if d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0:
            raise self.divergence(4, 0.0, -1)
        code, value, k = guard_kernel(
            d.qvel,
            d.qpos,
            self._d0,
            self._d1,
            int(self.load_qadr),
            self._load_p0,
            s.max_joint_speed_rad_s,
            s.max_load_excursion_m,
        )
        if code != 0:
            raise self.divergence(code, value, k)

    def divergence(self, code: int, value: float, k: int) -> DivergenceError:
        """The error for a failed state check (codes of
        coopmanip.plant.mujoco_kernels.guard_kernel, and 4 for MuJoCo's bad-acceleration
        warning), at the current time."""
        t, s = float(self.data.time), self.settings
        if code == 4:
            return DivergenceError(t, "MuJoCo warning mjWARN_BADQACC")
        if code == 1:
            return DivergenceError(t, "qpos/qvel not finite")
        if code == 2:
            return DivergenceError(
                t, f"joint {k} speed {value:.3g} rad/s exceeds {s.max_joint_speed_rad_s}"
            )
        return DivergenceError(t, f"load moved {value:.3g} m from its start")

    # -- zero-copy access for the compiled closed loop ------------------------------------
    def compiled_views(self) -> MujocoViews:
        """Views onto this plant's MjData (fixed buffers: valid for the plant's life) and the
        indices the compiled loop (coopmanip.sim.compiled) needs."""
        d, s = self.data, self.settings
        return MujocoViews(
            qpos=d.qpos,
            qvel=d.qvel,
            ctrl=d.ctrl,
            actuator_force=d.actuator_force,
            site_xpos=d.site_xpos,
            load_xpos=d.xpos[self.load_body],
            load_xmat=d.xmat[self.load_body],
            load_xfrc=d.xfrc_applied[self.load_body],
            warning_number=d.warning.number,
            index=np.array(
                [self._q0i, self._q1i, self._d0, self._d1, self.load_qadr, self.load_dadr],
                np.int64,
            ),
            load_sites=np.array(self.load_sites, np.int64),
            eq_ids=self._eq_id_arr,
            eq_type=int(mujoco.mjtConstraint.mjCNSTR_EQUALITY),
            badqacc=int(mujoco.mjtWarning.mjWARN_BADQACC),
            load_p0=self._load_p0,
            guard=np.array([s.max_joint_speed_rad_s, s.max_load_excursion_m]),
            nv=int(self.model.nv),
        )

    def raw_step(self) -> None:
        """One mj_step with the ctrl and xfrc already in MjData, without the guard (the
        compiled loop checks the state itself; everyone else calls :meth:`step`)."""
        mujoco.mj_step(self.model, self.data)

    def constraint_rows(self) -> tuple[Array, Array, Array, Array, Array]:
        """The last solve's constraint rows (efc_J flat, efc_force, efc_pos, efc_type,
        efc_id): new views every step (MuJoCo reallocates them)."""
        d = self.data
        return d.efc_J, d.efc_force, d.efc_pos, d.efc_type, d.efc_id

    # -- analysis-only quantities -------------------------------------------------------------
    def _weld_rows(self) -> tuple[bool, Array, Array, Array]:
        d = self.data
        key = (float(d.time), int(d.nefc))
        if self._weld_cache is not None and self._weld_cache[:2] == key:
            return self._weld_cache[2]
        J = d.efc_J.reshape(d.nefc, self.model.nv)
        out = weld_rows_kernel(
            J,
            d.efc_force,
            d.efc_pos,
            d.efc_type,
            d.efc_id,
            self._eq_id_arr,
            int(mujoco.mjtConstraint.mjCNSTR_EQUALITY),
            int(self.load_dadr),
            d.xmat[self.load_body].reshape(3, 3),  # the load's pose of the constraint solve
            d.site_xpos[self.load_sites],
            d.xpos[self.load_body].copy(),
        )
        self._weld_cache = (*key, out)
        return out

    def grasp_wrenches(self) -> Array:
        """h measured: the wrench each weld transmits to the load, [f_i; m_i about grasp point
        i], world, stacked (6n,) (theory §1 convention), from the last constraint solve, with
        the load's pose of that solve (MjData's xpos, xmat: after mj_step they are of the
        step's start, as the rows are, while qpos is already the next state's; with qpos the
        moment was off by v_L T x f, up to 0.035 N m at the joints in a violent collision)."""
        m, d = self.model, self.data
        n = self.team.n
        if d.nefc == 0:
            return np.zeros(6 * n)
        ok, h, _, _ = self._weld_rows()
        if ok:
            return h
        J = d.efc_J.reshape(d.nefc, m.nv)
        la = self.load_dadr
        R, p_L = d.xmat[self.load_body].reshape(3, 3), d.xpos[self.load_body]
        eq_rows = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
        for i, eq in enumerate(self.eq_ids):
            rows = eq_rows & (d.efc_id == eq)
            gen = J[rows][:, la : la + 6].T @ d.efc_force[rows]
            f = gen[:3]
            m_com = R @ gen[3:]
            r_i = d.site_xpos[self.load_sites[i]] - p_L
            h[6 * i : 6 * i + 3] = f
            h[6 * i + 3 : 6 * i + 6] = m_com - np.cross(r_i, f)
        return h

    def weld_arm_torques(self) -> tuple[Array, Array]:
        """(tau_weld, JTh), (N,) each, of the last constraint solve (after mj_step: the step's
        start): tau_weld the generalized force each weld puts on its arm's joints (its
        constraint rows' arm columns), JTh = J_i^T h_i with h_i the measured wrist wrench
        (:meth:`grasp_wrenches`) and J_i MuJoCo's Jacobian of arm i's grasp site. Each side's
        force acts at its own site, so the arm feels -h_i there: tau_weld = -JTh to rounding
        (tests/test_plant.py; tools/weld_sides.py over a run)."""
        m, d = self.model, self.data
        N = self.team.N
        tau_weld, JTh = np.zeros(N), np.zeros(N)
        if d.nefc == 0:
            return tau_weld, JTh
        J = d.efc_J.reshape(d.nefc, m.nv)
        h = self.grasp_wrenches()
        eq = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
        offs = self.team.arm_offsets
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for i in range(self.team.n):
            a0, a1 = offs[i], offs[i + 1]
            dofs = self.dadr[a0:a1]
            rows = (d.efc_type == eq) & (d.efc_id == self.eq_ids[i])
            tau_weld[a0:a1] = J[rows][:, dofs].T @ d.efc_force[rows]
            mujoco.mj_jacSite(m, d, jp, jr, self.arm_sites[i])
            JTh[a0:a1] = np.vstack([jp, jr])[:, dofs].T @ h[6 * i : 6 * i + 6]
        return tau_weld, JTh

    def weld_violation(self) -> tuple[Array, Array]:
        """Grasp constraint violation per arm: position [m] and orientation [rad], (n,) each,
        from the welds' constraint residuals (efc_pos) of the last solve; MuJoCo's rotational
        residual is the vector part v of the error quaternion, so the angle is 2 asin |v|
        (held against :meth:`weld_violation_exact` by a test)."""
        if self.data.nefc > 0:
            ok, _, pos, ang = self._weld_rows()
            if ok:
                return pos, ang
        return self.weld_violation_exact()

    def weld_violation_exact(self) -> tuple[Array, Array]:
        """Site-to-site distance [m] and geodesic angle [rad] of each weld, from the current
        kinematics, (n,) each."""
        d = self.data
        pos, ang = np.zeros(self.team.n), np.zeros(self.team.n)
        for i, (sa, sl) in enumerate(zip(self.arm_sites, self.load_sites, strict=True)):
            pos[i] = np.linalg.norm(d.site_xpos[sa] - d.site_xpos[sl])
            Ra = d.site_xmat[sa].reshape(3, 3)
            Rl = d.site_xmat[sl].reshape(3, 3)
            ang[i] = np.linalg.norm(rotation_log(Ra.T @ Rl))
        return pos, ang

    def load_acceleration(self) -> Array:
        """dv_L = [d^2 p_L/dt^2; domega/dt], world, (6,), from the last forward pass."""
        d, la = self.data, self.load_dadr
        R = self.load_rotation()
        return np.concatenate([d.qacc[la : la + 3], R @ d.qacc[la + 3 : la + 6]])

    def contact_count(self) -> int:
        return int(self.data.ncon)

    def grasp_site_pose(self, i: int) -> pin.SE3:
        d = self.data
        return pin.SE3(
            d.site_xmat[self.arm_sites[i]].reshape(3, 3).copy(),
            d.site_xpos[self.arm_sites[i]].copy(),
        )
