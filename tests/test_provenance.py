"""The libraries a result was computed with (coopmanip.provenance): recorded in metrics.json and
campaign rows, and part of every run key, so that a resume never reuses a result computed on
another install."""

from importlib import metadata

import numpy as np

from coopmanip.experiments import resume
from coopmanip.experiments.campaign import _provenance
from coopmanip.experiments.job import run_scenario
from coopmanip.provenance import DEPENDENCIES, dependency_versions, describe, versions_hash
from coopmanip.scenario.schema import load_scenario


def test_the_versions_are_this_installs():
    v = dependency_versions()
    assert list(v) == ["python", *DEPENDENCIES]
    assert v["numpy"] == np.__version__ == metadata.version("numpy")
    assert v["mujoco"] == metadata.version("mujoco")
    assert len(versions_hash()) == 12 and versions_hash() == versions_hash(dict(v))
    assert versions_hash({**v, "mujoco": "0.0.0"}) != versions_hash()
    assert f"mujoco {v['mujoco']}" in describe()


def test_another_install_changes_every_run_key(monkeypatch):
    sc = load_scenario("paper-nominal", ["duration_s=0.1", "windows={}"])
    key = resume.run_key(sc)
    assert resume.run_key(sc) == key
    monkeypatch.setattr(resume, "versions_hash", lambda: "000000000000")
    assert resume.run_key(sc) != key


def test_a_runs_metrics_record_them():
    sc = load_scenario("paper-nominal", ["duration_s=0.05", "windows={}"])
    _, m = run_scenario(sc, None, figure=False)
    assert m["versions"] == dependency_versions()
    assert m["code_version"] == resume.code_version() and m["run_key"] == resume.run_key(sc)


def test_the_campaign_summary_says_which_install_its_rows_ran_on():
    mine = versions_hash()
    assert _provenance([{"versions": mine}] * 3).startswith("Every row ran on python ")
    mixed = _provenance([{"versions": mine}, {"versions": "abc"}, {}])
    assert "more than one install" in mixed
    assert f"1 on {mine}" in mixed and "1 on abc" in mixed and "1 on unrecorded" in mixed
    assert "more than one" not in _provenance([{"versions": mine}])
