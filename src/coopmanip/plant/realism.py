"""Arms that differ from their model and sensors as a lab has them (theory §12): the profiles
``exact | lab | harsh`` of ``plant.realism`` and the draws of one model error.

The controller always keeps the nominal URDF; everything here acts on the MuJoCo plant only
(:mod:`coopmanip.plant.mujoco_plant`): its bodies' inertial parameters, its joints' friction and
rotor inertia, its actuators' lag, the loop's delay, and what its sensors report.

Representative values (``lab``; ``harsh`` is about twice them; ``exact`` is all zero, today's
perfect twin):

==============================  ==========  ====================================================
effect                          lab         source or reasoning
==============================  ==========  ====================================================
link masses                     +-10 %      CAD-derived URDF inertias are off by 5-20 % (§12)
link inertias (about the CoM)   +-10 %      same; one factor per body keeps them physical
centres of mass                 1 cm        a ball of this radius (§12: ~1 cm)
Coulomb friction                1.5 % of    "a few % of the rated torque": the URDF efforts
                                the effort  are peak torques, rated ~ half of them, so 3 % of
                                limit       rated; Jaco2 0.6 / 1.2 / 0.3 N m, UR5 2.3 / 0.4 N m
viscous friction                0.3 N m s   harmonic drives at joint speeds < 1 rad/s
                                /rad
rotor inertia (armature)        0.01 kg m2  a Jaco2 KA-75+ motor's rotor through its 160:1 gear
actuator lag (first order)      1 ms        §12: 1-3 ms
loop delay                      1 period    §12: 1-2 control periods
encoder quantisation            1e-4 rad    §12: ~1e-4 rad
joint-rate noise (std)          3e-3 rad/s  a rate from the motor-side encoder (gear ratio x
                                            finer than the joint's), filtered
torque-sensor noise (std)       0.1 N m     §12: 0.05-0.5 N m
torque-sensor offset            +-0.5 N m   §12: up to ~1 N m; drawn per joint
torque-sensor drift             +-0.01 N m  §12: "drifting slowly"; a ramp drawn per joint
                                /s
torque-sensor scale error       +-2 %       §12: a few %
load twist noise (std)          1e-3 m/s,   the joint-rate noise through a grasp Jacobian of
                                3e-3 rad/s  ~0.5 m reach
wrist F/T noise (std)           0.1 N,      the resolution of a small 6-axis wrist sensor
                                3e-3 N m    (ATI Mini45 class: 1/8 N, 1/376 N m), read only
                                            with ``plant.wrist_force_torque``
==============================  ==========  ====================================================

Per-joint and per-body draws (masses, inertias, centres of mass, the sensors' offsets, drifts
and scale errors) come from one generator seeded by ``plant.model_error_seed``: a seed is one
set of arms. Noise (torque sensors, joint rates, twist, wrist wrenches) has its own seeds.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from ..geometry import Array

REALISM_PROFILES = ("exact", "lab", "harsh")


@dataclass(frozen=True)
class Realism:
    """The resolved realism of one plant (the profile with every field that was set on top).

    Attributes (bounds of uniform draws unless "std"):
        mass_error / inertia_error: fractional error of each arm link's mass / inertia.
        com_error_m: radius of the ball each link's centre of mass is moved within [m].
        friction_coulomb_frac: Coulomb friction of each joint, as a fraction of its effort
            limit (MuJoCo frictionloss).
        friction_viscous_nms: viscous friction of each joint [N m s/rad] (MuJoCo damping).
        armature_kgm2: rotor inertia reflected to each joint [kg m^2] (MuJoCo armature).
        actuator_lag_s: first-order lag of each motor's torque behind its command [s].
        loop_delay_periods: whole control periods between a command and its application.
        encoder_resolution_rad: quantisation of the measured joint angles [rad].
        rate_noise_rad_s: std of the measured joint rates' noise [rad/s].
        torque_noise_nm: std of the joint torque sensors' noise [N m].
        torque_offset_nm: bound of each torque sensor's offset [N m].
        torque_drift_nm_per_s: bound of each torque sensor's drift rate [N m/s].
        torque_scale_error: bound of each torque sensor's scale error (fraction).
        twist_noise_m_s / twist_noise_rad_s: std of the measured load twist's noise.
        wrench_noise_n / wrench_noise_nm: std of the wrist force/torque sensors' noise (force,
            moment rows).
    """

    mass_error: float = 0.0
    inertia_error: float = 0.0
    com_error_m: float = 0.0
    friction_coulomb_frac: float = 0.0
    friction_viscous_nms: float = 0.0
    armature_kgm2: float = 0.0
    actuator_lag_s: float = 0.0
    loop_delay_periods: int = 0
    encoder_resolution_rad: float = 0.0
    rate_noise_rad_s: float = 0.0
    torque_noise_nm: float = 0.0
    torque_offset_nm: float = 0.0
    torque_drift_nm_per_s: float = 0.0
    torque_scale_error: float = 0.0
    twist_noise_m_s: float = 0.0
    twist_noise_rad_s: float = 0.0
    wrench_noise_n: float = 0.0
    wrench_noise_nm: float = 0.0

    @property
    def model_error(self) -> bool:
        return self.mass_error > 0 or self.inertia_error > 0 or self.com_error_m > 0

    @property
    def joint_sensors(self) -> bool:
        """Whether the measured joint angles or rates differ from the plant's."""
        return self.encoder_resolution_rad > 0 or self.rate_noise_rad_s > 0

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


