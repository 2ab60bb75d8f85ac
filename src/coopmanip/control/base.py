"""What every controller is to the closed loop (the paper's cases, the baselines, the rigid-chain
law, the allocation layer that wraps any of them).

A :class:`Controller` maps a measurement (:class:`~coopmanip.model.team.TeamState`) and the
time to a :class:`~coopmanip.control.controller.Command`, and declares what the loop needs to
know of it: the sizes of its internal state (integral e_I and estimate u^), whether it integrates
its error, whether its Lyapunov terms include |dgamma|^2/2, and, if it has one, its compiled
form (:class:`CompiledLaw`: the code of its kernel in :mod:`coopmanip.control.laws` and its own
parameters packed by a :class:`PackedLayout`). The loops, Python or compiled, use nothing else:
no loop reads a controller's gains or settings.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from ..errors import CoopmanipError
from ..geometry import Array
from ..model.team import TeamModel, TeamQuantities, TeamState


class LayoutError(CoopmanipError, ValueError):
    """Values that do not fit a PackedLayout (a missing, unknown or wrongly sized field)."""


class PackedLayout:
    """Named float fields of fixed sizes packed into one float array, plus named int scalars.

    The compiled side reads field i of the floats as ``fp[ip[1 + i] : ip[2 + i]]`` and int j
    as ``ip[2 + nf + j]`` (nf = number of float fields): :func:`coopmanip.control.laws.ffield`
    and ``ifield``. The packed ints start with nf and the nf + 1 offsets, so the arrays describe
    themselves; :meth:`pack` checks every name and size with exceptions.

    Args:
        floats: (name, size) of each float field, in order.
        ints: names of the int scalars, in order.
    """

    def __init__(self, floats: Sequence[tuple[str, int]], ints: Sequence[str] = ()) -> None:
        self.floats = tuple((str(k), int(v)) for k, v in floats)
        self.ints = tuple(str(k) for k in ints)
        names = [k for k, _ in self.floats] + list(self.ints)
        if len(set(names)) != len(names):
            raise LayoutError(f"duplicate field names in {names}")
        sizes = [v for _, v in self.floats]
        self.offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)

    def pack(self, **values: Any) -> tuple[Array, Any]:
        """(fp, ip) from every field by name; LayoutError on a missing, unknown or wrongly sized
        one."""
        want = {k for k, _ in self.floats} | set(self.ints)
        missing, extra = want - set(values), set(values) - want
        if missing or extra:
            raise LayoutError(f"missing fields {sorted(missing)}, unknown fields {sorted(extra)}")
        parts = []
        for name, size in self.floats:
            a = np.atleast_1d(np.asarray(values[name], float)).ravel()
            if a.size != size:
                raise LayoutError(f"field {name!r} has {a.size} values, the layout wants {size}")
            parts.append(a)
        fp = np.concatenate(parts) if parts else np.zeros(0)
        head = [len(self.floats), *self.offsets.tolist()]
        ip = np.array(head + [int(values[k]) for k in self.ints], np.int64)
        return fp, ip

    def unpack(self, fp: Array, ip: Array) -> dict[str, Any]:
        """The fields by name (the Python-side reading, for tests and inspection)."""
        nf = int(ip[0])
        if nf != len(self.floats) or fp.size != int(self.offsets[-1]):
            raise LayoutError(f"arrays of {nf} fields / {fp.size} floats do not fit this layout")
        out: dict[str, Any] = {}
        for i, (name, _) in enumerate(self.floats):
            out[name] = fp[int(ip[1 + i]) : int(ip[2 + i])]
        for j, name in enumerate(self.ints):
            out[name] = int(ip[2 + nf + j])
        return out


@dataclass(frozen=True)
class CompiledLaw:
    """A controller's compiled form: ``code`` selects its kernel in
    :func:`coopmanip.control.laws.law_step`; fp, ip are its own parameters, packed."""

    code: int
    fp: Array
    ip: Array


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
