"""The adaptive cooperative controller: law (5) + update law (6) for case A or case B.

The controller is independent of any plant: :meth:`AdaptiveController.step` maps a measured
:class:`~coopmanip.model.team.TeamState` and the time to a :class:`Command`. Its internal state
(the integral e_I and the estimate u^_d) is explicit (:attr:`AdaptiveController.internal`),
inspectable and resettable.

Integration over the control period dt: at each call the law is evaluated with the current
internal state, then both are advanced by forward Euler, e_I += e_P dt and u^_d += du^_d/dt dt,
so the estimate computed from the measurement at t_k acts from t_{k+1} on. The pure function
:meth:`AdaptiveController.evaluate` returns the derivatives instead, for integrators that treat
the controller as a continuous-time system (the Lyapunov tests on the ideal plant).
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from ...errors import ConfigError
from ...geometry import Array
from ...model.team import TeamModel, TeamQuantities, TeamState
from ..allocation import WithAllocation
from ..base import Controller, ControllerInternal
from ..command import Command
from ..compiled_law import CompiledLaw, f64
from ..fast import grasp_point_reference_kernel
from ..gains import (
    TABLE_I_A,
    TABLE_I_B,
    GainsA,
    GainsB,
    merged_table,
    paper_gains_a,
    paper_gains_b,
)
from ..law import LawTerms, control_law, lyapunov_terms, update_law
from ..reference import Reference
from .case_a import CaseA
from .case_b import CaseB
from .kernels import case_a_kernel, case_b_kernel
from .update_map import rigid_chain_update_map

GAMMA_D_READINGS = ("literal", "inverse")
IMPLEMENTATIONS = ("fast", "reference")


class CaseAParams(NamedTuple):
    """Case A's compiled parameters: Gamma's and Gamma_a's diagonals (K_I, K_P, K_D), the
    backstepping gains G1, G2 (S,), the update law's gamma, sigma (U,), the null-space damping,
    whether the estimate adapts, the paper's feedforward, the identity disturbance map."""

    K_I: Array
    K_P: Array
    K_D: Array
    G1: Array
    G2: Array
    gamma: Array
    sigma: Array
    k_null: float
    adaptive: bool
    paper_ff: bool
    pd_identity: bool


class CaseBParams(NamedTuple):
    """Case B's compiled parameters: K_I, K_P, K_D, G4, G5 (6,), G7 (N,), gamma, sigma (U,)."""

    K_I: Array
    K_P: Array
    K_D: Array
    G4: Array
    G5: Array
    G7: Array
    gamma: Array
    sigma: Array
    adaptive: bool
    pd_identity: bool


@njit(cache=True)
def case_a_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """Case A's compiled law (coopmanip.control.compiled_law's signature)."""
    uh = u_hat if P.adaptive else np.zeros(u_hat.shape[0])
    pr, dpr, ddpr = grasp_point_reference_kernel(xr, dxr, ddxr, m.r_b)
    u, du, e_P, e_D, z1, z2 = case_a_kernel(
        m.offs, m.mass, m.T, m.Ti, m.dT, m.deta, m.I_w, m.b_L, m.G, m.Gp, m.J, m.dJ, m.B,
        m.b_R, m.p, m.p_L, m.eta, m.v_L, m.dq, xr, dxr, ddxr, pr, dpr, ddpr, e_I, uh, P.K_I,
        P.K_P, P.K_D, P.G1, P.G2, P.gamma, P.sigma, P.adaptive, P.paper_ff, P.k_null,
        P.pd_identity,
    )  # fmt: skip
    return u, du, e_P, e_D, z1, z2, uh


@njit(cache=True)
def case_b_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """Case B's compiled law (coopmanip.control.compiled_law's signature)."""
    uh = u_hat if P.adaptive else np.zeros(u_hat.shape[0])
    u, du, e_P, e_D, z1, z2 = case_b_kernel(
        m.offs, m.mass, m.T, m.Ti, m.dT, m.deta, m.I_w, m.b_L, m.G, m.Gp, m.J, m.B, m.b_R,
        m.p_L, m.eta, m.v_L, m.dq, xr, dxr, ddxr, e_I, uh, P.K_I, P.K_P, P.K_D, P.G4, P.G5,
        P.G7, P.gamma, P.sigma, P.adaptive, P.pd_identity,
    )  # fmt: skip
    return u, du, e_P, e_D, z1, z2, uh


