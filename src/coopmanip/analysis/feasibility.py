"""Which joint faults the physics allows a team to ride through: an LP along the path.

On the rigid chain (theory (11a), (14a) for redundant arms) the load follows its reference
exactly when the joint torques satisfy

    A tau = w_r,   w_r = M_t dv_r + b_t   (at the reference's pose, twist and acceleration),

whatever the controller. The allocation layer can reach every tau of that affine set: its
variables D = [J^T N_G, Z] span the null space of A (6(n-1) internal wrenches and, per redundant
arm, n_i - 6 null-space torques: N - 6 in all). So a fault of joint k is survivable without
leaving the path exactly when, at every time of the fault window, some tau with A tau = w_r
and tau_k inside what the joint still delivers stays inside every other joint's limit.

This module measures it as the load factor of the best such tau,

    s*(t) = min s  subject to  A tau = w_r,  |tau_j| <= s limit_j (every j),  tau_k = 0,

one linear programme per sample (HiGHS through scipy.optimize.linprog). s* <= 1: the physics
allows the dead joint k at t; s* > 1: no torque distribution carries the load along the path
with joint k dead (the fault must move the load, whatever the controller). A dead joint is the
hardest case of a capacity fault: where it is allowed, a saturation of that joint at any level
is too (tau_k = 0 is inside every saturation's bounds). ``k = None`` gives the healthy team's
s* (how close to its limits the path runs anyway).

The joint configuration along the path is the IK's (coopmanip.model.ik.follow_path, from the
run's initial configuration; a redundant arm held near its start posture as the posture task
holds it), its rates the dynamically consistent ones, dq_i = Jbar_i G_i^T v_r (J_i^-1 for a
square arm): the self-motion the posture task keeps small is left out.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.optimize import linprog

from ..errors import ConfigError
from ..geometry import Array, rpy_rate_matrix, rpy_rate_matrix_dot
from ..model.ik import follow_path
from ..model.rigid_chain import rigid_chain
from ..model.team import TeamModel, TeamState
from ..sim.build import PATH_STEP_S, build_team, load_pose, reference_of

SAMPLE_S = 0.01  # the fault window's sampling [s]


@dataclass(frozen=True)
class JointFeasibility:
    """One joint's (or, joint None, the healthy team's) load factor along the window:
    peak s* and when; allowed: peak <= 1."""

    joint: int | None
    arm: int | None
    arm_joint: int | None
    peak_load_factor: float
    at_s: float

    @property
    def allowed(self) -> bool:
        return self.peak_load_factor <= 1.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "joint": self.joint,
            "arm": self.arm,
            "arm_joint": self.arm_joint,
            "peak_load_factor": self.peak_load_factor,
            "at_s": self.at_s,
            "allowed": self.allowed,
        }


def load_factor(A: Array, w: Array, limits: Array, dead: int | None) -> float:
    """s* = min s with A tau = w, |tau_j| <= s limit_j, tau_dead = 0 (module docstring);
    inf when no tau gives A tau = w with that joint dead."""
    N = A.shape[1]
    c = np.zeros(N + 1)
    c[-1] = 1.0
    eye = np.eye(N)
    lim = np.asarray(limits, float)[:, None]
    A_ub = np.vstack([np.hstack([eye, -lim]), np.hstack([-eye, -lim])])
    b_ub = np.zeros(2 * N)
    bounds: list[tuple[float | None, float | None]] = [(None, None)] * N + [(0.0, None)]
    if dead is not None:
        bounds[dead] = (0.0, 0.0)
    res = linprog(
        c, A_ub=A_ub, b_ub=b_ub, A_eq=np.hstack([A, np.zeros((6, 1))]), b_eq=w, bounds=bounds,
        method="highs",
    )  # fmt: skip
    if res.status == 2:  # infeasible: A without column `dead` does not reach w
        return float("inf")
    if res.status != 0:
        raise RuntimeError(f"linprog failed ({res.status}): {res.message}")
    return float(res.x[-1])


def reference_state(team: TeamModel, q: Array, x: Array, dx: Array) -> TeamState:
    """The team at configuration q with the load at the reference pose x, twist from dx
    (world angular velocity T(eta) deta) and the joint rates of the rigid grasps
    (dq = J_inv G^T v, module docstring)."""
    v = np.concatenate([dx[:3], rpy_rate_matrix(x[3:]) @ dx[3:]])
    s = TeamState(q=q, dq=np.zeros(team.N), p_L=x[:3].copy(), eta_L=x[3:].copy(), v_L=v)
    quant = team.update(s)
    rc = rigid_chain(quant, s, team.arm_slices)
    s.dq = rc.J_inv @ (quant.G.T @ v)
    return s


def required_wrench(team: TeamModel, s: TeamState, x: Array, dx: Array, ddx: Array) -> tuple:
    """(A, w_r): the load-space effect of the joint torques and the torque image w_r =
    M_t dv_r + b_t the reference needs at the state s (theory (11a), (14a))."""
    eta, deta = x[3:], dx[3:]
    dv = np.concatenate(
        [ddx[:3], rpy_rate_matrix(eta) @ ddx[3:] + rpy_rate_matrix_dot(eta, deta) @ deta]
    )
    rc = rigid_chain(team.update(s), s, team.arm_slices)
    return rc.A, rc.M_t @ dv + rc.b_t


def fault_feasibility(
    scenario: Any, t_start_s: float, t_end_s: float, sample_s: float = SAMPLE_S
) -> list[JointFeasibility]:
    """The LP of the module docstring for every joint of the scenario's team dead over
    [t_start_s, t_end_s], and the healthy team first (joint None). The configuration is
    followed from the run's initial one (t = 0) along the reference."""
    if not (0.0 <= t_start_s < t_end_s <= scenario.duration_s):
        raise ConfigError(
            "window", (t_start_s, t_end_s), f"0 <= start < end <= {scenario.duration_s:g} s"
        )
    team, ik = build_team(scenario)
    ref = reference_of(scenario, team)
    lead = np.arange(0.0, t_start_s, PATH_STEP_S)
    window = np.linspace(t_start_s, t_end_s, int(round((t_end_s - t_start_s) / sample_s)) + 1)
    times = np.concatenate([lead, window])
    pose = [(float(t), load_pose(ref(float(t))[0])) for t in times]
    limits = team.torque_limits
    peaks = np.full(team.N + 1, -np.inf)
    when = np.zeros(team.N + 1)
    for t, q in follow_path(team, ik.q, pose):
        if t < t_start_s - 1e-12:
            continue
        x, dx, ddx = (np.asarray(a, float) for a in ref(t))
        s = reference_state(team, q, x, dx)
        A, w = required_wrench(team, s, x, dx, ddx)
        for c, dead in enumerate([None, *range(team.N)]):
            f = load_factor(A, w, limits, dead)
            if f > peaks[c]:
                peaks[c], when[c] = f, t
    out = []
    for c, dead in enumerate([None, *range(team.N)]):
        arm = aj = None
        if dead is not None:
            arm = next(i for i, sl in enumerate(team.arm_slices) if sl.start <= dead < sl.stop)
            aj = dead - team.arm_slices[arm].start
        out.append(JointFeasibility(dead, arm, aj, float(peaks[c]), float(when[c])))
    return out


def fault_window(scenario: Any, start: float | None, end: float | None) -> tuple[float, float]:
    """The window to test: start / end as given, else the scenario's first disturbance's."""
    if start is None or end is None:
        timed = [d for d in scenario.disturbances if hasattr(d, "t_start_s")]
        if not timed:
            raise ConfigError(
                "--start / --end", (start, end), "a window for a scenario without disturbances"
            )
        d = timed[0]
        start = d.t_start_s if start is None else start
        end = (
            min(getattr(d, "t_end_s", scenario.duration_s), scenario.duration_s)
            if end is None
            else end
        )
    return float(start), float(end)


def feasibility_table(rows: list[JointFeasibility]) -> str:
    """A Markdown table of fault_feasibility's rows."""
    lines = [
        "| joint | arm / joint | peak load factor s* | at [s] | allowed |",
        "|---|---|---|---|---|",
    ]
    for r in rows:
        where = "healthy team" if r.joint is None else f"{r.arm} / {r.arm_joint}"
        lines.append(
            f"| {'-' if r.joint is None else r.joint} | {where} | {r.peak_load_factor:.3f} | "
            f"{r.at_s:.2f} | {'yes' if r.allowed else 'no'} |"
        )
    return "\n".join(lines)
