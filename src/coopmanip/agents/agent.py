"""One agent per arm: the controller of arm i with a runtime's lifecycle.

:class:`ArmAgent` follows ros2_control's controller lifecycle: :meth:`~ArmAgent.configure`
(the team's model, the reference and the settings, from the scenario), :meth:`~ArmAgent.activate`
(the plant's sensor layout), then each period :meth:`~ArmAgent.exchange` (what it sends the
others) and :meth:`~ArmAgent.update` (its arm's torques), :meth:`~ArmAgent.deactivate`, and
``error`` when a period fails. Its inputs are typed: its own arm's :class:`OwnMeasurement`
(from its driver) and the others' :class:`PeerState` messages; nothing else reaches it.

What it exchanges (theory §16, :func:`exchange_kind`): case A runs split by arm
(:class:`~coopmanip.agents.partition.CaseAShare`: each agent sends its term G_i d^_i of s, 6
numbers, or nothing for the base law). Every other controller kind and allocation mode runs as
a *replicated* team law: each agent broadcasts its arm's measurement (``ARM_STATE``: q_i, dq_i
and the arm's torque and wrist sensors where fitted), assembles the team's measurement from its
own and the received ones, runs the whole law (the same code as the in-process loop,
:func:`coopmanip.sim.runner.controller_period`) and sends only its own slice. In lockstep the
copies stay equal (the same inputs); their spread is measured.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..geometry import Array
from ..model.team import TeamState
from ..sim.loop import log_shapes
from ..sim.runner import CONTROLLER_SERIES, controller_period, log_controller_row
from .partition import CaseAShare
from .setup import AgentSettings, Layout, split_arm_state

EXCHANGES = ("auto", "arm_state")


def exchange_kind(controller: Any, settings: AgentSettings) -> str:
    """What the agents of ``controller`` exchange: "case_a_s" (case A adaptive: the 6-vector
    s of theory §16), "none" (case A base or with the identity disturbance map: nothing), or
    "arm_state" (every other law and mode, and when ``settings.exchange`` asks: each arm's
    measurement, the team law replicated)."""
    from ..control.framework.case_a import CaseA

    case = getattr(controller, "case", None)
    if settings.exchange == "arm_state" or not isinstance(case, CaseA):
        return "arm_state"
    if getattr(controller, "update_map", "ideal") != "ideal":
        return "arm_state"
    return "case_a_s" if controller.adaptive and not controller.pd_identity else "none"


@dataclass(frozen=True)
class OwnMeasurement:
    """What arm i's driver measured in period k: the arm's state payload (q_i, dq_i, its torque
    and wrist sensors where fitted; :class:`~coopmanip.agents.setup.Layout`) and the load
    tracker [p_L (3), eta_L (3), v_L (6)]."""

    period: int
    arm_state: Array
    tracker: Array


@dataclass(frozen=True)
class PeerState:
    """Another agent's ARM_STATE message of period k: its arm's state payload."""

    arm: int
    period: int
    arm_state: Array


class ArmAgent:
    """The controller of one arm (module docstring)."""

    def __init__(self, arm: int):
        self.arm = arm
        self.state = "unconfigured"
        self.rate_limited = 0  # periods in which the torque-rate limit cut the command
        self.torque_limited = 0

    # -- lifecycle -----------------------------------------------------------------------
    def configure(self, scenario: Any, settings: AgentSettings) -> None:
        """Build the team's model and the controller (the same for every agent)."""
        from ..errors import ConfigError
        from ..sim.build import build_controller_side, build_team

        team, ik = build_team(scenario)
        if not 0 <= self.arm < team.n:
            raise ConfigError("--arm", self.arm, f"an arm 0..{team.n - 1} of this team")
        self.scenario, self.settings = scenario, settings
        self.team = team
        self.controller = build_controller_side(scenario, team, ik)
        self.sl = team.arm_slices[self.arm]
        self.dt = scenario.control_period_s
        self._ik = ik
        self.exchange_kind = exchange_kind(self.controller, settings)
        self.share = (
            CaseAShare(self.controller, self.arm) if self.exchange_kind != "arm_state" else None
        )
        self.state = "inactive"

    def warm_up(self, layout: Layout) -> None:
        """Evaluate a copy of the law once at the initial state with the plant's sensors
        (``layout``), so that its compiled kernels are loaded (or compiled) before period 0."""
        from ..sim.build import build_controller_side

        c = build_controller_side(self.scenario, self.team, self._ik)
        x0 = np.concatenate([self.team.spec.load_position0_m, self.team.spec.load_rpy0_rad])
        s = TeamState(
            q=np.asarray(self._ik.q, float), dq=np.zeros(self.team.N), p_L=x0[:3].copy(),
            eta_L=x0[3:].copy(), v_L=np.zeros(6),
            tau_sensed=np.zeros(self.team.N) if layout.tau else None,
            h_sensed=np.zeros(6 * self.team.n) if layout.wrist else None,
        )  # fmt: skip
        controller_period(c, s, 0.0, self.dt)

    def activate(self, layout: Layout, periods: int) -> None:
        self.layout = layout
        shapes = log_shapes(self.controller)
        self.log = {k: np.full((periods, *shapes[k]), np.nan) for k in CONTROLLER_SERIES}
        self.log["tau_agent"] = np.full((periods, self.sl.stop - self.sl.start), np.nan)
        self.log["t"] = np.full(periods, np.nan)  # the periods this agent updated
        self.log["tau_team"] = np.full((periods, self.team.N), np.nan)  # its copy's command
        self.limits = np.asarray(self.team.torque_limits[self.sl], float)
        if self.share is not None:
            self.share_state = self.share.initial_state()
            self._qq: Any = None
        self.last_tau: Array | None = None
        self.last_period = -1
        self.state = "active"

    def deactivate(self) -> None:
        self.state = "inactive"

    def error(self) -> None:
        self.state = "finalized"

    # -- each period -----------------------------------------------------------------------
    def exchange(self, own: OwnMeasurement) -> Array | None:
        """What this agent sends the others in period k (None: nothing): its arm's state
        ("arm_state"), or its term G_i d^_i of case A's s ("case_a_s")."""
        if self.exchange_kind == "arm_state":
            return own.arm_state
        assert self.share is not None
        d = self.sl.stop - self.sl.start
        self._qq = self.share.quantities(own.arm_state[:d], own.arm_state[d : 2 * d], own.tracker)
        if self.exchange_kind == "none":
            return None
        return self.share.contribution(self._qq, self.share_state)

    def update(self, t: float, own: OwnMeasurement, peers: dict[int, PeerState]) -> Array:
        """Arm i's torques (d_i,) [N m] for period k from its own measurement and the others'
        messages of that period; within the torque and torque-rate limits."""
        if self.state != "active":
            raise RuntimeError(f"update in state {self.state}")
        k = own.period
        dt = self.dt * (k - self.last_period if self.last_period >= 0 else 1)
        if self.share is not None:
            raw = self._update_share(t, own, peers, dt)
        else:
            s = self._team_state(own, peers)
            cmd, q = controller_period(self.controller, s, t, dt)
            log_controller_row(
                self.log, k, s, q, cmd, self.team.torque_limits, self.controller.integral_size
            )
            self.log["tau_team"][k] = cmd.tau
            raw = cmd.tau[self.sl]
        tau = np.clip(raw, -self.limits, self.limits)
        if not np.array_equal(tau, raw):
            self.torque_limited += 1
        rate = self.settings.torque_rate_limit_nm_per_s
        if self.last_tau is not None and math.isfinite(rate):
            step = rate * dt
            cut = np.clip(tau, self.last_tau - step, self.last_tau + step)
            if not np.array_equal(cut, tau):
                self.rate_limited += 1
            tau = cut
        self.last_tau, self.last_period = tau, k
        self.log["tau_agent"][k] = tau
        self.log["t"][k] = t
        return tau

    def _update_share(
        self, t: float, own: OwnMeasurement, peers: dict[int, PeerState], dt: float
    ) -> Array:
        """Case A's share (coopmanip.agents.partition): its torques, its rows of the log, its
        state advanced by forward Euler over dt (as the in-process loop advances e_I and u^)."""
        from ..errors import DivergenceError
        from ..sim.loop import ESTIMATE_BOUND

        sh, st, k, i, sl = self.share, self.share_state, own.period, self.arm, self.sl
        assert sh is not None
        d = sl.stop - sl.start
        qq = (
            self._qq
            if self._qq is not None
            else sh.quantities(own.arm_state[:d], own.arm_state[d : 2 * d], own.tracker)
        )
        s = sh.contribution(qq, st)
        for ps in peers.values():
            s = s + ps.arm_state
        out = sh.output(qq, own.arm_state[d : 2 * d], own.tracker, t, st, s)
        peak = max(float(np.abs(out.tau).max()), float(np.abs(out.h).max()))
        rates = float(out.dd_hat.sum() + out.ddelta_hat.sum())
        if not (peak <= ESTIMATE_BOUND and math.isfinite(rates)):
            raise DivergenceError(
                t, f"agent {i}: controller output or estimate rate not finite or unbounded"
            )
        L, n = self.log, self.team.n
        x_r, dx_r, _ = sh.reference(t)
        rows = sh.rows
        L["x_r"][k], L["dx_r"][k] = x_r, dx_r
        L["dx_L"][k, :3], L["dx_L"][k, 3:] = own.tracker[6:9], qq.deta
        L["e_P"][k, rows], L["e_D"][k, rows] = out.e_P, out.e_D
        L["tau_cmd"][k, sl] = out.tau
        L["tau_lo"][k, sl], L["tau_hi"][k, sl] = -self.limits, self.limits
        L["alloc_status"][k], L["alloc_slack"][k] = 0, 0.0
        L["fault_estimate"][k, sl] = 0.0
        L["h_c"][k, 6 * i : 6 * i + 6] = out.h
        adapt = sh.adaptive
        L["u_hat"][k, 6 * i : 6 * i + 6] = st.d_hat if adapt else 0.0
        L["u_hat"][k, 6 * n + sl.start : 6 * n + sl.stop] = st.delta_hat if adapt else 0.0
        e_I = np.concatenate([st.e_I_L, st.e_I_p])
        own_rows = slice(0 if i == 0 else 6, 9)  # the load rows are counted by agent 0 alone
        L["V"][k] = (
            0.5 * float(e_I[own_rows] @ e_I[own_rows]),
            0.5 * float(out.z1[own_rows] @ out.z1[own_rows]),
            0.5 * float(out.z2[own_rows] @ out.z2[own_rows]),
            0.0,
        )
        L["p"][k, 3 * i : 3 * i + 3] = qq.p[3 * i : 3 * i + 3]
        L["tau_team"][k, sl] = out.tau
        st.e_I_L = st.e_I_L + dt * out.de_I_L
        st.e_I_p = st.e_I_p + dt * out.de_I_p
        st.d_hat = st.d_hat + dt * out.dd_hat
        st.delta_hat = st.delta_hat + dt * out.ddelta_hat
        self._qq = None
        return out.tau

    def load_from_kinematics(self, arm_state: Array) -> Array:
        """The load state [p_L (3), eta_L (3), v_L (6)] from this arm's own joints under a rigid
        grasp (theory §16): the grasp frame's pose from forward kinematics, moved by the grasp
        offset, and v_L from J_i dgamma_i = G_i^T v_L. What the agent reads with
        ``--load-source kinematics`` in place of the plant's tracker."""
        from ..geometry import matrix_to_rpy, skew

        team, i, sl = self.team, self.arm, self.sl
        d = sl.stop - sl.start
        q = np.asarray(team.q_nominal, float).copy()
        dq = np.zeros(team.N)
        q[sl], dq[sl] = arm_state[:d], arm_state[d : 2 * d]
        x0 = np.concatenate([team.spec.load_position0_m, team.spec.load_rpy0_rad])
        # (the load pose enters only the load terms, which this does not read)
        qq = team.update(TeamState(q=q, dq=dq, p_L=x0[:3], eta_L=x0[3:], v_L=np.zeros(6)))
        g = team.spec.grasps[i]
        R_L = qq.R_grasp[i] @ np.asarray(g.R_load_grasp, float).T
        r_i = R_L @ np.asarray(g.r_b_m, float)
        p_L = qq.p[3 * i : 3 * i + 3] - r_i
        twist = qq.J[6 * i : 6 * i + 6, sl] @ dq[sl]  # [dp_i; omega], world
        omega = twist[3:]
        v = twist[:3] - skew(omega) @ r_i
        return np.concatenate([p_L, matrix_to_rpy(R_L), v, omega])

    def _team_state(self, own: OwnMeasurement, peers: dict[int, PeerState]) -> TeamState:
        """The team's measurement: this arm's own and each peer's message, stacked."""
        team, lay = self.team, self.layout
        q, dq = np.empty(team.N), np.empty(team.N)
        tau = np.empty(team.N) if lay.tau else None
        h = np.empty(6 * team.n) if lay.wrist else None
        for i, sl in enumerate(team.arm_slices):
            x = own.arm_state if i == self.arm else peers[i].arm_state
            part = split_arm_state(lay, i, x)
            q[sl], dq[sl] = part["q"], part["dq"]
            if tau is not None:
                tau[sl] = part["tau"]
            if h is not None:
                h[6 * i : 6 * i + 6] = part["h"]
        tr = own.tracker
        return TeamState(
            q=q, dq=dq, p_L=tr[:3].copy(), eta_L=tr[3:6].copy(), v_L=tr[6:12].copy(),
            tau_sensed=tau, h_sensed=h,
        )  # fmt: skip
