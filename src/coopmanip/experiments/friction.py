"""``coopmanip identify-friction RUN``: the joints' friction identified from a run of the
rigid-chain adaptive law, as a calibration on a real team would (theory §12).

On the rigid chain a joint torque disturbance tau_d enters the load dynamics as w = A tau_d
(theory (11a)), and the law's composite estimate w^ follows w (``u_hat[:6]`` of the run's log).
Joint friction, tau_f = -(c tanh(dq / eps) + v dq) per joint, is such a disturbance; the
model's other errors (a payload, link masses) add a wrench that varies slowly. So over the
run, with the logged measurements only (joint angles and rates, the load's pose and twist,
the estimate: nothing the plant did not report),

    w^(t) = -A(t) [diag(tanh(dq(t) / eps)) c + diag(dq(t)) v] + w_0 + e(t)

is linear in (c, v, w_0): least squares over every ``stride``-th step, c and v held >= 0 (a
non-negative least squares on the stacked rows). Only A tau_f reaches the load (A D = 0: the
internal directions are invisible), so the split between joints is not identifiable; a small
ridge on (c, v) (RIDGE, the columns scaled to norm 1) picks the least-norm split among those
that fit alike (measured on lab arms: the residual 0.586 against 0.583 without it, the largest
viscous term 6.3 instead of 13 N m s/rad). The result is written as the controller
fields ``friction_coulomb_nm`` / ``friction_viscous_nms`` of the compensation layer
(coopmanip.control.allocation) and printed as ``--set`` lines.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import yaml
from scipy.optimize import nnls

from ..analysis.runfolder import read_run
from ..errors import ConfigError
from ..geometry import rpy_rate_matrix
from ..io import write_text_atomic
from ..model.rigid_chain import rigid_chain
from ..model.team import TeamState
from ..sim.build import build_team

FRICTION_FILE = "friction.yaml"
RIDGE = 0.01  # weight of |(c, v)|^2 (columns scaled to norm 1) beside the squared residual


def identify_friction(run_dir: str | Path, stride: int = 5, skip_s: float = 1.0) -> dict[str, Any]:
    """(c, v) per joint from the run in run_dir (module docstring): {coulomb_nm, viscous_nms,
    smoothing_rad_s, residual_rms, rows}. The run must be of the adaptive rigid-chain law and
    not diverged; ``skip_s`` leaves out the start (the estimate's transient)."""
    run = Path(run_dir)
    for name in ("log.npz", "scenario.yaml"):
        if not (run / name).is_file():
            raise ConfigError("identify-friction", str(run), f"a run folder with {name}")
    saved = read_run(run, ("t", "q", "dq", "x_L", "dx_L", "u_hat"), "identify-friction",
                     scenario=True)  # fmt: skip
    sc, log = saved.scenario, saved.log
    ctrl = sc.controller
    if ctrl.kind != "rigid_chain" or not getattr(ctrl, "adaptive", False):
        raise ConfigError(
            "identify-friction", str(run), "a run of the adaptive rigid-chain law (its w^)"
        )
    if log.meta.get("diverged"):
        raise ConfigError("identify-friction", str(run), "a run that did not diverge")
    team, _ = build_team(sc)
    if log["q"].shape[1] != team.N or log["u_hat"].shape[1] < 6:
        raise ConfigError("identify-friction", str(run), "a log of its scenario's team")
    eps = float(getattr(ctrl, "friction_smoothing_rad_s", 0.05))
    t = np.asarray(log["t"])
    ks = np.arange(int(np.searchsorted(t, skip_s)), len(t), max(1, int(stride)))
    if len(ks) < 10:
        raise ConfigError("identify-friction", str(run), f"a run longer than {skip_s} s")
    N = team.N
    rows, ys = [], []
    for k in ks:
        x, dx = log["x_L"][k], log["dx_L"][k]
        omega = rpy_rate_matrix(x[3:]) @ dx[3:]
        s = TeamState(q=log["q"][k], dq=log["dq"][k], p_L=x[:3], eta_L=x[3:],
                      v_L=np.concatenate([dx[:3], omega]))  # fmt: skip
        A = rigid_chain(team.update(s), s, team.arm_slices).A
        dq = s.dq
        rows.append(np.hstack([-A * np.tanh(dq / eps), -A * dq, np.eye(6), -np.eye(6)]))
        ys.append(np.asarray(log["u_hat"][k][:6], float))
    Phi, y = np.vstack(rows), np.concatenate(ys)
    # w_0 free in sign: its two non-negative halves (w_0 = w+ - w-). The internal directions
    # (A D = 0) leave the split between joints free: a small ridge on (c, v) picks the
    # least-norm split among those that fit alike (every joint some friction, none a lot)
    scale = np.maximum(np.linalg.norm(Phi, axis=0), 1e-12)
    P = Phi / scale
    n_cv = 2 * N
    ridge = np.zeros((n_cv, P.shape[1]))
    ridge[:, :n_cv] = np.sqrt(RIDGE) * np.eye(n_cv)
    theta, _ = nnls(np.vstack([P, ridge]), np.concatenate([y, np.zeros(n_cv)]),
                    maxiter=50 * P.shape[1])  # fmt: skip
    theta = theta / scale
    resid = y - Phi @ theta
    return {
        "coulomb_nm": [float(v) for v in theta[:N]],
        "viscous_nms": [float(v) for v in theta[N : 2 * N]],
        "smoothing_rad_s": eps,
        "residual_rms": float(np.sqrt(np.mean(resid**2))),
        "estimate_rms": float(np.sqrt(np.mean(y**2))),
        "rows": int(len(ks)),
    }


def set_lines(result: dict[str, Any]) -> list[str]:
    """The --set lines that give a controller the identified friction."""
    c = ", ".join(f"{v:.4g}" for v in result["coulomb_nm"])
    v = ", ".join(f"{x:.4g}" for x in result["viscous_nms"])
    return [f"controller.friction_coulomb_nm=[{c}]", f"controller.friction_viscous_nms=[{v}]"]


def write_friction(result: dict[str, Any], path: str | Path) -> Path:
    """friction.yaml: the identified values and the --set lines that use them."""
    doc = {**result, "set": set_lines(result)}
    return write_text_atomic(Path(path), yaml.safe_dump(doc, sort_keys=False))