LAB = Realism(
    mass_error=0.10,
    inertia_error=0.10,
    com_error_m=0.01,
    friction_coulomb_frac=0.015,
    friction_viscous_nms=0.3,
    armature_kgm2=0.01,
    actuator_lag_s=0.001,
    loop_delay_periods=1,
    encoder_resolution_rad=1e-4,
    rate_noise_rad_s=3e-3,
    torque_noise_nm=0.1,
    torque_offset_nm=0.5,
    torque_drift_nm_per_s=0.01,
    torque_scale_error=0.02,
    twist_noise_m_s=1e-3,
    twist_noise_rad_s=3e-3,
    wrench_noise_n=0.1,
    wrench_noise_nm=3e-3,
)

PROFILES: dict[str, Realism] = {
    "exact": Realism(),
    "lab": LAB,
    "harsh": replace(LAB, **{f.name: 2 * getattr(LAB, f.name) for f in fields(LAB)}),
}

REALISM_FIELDS = tuple(f.name for f in fields(Realism))


def resolve(profile: str, given: dict[str, Any]) -> Realism:
    """The profile's values with every field of ``given`` that is not None on top."""
    base = PROFILES[profile]
    return replace(base, **{k: v for k, v in given.items() if v is not None})


@dataclass(frozen=True)
class ArmErrors:
    """One draw of the arms' errors (per arm link: factors and a CoM shift; per joint: the
    torque sensor's offset, drift rate and scale error)."""

    mass_factor: Array  # (B,) one per arm link
    inertia_factor: Array  # (B,)
    com_shift_m: Array  # (B, 3)
    torque_offset_nm: Array  # (N,)
    torque_drift_nm_per_s: Array  # (N,)
    torque_scale: Array  # (N,) 1 + scale error

    def summary(self) -> dict[str, Any]:
        """What a run log records of the draw."""
        return {
            "mass_factor": self.mass_factor.round(6).tolist(),
            "inertia_factor": self.inertia_factor.round(6).tolist(),
            "com_shift_m": self.com_shift_m.round(6).tolist(),
            "torque_offset_nm": self.torque_offset_nm.round(6).tolist(),
            "torque_drift_nm_per_s": self.torque_drift_nm_per_s.round(8).tolist(),
            "torque_scale": self.torque_scale.round(6).tolist(),
        }


def draw_model_error(r: Realism, seed: int, links: int, joints: int) -> ArmErrors:
    """The errors of ``links`` arm links and ``joints`` joints for realism r, from ``seed``
    (the same seed, the same arms: every quantity has its own stream of the generator, so that
    changing one bound leaves the other draws as they were)."""
    streams = np.random.SeedSequence(seed).spawn(6)
    g = [np.random.default_rng(s) for s in streams]

    def uniform(rng: np.random.Generator, bound: float, size: Any) -> Array:
        return bound * rng.uniform(-1.0, 1.0, size)

    direction = g[2].standard_normal((links, 3))
    direction /= np.maximum(np.linalg.norm(direction, axis=1, keepdims=True), 1e-12)
    radius = r.com_error_m * np.cbrt(g[2].uniform(0.0, 1.0, links))  # uniform in the ball
    return ArmErrors(
        mass_factor=1.0 + uniform(g[0], r.mass_error, links),
        inertia_factor=1.0 + uniform(g[1], r.inertia_error, links),
        com_shift_m=direction * radius[:, None],
        torque_offset_nm=uniform(g[3], r.torque_offset_nm, joints),
        torque_drift_nm_per_s=uniform(g[4], r.torque_drift_nm_per_s, joints),
        torque_scale=1.0 + uniform(g[5], r.torque_scale_error, joints),
    )
