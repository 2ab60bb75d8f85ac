"""An adaptive law derived on the rigid-chain dynamics (theory §11): ``controller.kind:
rigid_chain``.

The plant is (11a), M_t dv_L + b_t = A (tau + tau_d) + w_ext, with w = A tau_d + w_ext the
load-space disturbance. With the load rows of case A (Table I's G1-G3 for the load position
and attitude by default),

    e_P = x_r - x_L (angles wrapped), e_D = dx_r - dx_L, de_I/dt = e_P
    a    = ddx_r + K_D e_D + K_P e_P + K_I e_I          (K_* = backstepping_diagonals(G1, G2, G3))
    dv_c = TT a + dTT dx_L                               (the load acceleration asked for)
    A tau_c = M_t dv_c + b_t - w^                        (the command, exactly, on (11a))

so the closed loop is de_D/dt = -(K_I e_I + K_P e_P + K_D e_D) - Lambda_t w~, Lambda_t =
TT^-1 M_t^-1, the analogue of the paper's (7) with Lambda_d replaced by Lambda_t, and

    dw^/dt = -Gamma_w (Lambda_t^T z_2 + Sigma_w w^)                               (11b)
    V_t = |e_I|^2/2 + |z_1|^2/2 + |z_2|^2/2 + |w~|^2_(Gamma_w^-1)/2
    dV_t/dt = -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3   (constant w, Sigma_w = 0)

with z_1 = -G1 e_I - e_P, z_2 = -G2 z_1 + e_I + G1 e_P + e_D (tests/test_rigid_chain.py checks
both on the rigid-chain plant, which integrates (11a)). Any tau_c with that A tau_c may be
sent; this law sends the one whose grasp wrenches have no internal part beyond the one asked
for: each arm accelerates with the load (J_i ddgamma_i = G_i^T dv_c + dG_i^T v_L - dJ_i dgamma_i)
and transmits h = G^+ (M dv_c + b_L - w^) + N_G z_sq, i.e. tau = B ddgamma + b_R + J^T h
(A tau = M_t dv_c + b_t - w^ exactly: tested). z_sq (``squeeze``) is a commanded internal wrench
in the coordinates of coopmanip.model.rigid_chain.internal_wrench_basis (default zero). An
optional ``estimate_bound`` projects each |w^_k| onto [0, bound]. The allocation layer
(``controller.allocation``) may follow, as after any controller.

Integral action or the estimate (``integral``): with the three stages above, the closed loop
linearised about the path keeps a slow mode whatever Gamma_w is: as the adaptation gain grows,
two roots tend to those of s^2 + (G1 + G2) s + (G1 G2 + 1) (the z_2 = 0 manifold), -0.53 1/s
for Table I's load-position rows, so the integral, filled during a disturbance's onset, drains
in ~2 s and the estimate cannot speed that up. Without the integral stage (``integral:
false``, or ``auto``: false when adaptive, true otherwise), two-stage backstepping on the same
G2, G3,

    z_1 = -e_P, z_2 = G2 e_P + e_D,  a = ddx_r + (G2 + G3) e_D + (1 + G2 G3) e_P
    V_t = |z_1|^2/2 + |z_2|^2/2 + |w~|^2_(Gamma_w^-1)/2,  dV_t/dt = -|z_1|^2_G2 - |z_2|^2_G3,

with the same update (11b): the estimate is then the integral action. Its slowest mode is then
set by G3: the low-frequency roots solve (G2 + G3) s^2 + (1 + G2 G3) s + G2 kappa = 0 (kappa ~
Gamma_w / M_t^2 per row), which decay at ~G3 / 2 once kappa is large: 3 1/s on the position
rows, 0.4 1/s on yaw (Table I's G3_psi = 0.8), the mode that lingers. Both forms are the
kernel's own with G1 = 0, e_I = 0 (z_1, z_2 above are then the three-stage formulas' values)
and these K_P, K_D; tests/test_rigid_chain.py checks the proof of each on the rigid-chain
plant. Measured (``coopmanip targets rigid-chain``, docs/rigid-chain-law.md): neither is
better on every target, so the default keeps the integral (``true``), as in the paper's law.

The composite term (``prediction_rate`` k_o > 0, the default; 0 leaves (11b) alone). (11b)
learns w through the tracking error only, so its estimate lags a disturbance that changes
along the path by the slow modes above: a joint-torque bias maps to w = A tau_d, which the
moving configuration turns by tens of N on the paper's path, and a saturated joint's missing
torque comes and goes. The plant itself says what w is: on (11a) with the command above,
M_t (dv_L - dv_c) = w - w^. Filtered by H = omega / (s + omega), without differentiating the
measured twist,

    dv_f/dt = omega (v_L - v_f),   df_f/dt = omega (f - f_f),   f = M_t dv_c - w^
    w_o = M_t omega (v_L - v_f) - f_f            (= H[w] while M_t is constant)

and the estimate follows the prediction error w^ - w_o as well as the tracking error
(composite adaptation, Slotine and Li 1989):

    dw^/dt = -Gamma_w (Lambda_t^T z_2 + Sigma_w w^) - k_o (w^ - w_o)

With w~ = w - w^ and e_o = w - w_o, for a constant w on (11a),

    dV_t/dt = -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3 - k_o w~^T Gamma_w^-1 (w~ - e_o)
    de_o/dt = -omega e_o - dM_t/dt omega (v_L - v_f)
    V_c = V_t + k_o / (2 omega) |e_o|^2_(Gamma_w^-1):
    dV_c/dt <= -|e_I|^2_G1 - |z_1|^2_G2 - |z_2|^2_G3 - k_o/2 (|w~|^2 + |e_o|^2)_(Gamma_w^-1)
               - k_o/omega e_o^T Gamma_w^-1 dM_t/dt omega (v_L - v_f)

(|w~|^2 - w~.e_o + |e_o|^2 >= (|w~|^2 + |e_o|^2)/2): V_c decreases but for the last term,
which is as small as M_t's rate of change along the path (tests/test_rigid_chain.py checks
dV_t/dt against the first line and V_c on the rigid-chain plant). v_f, f_f follow w^ in u^
(u^ = [w^; tau^; v_f; f_f]); they start at zero (at rest, v_f = v_L). The dead zone holds
both terms (the filters run on): without it on the composite term, the estimate chases the
model's own small mismatch with MuJoCo: measured 1.28 x the non-adaptive RMS (0.018 mm
against 0.014 mm) on the UR5 + Jaco2 team at base radius 0.65 m, undisturbed. The defaults
(k_o = 100 1/s, omega = 60 rad/s) were chosen by measurement (``coopmanip targets
rigid-chain``, docs/rigid-chain-law.md).

Joint stops (``limit_margin_rad``): on a joint's position limit the plant is not (11a) (the
stop's reaction joins w and no load-space wrench can move the joint through it), and both
terms would wind the estimate up to its bound; while any joint is within the margin of its
URDF limit the estimate holds (the filter states run on). Measured: the paper scene at base
radius 0.6 m, load height 0.25 m rests a joint on its stop for 94 % of the run, and the
estimate then made it 1.4 x worse than the non-adaptive law; with the hold it is 1.00 x.

A joint-torque bias maps to w = A tau_d, which varies with the configuration: (11b) alone
leaves a residual (theory §11) that the composite term mostly removes.
"""