class FrameworkConfig(WithAllocation):
    """``controller.kind: framework``: the paper's law (5) with update law (6) (theory §3-§4).
    Options that do not apply to the chosen case are errors, not ignored."""

    kind: Literal["framework"] = "framework"
    case: Literal["a", "b"] = "a"
    disturbance_map: Literal["P_d", "identity"] = "P_d"
    adaptive: bool = True
    feedforward: Literal["exact", "paper"] = Field(
        "exact", description="case A's feed-forward (theory §4)"
    )
    gamma_d_reading: Literal["literal", "inverse"] = "literal"
    null_space_damping: float = Field(0.0, ge=0, description="case A only [1/s]")
    update_map: Literal["ideal", "rigid_chain"] = Field(
        "ideal",
        description="case A only: Lambda_d of update law (6), the ideal plant's (the published "
        "law) or the rigid chain's (coopmanip.control.rigid_chain.rigid_chain_update_map)",
    )
    gains_a: dict[str, dict[str, float]] | None = Field(
        None, description="case A: Table I overrides per component kind"
    )
    gains_b: dict[str, dict[str, Any]] | None = Field(
        None, description="case B: Table I overrides per component kind"
    )

    @model_validator(mode="after")
    def _applies(self) -> FrameworkConfig:
        if self.case == "b":
            for name, bad in (
                ("gains_a", self.gains_a is not None),
                ("feedforward", self.feedforward != "exact"),
                ("null_space_damping", self.null_space_damping != 0.0),
                ("update_map", self.update_map != "ideal"),
            ):
                if bad:
                    raise ValueError(f"controller.{name}: applies to case a only (case is b)")
        elif self.gains_b is not None:
            raise ValueError("controller.gains_b: applies to case b only (case is a)")
        return self

    def build(self, team: TeamModel, reference: Reference) -> AdaptiveController:
        dofs = [sl.stop - sl.start for sl in team.arm_slices]
        gains = (
            GainsA.from_kinds(merged_table(TABLE_I_A, self.gains_a), team.n, team.N)
            if self.case == "a"
            else GainsB.from_kinds(merged_table(TABLE_I_B, self.gains_b), team.n, dofs)
        )
        return AdaptiveController(
            team,
            self.case,
            reference,
            gains,
            adaptive=self.adaptive,
            feedforward=self.feedforward,
            gamma_d_reading=self.gamma_d_reading,
            null_space_damping=self.null_space_damping,
            disturbance_map=self.disturbance_map,
            update_map=self.update_map,
        )


