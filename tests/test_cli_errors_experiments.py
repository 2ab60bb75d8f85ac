"""Bad input and faults of the newer commands (campaign, targets, tune, run --gains and the
rigid-chain options) through the CLI's entry point, class by class: every refusal exits 2
before any simulation, names the field and its value, and shows no traceback; a resume never
reuses a result of other settings and survives a torn run file."""

from __future__ import annotations

import glob
import json
import sys
from pathlib import Path

import pytest
import yaml

from .test_cli_errors import _refused, cli

SMALL = {
    "name": "small",
    "scenario": "paper-nominal",
    "overrides": ["duration_s=1.0", "reference.blend_s=0.3", "windows={}"],
    "controllers": {"traditional": ["controller={kind: traditional}"]},
    "faults": {"onset_s": [0.2, 0.5], "duration_s": [0.1, 0.4], "level": [0.0, 1.0]},
    "seed": 7,
}
TARGET = {
    "name": "t",
    "overrides": ["controller={kind: rigid_chain}", "duration_s=0.2",
                  "windows={a: {t0: 0, t1: 0.2}}"],
    "test": ["controller.adaptive=true"],
    "reference": ["controller.adaptive=false"],
    "rows": [{"label": "r", "scenes": [{"scenario": "paper-nominal"}], "windows": ["a"],
              "max_ratio": 2.0}],
}  # fmt: skip