from __future__ import annotations

from typing import Any, Literal, NamedTuple

import numpy as np
from numba import njit
from pydantic import Field, model_validator

from ...geometry import Array, wrap_angle
from ...linalg import lu_solve, mm, mtv, mv
from ...model.kinematics import load_inertia
from ...model.rigid_chain import (
    add_internal_wrench,
    grasp_inverse_times,
    internal_wrench_basis,
    rigid_chain,
)
from ...model.team import TeamModel, TeamQuantities, TeamState
from ..allocation import WithAllocation
from ..base import Controller, ControllerInternal
from ..command import Command
from ..compiled_law import CompiledLaw, f64, no_terms
from ..fast import _rigid_grasp_torques, backstepping_errors, load_pid_acceleration, load_wrench
from ..gains import TABLE_I_A, backstepping_diagonals, merged_table
from ..law import LawTerms, lyapunov_terms
from ..reference import Reference
from ..rigid_grasp import rigid_grasp_torques

# ruff: noqa: N803, N806  (the paper's upper-case matrix names)

LOAD_ROWS = ("load_pos", "phi", "theta", "psi")
#: defaults chosen by measurement on MuJoCo (docs/rigid-chain-law.md): Gamma_w for
#: the force and moment rows: with the composite term doing most of the work, 300 / 0.4 hold
#: the same targets as 3000 / 4 (the defaults of (11b) alone) and inject a tenth of a noisy
#: twist's error (measured: 25 of 27 targets against 22 under 2 mm/s, 0.01 rad/s of twist
#: noise); a projection bound on |w^_k| [N, N m] against wind-up under faults no load-space
#: wrench can mend (a locked joint); a dead zone on |z_2 / G2| [~m, rad], below which the
#: estimate holds: 1e-4 (above the nominal error, ~3e-5, so the estimate stayed still
#: undisturbed) limited the payload error to what the dead zone lets through (0.053 mm on the
#: paper team with +50 %); 1e-5 holds the same 27 + 30 targets clean and 25 of 27 under twist
#: noise, and tracks that payload to 0.012 mm (3e-5: a minimum-jerk hold 1.33 x, at 0.9 um)
GAMMA_W_DEFAULT = (300.0, 300.0, 300.0, 0.4, 0.4, 0.4)
ESTIMATE_BOUND_DEFAULT = 25.0
GAMMA_TAU_DEFAULT = 0.05
DEAD_ZONE_DEFAULT = 1e-5
#: the composite term (module docstring): k_o [1/s] and the filter's omega [rad/s]. Measured
#: (coopmanip targets rigid-chain and rigid-chain-more, docs/rigid-chain-law.md): (50, 30)
#: holds 27 + 28
#: (the UR5 + Jaco2 team on a faster path 1.34 x undisturbed, a 6 N m shoulder saturation
#: 0.88), (100, 60) 27 + 30, (200, 100) 27 + 30 with somewhat smaller ratios; (100, 60) keeps
#: k_o Tc, omega Tc <= 0.1 at 1 kHz (the Euler step of the estimate and the filters must stay
#: below 1: checked against control_period_s) and less gain on a measured twist's noise.
PREDICTION_RATE_DEFAULT = 100.0
OBSERVER_BANDWIDTH_DEFAULT = 60.0
#: the estimate holds while a joint is this close [rad] to its stop (anti-windup, docstring)
LIMIT_MARGIN_DEFAULT = 0.02


