"""Metrics over time windows, computed from a saved run log only."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import Array


def rpy_to_matrices(eta: Array) -> Array:
    """coopmanip.geometry.rpy_to_matrix for each row of eta (K, 3): (K, 3, 3)."""
    cf, sf = np.cos(eta[:, 0]), np.sin(eta[:, 0])
    ct, st = np.cos(eta[:, 1]), np.sin(eta[:, 1])
    cp, sp = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    R = np.empty((len(eta), 3, 3))
    R[:, 0, 0] = cp * ct
    R[:, 0, 1] = cp * st * sf - sp * cf
    R[:, 0, 2] = cp * st * cf + sp * sf
    R[:, 1, 0] = sp * ct
    R[:, 1, 1] = sp * st * sf + cp * cf
    R[:, 1, 2] = sp * st * cf - cp * sf
    R[:, 2, 0] = -st
    R[:, 2, 1] = ct * sf
    R[:, 2, 2] = ct * cf
    return R


def geodesic_angles(Ra: Array, Rb: Array) -> Array:
    """|rotation_log(Ra_k^T Rb_k)| for stacks (K, 3, 3): atan2(|vee(E - E^T)| / 2,
    (tr E - 1) / 2) with E = Ra^T Rb, accurate at small and large angles alike."""
    E = np.einsum("kba,kbc->kac", Ra, Rb)
    v = np.stack([E[:, 2, 1] - E[:, 1, 2], E[:, 0, 2] - E[:, 2, 0], E[:, 1, 0] - E[:, 0, 1]], 1)
    return np.arctan2(0.5 * np.linalg.norm(v, axis=1), 0.5 * (np.trace(E, axis1=1, axis2=2) - 1))


def internal_wrench_norms(R: Array, r_b: Array, h: Array) -> Array:
    """|P_G h_k| = |h_k - G^+ G h_k| per step, G = G(R_k r_b), h (K, 6n); NaN where h is."""
    K, n = len(R), r_b.shape[0]
    r = np.einsum("kab,ib->kia", R, r_b)  # (K, n, 3) world grasp vectors
    G = np.zeros((K, 6, 6 * n))
    for i in range(n):
        G[:, :, 6 * i : 6 * i + 6] = np.eye(6)
        x, y, z = r[:, i, 0], r[:, i, 1], r[:, i, 2]
        G[:, 3, 6 * i + 1], G[:, 3, 6 * i + 2] = -z, y
        G[:, 4, 6 * i + 0], G[:, 4, 6 * i + 2] = z, -x
        G[:, 5, 6 * i + 0], G[:, 5, 6 * i + 1] = -y, x
    ok = np.isfinite(h).all(axis=1)
    out = np.full(K, np.nan)
    if ok.any():
        Gk, hk = G[ok], h[ok]
        GGt = np.einsum("kab,kcb->kac", Gk, Gk)
        z = np.linalg.solve(GGt, np.einsum("kab,kb->ka", Gk, hk)[..., None])[..., 0]
        out[ok] = np.linalg.norm(hk - np.einsum("kba,kb->ka", Gk, z), axis=1)
    return out


#: the series error_series reads (a reader of a saved log asks for them: analysis.runfolder)
ERROR_SERIES = ("t", "x_L", "x_r", "p", "tau_applied", "h_c", "h_meas", "weld_pos_m",
                "weld_ang_rad")  # fmt: skip


def error_series(log: Any) -> dict[str, Array]:
    """Per-step scalars: load position error [m], attitude error (geodesic angle) [rad],
    worst grasp-point error [m], joint torque norm [N m], internal wrench norms |P_G h|
    (commanded, transmitted), worst weld violation [m, rad]. Vectorised over the steps (the
    per-step form is held against it by tests/test_closed_loop.py)."""
    meta = log.meta
    r_b = np.asarray(meta["r_b"], float)
    n = r_b.shape[0]
    x, xr = log["x_L"], log["x_r"]
    K = len(x)
    pos = np.linalg.norm(xr[:, :3] - x[:, :3], axis=1)
    R, Rr = rpy_to_matrices(x[:, 3:]), rpy_to_matrices(xr[:, 3:])
    att = geodesic_angles(Rr, R)
    p_r = xr[:, None, :3] + np.einsum("kab,ib->kia", Rr, r_b)
    grasp = np.linalg.norm(log["p"].reshape(K, n, 3) - p_r, axis=2).max(axis=1)
    return {
        "pos": pos,
        "att": att,
        "grasp": grasp,
        "torque": np.linalg.norm(log["tau_applied"], axis=1),
        # the commanded internal wrench P_G h_c + N_G z (the allocation's squeeze included)
        "internal_cmd": np.linalg.norm(log["h_int_cmd"], axis=1)
        if "h_int_cmd" in log.data
        else internal_wrench_norms(R, r_b, log["h_c"]),
        "internal_meas": internal_wrench_norms(R, r_b, log["h_meas"]),
        "weld_pos": np.nanmax(log["weld_pos_m"], axis=1)
        if np.isfinite(log["weld_pos_m"]).any()
        else np.full(K, np.nan),
        "weld_ang": np.nanmax(log["weld_ang_rad"], axis=1)
        if np.isfinite(log["weld_ang_rad"]).any()
        else np.full(K, np.nan),
    }


def window_mask(t: Array, t0: float, t1: float) -> np.ndarray:
    """The steps of a window: t in [t0, t1), or [t0, end] for a window that reaches the
    run's last step or beyond (so that a window [7, 10) of a 10 s run keeps its last sample)."""
    mask: np.ndarray = (t >= t0) & (t < t1) if t1 < t[-1] + 1e-9 else (t >= t0)
    return mask


