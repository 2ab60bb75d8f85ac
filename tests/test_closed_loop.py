"""Closed-loop behaviour on the MuJoCo plant, the runner and the saturation disturbance."""

import numpy as np
import pytest

from coopmanip.control.framework.controller import AdaptiveController
from coopmanip.control.reference import Sinusoid
from coopmanip.disturbances import TorqueSaturation
from coopmanip.errors import ConfigError
from coopmanip.plant.mujoco_plant import MujocoPlant
from coopmanip.runlog import RunLog
from coopmanip.sim.runner import run_closed_loop


def _loop(team, case="a", adaptive=False, t_end=10.0, disturbances=(), **kw):
    plant = MujocoPlant(team.model, team.q0)
    ref = Sinusoid.create(plant.measure().x_L, [0.05] * 3 + [0.1] * 3, 5.0, 0.0, 1.0)
    ctrl = AdaptiveController(team.model, case, ref, adaptive=adaptive, **kw)
    return run_closed_loop(plant, ctrl, t_end, 0.001, disturbances), plant


def _rms(log):
    e = log["e_P"]
    return (np.sqrt((e[:, :3] ** 2).sum(1).mean()), np.sqrt((e[:, 3:6] ** 2).sum(1).mean()))


@pytest.fixture(scope="module")
def a_base(paper):
    return _loop(paper)[0]


def test_case_a_tracks_the_sinusoid_on_mujoco(a_base):
    """Measured: RMS 0.36 mm and 5.5 mrad against amplitudes of 50 mm and 100 mrad. Bound: 2 %
    of the position amplitude and 10 % of the attitude amplitude; a sign or frame error in the
    model or the law gives errors of the order of the amplitude (case B, whose joint damping
    opposes the motion of the closed chain, sits at 41 mm)."""
    pos, att = _rms(a_base)
    assert pos < 1e-3 and att < 1e-2
    assert np.nanmax(a_base["weld_pos_m"]) < 1e-5 and np.nanmax(a_base["weld_ang_rad"]) < 1e-4


def test_commanded_and_transmitted_wrench_agree_on_the_load(paper, a_base):
    """G h_c is what the law asks of the load; G h_meas is what the welds deliver. Without a
    disturbance they agree to a few percent (the rest is tracking error dynamics)."""
    tm = paper.model
    worst = 0.0
    for k in range(500, len(a_base["t"]), 500):
        from coopmanip.model.team import TeamState

        x = a_base["x_L"][k]
        s = TeamState(a_base["q"][k], a_base["dq"][k], x[:3], x[3:], np.zeros(6))
        q = tm.update(s)
        wc, wm = q.G @ a_base["h_c"][k], q.G @ a_base["h_meas"][k]
        worst = max(worst, np.abs(wc[:3] - wm[:3]).max() / np.abs(wm[:3]).max())
    assert worst < 0.05


def test_control_period_must_be_a_multiple_of_the_physics_step(paper):
    plant = MujocoPlant(paper.model, paper.q0)
    ref = Sinusoid.create(plant.measure().x_L, 0.0, 5.0)
    ctrl = AdaptiveController(paper.model, "a", ref)
    with pytest.raises(ConfigError, match="control_period_s.*whole multiple"):
        run_closed_loop(plant, ctrl, 0.1, 0.0015)


def test_same_run_twice_is_identical(paper):
    a, _ = _loop(paper, adaptive=True, t_end=0.3)
    b, _ = _loop(paper, adaptive=True, t_end=0.3)
    for key in ("x_L", "tau_cmd", "u_hat"):
        np.testing.assert_array_equal(a[key], b[key])


def test_saturation_binds_only_in_its_window(paper):
    sat = TorqueSaturation(arm=0, joint=2, limit_nm=2.0, t_start_s=0.2, t_end_s=0.4)
    log, _ = _loop(paper, t_end=0.6, disturbances=[sat])
    t, k = log["t"], 2
    inside = (t >= 0.2) & (t < 0.4)
    assert np.abs(log["tau_applied"][inside, k]).max() <= 2.0 + 1e-12
    assert np.abs(log["tau_cmd"][inside, k]).min() > 2.0  # it really binds
    np.testing.assert_allclose(
        log["dist_effect"][inside, k], log["tau_cmd"][inside, k] - log["tau_applied"][inside, k]
    )
    np.testing.assert_array_equal(log["tau_applied"][~inside], log["tau_cmd"][~inside])
    assert np.abs(log["dist_effect"][~inside]).max() == 0


@pytest.mark.parametrize(
    "kw,field",
    [
        ({"arm": 2}, "disturbance.arm"),
        ({"joint": 6}, "disturbance.joint"),
        ({"t_start_s": 0.5, "t_end_s": 0.4}, "t_start_s"),
    ],
)
def test_bad_saturation(paper, kw, field):
    args = {"arm": 0, "joint": 2, "limit_nm": 2.0, "t_start_s": 0.2, "t_end_s": 0.4, **kw}
    from pydantic import ValidationError

    with pytest.raises((ConfigError, ValidationError), match=field):
        TorqueSaturation(**args).check_team(paper.model)