def load_row_gains(overrides: dict[str, dict[str, float]] | None = None) -> list[Array]:
    """G1, G2, G3 (6,) each: Table I's case A load rows (position x3, phi, theta, psi), with
    the overrides {"G2": {"load_pos": ..}, ..} merged in."""
    table = merged_table({k: dict(TABLE_I_A[k]) for k in ("G1", "G2", "G3")}, overrides)
    return [np.array([table[g]["load_pos"]] * 3 + [table[g][k] for k in LOAD_ROWS[1:]])
            for g in ("G1", "G2", "G3")]  # fmt: skip


class RigidChainControllerConfig(WithAllocation):
    """``controller.kind: rigid_chain`` (module docstring).

    Attributes:
        adaptive: False gives the non-adaptive law (w^ = 0).
        gains: overrides of Table I's case A load rows, {"G1": {"load_pos": .., "phi": ..}, ..}.
        gamma_w: Gamma_w, (6,) [force rows; moment rows], > 0.
        sigma_w: Sigma_w, (6,), >= 0 (0: the proof's law; > 0: sigma-modification).
        squeeze: commanded internal wrench z_sq, 6(n-1) values, or None (zero).
        estimate_bound: projection bound on each |w^_k| [N, N m], or None.
        prediction_rate, observer_bandwidth: the composite term's k_o and omega.
        limit_margin_rad: the estimate holds while a joint is this close to a stop (0: off).
    """

    kind: Literal["rigid_chain"] = "rigid_chain"
    adaptive: bool = True
    gains: dict[str, dict[str, float]] | None = None
    gamma_w: list[float] = Field(default_factory=lambda: list(GAMMA_W_DEFAULT))
    sigma_w: list[float] = Field(default_factory=lambda: [0.0] * 6)
    squeeze: list[float] | None = None
    estimate_bound: float | None = Field(ESTIMATE_BOUND_DEFAULT, gt=0, allow_inf_nan=False)
    dead_zone: float = Field(
        DEAD_ZONE_DEFAULT,
        ge=0,
        allow_inf_nan=False,
        description="no adaptation while |z_2 / G2| (~ the pose error, m and rad) is below this "
        "(0: the proof's law)",
    )
    integral: bool | Literal["auto"] = Field(
        True,
        description="the integral stage (e_I, G1): true, false (two-stage backstepping, the "
        "estimate is the integral action), or auto = false when adaptive, true otherwise",
    )
    joint_bias: bool = Field(
        False, description="estimate a constant joint-torque bias tau_d too (w = w_L + A tau_d)"
    )
    gamma_tau: float | Literal["matched"] = Field(
        "matched",
        description="the joint-bias gain Gamma_tau: a scalar (times I), or 'matched': "
        "A0^+ diag(Gamma_w) A0^+T (+ 1e-3 of its smallest gain on the null space of A0) at the "
        "run's initial state (A tau^'s load-space gain A Gamma_tau A^T is Gamma_w there)",
    )
    sigma_tau: float = Field(0.0, ge=0, allow_inf_nan=False)
    prediction_rate: float = Field(
        PREDICTION_RATE_DEFAULT,
        ge=0,
        allow_inf_nan=False,
        description="k_o [1/s]: the composite term's rate, w^ towards the filtered plant's "
        "disturbance w_o (0: the tracking-error law (11b) alone)",
    )
    observer_bandwidth: float = Field(
        OBSERVER_BANDWIDTH_DEFAULT,
        gt=0,
        allow_inf_nan=False,
        description="omega [rad/s]: the bandwidth of the filter H = omega / (s + omega) that "
        "gives w_o",
    )
    limit_margin_rad: float = Field(
        LIMIT_MARGIN_DEFAULT,
        ge=0,
        allow_inf_nan=False,
        description="no estimate update while a joint is within this [rad] of its position "
        "limit (the URDF's): on a joint stop the plant is not (11a) (0: off)",
    )

    def check_control_period(self, control_period_s: float) -> str | None:
        """Why this configuration cannot run at control_period_s, or None: the loop advances
        the estimate and the filters by explicit Euler steps, whose factors 1 - k_o Tc and
        1 - omega Tc must stay positive (with the composite term)."""
        if not self.adaptive or self.prediction_rate == 0:
            return None
        for name, rate in (
            ("prediction_rate", self.prediction_rate),
            ("observer_bandwidth", self.observer_bandwidth),
        ):
            if rate * control_period_s >= 1.0:
                return (
                    f"controller.{name} = {rate}: {name} x control_period_s must be below 1 "
                    f"(the Euler step of the composite term; control_period_s = "
                    f"{control_period_s} s allows < {1.0 / control_period_s:.4g})"
                )
        return None

    @model_validator(mode="after")
    def _shapes(self) -> RigidChainControllerConfig:
        for name, v, pos in (("gamma_w", self.gamma_w, True), ("sigma_w", self.sigma_w, False)):
            a = np.asarray(v, float)
            if a.shape != (6,) or not np.isfinite(a).all() or (a <= 0 if pos else a < 0).any():
                raise ValueError(
                    f"controller.{name}: 6 finite values, {'> 0' if pos else '>= 0'} (got {v})"
                )
        if self.gains is not None:
            extra = set(self.gains) - {"G1", "G2", "G3"}
            rows = {k for t in self.gains.values() for k in t} - set(LOAD_ROWS)
            if extra or rows:
                raise ValueError(
                    f"controller.gains: G1, G2, G3 over {list(LOAD_ROWS)} (got "
                    f"{sorted(extra | rows)})"
                )
            for g, table in self.gains.items():
                for row, gain in table.items():
                    if not (np.isfinite(gain) and gain > 0):
                        raise ValueError(
                            f"controller.gains.{g}.{row} = {gain}: a backstepping gain, finite > 0"
                        )
        if self.gamma_tau != "matched" and not (np.isfinite(self.gamma_tau) and self.gamma_tau > 0):
            raise ValueError(
                f"controller.gamma_tau = {self.gamma_tau}: 'matched' or a finite gain > 0"
            )
        return self

    def build(self, team: TeamModel, reference: Reference) -> RigidChainController:
        G = load_row_gains(self.gains)
        squeeze = None if self.squeeze is None else np.asarray(self.squeeze, float)
        if squeeze is not None and squeeze.shape != (6 * (team.n - 1),):
            from ..errors import ConfigError

            raise ConfigError(
                "controller.squeeze", self.squeeze, f"{6 * (team.n - 1)} values for {team.n} arms"
            )
        gamma, sigma = np.asarray(self.gamma_w, float), np.asarray(self.sigma_w, float)
        if self.joint_bias:
            g_tau = 1.0 if self.gamma_tau == "matched" else float(self.gamma_tau)
            gamma = np.concatenate([gamma, np.full(team.N, g_tau)])
            sigma = np.concatenate([sigma, np.full(team.N, self.sigma_tau)])
        return RigidChainController(
            team,
            reference,
            G1=G[0],
            G2=G[1],
            G3=G[2],
            gamma_w=gamma,
            sigma_w=sigma,
            adaptive=self.adaptive,
            squeeze=squeeze,
            estimate_bound=self.estimate_bound,
            dead_zone=self.dead_zone,
            integral=not self.adaptive if self.integral == "auto" else bool(self.integral),
            matched_joint_gain=self.joint_bias and self.gamma_tau == "matched",
            prediction_rate=self.prediction_rate,
            observer_bandwidth=self.observer_bandwidth,
            limit_margin=self.limit_margin_rad,
        )


