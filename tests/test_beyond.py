"""Beyond the paper: disturbances, baselines, larger and mixed teams, the resumable comparison."""

import csv
import subprocess
import sys
import time

import numpy as np
import pytest

from coopmanip.control.framework.controller import AdaptiveController, ControllerInternal
from coopmanip.errors import ConfigError
from coopmanip.plant.base import PlantInput
from coopmanip.plant.ideal import IdealPlant
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop

from .conftest import random_state

T0, T1 = 0.3, 0.6
SHORT = ["duration_s=1.0", "windows={}", "controller.adaptive=false"]


def _run(dist: str, extra=()):
    sc = load_scenario("paper", [*SHORT, f"disturbances=[{dist}]", *extra])
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, 0.001, b.disturbances)
    t = log["t"]
    return b, log, t, (t >= T0) & (t < T1)


def test_joint_failure_free_gives_no_torque_only_in_window():
    _, log, t, w = _run(
        f"{{kind: joint_failure, arm: 0, joint: 2, mode: free, t_start_s: {T0}, t_end_s: {T1}}}"
    )
    assert np.abs(log["tau_applied"][w, 2]).max() == 0.0
    assert np.abs(log["tau_cmd"][w, 2]).min() > 1.0
    np.testing.assert_array_equal(log["tau_applied"][~w], log["tau_cmd"][~w])
    np.testing.assert_allclose(log["dist_effect"][w, 2], log["tau_cmd"][w, 2])


def test_locked_joint_does_not_move_in_window():
    _, log, t, w = _run(
        f"{{kind: joint_failure, arm: 0, joint: 1, mode: locked, t_start_s: {T0}, t_end_s: {T1}}}"
    )
    assert np.ptp(log["q"][w, 1]) < 5e-5  # braked (measured 1.7e-5 rad: 3 x)
    assert np.ptp(log["q"][t < T0, 1]) > 1e-3  # it moves otherwise
    assert np.ptp(log["q"][t >= T1 + 0.05, 1]) > 1e-3  # and the brake releases


def test_torque_bias_appears_in_the_applied_torque():
    _, log, t, w = _run(
        f"{{kind: torque_bias, arm: 0, joint: 2, bias_nm: 2.0, t_start_s: {T0}, t_end_s: {T1}}}"
    )
    np.testing.assert_allclose(log["tau_applied"][w, 2] - log["tau_cmd"][w, 2], 2.0, atol=1e-12)
    np.testing.assert_array_equal(log["tau_applied"][~w], log["tau_cmd"][~w])


def test_pulsed_load_wrench_on_and_off():
    _, log, t, w = _run(
        f"{{kind: load_wrench, wrench_w: [0, 0, -10, 0, 1, 0], t_start_s: {T0}, "
        f"t_end_s: {T1}, pulse_period_s: 0.1, duty: 0.5}}"
    )
    ext = log["load_wrench_ext"]
    on = w & (((t - T0) % 0.1) < 0.05 - 1e-9)
    np.testing.assert_allclose(ext[on], np.tile([0, 0, -10, 0, 1, 0], (on.sum(), 1)))
    assert np.abs(ext[~on]).max() == 0.0
    assert on.sum() > 100 and (w & ~on).sum() > 100


def test_payload_mismatch_changes_the_plant_not_the_model():
    b, log, _, _ = _run("{kind: payload_mismatch, mass_scale: 1.5, inertia_scale: 2.0}")
    assert b.plant.model.body_mass[b.plant.load_body] == pytest.approx(1.5 * 2.117)
    np.testing.assert_allclose(
        np.sort(b.plant.model.body_inertia[b.plant.load_body]),
        np.sort(2.0 * np.array([0.0297, 0.0316, 0.0440])),
        rtol=1e-12,
    )
    assert b.team.mass_kg == 2.117  # the controller keeps the nominal model
    err = np.linalg.norm(log["e_P"][:, :3], axis=1)
    assert err.max() > 2e-3  # and the load sags: measured 13.5 mm peak


def test_collision_produces_contact_forces_only_in_window():
    _, log, t, w = _run(
        f"{{kind: collision, arm: 0, joint: 2, t_start_s: {T0}, t_end_s: {T1}, "
        f"direction: [0, 0, 1], depth_m: 0.01}}"
    )
    cf = log["contact_force"]
    assert cf[w].max() > 1.0
    assert cf[t < T0].max() == 0.0 and cf[t >= T1 + 0.1 + 0.01].max() == 0.0
    err = np.linalg.norm(log["e_P"][:, :3], axis=1)
    assert err[w].max() > 5 * err[t < T0].max()  # the strike moves the load


def test_locked_joint_needs_mujoco():
    sc = load_scenario(
        "paper",
        [
            *SHORT,
            "plant.kind=ideal",
            "disturbances=[{kind: joint_failure, arm: 0, joint: 1, "
            "mode: locked, t_start_s: 0.3, t_end_s: 0.6}]",
        ],
    )
    with pytest.raises(ConfigError, match="plant.kind.*MuJoCo"):
        build(sc)


def test_traditional_baseline_tracks_the_undisturbed_reference():
    """Computed torque on the load pose with an exact model of a rigid chain: near-perfect
    (measured 0.011 mm and 0.047 mrad RMS over 10 s); bound 1 mm and 5 mrad, 5 % and 5 % of the
    amplitudes, loose enough for integrator and weld compliance, tight enough to catch a wrong
    allocation (the load then drifts by centimetres)."""
    sc = load_scenario("paper-nominal", ["windows={}", "controller.kind=traditional"])
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, 0.001)
    e = log["e_P"]
    assert np.sqrt((e[:, :3] ** 2).sum(1).mean()) < 1e-3
    assert np.sqrt((e[:, 3:6] ** 2).sum(1).mean()) < 5e-3


