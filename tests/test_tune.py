"""Gain tuning (coopmanip.experiments.tune) with Optuna: a study on SQLite, diverged trials
pruned and recorded, best_gains.yaml taken by `run --gains`, and two processes sharing one
study file."""

import csv
import subprocess
import sys
import time

import pytest
import yaml

from coopmanip.errors import ConfigError
from coopmanip.experiments.tune import DEFAULT_SPACES, gains_overrides, parse_params, tune

SHORT = ("duration_s=0.5", "windows={all: {t0: 0, t1: 0.5}}", "disturbances=[]",
         "controller.case=b", "reference.blend_s=0.2")  # fmt: skip
SPACE = ["controller.gains_b.G7.joint=0.5:400:log", "controller.gains_b.G7.last_joint=0.5:400:log"]


def test_a_study_writes_its_best_gains_and_history(tmp_path):
    paths = tune("paper", 6, tmp_path, SHORT, parse_params(SPACE), seed=1)
    best = yaml.safe_load(paths["best_gains.yaml"].read_text())
    assert set(best["set"]) == {"controller.gains_b.G7.joint", "controller.gains_b.G7.last_joint"}
    rows = list(csv.DictReader(open(paths["history.csv"])))
    assert len(rows) == 6 and paths["history.png"].is_file()
    values = [float(r["objective_m"]) for r in rows if r["state"] == "COMPLETE"]
    assert best["objective_m"] == pytest.approx(min(values))
    # the study continues where it stopped (same storage, same name)
    tune("paper", 2, tmp_path, SHORT, parse_params(SPACE), seed=2)
    assert len(list(csv.DictReader(open(paths["history.csv"])))) == 8
    # run --gains takes the file (as --set would)
    over = gains_overrides(paths["best_gains.yaml"])
    assert any(o.startswith("controller.gains_b.G7.joint=") for o in over)
    res = subprocess.run(
        [sys.executable, "-m", "coopmanip.cli", "run", "paper", "--out", str(tmp_path / "r"),
         "--gains", str(paths["best_gains.yaml"]), *[a for s in SHORT for a in ("--set", s)]],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    saved = yaml.safe_load((tmp_path / "r" / "scenario.yaml").read_text())
    assert saved["controller"]["gains_b"]["G7"]["joint"] == pytest.approx(
        best["set"]["controller.gains_b.G7.joint"]
    )


def test_diverged_trials_are_pruned_and_recorded(tmp_path):
    # the inverse reading of Gamma_d diverges in case B within tens of ms
    paths = tune("paper", 2, tmp_path, (*SHORT, "controller.gamma_d_reading=inverse"),
                 parse_params(SPACE), seed=0)  # fmt: skip
    rows = list(csv.DictReader(open(paths["history.csv"])))
    assert [r["state"] for r in rows] == ["PRUNED", "PRUNED"]
    assert all(r["diverged"] == "True" for r in rows)
    assert "best_gains.yaml" not in paths


def test_two_processes_share_one_sqlite_study(tmp_path):
    args = [sys.executable, "-m", "coopmanip.cli", "tune", "paper", "--trials", "2", "--out",
            str(tmp_path), *[a for p in SPACE for a in ("--param", p)],
            *[a for s in SHORT for a in ("--set", s)]]  # fmt: skip
    procs = [subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
             for _ in range(2)]  # fmt: skip
    for p in procs:
        _, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    import optuna

    study = optuna.load_study(study_name="coopmanip", storage=f"sqlite:///{tmp_path}/study.db")
    assert len(study.trials) == 4


def test_bad_parameters_are_refused():
    with pytest.raises(ConfigError, match="--param"):
        parse_params(["x=3:1"])
    with pytest.raises(ConfigError, match="--param"):
        parse_params(["x=0:1:log"])
    with pytest.raises(ConfigError, match="gains_b"):
        tune("paper", 1, "/tmp/unused-tune", ("controller.case=a",),
             parse_params(["controller.gains_b.G7.joint=1:2"]))  # fmt: skip


@pytest.mark.parametrize("kind", sorted(DEFAULT_SPACES))
def test_gains_files_round_trip_for_every_default_space(tmp_path, kind):
    """What a trial of the default space ran is what run --gains rebuilds from the file tune
    writes (its overrides recorded): the same resolved scenario, field by field."""
    from coopmanip.experiments.tune import _overrides
    from coopmanip.scenario.schema import load_scenario

    base = {"framework-a": ("controller.case=a",), "framework-b": ("controller.case=b",),
            "rigid_chain": ("controller={kind: rigid_chain}",)}[kind]  # fmt: skip
    values = {k: (lo * hi) ** 0.5 for k, (lo, hi, _) in DEFAULT_SPACES[kind].items()}
    f = tmp_path / "best_gains.yaml"
    f.write_text(yaml.safe_dump({"scenario": "paper", "overrides": list(base), "set": values}))
    trial = load_scenario("paper", _overrides(values, "paper", base)).model_dump(mode="json")
    assert load_scenario("paper", gains_overrides(f)).model_dump(mode="json") == trial
    # and with the run's own --set beside it (a gain it sets itself keeps the run's value)
    first = next(iter(values))
    mine = [f"{first}=1.5"] if not first.split(".")[-1].isdigit() else []
    again = load_scenario("paper", gains_overrides(f, "paper", ["load.mass_kg=2.5", *mine]))
    assert again.load.mass_kg == 2.5


def test_a_trial_killed_before_its_first_heartbeat_is_failed_by_the_next_process(
    tmp_path, monkeypatch
):
    """Optuna fails a trial whose heartbeat went stale, not one that never beat (a process
    killed between creating the trial and starting its heartbeat): the next process that
    opens the study marks it FAIL once it is older than the grace period, not sooner."""
    import optuna

    from coopmanip.experiments import tune as T

    url = f"sqlite:///{tmp_path / 'study.db'}"
    study = T._open_study(url, "s", 0)
    orphan = study.ask()  # RUNNING, no heartbeat: its process "died" here
    assert T._open_study(url, "s", 0).trials[orphan.number].state.name == "RUNNING"  # too young
    time.sleep(1.1)
    monkeypatch.setattr(T, "GRACE_S", 1)
    again = T._open_study(url, "s", 0)
    assert again.trials[orphan.number].state == optuna.trial.TrialState.FAIL