class RigidChainController(Controller):
    """The rigid-chain law (module docstring). Internal state: e_I (6,), u_hat = [w^ (6,);
    tau^ (N,) with a joint-bias estimate; v_f, f_f (6,) each with the composite term].

    Every default is the scenario's (``RigidChainControllerConfig()``): built by hand with no
    options it is the law a scenario runs (tests/test_registry.py holds them equal).

    Args:
        team, reference: the model and the load-pose reference.
        G1, G2, G3: backstepping gains of the load rows, (6,) each (default Table I's case A
            load rows).
        gamma_w, sigma_w: the adaptation and sigma gains, (6,) for the load wrench alone, or
            (6 + N,) to estimate a joint-torque bias too (u_hat = [w_L^; tau_d^]); default
            GAMMA_W_DEFAULT and zeros.
            adaptive: False gives w^ = 0.
        squeeze: commanded internal wrench (6(n-1),) or None. estimate_bound: or None.
        dead_zone: no adaptation while |z_2 / G2| < dead_zone [~m, rad] (0: the proof's law).
        integral: True: three-stage backstepping (e_I, G1); False: two-stage on G2, G3 (G1 and
            e_I held at zero; module docstring).
        matched_joint_gain: with a joint-bias estimate, its gain Gamma_tau (N x N) is
            A0^+ diag(gamma_w[:6]) A0^+T (+ 1e-3 of its smallest gain times I) at the state
            :meth:`start` is given (else diag(gamma_w[6:])).
        prediction_rate, observer_bandwidth: k_o [1/s] (0: no composite term) and omega
            [rad/s] of the composite term.
        limit_margin: no estimate update while a joint is within this of its position limit
            [rad] (0: off).
        implementation: "fast" (compiled kernel, also the compiled loop's) or "reference"
            (numpy on coopmanip.model.rigid_chain's A, M_t, b_t, line by line); tests hold
            them equal.
    """

    kind = "rigid_chain"
    integral_size = 6  # type: ignore[assignment]

    def __init__(
        self,
        team: TeamModel,
        reference: Reference,
        *,
        G1: Array | None = None,
        G2: Array | None = None,
        G3: Array | None = None,
        gamma_w: Array | None = None,
        sigma_w: Array | None = None,
        adaptive: bool = True,
        squeeze: Array | None = None,
        estimate_bound: float | None = ESTIMATE_BOUND_DEFAULT,
        dead_zone: float = DEAD_ZONE_DEFAULT,
        integral: bool = True,
        matched_joint_gain: bool = False,
        prediction_rate: float = PREDICTION_RATE_DEFAULT,
        observer_bandwidth: float = OBSERVER_BANDWIDTH_DEFAULT,
        limit_margin: float = LIMIT_MARGIN_DEFAULT,
        implementation: str = "fast",
    ) -> None:
        table = load_row_gains()
        G1 = table[0] if G1 is None else G1
        G2 = table[1] if G2 is None else G2
        G3 = table[2] if G3 is None else G3
        gamma_w = np.asarray(GAMMA_W_DEFAULT if gamma_w is None else gamma_w, float)
        sigma_w = np.zeros(len(gamma_w)) if sigma_w is None else sigma_w
        self.team = team
        self.limit_margin = float(limit_margin)
        self.prediction_rate = float(prediction_rate)
        self.observer_bandwidth = float(observer_bandwidth)
        self.reference = reference
        self.matched_joint_gain = bool(matched_joint_gain)
        self.integral = bool(integral)
        self.G1, self.G2, self.G3 = (np.asarray(g, float) for g in (G1, G2, G3))
        if self.integral:
            self.K_I, self.K_P, self.K_D, _, _ = backstepping_diagonals(self.G1, self.G2, self.G3)
        else:  # two-stage backstepping (module docstring); G1 = 0 makes z_1, z_2 its own
            self.G1 = np.zeros(6)
            self.K_I = np.zeros(6)
            self.K_P = 1.0 + self.G2 * self.G3
            self.K_D = self.G2 + self.G3
        self.gamma_w = np.asarray(gamma_w, float)
        self.sigma_w = np.asarray(sigma_w, float)
        self.adaptive = bool(adaptive)
        self.squeeze = np.zeros(6 * (team.n - 1)) if squeeze is None else np.asarray(squeeze)
        self.estimate_bound = estimate_bound
        self.dead_zone = float(dead_zone)
        self.implementation = implementation
        self.internal = self.initial_internal()
        nj = len(self.gamma_w) - 6  # joint-bias components (0 or N)
        self.gamma_tau = np.diag(self.gamma_w[6:]) if nj else np.zeros((0, 0))
        self._started = not (nj and self.matched_joint_gain)

    def start(self, s: TeamState) -> None:
        """With a matched joint-bias gain: Gamma_tau from A at s (constant for the run, so the
        Lyapunov argument of (11b) holds for the joint-space estimate as for w^)."""
        if len(self.gamma_w) > 6 and self.matched_joint_gain:
            q = self.team.update(s)
            A = rigid_chain(q, s, self.team.arm_slices).A
            Ap = np.linalg.pinv(A)
            G = Ap @ np.diag(self.gamma_w[:6]) @ Ap.T
            G = 0.5 * (G + G.T)
            # rank 6: the null space of A (motionless joint torques) gets 1e-3 of G's smallest
            # gain, so that Gamma_tau is positive definite without adding load-space gain
            lam6 = np.linalg.eigvalsh(G)[-6]
            self.gamma_tau = G + 1e-3 * lam6 * np.eye(G.shape[0])
        self._started = True

    @property
    def integrates_error(self) -> bool:  # type: ignore[override]
        """The loop advances e_I only with the integral stage."""
        return self.integral

    @property
    def name(self) -> str:
        return f"rigid_chain-{'adaptive' if self.adaptive else 'base'}"

    def initial_internal(self) -> ControllerInternal:
        extra = 12 if self.prediction_rate > 0 else 0
        return ControllerInternal(np.zeros(6), np.zeros(len(self.gamma_w) + extra))

    def estimate_groups(self) -> list[tuple[str, int, int]]:
        if not self.adaptive:
            return []
        out = [("|w^| force [N]", 0, 3), ("|w^| moment [N m]", 3, 6)]
        if len(self.gamma_w) > 6:
            out.append(("|tau^| joint bias [N m]", 6, len(self.gamma_w)))
        return out

    def no_compiled_form(self) -> str:
        if not self._started:
            return "needs start(s) first (the matched joint-bias gain depends on the state)"
        return "runs the fast implementation only (implementation='reference' is the check)"

    def compiled_law(self) -> CompiledLaw | None:
        if self.implementation != "fast":
            return None
        if not self._started:  # (the matched gain is fixed by start or by the first step)
            return None
        n, N, U = self.team.n, self.team.N, len(self.gamma_w)
        rec = RigidChainParams(
            K_I=f64(self.K_I, 6), K_P=f64(self.K_P, 6), K_D=f64(self.K_D, 6), G1=f64(self.G1, 6),
            G2=f64(self.G2, 6), gamma_w=f64(self.gamma_w, U), sigma_w=f64(self.sigma_w, U),
            gamma_tau=f64(self.gamma_tau, (U - 6) ** 2).reshape((U - 6, U - 6)),
            squeeze=f64(self.squeeze, 6 * (n - 1)), bound=float(self.estimate_bound or 0.0),
            dead_zone=float(self.dead_zone), adaptive=bool(self.adaptive),
            prediction=f64([self.prediction_rate, self.observer_bandwidth], 2),
            q_lower=f64(self.team.q_lower, N), q_upper=f64(self.team.q_upper, N),
            limit_margin=float(self.limit_margin),
        )  # fmt: skip
        return CompiledLaw(rigid_chain_law, rec, self.name)

    # -- the law ---------------------------------------------------------------------------
    def evaluate(
        self, s: TeamState, t: float, internal: ControllerInternal, q: TeamQuantities | None = None
    ) -> tuple[Any, Array, Array]:
        if not self._started:  # (a loop of the user's own that did not call start)
            self.start(s)
        if q is None:
            q = self.team.update(s)
        x_r, dx_r, ddx_r = self.reference(t)
        w_hat = internal.u_hat.copy() if self.adaptive else np.zeros(len(internal.u_hat))
        if self.implementation == "fast":  # (by position: AdaptiveController._evaluate_fast)
            u, du, e_P, e_D, z1, z2 = rigid_chain_kernel(
                self.team.arm_offsets, self.team.mass_kg, q.T, q.T_inv, q.dT, q.deta, q.I_w,
                q.b_L, q.G, q.G_pinv, q.J, q.dJ, q.B, q.b_R, q.r, s.p_L, s.eta_L, s.v_L, s.dq,
                x_r, dx_r, ddx_r, internal.e_I, w_hat, self.K_I, self.K_P, self.K_D, self.G1,
                self.G2, self.gamma_w, self.sigma_w, self.gamma_tau, self.adaptive,
                self.squeeze, self.estimate_bound or 0.0, self.dead_zone,
                np.array([self.prediction_rate, self.observer_bandwidth]), s.q,
                self.team.q_nominal, self.team.q_lower, self.team.q_upper, self.limit_margin,
                *no_terms()[:2],
            )  # fmt: skip
        else:
            u, du, e_P, e_D, z1, z2 = self._readable(q, s, x_r, dx_r, ddx_r, internal.e_I, w_hat)
        n6 = 6 * self.team.n
        terms = LawTerms.vectors(
            np.concatenate([internal.e_I, e_P, e_D]), internal.e_I, e_P, e_D, z1, z2
        )
        cmd = Command(
            tau=u[n6:],
            h_c=u[:n6],
            u_c=u,
            terms=terms,
            u_hat=w_hat,
            du_hat=du,
            lyapunov=lyapunov_terms(terms, None),
            x_r=x_r,
            dx_r=dx_r,
        )
        return cmd, (e_P if self.integral else np.zeros(6)), du

    def _readable(
        self,
        q: TeamQuantities,
        s: TeamState,
        x_r: Array,
        dx_r: Array,
        ddx_r: Array,
        e_I: Array,
        w_hat: Array,
    ) -> tuple[Array, ...]:
        """The module docstring's formulas, line by line (numpy; the test oracle)."""
        tm = self.team
        rc = rigid_chain(q, s, tm.arm_slices)
        dx_L = np.concatenate([s.v_L[:3], q.deta])
        e_P = x_r - s.x_L
        e_P[3:] = wrap_angle(e_P[3:])
        e_D = dx_r - dx_L
        a = ddx_r + self.K_D * e_D + self.K_P * e_P + self.K_I * e_I
        dv_c = q.TT @ a + q.dTT @ dx_L
        w_L, tau_d = w_hat[:6], w_hat[6 : len(self.gamma_w)]
        h = q.G_pinv @ (q.M @ dv_c + q.b_L - w_L) + internal_wrench_basis(q.r) @ self.squeeze
        tau = rigid_grasp_torques(tm, q, s, dv_c, h)
        if tau_d.size:
            tau = tau - tau_d  # so that A tau = M_t dv_c + b_t - (w_L^ + A tau_d^)
        z1 = -self.G1 * e_I - e_P
        z2 = -self.G2 * z1 + e_I + self.G1 * e_P + e_D
        ne = len(self.gamma_w)
        du = np.zeros(len(w_hat))
        outside = np.linalg.norm(z2 / self.G2) >= self.dead_zone  # (the dead zone)
        if self.adaptive and outside:
            Lambda_t = q.TT_inv @ np.linalg.inv(rc.M_t)
            g = Lambda_t.T @ z2
            du[:6] = -self.gamma_w[:6] * (g + self.sigma_w[:6] * w_hat[:6])
            if tau_d.size:  # the regressor of w = w_L + A tau_d is [I_6, A]
                du[6:ne] = -self.gamma_tau @ (rc.A.T @ g + self.sigma_w[6:] * tau_d)
        if self.adaptive and self.prediction_rate > 0:  # the composite term (docstring)
            w_tot = w_L + (rc.A @ tau_d if tau_d.size else 0.0)
            w_obs, dvf = self.observed_disturbance(rc.M_t, s.v_L, w_hat)
            if outside:
                du[:6] -= self.prediction_rate * (w_tot - w_obs)
            du[ne : ne + 6] = dvf
            f = rc.M_t @ dv_c - w_tot
            du[ne + 6 : ne + 12] = self.observer_bandwidth * (f - w_hat[ne + 6 :])
        if self.adaptive and self.estimate_bound is not None:
            est, d_est = w_hat[:ne], du[:ne]
            d_est[(np.abs(est) >= self.estimate_bound) & (np.sign(d_est) == np.sign(est))] = 0.0
        if (
            self.limit_margin > 0
            and (
                (s.q < tm.q_lower + self.limit_margin) | (s.q > tm.q_upper - self.limit_margin)
            ).any()
        ):
            du[:ne] = 0.0  # a joint on its stop: the plant is not (11a) there (docstring)
        return np.concatenate([h, tau]), du, e_P, e_D, z1, z2

    def observed_disturbance(self, M_t: Array, v_L: Array, u_hat: Array) -> tuple[Array, Array]:
        """The filtered plant's load-space disturbance, w_o = M_t omega (v_L - v_f) - f_f, and
        dv_f/dt = omega (v_L - v_f), from the filter states v_f, f_f that follow the estimate in
        u_hat (module docstring, "The composite term")."""
        ne = len(self.gamma_w)
        vf, ff = u_hat[ne : ne + 6], u_hat[ne + 6 : ne + 12]
        dvf = self.observer_bandwidth * (v_L - vf)
        return M_t @ dvf - ff, dvf


