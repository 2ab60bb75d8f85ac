"""The ideal plant of theory §6: system (3) with u = [h; tau] applied as given.

    M dv_L + b_L = G h + w_ext          (2a, plus an optional external wrench on the load)
    B ddgamma + b_R = tau - J^T h       (2b)

There is no grasp constraint: h drives the load and reacts on the arms exactly as commanded,
which is the system the paper's Lyapunov proofs hold for. The state
y = [p_L (3), eta (3), v_L (6), gamma (N), dgamma (N)] is integrated with classical RK4 with the
input held over each step.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Literal

import numpy as np
from pydantic import Field

from ..config import Strict
from ..errors import ConfigError
from ..geometry import Array, rpy_rate_matrix
from ..model.load import LoadSpec
from ..model.team import TeamModel, TeamState
from .base import PlantInput, rk4_steps


def pack(s: TeamState) -> Array:
    return np.concatenate([s.p_L, s.eta_L, s.v_L, s.q, s.dq])


def unpack(y: Array, N: int) -> TeamState:
    return TeamState(
        q=y[12 : 12 + N].copy(),
        dq=y[12 + N : 12 + 2 * N].copy(),
        p_L=y[0:3].copy(),
        eta_L=y[3:6].copy(),
        v_L=y[6:12].copy(),
    )


class IdealConfig(Strict):
    """``plant.kind: ideal``: system (3) with u = [h; tau] applied as given (module docstring),
    integrated by RK4 at ``timestep_s``; what the paper's proofs hold for."""

    kind: Literal["ideal"] = "ideal"
    timestep_s: float = Field(0.001, gt=0, le=0.01, allow_inf_nan=False)

    def build(self, team: TeamModel, q0: Array, requirements: dict[str, Any]) -> IdealPlant:
        """The plant (the registry's factory): at rest at q0 and the team's initial load pose;
        a payload mismatch integrates a model with the other payload."""
        if requirements.get("lockable_joints") or requirements.get("obstacles"):
            raise ConfigError(
                "plant.kind",
                "ideal",
                "locked joints and collisions need the MuJoCo plant (plant.kind: mujoco)",
            )
        s0 = TeamState(
            np.asarray(q0, float).copy(),
            np.zeros(team.N),
            np.asarray(team.spec.load_position0_m, float).copy(),
            np.asarray(team.spec.load_rpy0_rad, float).copy(),
            np.zeros(6),
        )
        plant_team = team
        if "load_mass_kg" in requirements:
            load = team.spec.load
            other = LoadSpec.create(
                requirements["load_mass_kg"],
                requirements["load_inertia_b"],
                load.box_size_m,
                load.box_offset_b_m,
            )
            plant_team = TeamModel(dataclasses.replace(team.spec, load=other))
        return IdealPlant(plant_team, s0, self.timestep_s)


class IdealPlant:
    """System (3) integrated by RK4 (see module docstring).

    Args:
        team: the model whose equations are integrated (the controller's own model).
        initial: initial state.
        timestep_s: RK4 step [s].
    """

    def __init__(self, team: TeamModel, initial: TeamState, timestep_s: float = 0.001) -> None:
        self.team = team
        self.timestep_s = float(timestep_s)
        self._initial = initial.copy()
        self.reset()

    def reset(self) -> None:
        self.y = pack(self._initial)
        self.time_s = 0.0
        self._tau = np.zeros(self.team.N)

    def measure(self) -> TeamState:
        """The state, with exact joint torque sensors (tau_sensed: the torque last applied)."""
        s = unpack(self.y, self.team.N)
        s.tau_sensed = self._tau.copy()
        return s

    def derivative(self, y: Array, u: PlantInput) -> Array:
        """dy/dt of the ideal plant for the input u (h = 0 when u.h is None)."""
        N, n = self.team.N, self.team.n
        s = unpack(y, N)
        q = self.team.update(s)
        h = np.zeros(6 * n) if u.h is None else u.h
        w = q.G @ h - q.b_L
        if u.load_wrench_w is not None:
            w = w + u.load_wrench_w
        dv_L = np.linalg.solve(q.M, w)
        ddq = np.linalg.solve(q.B, u.tau - q.J.T @ h - q.b_R)
        deta = np.linalg.solve(rpy_rate_matrix(s.eta_L), s.v_L[3:])
        return np.concatenate([s.v_L[:3], deta, dv_L, s.dq, ddq])

    def step(self, u: PlantInput, n_steps: int = 1) -> None:
        self._tau = u.tau.copy()
        rk4_steps(self, u, n_steps)

    def applied_torque(self) -> Array:
        return self._tau.copy()