def _yaml(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def _campaign_file(tmp_path, **changes):
    data = json.loads(json.dumps(SMALL))
    for k, v in changes.items():
        node, *rest = k.split(".")
        if rest:
            data[node][rest[0]] = v
        else:
            data[k] = v
    return _yaml(tmp_path / "c.yaml", data)


@pytest.mark.parametrize(
    "changes,needles",
    [
        ({"faults.onset_s": [12.0, 14.0], "overrides": []}, ["faults.onset_s", "end of the run"]),
        ({"faults.onset_s": [0.5, 1.5]}, ["faults.onset_s", "duration_s = 1.0"]),
        ({"faults.level": [0.0, 1.5]}, ["faults.level", "never binds"]),
        ({"faults.level": [-0.2, 0.5]}, ["faults.level", ">= 0"]),
        ({"controllers": {"x": ["controller.kind=nosuch"]}}, ["controllers.x", "nosuch"]),
        ({"controllers": {"x": ["controller.dead_zone=1"]}}, ["controllers.x", "dead_zone"]),
    ],
)
def test_campaign_files_that_contradict_their_scenario_are_refused(tmp_path, changes, needles):
    f = _campaign_file(tmp_path, **changes)
    _refused(cli("campaign", f, "--runs", 1, "--out", tmp_path / "o"), 2, *needles)
    assert not (tmp_path / "o").exists()  # before any output


def test_duplicate_keys_are_refused_in_every_experiment_file(tmp_path):
    c = tmp_path / "c.yaml"
    c.write_text(yaml.safe_dump(SMALL, sort_keys=False) + "seed: 8\n")
    _refused(cli("campaign", c, "--runs", 1, "--out", tmp_path / "o"), 2, "'seed'", "twice")
    t = tmp_path / "t.yaml"
    t.write_text(yaml.safe_dump(TARGET, sort_keys=False) + "name: again\n")
    _refused(cli("targets", t, "--out", tmp_path / "o"), 2, "'name'", "twice")
    g = tmp_path / "g.yaml"
    g.write_text("scenario: paper\nset:\n  controller.gains_a.G2.load_pos: 3\n"
                 "  controller.gains_a.G2.load_pos: 4\n")  # fmt: skip
    _refused(cli("run", "paper", "--out", tmp_path / "r", "--gains", g), 2, "twice")


def test_campaign_options_are_checked(tmp_path):
    f = _campaign_file(tmp_path)
    out = tmp_path / "o"
    _refused(cli("campaign", f, "--runs", 1, "--out", out, "--dask", "not an address"), 2,
             "--dask", "tcp://HOST:PORT")  # fmt: skip
    _refused(cli("campaign", f, "--runs", 1, "--out", out, "--dask", "tcp://127.0.0.1:99999"),
             2, "--dask")  # fmt: skip
    res = cli("campaign", f, "--runs", 1, "--out", out, "--dask", "tcp://127.0.0.1:9")
    _refused(res, 2, "--dask", "no", "answered")  # nothing listens there: exit 2, not 4
    _refused(cli("campaign", f, "--runs", 1, "--out", out, "--seed", -1), 2, "--seed")
    _refused(cli("campaign", f, "--runs", 1, "--out", out, "--set", "load.mass=3"), 2,
             "load", "mass")  # fmt: skip


def test_a_campaign_resume_redoes_torn_runs_and_an_edited_scenario(tmp_path):
    scen = tmp_path / "scene.yaml"
    base = yaml.safe_load(
        (Path(__file__).parent.parent / "src/coopmanip/scenario/builtin/paper-nominal.yaml")
        .read_text()
    )  # fmt: skip
    _yaml(scen, base)
    f = _campaign_file(tmp_path, scenario=str(scen))
    out = tmp_path / "o"
    assert cli("campaign", f, "--runs", 2, "--out", out, "--jobs", 1).returncode == 0
    files = sorted((out / "runs").glob("*.json"))
    assert len(files) == 2
    files[0].write_text(files[0].read_text()[:40])  # a torn run file
    res = cli("campaign", f, "--runs", 2, "--out", out, "--jobs", 1)
    _refused(res, 0)
    assert json.loads(files[0].read_text())["row_key"] == files[0].stem  # redone, whole
    base["load"]["mass_kg"] = 2.5  # the scenario file edited: its rows are other runs now
    _yaml(scen, base)
    assert cli("campaign", f, "--runs", 2, "--out", out, "--jobs", 1).returncode == 0
    now = sorted((out / "runs").glob("*.json"))
    assert len(now) == 4 and not {p.name for p in files} >= {p.name for p in now}


def test_targets_files_refuse_empty_grids_and_keep_rows_through_a_rename(tmp_path):
    bad = json.loads(json.dumps(TARGET))
    bad["rows"][0]["scenes"][0]["grid"] = {"team.load_height_m": []}
    _refused(cli("targets", _yaml(tmp_path / "e.yaml", bad), "--out", tmp_path / "o"), 2,
             "grid", "at least one value")  # fmt: skip
    out = tmp_path / "o"
    assert cli("targets", _yaml(tmp_path / "t.yaml", TARGET), "--out", out).returncode == 0
    before = (out / "results.csv").read_text()
    renamed = json.loads(json.dumps(TARGET))
    renamed["rows"][0]["label"] = "the same claim, renamed"
    res = cli("targets", _yaml(tmp_path / "t.yaml", renamed), "--out", out)
    _refused(res, 0)
    assert (out / "results.csv").read_text() == before  # nothing run again
    assert "**1 of 1 scene claims hold**" in (out / "summary.md").read_text()


@pytest.mark.parametrize(
    "args,needles",
    [
        (["--set", "controller.kind=rigid_chain", "--param", "controller.gamma_w.9=1:2"],
         ["controller.gamma_w.9", "below 6"]),
        (["--set", "controller.kind=rigid_chain", "--param", "controller.dead_zone.0=1:2"],
         ["controller.dead_zone", "a list"]),
        (["--param", "controller.gains_b.G7.joint=1:2"], ["gains_b"]),
        (["--set", "controller.kind=rigid_chain", "--param", "controller.nosuch.0=1:2"],
         ["controller.nosuch", "nosuch"]),
        (["--param", "controller.gains_a.G2.load_pos"], ["--param", "key=low:high"]),
    ],
)  # fmt: skip
def test_tune_parameters_that_do_not_apply_are_refused(tmp_path, args, needles):
    _refused(cli("tune", "paper", "--trials", 1, "--out", tmp_path / "o", *args), 2, *needles)


def test_a_study_of_other_settings_is_not_resumed(tmp_path):
    short = ["--set", "duration_s=0.2", "--set", "windows={a: {t0: 0, t1: 0.2}}", "--set",
             "disturbances=[]", "--param", "controller.gains_a.G2.load_pos=5:50"]  # fmt: skip
    out = tmp_path / "o"
    assert cli("tune", "paper", "--trials", 1, "--out", out, *short).returncode == 0
    other = [*short, "--set", "load.mass_kg=3"]
    _refused(cli("tune", "paper", "--trials", 1, "--out", out, *other), 2, "--study",
             "other settings")  # fmt: skip
    ok = cli("tune", "paper", "--trials", 1, "--out", out, "--study", "heavy", *other)
    assert ok.returncode == 0, ok.stderr


def test_gains_files_are_validated_and_round_trip(tmp_path):
    g = _yaml(tmp_path / "g.yaml", {"scenario": "paper",
                                    "set": {"controller.gains_a.G2.load_pos": "fast"}})  # fmt: skip
    _refused(cli("run", "paper", "--out", tmp_path / "r", "--gains", g), 2,
             "controller.gains_a.G2.load_pos", "fast")  # fmt: skip
    _refused(cli("run", "paper", "--out", tmp_path / "r", "--gains",
                 _yaml(tmp_path / "n.yaml", {"scenario": "paper"})), 2, "set")  # fmt: skip
    # the shipped rigid-chain tune: taken by run --gains as it is
    shipped = Path(__file__).parent.parent / "docs/tuning/rigid-chain/best_gains.yaml"
    res = cli("run", "paper", "--out", tmp_path / "rc", "--gains", shipped, "--set",
              "duration_s=0.2", "--set", "windows={}", "--set", "disturbances=[]")  # fmt: skip
    _refused(res, 0)
    saved = yaml.safe_load((tmp_path / "rc" / "scenario.yaml").read_text())
    want = yaml.safe_load(shipped.read_text())["set"]
    assert saved["controller"]["kind"] == "rigid_chain"
    assert saved["controller"]["gamma_w"][:3] == [pytest.approx(want["controller.gamma_w.0"])] * 3
    assert saved["controller"]["dead_zone"] == pytest.approx(want["controller.dead_zone"])


def _panda_urdf() -> str:
    found = glob.glob(f"{sys.prefix}/**/panda_description/urdf/panda.urdf", recursive=True)
    if not found:
        pytest.skip("example-robot-data has no panda URDF here")
    return found[0]


@pytest.mark.parametrize(
    "sets,needles",
    [
        (["controller={kind: rigid_chain, gains: {G2: {load_pos: -1}}}"],
         ["controller.gains.G2.load_pos = -1", "> 0"]),
        (["controller={kind: rigid_chain, gains: {G3: {psi: 0}}}"], ["controller.gains.G3.psi"]),
        (["controller={kind: rigid_chain, joint_bias: true, gamma_tau: 0}"],
         ["controller.gamma_tau = 0"]),
        (["controller={kind: rigid_chain, allocation: sensed}", "plant.kind=ideal"],
         ["controller.allocation = 'sensed'", "ideal plant"]),
        (["controller={kind: traditional, allocation: limits}", "plant.kind=ideal"],
         ["controller.allocation = 'limits'"]),
    ],
)  # fmt: skip
def test_controller_options_are_validated_before_any_run(tmp_path, sets, needles):
    args = ["run", "paper", "--out", tmp_path / "o"]
    for s in sets:
        args += ["--set", s]
    _refused(cli(*args), 2, *needles)
    assert not (tmp_path / "o").exists()


def test_a_redundant_arm_under_the_fused_estimator_is_refused_by_name(tmp_path):
    """A user's Panda URDF (its finger joints locked: 7 joints on the grasp chain) runs under
    the rigid-chain law with the sensed or the observed allocation (tests/test_redundant.py,
    targets observed-redundant); the fused mode's joint residual needs 6-DoF arms, and it is
    refused by name at load."""
    urdf = _panda_urdf()
    arms = f"team.arms=[{{urdf: {urdf}, grasp_frame: panda_hand}}, {{arm: jaco2}}]"
    ctrl = "controller={kind: rigid_chain, allocation: fused}"
    res = cli("run", "paper", "--out", tmp_path / "o", "--set", arms, "--set", ctrl,
              "--set", "plant.wrist_force_torque=true")  # fmt: skip
    _refused(res, 2, "controller.allocation", "6 joints", "[7, 6]")


@pytest.mark.parametrize(
    "args,needles",
    [
        (["--start", "5", "--end", "3"], ["window", "(5.0, 3.0)", "start < end"]),
        (["--start", "4", "--end", "12"], ["window", "<= 10 s"]),
        (["--set", "disturbances=[]"], ["--start / --end", "a window"]),
        (["--set", "load.mass_kg=-1"], ["load.mass_kg"]),
    ],
)  # fmt: skip
def test_feasibility_refuses_a_bad_window_by_name(tmp_path, args, needles):
    _refused(cli("feasibility", "paper", "--out", tmp_path / "o", *args), 2, *needles)
    assert not (tmp_path / "o").exists()