@njit(cache=True)
def _inertia_terms(offs, mass, I_w, J, B, r, Jbars):
    """(A^T (N, 6), M_t (6, 6)) by arm (the rigid-chain law's docstring): X_i = J_i^-1 G_i^T
    (Jbar_i G_i^T for a redundant arm, Jbars from _rigid_grasp_torques), M_t = M + sum_i
    X_i^T B_i X_i; the same arithmetic as rigid_chain_terms' A and M_t (held equal bit for bit
    by tests/test_compiled_laws.py)."""
    n = offs.shape[0] - 1
    N = B.shape[0]
    Mt = load_inertia(mass, I_w)
    Xs = np.empty((N, 6))  # the X_i stacked: A^T = [X_1; ...; X_n]
    for i in range(n):
        a0, a1 = offs[i], offs[i + 1]
        GiT = np.eye(6)  # G_i^T = [[I, -S(r_i)], [0, I]]
        ri = r[i]
        GiT[0, 4], GiT[0, 5] = ri[2], -ri[1]
        GiT[1, 3], GiT[1, 5] = -ri[2], ri[0]
        GiT[2, 3], GiT[2, 4] = ri[1], -ri[0]
        m = a1 - a0
        if m > 6:  # Jbar_i G_i^T, Jbar_i as _rigid_grasp_torques made it (grasp_inverse_times)
            X = mm(Jbars[a0:a1], GiT)
        else:
            X = grasp_inverse_times(J[6 * i : 6 * i + 6, a0:a1], B[a0:a1, a0:a1], GiT)
        # Mt += X^T B_i X (loops: BLAS calls cost more at 6 x 6)
        BX = np.zeros((m, 6))
        for j in range(m):
            for k in range(m):
                bjk = B[a0 + j, a0 + k]
                for c in range(6):
                    BX[j, c] += bjk * X[k, c]
        for a in range(6):
            for c in range(a, 6):
                acc = 0.0
                for j in range(m):
                    acc += X[j, a] * BX[j, c]
                Mt[a, c] += acc
                if c != a:
                    Mt[c, a] += acc
        Xs[a0:a1] = X
    return Xs, Mt


