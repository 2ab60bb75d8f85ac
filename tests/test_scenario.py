"""Scenario files, the command line and the reproduction pipeline."""

import json
import shutil

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from coopmanip.analysis.claims import evaluate_claims
from coopmanip.cli import app
from coopmanip.errors import ConfigError
from coopmanip.experiments.reproduce import reproduce
from coopmanip.runlog import RunLog
from coopmanip.scenario.schema import (
    builtin_names,
    dump_scenario,
    load_scenario,
    parse_scenario,
)

runner = CliRunner()


def _paper_dict():
    return yaml.safe_load(dump_scenario(load_scenario("paper")))


def test_builtins_load_and_state_the_open_choices():
    assert {"paper", "paper-nominal"} <= set(builtin_names())
    sc = load_scenario("paper")
    assert sc.load.mass_kg == 2.117 and sc.duration_s == 10.0 and sc.control_period_s == 0.001
    (sat,) = sc.disturbances
    assert (sat.arm, sat.joint, sat.t_start_s, sat.t_end_s) == (0, 2, 4.0, 6.0)
    assert sat.limit_nm == 4.0
    assert sc.reference.amplitude == [0.05] * 3 + [0.1] * 3 and sc.reference.period_s == 5.0
    assert load_scenario("paper-nominal").disturbances == []


def test_overrides_and_yaml_roundtrip(tmp_path):
    sc = load_scenario(
        "paper", ["load.mass_kg=3.5", "controller.case=b", "disturbances.0.limit_nm=2.5"]
    )
    assert sc.load.mass_kg == 3.5 and sc.controller.case == "b"
    assert sc.disturbances[0].limit_nm == 2.5
    f = tmp_path / "s.yaml"
    f.write_text(dump_scenario(sc))
    assert load_scenario(f) == sc


@pytest.mark.parametrize(
    "patch,field,msg",
    [
        ({"colour": "red"}, "colour", "Extra inputs"),
        ({"duration_s": "long"}, "duration_s", "valid number"),
        (
            {"load": {"mass_kg": -1.0, "inertia_b_kgm2": [0.03, 0.03, 0.04]}},
            "load.mass_kg",
            "greater than 0",
        ),
        (
            {
                "disturbances": [
                    {
                        "kind": "torque_saturation",
                        "arm": 0,
                        "joint": 2,
                        "limit_nm": 4.0,
                        "t_start_s": 9.0,
                        "t_end_s": 12.0,
                    }
                ]
            },
            "scenario",
            "ends after the run",
        ),
        (
            {
                "disturbances": [
                    {
                        "kind": "torque_saturation",
                        "arm": 5,
                        "joint": 2,
                        "limit_nm": 4.0,
                        "t_start_s": 4.0,
                        "t_end_s": 6.0,
                    }
                ]
            },
            "scenario.disturbances.0.arm",
            "the team has 2 arms",
        ),
        ({"control_period_s": 0.0015}, "scenario.control_period_s", "whole multiple"),
        ({"duration_s": 1.0}, "scenario.disturbances.0", "ends after the run"),
        (
            {"reference": {"kind": "sinusoid", "amplitude": [0.1, 0.1]}},
            "reference.amplitude",
            "at least 6",
        ),
    ],
)
def test_malformed_scenarios_name_the_field(patch, field, msg):
    data = {**_paper_dict(), **patch}
    with pytest.raises(ConfigError, match=msg) as exc:
        parse_scenario(data, source="scenario")
    assert field in exc.value.field
    # the value shown is the offending one, never the whole scenario
    assert not (isinstance(exc.value.value, dict) and "team" in exc.value.value)


def test_unknown_joint_index_fails_when_the_scenario_loads():
    # checked against the arm's URDF at load time, so a sweep rejects a bad cell before any run
    with pytest.raises(ConfigError, match=r"disturbances\.0\.joint = 6.*0\.\.5") as exc:
        load_scenario("paper", ["disturbances.0.joint=6"])
    assert exc.value.field == "paper.disturbances.0.joint" and exc.value.value == 6


def test_unknown_scenario_and_bad_override():
    with pytest.raises(ConfigError, match="built-ins"):
        load_scenario("no-such-scenario")
    with pytest.raises(ConfigError, match="key=value"):
        load_scenario("paper", ["load.mass_kg"])