def test_log_roundtrip(tmp_path, paper):
    log, _ = _loop(paper, t_end=0.05)
    log.meta.update(peak=np.float64(2.5), bound=float("inf"), sizes=np.array([2, 3]))
    path = log.save(tmp_path / "log.npz")
    back = RunLog.load(path)
    np.testing.assert_array_equal(back["x_L"], log["x_L"])
    assert back.meta == {**log.meta, "sizes": [2, 3]}  # JSON: numpy values as plain ones
    assert back.meta["bound"] == float("inf") and type(back.meta["peak"]) is float
    assert not list(tmp_path.glob("*.part"))


def test_a_damaged_or_foreign_log_is_a_clear_error(tmp_path, paper):
    from coopmanip.runlog import LogError

    log, _ = _loop(paper, t_end=0.02)
    good = log.save(tmp_path / "log.npz").read_bytes()
    cases = {
        "truncated.npz": good[: len(good) // 2],
        "flipped.npz": good[:200] + bytes([good[200] ^ 0xFF]) + good[201:],
        "text.npz": b"not a log at all",
    }
    for name, blob in cases.items():
        (tmp_path / name).write_bytes(blob)
    np.savez(tmp_path / "foreign.npz", a=np.zeros(3))
    for name in (*cases, "foreign.npz", "missing.npz"):
        with pytest.raises(LogError, match=name):
            RunLog.load(tmp_path / name)


def _error_series_per_step(log):
    """The per-step form of coopmanip.analysis.metrics.error_series (the readable one)."""
    from coopmanip.geometry import rotation_log, rpy_to_matrix, skew

    r_b = np.asarray(log.meta["r_b"], float)
    n = r_b.shape[0]
    x, xr = log["x_L"], log["x_r"]
    out = {k: np.empty(len(x)) for k in ("att", "grasp", "internal_cmd", "internal_meas")}
    for k in range(len(x)):
        R, Rr = rpy_to_matrix(x[k, 3:]), rpy_to_matrix(xr[k, 3:])
        out["att"][k] = np.linalg.norm(rotation_log(Rr.T @ R))
        p_r = xr[k, :3] + r_b @ Rr.T
        out["grasp"][k] = np.linalg.norm(log["p"][k].reshape(n, 3) - p_r, axis=1).max()
        G = np.zeros((6, 6 * n))
        for i, ri in enumerate(r_b @ R.T):
            G[:, 6 * i : 6 * i + 6] = np.eye(6)
            G[3:, 6 * i : 6 * i + 3] = skew(ri)
        Gp = G.T @ np.linalg.inv(G @ G.T)
        for key, h in (("internal_cmd", log["h_c"][k]), ("internal_meas", log["h_meas"][k])):
            out[key][k] = np.linalg.norm(h - Gp @ (G @ h)) if np.isfinite(h).all() else np.nan
    return out


def test_vectorised_error_series_equals_the_per_step_form(a_base, paper):
    from coopmanip.analysis.metrics import error_series

    log = RunLog({k: v[:2000].copy() for k, v in a_base.data.items()}, dict(a_base.meta))
    log.meta["r_b"] = paper.model.r_b.tolist()
    log.data["h_meas"][7] = np.nan  # a step without a measurement
    log.data["x_L"][11, 3:] += [0.4, -0.3, 2.9]  # a large attitude error too
    slow = _error_series_per_step(log)
    # the loop's own commanded internal wrench P_G h_c (+ N_G z), logged as h_int_cmd: equal
    # to the per-step projection of h_c to rounding (this run has no allocation)
    logged = error_series(log)["internal_cmd"]
    scale = np.abs(log["h_c"]).max()
    keep = np.arange(len(logged)) != 11  # (step 11's attitude was altered after the run)
    np.testing.assert_allclose(logged[keep], slow["internal_cmd"][keep], rtol=0, atol=1e-12 * scale)
    del log.data["h_int_cmd"]  # a log without it: the projection computed from h_c
    fast = error_series(log)
    for key, ref in slow.items():
        np.testing.assert_allclose(fast[key], ref, rtol=1e-9, atol=1e-12, err_msg=key)
    assert np.isnan(fast["internal_meas"][7]) and fast["att"][11] > 1.0


def test_windows_and_rms_by_hand():
    """A window is [t0, t1) on the logged steps (the last one closed at the run's end); RMS is
    the root of the mean square, peak the largest value."""
    from coopmanip.analysis.metrics import _peak, _rms, window_mask

    t = np.arange(10000) * 1e-3  # a 10 s log at 1 kHz: 0 .. 9.999 s
    assert window_mask(t, 4.0, 7.0).sum() == 3000
    assert window_mask(t, 4.0, 7.0)[4000] and not window_mask(t, 4.0, 7.0)[7000]
    late = window_mask(t, 7.0, 10.0)
    assert late.sum() == 3000 and late[-1] and not late[6999]
    assert _rms(np.array([3.0, -4.0])) == pytest.approx(np.sqrt(12.5))
    assert _rms(np.array([1.0, 7.0])) == pytest.approx(5.0)
    assert _peak(np.array([0.2, 0.9, 0.1])) == 0.9
    assert np.isnan(_rms(np.array([])))