@njit(cache=True)
def rigid_chain_kernel(offs, mass, T, Ti, dT, deta, I_w, b_L, G, Gp, J, dJ, B, b_R, r, p_L, eta,
                       v_L, dq, xr, dxr, ddxr, e_I, w_hat, K_I, K_P, K_D, G1, G2, gamma_w,
                       sigma_w, gamma_tau, adaptive, squeeze, bound, dead_zone,
                       prediction, q, q_nom, q_lower, q_upper, limit_margin, terms,
                       terms_Mt):  # fmt: skip
    """The rigid-chain law, one step (module docstring), block by block per arm: returns
    u_c = [h; tau] (6n+N,), du^/dt, e_P, e_D, z1, z2 (6,); prediction = [k_o, omega] of the
    composite term; no estimate update while a joint of q is within limit_margin of q_lower or
    q_upper (> 0). M_t = M + sum_i X_i^T B_i X_i with X_i = J_i^-1 G_i^T (so A B A^T without
    forming A); terms (6, N), terms_Mt: A and M_t when the caller has them at this state
    (ModelQuantities' A, Mt: the compiled loop's layer_terms), else terms (6, 0) and they are
    computed here (_inertia_terms, the same arithmetic)."""
    n = offs.shape[0] - 1
    N = dq.shape[0]
    e_P, e_D, dv = load_pid_acceleration(xr, dxr, ddxr, p_L, eta, v_L, deta, e_I, K_I, K_P,
                                         K_D, T, dT)  # fmt: skip
    F = load_wrench(mass, I_w, b_L, dv)
    for k in range(6):
        F[k] -= w_hat[k]
    h = mv(Gp, F)
    U = gamma_w.shape[0]  # 6 (load wrench) or 6 + N (and a joint-torque bias)
    add_internal_wrench(r, squeeze, h)  # the N_G squeeze: h += N_G e
    u = np.empty(6 * n + N)
    u[: 6 * n] = h
    Jbars = np.empty((N, 6))  # the redundant arms' consistent inverses, for M_t below
    _rigid_grasp_torques(offs, J, dJ, B, b_R, r, v_L[3:], q, dq, q_nom, dv, h, u, Jbars)
    if U > 6:  # tau -= tau_d^ (A (tau - tau_d^) = ... - A tau_d^)
        for k in range(N):
            u[6 * n + k] -= w_hat[6 + k]
    z1, z2 = backstepping_errors(G1, G2, e_I, e_P, e_D)
    du = np.zeros(w_hat.shape[0])
    zn = 0.0  # |z_2 / G2|: z_2 in units of the pose error (m, rad) it mostly is
    for k in range(6):
        zn += (z2[k] / G2[k]) ** 2
    outside = np.sqrt(zn) >= dead_zone  # (the dead zone holds both terms)
    k_o, om = prediction[0], prediction[1]
    if not adaptive or not (outside or k_o > 0):
        return u, du, e_P, e_D, z1, z2
    if terms.shape[1] == N:  # A and M_t already computed (the loop's layer_terms): the same
        Xs = np.ascontiguousarray(terms.T)  # numbers as _inertia_terms (A^T's rows; M_t)
        Mt = terms_Mt.copy()
    else:
        Xs, Mt = _inertia_terms(offs, mass, I_w, J, B, r, Jbars)
    if outside:
        y = np.empty(6)  # TT^-T z2
        y[:3] = z2[:3]
        y[3:] = mtv(Ti, z2[3:])
        g = lu_solve(0.5 * (Mt + Mt.T), y.reshape((6, 1)))[:, 0]  # Lambda_t^T z2
        for k in range(6):
            du[k] = -gamma_w[k] * (g[k] + sigma_w[k] * w_hat[k])
        if U > 6:  # d tau^/dt = -Gamma_tau (A^T Lambda_t^T z2 + Sigma_tau tau^)
            gj = mv(Xs, g)  # A^T Lambda_t^T z2
            for k in range(N):
                gj[k] += sigma_w[6 + k] * w_hat[6 + k]
            dt_ = mv(gamma_tau, gj)
            for k in range(N):
                du[6 + k] = -dt_[k]
    if k_o > 0:  # the prediction error of the filtered plant (module docstring)
        w_tot = w_hat[:6].copy()  # w^ = w_L^ + A tau^
        if U > 6:
            w_tot += mtv(Xs, w_hat[6:U])
        vf, ff = w_hat[U : U + 6], w_hat[U + 6 : U + 12]
        f = mv(Mt, dv) - w_tot
        dvf = np.empty(6)
        for k in range(6):
            dvf[k] = om * (v_L[k] - vf[k])
        w_obs = mv(Mt, dvf) - ff
        for k in range(6):
            if outside:
                du[k] -= k_o * (w_tot[k] - w_obs[k])
            du[U + k] = dvf[k]
            du[U + 6 + k] = om * (f[k] - ff[k])
    for k in range(U):
        if bound > 0 and abs(w_hat[k]) >= bound and du[k] * w_hat[k] > 0:
            du[k] = 0.0
    if limit_margin > 0:
        for k in range(N):
            if q[k] < q_lower[k] + limit_margin or q[k] > q_upper[k] - limit_margin:
                du[:U] = 0.0  # the plant is not (11a) on a joint stop
                break
    return u, du, e_P, e_D, z1, z2