SHORT = [
    "duration_s=0.3",
    "windows={all: {t0: 0.0, t1: 0.3}}",
    "disturbances=[{kind: torque_saturation, arm: 0, joint: 2, limit_nm: 4.0, "
    "t_start_s: 0.1, t_end_s: 0.2}]",
]


def test_cli_run_writes_every_file_and_plot_redraws(tmp_path):
    out = tmp_path / "run"
    args = ["run", "paper", "--out", str(out), "--case", "b", "--no-adaptive"]
    for s in SHORT:
        args += ["--set", s]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    for name in ("log.npz", "metrics.json", "scenario.yaml", "run.png"):
        assert (out / name).is_file(), name
    m = json.loads((out / "metrics.json").read_text())
    assert m["loop"] == "compiled"  # auto picks the compiled loop for this run
    assert (m["scenario"], m["case"], m["adaptive"], m["plant"], m["diverged"]) == (
        "paper",
        "b",
        False,
        "mujoco",
        False,
    )
    w = m["windows"]["all"]
    assert {
        "t0",
        "t1",
        "rms_pos_error_m",
        "peak_pos_error_m",
        "rms_att_error_rad",
        "peak_att_error_rad",
    } <= set(w)
    log = RunLog.load(out / "log.npz")
    assert len(log["t"]) == 300 and np.isfinite(log["x_L"]).all()
    before = (out / "run.png").read_bytes()
    (out / "run.png").unlink()
    res = runner.invoke(app, ["plot", str(out)])
    assert res.exit_code == 0, res.output
    assert (out / "run.png").read_bytes() == before
    assert not list(out.glob("*.part"))


def test_cli_bad_input_is_a_clear_error_not_a_traceback(tmp_path):
    res = runner.invoke(app, ["run", "paper", "--out", str(tmp_path), "--set", "load.mass_kg=-2"])
    assert res.exit_code != 0
    assert isinstance(res.exception, ConfigError) and "load.mass_kg" in str(res.exception)


def _metrics(pos, att):
    return {
        "diverged": False,
        "windows": {
            w: {"rms_pos_error_m": pos[i], "rms_att_error_rad": att[i]}
            for i, w in enumerate(("before", "during", "late", "all"))
        },
    }


def test_claims_are_computed_from_metrics():
    good = {
        "a-base": _metrics([1e-3, 2e-3, 1e-3, 1.5e-3], [2e-3, 4e-3, 2e-3, 3e-3]),
        "a-adaptive": _metrics([1e-3, 1e-3, 1e-3, 1e-3], [2e-3, 3e-3, 2e-3, 2e-3]),
        "b-base": _metrics([1e-3, 1e-3, 1e-3, 1e-3], [2e-3, 9e-3, 3e-3, 5e-3]),
        "b-adaptive": _metrics([1e-3, 1e-3, 1e-3, 1e-3], [2e-3, 5e-3, 3e-3, 4e-3]),
    }
    claims = {c["id"]: c for c in evaluate_claims(good)}
    assert all(c["holds"] for c in claims.values()), [
        k for k, c in claims.items() if not c["holds"]
    ]
    bad = {**good, "a-adaptive": _metrics([1e-3, 3e-3, 1e-3, 2e-3], [2e-3, 5e-3, 2e-3, 3e-3])}
    claims = {c["id"]: c for c in evaluate_claims(bad)}
    assert not claims["A-adaptive-reduces-oscillation"]["holds"]
    assert claims["A-adaptive-reduces-oscillation"]["values"]["adaptive_pos_during"] == 3e-3
    diverged = {**good, "b-base": {"diverged": True, "windows": {}}}
    claims = {c["id"]: c for c in evaluate_claims(diverged)}
    assert not claims["B-base-tracks-position"]["holds"]
    assert "missing" in claims["B-base-tracks-position"]["values"]