def test_no_pd_baseline_equals_the_law_on_the_ideal_plant(paper):
    """P_c P_d = P_c: on the ideal plant P_d changes nothing the dynamics see, so the baseline
    without it must produce the same accelerations; in the welded plant it differs (only tau
    acts), which is what the comparison measures."""
    from coopmanip.control.reference import Sinusoid

    rng = np.random.default_rng(50)
    ref = Sinusoid.create(np.r_[paper.spec.load_position0_m, 0, 0, 0], [0.05] * 3 + [0.1] * 3)
    for case in ("a", "b"):
        a = AdaptiveController(paper.model, case, ref)
        b = AdaptiveController(paper.model, case, ref, disturbance_map="identity")
        s = random_state(paper, rng)
        internal = ControllerInternal(np.zeros(a.case.integral_size), rng.normal(size=24))
        ca, _, _ = a.evaluate(s, 1.0, internal)
        cb, _, _ = b.evaluate(s, 1.0, internal)
        plant = IdealPlant(paper.model, s)
        da = plant.derivative(plant.y, PlantInput(tau=ca.tau, h=ca.h_c))
        db = plant.derivative(plant.y, PlantInput(tau=cb.tau, h=cb.h_c))
        np.testing.assert_allclose(da, db, atol=1e-8)
        assert np.abs(ca.tau - cb.tau).max() > 1e-3  # yet the torques differ


@pytest.mark.parametrize("name,n", [("trio", 3), ("quad", 4), ("mixed", 2)])
def test_team_scenarios_run(name, n):
    sc = load_scenario(name, ["duration_s=0.5", "windows={all: {t0: 0, t1: 0.5}}"])
    b = build(sc)
    assert b.team.n == n and (b.ik.sigma_min > 0.05).all()
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, 0.001)
    assert np.isfinite(log["x_L"]).all()
    assert np.linalg.norm(log["e_P"][:, :3], axis=1).max() < 5e-3


def test_compare_resumes_after_a_kill(tmp_path):
    out = tmp_path / "cmp"
    args = [
        sys.executable,
        "-m",
        "coopmanip.cli",
        "compare",
        "--out",
        str(out),
        "--teams",
        "paper",
        "--controllers",
        "A-base,B-base,traditional",
        "--disturbances",
        "none,payload+50%",
        "--jobs",
        "1",
        "--set",
        "duration_s=0.3",
        "--set",
        "windows={before: {t0: 0, t1: 0.1}, during: {t0: 0.1, t1: 0.2}, "
        "late: {t0: 0.2, t1: 0.3}, all: {t0: 0, t1: 0.3}}",
    ]
    table = out / "results.csv"
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:
        if table.is_file() and len(table.read_text().splitlines()) >= 2:
            break
        time.sleep(0.05)
    proc.kill()
    proc.wait()
    first = list(csv.DictReader(open(table)))
    assert 1 <= len(first) < 6
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rows = list(csv.DictReader(open(table)))
    keys = [(r["controller"], r["disturbance"]) for r in rows]
    assert len(rows) == 6 and len(set(keys)) == 6
    for r in first:  # kept, not redone
        again = next(
            x
            for x in rows
            if (x["controller"], x["disturbance"]) == (r["controller"], r["disturbance"])
        )
        assert again["wall_time_s"] == r["wall_time_s"]
    assert (out / "summary.md").is_file() and (out / "summary.png").is_file()


def test_decentralized_baseline_on_its_own_claims():
    """Culbertson, Slotine and Schwager's claims, on the welded MuJoCo team: starting with no
    knowledge of the load, each agent adapting its own estimate without communication, the
    closed loop stays bounded and tracks, and the estimates together account for the load
    (measured: RMS 11.8 mm over the first 2 s, 0.014 mm over [8, 10] s; sum of the mass
    estimates 2.11696 kg against 2.117 kg, each agent half)."""
    sc = load_scenario("paper-nominal", ["windows={}", "controller.kind=decentralized"])
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, 0.001)
    t = log["t"]
    e = np.linalg.norm(log["e_P"][:, :3], axis=1)
    early = np.sqrt((e[t < 2.0] ** 2).mean())
    late = np.sqrt((e[t >= 8.0] ** 2).mean())
    assert late < 1e-3 and late < 0.05 * early
    assert np.isfinite(log["tau_cmd"]).all() and np.abs(log["u_hat"]).max() < 100
    A = log["u_hat"][-1].reshape(2, 7)
    assert abs(A[:, 0].sum() - 2.117) < 0.01 * 2.117
    assert (A[:, 0] > 0.3 * 2.117).all()  # each agent carries a share


def test_payload_mismatch_is_reported_in_the_run(tmp_path):
    from coopmanip.experiments.job import run_scenario

    sc = load_scenario(
        "paper-nominal",
        [
            "duration_s=0.1",
            "windows={}",
            "plant.kind=ideal",
            "disturbances=[{kind: payload_mismatch, mass_scale: 1.25}]",
        ],
    )
    log, _ = run_scenario(sc, None, figure=False)
    assert log.meta["plant_load_mass_kg"] == pytest.approx(1.25 * 2.117)