class RigidChainParams(NamedTuple):
    """The rigid-chain law's compiled parameters: the load PID's diagonals K_I, K_P, K_D and
    the backstepping gains G1, G2 (6,); the composite update's gamma_w, sigma_w (U,) and the
    joint-bias gain gamma_tau (U-6, U-6); the squeeze references (6(n-1),); the estimate's
    bound (0: none) and dead zone; whether it adapts; the prediction rate and observer
    bandwidth (2,); the joint limits (N,) and the margin at which the hold acts."""

    K_I: Array
    K_P: Array
    K_D: Array
    G1: Array
    G2: Array
    gamma_w: Array
    sigma_w: Array
    gamma_tau: Array
    squeeze: Array
    bound: float
    dead_zone: float
    adaptive: bool
    prediction: Array
    q_lower: Array
    q_upper: Array
    limit_margin: float


@njit(cache=True)
def rigid_chain_law(m, xr, dxr, ddxr, e_I, u_hat, P):  # noqa: N803
    """The rigid-chain law's compiled law (coopmanip.control.compiled_law's signature)."""
    uh = u_hat if P.adaptive else np.zeros(u_hat.shape[0])
    u, du, e_P, e_D, z1, z2 = rigid_chain_kernel(
        m.offs, m.mass, m.T, m.Ti, m.dT, m.deta, m.I_w, m.b_L, m.G, m.Gp, m.J, m.dJ, m.B,
        m.b_R, m.r, m.p_L, m.eta, m.v_L, m.dq, xr, dxr, ddxr, e_I, uh, P.K_I, P.K_P, P.K_D,
        P.G1, P.G2, P.gamma_w, P.sigma_w, P.gamma_tau, P.adaptive, P.squeeze, P.bound,
        P.dead_zone, P.prediction, m.q, m.q_nom, P.q_lower, P.q_upper, P.limit_margin, m.A,
        m.Mt,
    )  # fmt: skip
    return u, du, e_P, e_D, z1, z2, uh
