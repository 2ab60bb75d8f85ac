"""What every controller is to the closed loop (the paper's cases, the baselines, the rigid-chain
law, the allocation layer that wraps any of them).

A :class:`Controller` maps a measurement (:class:`~coopmanip.model.team.TeamState`) and the
time to a :class:`~coopmanip.control.command.Command`, and declares what the loop needs to
know of it: the sizes of its internal state (integral e_I and estimate u^), whether it integrates
its error, whether its Lyapunov terms include |dgamma|^2/2, and, if it has one, its compiled
form (:class:`~coopmanip.control.compiled_law.CompiledLaw`: its kernel and its own parameters
as a named record). The loops, Python or compiled, use nothing else:
no loop reads a controller's gains or settings.
"""

from __future__ import annotations

import abc
from dataclasses import dataclass
from typing import Any, ClassVar

from ..geometry import Array
from ..model.team import TeamModel, TeamQuantities, TeamState
from .compiled_law import CompiledLaw


@dataclass
class ControllerInternal:
    """A controller's state. e_I: (integral_size,). u_hat: the estimate, (estimate_size,)."""

    e_I: Array
    u_hat: Array

    def copy(self) -> ControllerInternal:
        return ControllerInternal(self.e_I.copy(), self.u_hat.copy())


class Controller(abc.ABC):
    """The interface of every controller (module docstring).

    Attributes:
        kind: the scenario's ``controller.kind`` of this class.
        team: the controller's model. reference: the load-pose reference.
        internal: the current internal state (advanced by :meth:`step` or the loops).
    """

    kind: ClassVar[str] = ""
    team: TeamModel
    reference: Any
    internal: ControllerInternal
    adaptive: bool = False
    #: V's fourth term is |dgamma|^2/2 (case B)
    lyapunov_includes_dq: bool = False
    #: the loop advances e_I by e_P dt (False: no integral action)
    integrates_error: bool = True

    @property
    @abc.abstractmethod
    def name(self) -> str: ...

    @property
    @abc.abstractmethod
    def integral_size(self) -> int:
        """Size of e_I (and of the logged e_P, e_D)."""

    @property
    def estimate_size(self) -> int:
        """Size of u^ (the logged u_hat)."""
        return len(self.initial_internal().u_hat)

    @abc.abstractmethod
    def initial_internal(self) -> ControllerInternal: ...

    def reset(self) -> None:
        self.internal = self.initial_internal()

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        """What the logged u^ holds, for figures and reports: (label with unit, start, stop)
        per group of its entries whose norm means something; [] for a controller that
        estimates nothing (no estimate panel is drawn then)."""
        return []

    @abc.abstractmethod
    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Any, Array, Array]:
        """(command, de_I/dt, du^/dt) at state s, time t, internal state ``internal``."""

    def step(self, s: TeamState, t: float, dt: float) -> Any:
        """Evaluate, then advance e_I and u^ over the control period dt (forward Euler)."""
        cmd, de_I, du = self.evaluate(s, t, self.internal)
        if self.integrates_error:
            self.internal.e_I = self.internal.e_I + dt * de_I
        self.internal.u_hat = self.internal.u_hat + dt * du
        return cmd

    def start(self, s: TeamState) -> None:
        """Fix what depends on the state a run starts from (the loops call it once, before the
        first step and before :meth:`compiled_law`); by default nothing does."""
        return None

    def compiled_law(self) -> CompiledLaw | None:
        """This controller's compiled form, or None (it then runs in the Python loop)."""
        return None

    def no_compiled_form(self) -> str:
        """Why :meth:`compiled_law` is None (for the loop's error message)."""
        return f"has no compiled form for {type(self).__name__}"