def _rms(v: Array) -> float:
    return float(np.sqrt(np.mean(v**2))) if len(v) else float("nan")


def _peak(v: Array) -> float:
    return float(np.max(v)) if len(v) else float("nan")


def _clean(v: float) -> float | None:
    return None if not np.isfinite(v) else float(v)


def window_metrics(log: Any, windows: dict[str, tuple[float, float]]) -> dict[str, Any]:
    """metrics.json's ``windows``: for each name, t0, t1 and the RMS and peak errors."""
    t = log["t"]
    es = error_series(log)
    out: dict[str, Any] = {}
    for name, (t0, t1) in windows.items():
        m = window_mask(t, t0, t1)
        w = {
            "t0": t0,
            "t1": t1,
            "rms_pos_error_m": _rms(es["pos"][m]),
            "peak_pos_error_m": _peak(es["pos"][m]),
            "rms_att_error_rad": _rms(es["att"][m]),
            "peak_att_error_rad": _peak(es["att"][m]),
            "rms_grasp_error_m": _rms(es["grasp"][m]),
            "peak_grasp_error_m": _peak(es["grasp"][m]),
            "rms_torque_nm": _rms(es["torque"][m]),
            "rms_internal_wrench_cmd": _rms(es["internal_cmd"][m]),
            "rms_internal_wrench_meas": _rms(es["internal_meas"][m]),
            "max_weld_violation_m": _peak(es["weld_pos"][m]),
            "max_weld_violation_rad": _peak(es["weld_ang"][m]),
        }
        if "alloc_status" in log.data:  # the allocation layer (coopmanip.control.allocation)
            st = log["alloc_status"][m]
            w["alloc_share_corrected"] = float(np.mean(st > 0)) if len(st) else float("nan")
            w["alloc_share_infeasible"] = float(np.mean(st == 2)) if len(st) else float("nan")
            w["alloc_max_slack_nm"] = _peak(log["alloc_slack"][m])
        out[name] = {k: (_clean(v) if isinstance(v, float) else v) for k, v in w.items()}
    return out


def fault_detections(log: Any) -> list[dict[str, Any]]:
    """The allocation layer's detection events of a run: each time a joint becomes flagged
    after not being flagged (the first step counts as not flagged). A joint is flagged while
    its bound (logged ``tau_hi``) is below its actuator limit (the limits:
    ``meta['torque_limits']``) or while the observed mode's fault estimator holds it isolated
    (a nonzero logged ``fault_estimate``: a fault that adds torque is accommodated, not
    bounded). One event per fault found: while a joint stays flagged (its bound growing back,
    re-tightened) it is one event. [{"t_s", "joint" (team index), "arm", "arm_joint"}], in
    time order; [] without the layer's sensed or observed mode or without the limits in the
    log."""
    limits = log.meta.get("torque_limits")
    if limits is None or "tau_hi" not in log.data or len(log["t"]) == 0:
        return []
    hi = np.asarray(log["tau_hi"], float)
    lim = np.asarray(limits, float)
    tight = hi < lim * (1.0 - 1e-12)
    if "fault_estimate" in log.data:
        tight = tight | (np.asarray(log["fault_estimate"], float) != 0.0)
    prev = np.vstack([np.zeros((1, tight.shape[1]), bool), tight[:-1]])
    ks, js = np.nonzero(tight & ~prev)
    starts = list(log.meta.get("arm_starts", [0]))
    t = np.asarray(log["t"], float)
    out = []
    for k, j in sorted(zip(ks.tolist(), js.tolist(), strict=True)):
        arm = max(i for i, s in enumerate(starts) if s <= j)
        out.append({"t_s": float(t[k]), "joint": j, "arm": arm, "arm_joint": j - starts[arm]})
    return out