class AdaptiveController(Controller):
    """Law (5) with update law (6) and the sigma-modification, for any n and any team.

    Args:
        team: the controller's model.
        case: "a" or "b".
        reference: the load-pose reference.
        gains: GainsA/GainsB; default: Table I expanded to the team.
        adaptive: False gives the base controller (u^_d = 0, no update).
        feedforward: case A only, "exact" (default) or "paper" (theory §4).
        gamma_d_reading: "literal" (law (6) multiplies by Gamma_d, default) or "inverse"
            (the adaptation gain is Gamma_d^-1, the weight the printed V_A suggests).
        null_space_damping: case A only, see :mod:`coopmanip.control.framework.case_a` (default 0).
        disturbance_map: "P_d" (the paper's law (5)) or "identity" (the baseline without the
            kernel projection: u_c = ... - u^_d), to measure what P_d buys.
        implementation: "fast" (compiled block kernels, coopmanip.control.fast) or
            "reference" (the dense matrices of theory §4, line by line); tests hold them
            equal.
    """

    def __init__(
        self,
        team: TeamModel,
        case: str,
        reference: Reference,
        gains: GainsA | GainsB | None = None,
        *,
        adaptive: bool = True,
        feedforward: str = "exact",
        gamma_d_reading: str = "literal",
        null_space_damping: float = 0.0,
        implementation: str = "fast",
        disturbance_map: str = "P_d",
        update_map: str = "ideal",
    ) -> None:
        n, N = team.n, team.N
        self.team = team
        if case == "a":
            g = gains if gains is not None else paper_gains_a(n, N)
            if not isinstance(g, GainsA):
                raise ConfigError("gains", type(g).__name__, "GainsA for case a")
            self.case: CaseA | CaseB = CaseA(n, N, team.r_b, g, feedforward, null_space_damping)
        elif case == "b":
            dofs = [sl.stop - sl.start for sl in team.arm_slices]
            g = gains if gains is not None else paper_gains_b(n, dofs)
            if not isinstance(g, GainsB):
                raise ConfigError("gains", type(g).__name__, "GainsB for case b")
            if feedforward not in ("exact", "paper"):
                raise ConfigError("controller.feedforward", feedforward, "exact or paper")
            self.case = CaseB(n, N, g)
        else:
            raise ConfigError("controller.case", case, "'a' or 'b'")
        if gamma_d_reading not in GAMMA_D_READINGS:
            raise ConfigError(
                "controller.gamma_d_reading", gamma_d_reading, f"one of {GAMMA_D_READINGS}"
            )
        if implementation not in IMPLEMENTATIONS:
            raise ConfigError(
                "controller.implementation", implementation, f"one of {IMPLEMENTATIONS}"
            )
        self.implementation = implementation
        if disturbance_map not in ("P_d", "identity"):
            raise ConfigError("controller.disturbance_map", disturbance_map, "'P_d' or 'identity'")
        self.pd_identity = disturbance_map == "identity"
        if update_map not in ("ideal", "rigid_chain") or (update_map != "ideal" and case != "a"):
            raise ConfigError(
                "controller.update_map", update_map, "'ideal', or 'rigid_chain' in case a"
            )
        self.update_map = update_map
        self.gains = g
        self.reference = reference
        self.adaptive = bool(adaptive)
        self.gamma_d_reading = gamma_d_reading
        gd = np.asarray(g.Gamma_d, float)
        self.gamma_d_eff = gd if gamma_d_reading == "literal" else 1.0 / gd
        self.sigma = np.asarray(g.sigma, float)
        self.internal = self.initial_internal()

    kind = "framework"

    @property
    def name(self) -> str:
        return f"{self.case.name}-{'adaptive' if self.adaptive else 'base'}"

    @property
    def integral_size(self) -> int:
        return self.case.integral_size

    @property
    def lyapunov_includes_dq(self) -> bool:  # type: ignore[override]
        return self.case.name == "b"

    def no_compiled_form(self) -> str:
        if self.update_map != "ideal":
            return "has no compiled form of update_map='rigid_chain' (the Python loop runs it)"
        return "runs the fast implementation only (implementation='reference' is the check)"

    def compiled_law(self) -> CompiledLaw | None:
        if self.implementation != "fast" or self.update_map != "ideal":
            return None
        c, U = self.case, 6 * self.team.n + self.team.N
        if isinstance(c, CaseA):
            pa = CaseAParams(
                K_I=f64(c.K_I, c.integral_size), K_P=f64(c.K_P, c.integral_size),
                K_D=f64(c.K_D, c.integral_size), G1=f64(c.gains.G1, c.integral_size),
                G2=f64(c.gains.G2, c.integral_size), gamma=f64(self.gamma_d_eff, U),
                sigma=f64(self.sigma, U), k_null=float(c.null_space_damping),
                adaptive=bool(self.adaptive), paper_ff=c.feedforward == "paper",
                pd_identity=bool(self.pd_identity),
            )  # fmt: skip
            return CompiledLaw(case_a_law, pa, self.name)
        pb = CaseBParams(
            K_I=f64(c.K_I, 6), K_P=f64(c.K_P, 6), K_D=f64(c.K_D, 6), G4=f64(c.gains.G4, 6),
            G5=f64(c.gains.G5, 6), G7=f64(c.gains.G7, self.team.N), gamma=f64(self.gamma_d_eff, U),
            sigma=f64(self.sigma, U), adaptive=bool(self.adaptive),
            pd_identity=bool(self.pd_identity),
        )  # fmt: skip
        return CompiledLaw(case_b_law, pb, self.name)

    def initial_internal(self) -> ControllerInternal:
        return ControllerInternal(
            np.zeros(self.case.integral_size), np.zeros(6 * self.team.n + self.team.N)
        )

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        if not self.adaptive:
            return []
        n6 = 6 * self.team.n
        return [("|d^| [N, N m]", 0, n6), ("|delta^| [N m]", n6, n6 + self.team.N)]

    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Command, Array, Array]:
        """Pure evaluation: (command, de_I/dt, du^_d/dt) at state s, time t, internal state."""
        if q is None:
            q = self.team.update(s)
        u_hat = internal.u_hat if self.adaptive else np.zeros_like(internal.u_hat)
        ref = self.reference(t)
        if self.implementation == "fast":
            terms, u_c, du = self._evaluate_fast(q, s, ref, internal.e_I, u_hat)
        else:
            terms = self.case.terms(q, s, internal.e_I, ref)
            u_c = control_law(terms, q, u_hat, self.pd_identity)
            if self.adaptive:
                du = update_law(terms, self.gamma_d_eff, self.sigma, u_hat)
            else:
                du = np.zeros_like(u_hat)
        if self.adaptive and self.update_map == "rigid_chain":  # (6) with the rigid chain's map
            Lambda_rc = rigid_chain_update_map(q, s, self.team)
            du = -self.gamma_d_eff * (Lambda_rc.T @ terms.z2 + self.sigma * u_hat)
        n6 = 6 * self.team.n
        cmd = Command(
            tau=u_c[n6:],
            h_c=u_c[:n6],
            u_c=u_c,
            terms=terms,
            u_hat=u_hat.copy(),
            du_hat=du,
            lyapunov=lyapunov_terms(terms, s.dq if self.case.name == "b" else None),
            x_r=ref[0],
            dx_r=ref[1],
        )
        return cmd, terms.e_P[: self.case.integral_size], du

    def _evaluate_fast(
        self,
        q: TeamQuantities,
        s: TeamState,
        ref: tuple[Array, Array, Array],
        e_I: Array,
        u_hat: Array,
    ) -> tuple[LawTerms, Array, Array]:
        """The fast form from Python: the case's kernel with its arguments by position, not
        case_a_law / case_b_law with the two records (measured: numba types a NamedTuple
        argument anew at every call, which cost this step 13-20 us more, +40 %);
        tests/test_compiled_laws.py holds the two wirings equal."""
        tm, c = self.team, self.case
        x_r, dx_r, ddx_r = ref
        common = (
            tm.arm_offsets,
            tm.mass_kg,
            q.T,
            q.T_inv,
            q.dT,
            q.deta,
            q.I_w,
            q.b_L,
            q.G,
            q.G_pinv,
            q.J,
        )
        if isinstance(c, CaseA):
            p_r, dp_r, ddp_r = grasp_point_reference_kernel(x_r, dx_r, ddx_r, tm.r_b)
            u, du, e_P, e_D, z1, z2 = case_a_kernel(
                *common,
                q.dJ,
                q.B,
                q.b_R,
                q.p,
                s.p_L,
                s.eta_L,
                s.v_L,
                s.dq,
                x_r,
                dx_r,
                ddx_r,
                p_r,
                dp_r,
                ddp_r,
                e_I,
                u_hat,
                c.K_I,
                c.K_P,
                c.K_D,
                c.gains.G1,
                c.gains.G2,
                self.gamma_d_eff,
                self.sigma,
                self.adaptive,
                c.feedforward == "paper",
                c.null_space_damping,
                self.pd_identity,
            )
            e = np.concatenate([e_I, e_P, e_D])
        else:
            u, du, e_P, e_D, z1, z2 = case_b_kernel(
                *common,
                q.B,
                q.b_R,
                s.p_L,
                s.eta_L,
                s.v_L,
                s.dq,
                x_r,
                dx_r,
                ddx_r,
                e_I,
                u_hat,
                c.K_I,
                c.K_P,
                c.K_D,
                c.gains.G4,
                c.gains.G5,
                c.gains.G7,
                self.gamma_d_eff,
                self.sigma,
                self.adaptive,
                self.pd_identity,
            )
            e = np.concatenate([e_I, e_P, e_D, -s.dq])
        terms = LawTerms.vectors(e, e_I, e_P, e_D, z1, z2)
        return terms, u, du