def _short_reproduction(tmp_path):
    """(out folder, (saturated, nominal) scenario files) of a reproduction on 0.6 s runs."""
    base = _paper_dict()
    base.update(
        duration_s=0.6,
        windows={
            "before": {"t0": 0, "t1": 0.2},
            "during": {"t0": 0.2, "t1": 0.4},
            "late": {"t0": 0.4, "t1": 0.6},
            "all": {"t0": 0, "t1": 0.6},
        },
    )
    sat = dict(base, disturbances=[{**base["disturbances"][0], "t_start_s": 0.2, "t_end_s": 0.3}])
    # (a fault at 0.2 s: the sensed runs trust their exact sensors from the start)
    sat["controller"] = {**sat["controller"], "allocation_calibration_s": 0.0}
    nom = dict(base, name="paper-nominal", disturbances=[])
    (tmp_path / "sat.yaml").write_text(yaml.safe_dump(sat))
    (tmp_path / "nom.yaml").write_text(yaml.safe_dump(nom))
    return tmp_path / "rep", (str(tmp_path / "sat.yaml"), str(tmp_path / "nom.yaml"))


def test_reproduce_end_to_end_on_a_short_horizon(tmp_path):
    """The whole pipeline on 0.6 s runs (windows scaled down); it resumes without rerunning."""
    out, scen = _short_reproduction(tmp_path)
    paths = reproduce(out, jobs=1, scenarios=scen)
    claims = json.loads(paths["claims"].read_text())
    assert len(claims["claims"]) == 8 and claims["gamma_d_reading"] == "literal"
    assert all({"id", "statement", "values", "holds"} <= set(c) for c in claims["claims"])
    assert (out / "fig3.png").is_file() and (out / "REPORT.md").is_file()
    assert "| A-base-tracks |" in (out / "REPORT.md").read_text()
    assert len(list(out.glob("*/*/metrics.json"))) == 16  # 12 + 4 with the allocation
    assert len(claims["claims_with_allocation"]) == 8
    # resume: a finished run is not redone; a removed one is
    keep = out / "paper" / "a-base" / "log.npz"
    stamp = keep.stat().st_mtime_ns
    shutil.rmtree(out / "paper" / "b-base")
    reproduce(out, jobs=1, scenarios=scen)
    assert keep.stat().st_mtime_ns == stamp
    assert (out / "paper" / "b-base" / "metrics.json").is_file()


def test_reproduce_saturated_overrides_touch_only_the_saturated_runs():
    from coopmanip.experiments.reproduce import run_matrix

    m = dict(run_matrix((), saturated_overrides=("disturbances.0.limit_nm=6.5",)))
    assert m["paper/a-base"].disturbances[0].limit_nm == 6.5
    assert m["paper-nominal/a-base"].disturbances == []
    assert len(m) == 16


def test_demo_passes_every_option_of_reproduce(monkeypatch, tmp_path):
    # demo calls the reproduce command as a function: a parameter it forgets arrives as
    # typer's OptionInfo default (that broke `make demo` once); run it with the work stubbed.
    import json

    from typer.testing import CliRunner

    import coopmanip.experiments.reproduce as rep
    from coopmanip.cli import app

    seen = {}

    def fake(out, **kw):
        seen.update(kw)
        (tmp_path / "claims.json").write_text(json.dumps({"claims": []}))
        return {"claims": str(tmp_path / "claims.json")}

    monkeypatch.setattr(rep, "reproduce", fake)
    res = CliRunner().invoke(app, ["demo", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    assert seen["overrides"] == () and seen["saturated_overrides"] == ()


def test_ik_is_solved_once_per_team_and_copied_out():
    from coopmanip.sim import build as build_mod

    sc = load_scenario("paper", ["duration_s=0.1", "windows={}", "disturbances=[]"])
    build_mod._IK_CACHE.clear()
    _, ik1 = build_mod.build_team(sc)
    assert len(build_mod._IK_CACHE) == 1
    ik1.q[:] = 0.0  # a caller's changes do not reach the cache
    _, ik2 = build_mod.build_team(sc)
    assert len(build_mod._IK_CACHE) == 1 and np.abs(ik2.q).max() > 0.1
    other = load_scenario("paper-nominal", ["load.mass_kg=3.0"])
    build_mod.build_team(other)  # mass is not geometry, but the key is conservative
    wide = load_scenario("paper-nominal", ["team.base_radius_m=0.8"])
    _, ik3 = build_mod.build_team(wide)
    assert len(build_mod._IK_CACHE) == 3 and np.abs(ik3.q - ik2.q).max() > 1e-3