#: the joint faults a diagnosis is scored for, and the sign that turns each one's logged
#: ``dist_effect`` (coopmanip.torque_rules) into the fault f (the joint delivers sent + f)
FAULT_SIGN = {"torque_saturation": -1.0, "joint_failure": -1.0, "torque_bias": 1.0}
FALSE_ALARM_GRACE_S = 0.1  # a detection this soon after a fault's end still belongs to it


def fault_diagnosis(
    log: Any, detections: list[dict[str, Any]], faults: list[tuple[str, int, float, float]]
) -> dict[str, Any]:
    """How the run's fault detection did (theory §13), for a run with at most one joint fault
    ``faults`` = [(kind, team joint index, t_start_s, t_end_s)] (kinds of FAULT_SIGN):

    detected: a detection in [t_start, t_end); isolated_joint: the joint of the first one (team
    index; None without); detection_delay_s: its time from the onset; first_effect_s: the
    first step in [t_start, t_end) at which the joint does not deliver what it is sent (the
    plant's ``dist_effect`` is not zero: a dead joint or a bias from the onset, a saturation
    once its demand reaches the limit; None if it never does); detection_delay_effect_s: the
    detection's time from that step (None without both; negative if the detection came
    first, which a fault that does not act yet cannot explain); estimate_error_nm: the
    RMS, over the steps of the window in which the estimator held that joint isolated (a
    nonzero ``fault_estimate``, the observed mode), of f^ against the fault of the period it
    estimates (the previous step's f, from ``dist_effect``); None without such steps (the
    sensed mode has no estimate); false_alarm: a detection outside [t_start, t_end + grace),
    or any detection in a run without a joint fault; wrong_detections: how many detections
    were not of the faulty joint in its window (every one without a joint fault). With more
    than one joint fault nothing is scored (all None)."""
    keys = ("detected", "isolated_joint", "detection_delay_s", "first_effect_s",
            "detection_delay_effect_s", "estimate_error_nm", "false_alarm",
            "wrong_detections")  # fmt: skip
    out: dict[str, Any] = dict.fromkeys(keys)
    if len(faults) > 1:
        return out
    if not faults:
        out["false_alarm"] = bool(detections)
        out["wrong_detections"] = len(detections)
        return out
    kind, j, t0, t1 = faults[0]
    inside = [d for d in detections if t0 <= d["t_s"] < t1]
    out["detected"] = bool(inside)
    if inside:
        out["isolated_joint"] = int(inside[0]["joint"])
        out["detection_delay_s"] = float(inside[0]["t_s"] - t0)

    def of_the_fault(d: dict[str, Any]) -> bool:
        return t0 <= d["t_s"] < t1 + FALSE_ALARM_GRACE_S

    out["false_alarm"] = not all(of_the_fault(d) for d in detections)
    out["wrong_detections"] = sum(
        1 for d in detections if not (of_the_fault(d) and d["joint"] == j)
    )
    t = np.asarray(log["t"], float)
    window = (t >= t0) & (t < t1)
    if "dist_effect" not in log.data:
        return out
    effect = np.asarray(log["dist_effect"], float)[:, j]
    acts = np.nonzero(window & (effect != 0.0))[0]
    if len(acts):
        out["first_effect_s"] = float(t[acts[0]])
        if inside:
            out["detection_delay_effect_s"] = float(inside[0]["t_s"] - t[acts[0]])
    if "fault_estimate" in log.data and len(t) > 1:
        fe = np.asarray(log["fault_estimate"], float)[:, j]
        f = FAULT_SIGN[kind] * effect
        ks = np.nonzero(window & (fe != 0.0))[0]
        ks = ks[ks >= 1]
        if len(ks):
            out["estimate_error_nm"] = float(np.sqrt(np.mean((fe[ks] - f[ks - 1]) ** 2)))
    return out
