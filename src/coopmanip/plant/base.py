"""What every plant offers the closed loop (the controller never imports a plant)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from ..geometry import Array
from ..model.team import TeamState


@dataclass
class PlantInput:
    """What acts on the plant during one step.

    Attributes:
        tau: joint torques, (N,) [N m].
        h: grasp wrenches [h_1; ...; h_n], (6n,), used by the ideal plant only (in the physical
            plant the grasp wrench is the constraint force and cannot be commanded).
        load_wrench_w: an external wrench on the load [force; moment about the CoM], world, (6,).
    """

    tau: Array
    h: Array | None = None
    load_wrench_w: Array | None = None

    def copy(self) -> PlantInput:
        return PlantInput(
            self.tau.copy(),
            None if self.h is None else self.h.copy(),
            None if self.load_wrench_w is None else self.load_wrench_w.copy(),
        )


class Plant(Protocol):
    """A simulated team: measured by :meth:`measure`, advanced by :meth:`step`."""

    timestep_s: float
    time_s: float

    def measure(self) -> TeamState: ...

    def step(self, u: PlantInput, n_steps: int = 1) -> None: ...

    def applied_torque(self) -> Array: ...


def check_finite(time_s: float, **arrays: Array) -> None:
    """Raise DivergenceError naming the first non-finite array."""
    from ..errors import DivergenceError

    for name, a in arrays.items():
        if not np.all(np.isfinite(a)):
            raise DivergenceError(time_s, f"{name} is not finite")


EULER_PITCH_LIMIT_RAD = 1.4  # the plants that integrate roll-pitch-yaw stop before theta = pi/2


def rk4_steps(plant: Any, u: PlantInput, n_steps: int) -> None:
    """Advance a plant whose state ``plant.y`` = [p_L (3), eta (3), ...] has a
    ``derivative(y, u)`` by n_steps classical RK4 steps of ``plant.timestep_s`` with u held;
    DivergenceError on a non-finite state or a load pitch near the Euler singularity."""
    from ..errors import DivergenceError

    dt = plant.timestep_s
    for _ in range(n_steps):
        y = plant.y
        k1 = plant.derivative(y, u)
        k2 = plant.derivative(y + 0.5 * dt * k1, u)
        k3 = plant.derivative(y + 0.5 * dt * k2, u)
        k4 = plant.derivative(y + dt * k3, u)
        plant.y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        plant.time_s += dt
        check_finite(plant.time_s, state=plant.y)
        if abs(plant.y[4]) > EULER_PITCH_LIMIT_RAD:
            raise DivergenceError(
                plant.time_s,
                "load pitch near the Euler singularity",
                f"theta = {plant.y[4]:.3f} rad",
            )
