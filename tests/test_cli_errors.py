"""Bad input, faults and resumes through the command line's entry point: every refusal exits
with its documented code (2 bad input, 3 diverged, 4 incomplete), names the field and its value,
and shows no traceback; interrupted or re-pointed work never reports a stale result and leaves
no temporary file. ``cli`` runs ``coopmanip.cli.main`` (what the installed script calls) in this
process; what only a real process shows (its exit status, a kill, a signal) runs through
``subprocess_cli`` or a Popen."""

import csv
import errno
import io
import os
import random
import signal
import subprocess
import sys
import time
import traceback
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest

from coopmanip.cli import main

CLI = [sys.executable, "-m", "coopmanip.cli"]
SHORT = ["--set", "duration_s=0.2", "--set", "windows={}", "--set", "disturbances=[]"]


def subprocess_cli(*args, timeout=300):
    """The command line in a process of its own, as a user runs it."""
    return subprocess.run([*CLI, *map(str, args)], capture_output=True, text=True, timeout=timeout)


def cli(*args):
    """The command line's entry point in this process, reported as subprocess.run reports a
    process: exit code, stdout, stderr (an exception main() lets through is a traceback on
    stderr and code 1, as in a process). It skips a process's start and imports, 1.6 s a call."""
    argv, out, err = sys.argv, io.StringIO(), io.StringIO()
    sys.argv = ["coopmanip", *map(str, args)]
    code = 0
    try:
        with redirect_stdout(out), redirect_stderr(err):
            try:
                main()
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
            except Exception:
                traceback.print_exc()
                code = 1
    finally:
        sys.argv = argv
    return subprocess.CompletedProcess(list(args), code, out.getvalue(), err.getvalue())


def _refused(res, code, *needles):
    text = res.stdout + res.stderr
    assert res.returncode == code, (res.returncode, text)
    assert "Traceback" not in text, text
    for n in needles:
        assert n in text, (n, text)


@pytest.mark.parametrize(
    "sets,needles",
    [
        (["duration_s=0.0005", "disturbances=[]"], ["duration_s", "one control period"]),
        (["duration_s=1e7", "disturbances=[]"], ["duration_s", "control steps"]),
        (["duration_s=1.0005", "disturbances=[]"], ["duration_s", "whole number"]),
        (["team.base_radius_m=.nan"], ["team.base_radius_m", "finite"]),
        (["load.mass_kg=.inf"], ["load.mass_kg", "finite"]),
        (["plant.weld_timeconst_s=.inf"], ["plant.weld_timeconst_s", "finite"]),
        (["plant.timestep_s=0.002", "control_period_s=0.002"], ["plant.weld_timeconst_s"]),
        (["disturbances.0.limit_nm=true"], ["disturbances.0.limit_nm", "boolean"]),
        (["disturbances.0.joint=true"], ["disturbances.0.joint", "boolean"]),
        (["disturbances.0.joint=6"], ["disturbances.0.joint = 6", "0..5"]),
        (["disturbances.0.arm=2"], ["disturbances.0.arm = 2"]),
        (["controller.gains_b={G7: {joint: 1}}"], ["controller.gains_b", "case b only"]),
        (["controller.case=b", "controller.feedforward=paper"], ["controller.feedforward"]),
        (["team.arms.0.grasp_frame=tool0"], ["team.arms.0", "URDF arm only"]),
        (["controller.kind=nosuch"], ["controller.kind", "nosuch"]),
        (["plant.kind=nosuch"], ["plant.kind", "nosuch"]),
        (
            ["reference={kind: minimum_jerk, displacement: [0, 0, 0, 0, 1.5, 0]}"],
            ["reference.displacement", "singularity"],
        ),  # fmt: skip
        (["team.base_radius_m=3.0"], ["team.base_radius_m", "reach"]),
        (
            ["controller={kind: rigid_chain}", "control_period_s=0.02", "plant.timestep_s=0.001"],
            ["controller.prediction_rate", "100.0", "control_period_s", "< 50"],
        ),  # the composite term's Euler step
        (["load.mass_kg"], ["--set", "key=value"]),
    ],
)
def test_bad_scenario_values_are_refused_with_their_field(tmp_path, sets, needles):
    args = ["run", "paper", "--out", tmp_path / "o"]
    for s in sets:
        args += ["--set", s]
    _refused(cli(*args), 2, *needles)
    assert not (tmp_path / "o" / "log.npz").exists()


def test_bad_output_locations_are_refused_before_any_work(tmp_path):
    afile = tmp_path / "a-file"
    afile.write_text("x")
    _refused(cli("run", "paper", "--out", "", *SHORT), 2, "--out", "empty")
    _refused(cli("run", "paper", "--out", afile, *SHORT), 2, "--out", "existing file")
    _refused(cli("run", "paper", "--out", "/proc/coopmanip-cannot", *SHORT), 2, "--out")
    _refused(cli("bench", "--out", tmp_path), 2, "--out", "existing folder")
    _refused(cli("compare", "--jobs", "0"), 2, "--jobs")
    _refused(cli("sweep", "paper", "--vary", "disturbances.0.limit_nm=1,1.0", "--out",
                 tmp_path / "s"), 2, "--vary", "give each value once")  # fmt: skip
    _refused(cli("targets", "no-such", "--out", tmp_path / "t"), 2, "targets", "built-in")
    _refused(cli("targets", "rigid-chain", "--set", "controller.dead_zone=-1", "--out",
                 tmp_path / "t"), 2, "controller.dead_zone")  # fmt: skip


def test_duplicate_yaml_keys_and_foreign_logs(tmp_path):
    y = tmp_path / "dup.yaml"
    y.write_text("name: a\nname: b\n")
    _refused(cli("run", y, "--out", tmp_path / "o"), 2, "given twice")
    bad = tmp_path / "run"
    bad.mkdir()
    (bad / "log.npz").write_bytes(b"PK\x03\x04 not really a zip")
    _refused(cli("plot", bad), 2, "log.npz", "cannot be read")
    _refused(cli("video", bad), 2, "log.npz")


def test_exit_codes_for_a_diverged_run_and_an_empty_report(tmp_path):
    # the inverse reading of Gamma_d diverges within tens of ms in case B (docs/reproduction)
    res = cli("run", "paper", "--out", tmp_path / "d", *SHORT, "--set", "controller.case=b",
              "--set", "controller.gamma_d_reading=inverse")  # fmt: skip
    _refused(res, 3, "diverged")
    assert (tmp_path / "d" / "metrics.json").is_file()  # saved, marked, not scored
    _refused(cli("reproduce", "--out", tmp_path / "empty", "--report-only"), 4, "no finished")
    ok = cli("run", "paper", "--out", tmp_path / "ok", *SHORT)
    assert ok.returncode == 0 and "Traceback" not in ok.stderr


VARY = ["--vary", "disturbances.0.limit_nm=2,4,6,8"]
SWEEP_SETS = ["--set", "duration_s=0.3", "--set", "windows={all: {t0: 0, t1: 0.3}}",
              "--set", "disturbances.0.t_start_s=0.1", "--set", "disturbances.0.t_end_s=0.2",
              "--jobs", "1"]  # fmt: skip


def _rows(table):
    with open(table, newline="") as f:
        return {r["disturbances.0.limit_nm"]: r for r in csv.DictReader(f)}


def _sweep(out, *extra):
    return cli("sweep", "paper", *VARY, "--out", out, *SWEEP_SETS, *extra)


@pytest.fixture(scope="module")
def reference_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "s"
    assert _sweep(out).returncode == 0
    return _rows(out / "results.csv")


@pytest.mark.parametrize("seed", [1, 2])
def test_a_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path, reference_sweep, seed):
    """SIGKILL at a random point (several seeds), then the same command: every row equals the
    uninterrupted run's, none twice, no temporary file left."""
    out = tmp_path / "s"
    proc = subprocess.Popen([*CLI, "sweep", "paper", *VARY, "--out", str(out), *SWEEP_SETS],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)  # fmt: skip
    rng = random.Random(seed)
    table = out / "results.csv"
    deadline = time.time() + 120
    want = rng.randint(1, 3)  # rows finished before the kill
    while time.time() < deadline and proc.poll() is None:
        if table.is_file() and len(table.read_text().splitlines()) >= 1 + want:
            break
        time.sleep(0.01)
    time.sleep(rng.uniform(0, 0.3))
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    if table.is_file() and rng.random() < 0.5:  # and a row cut in the middle, as a kill can
        with open(table, "a") as f:
            f.write("6,False,,,0.001")
    res = _sweep(out)
    assert res.returncode == 0, res.stderr
    rows = _rows(table)
    assert set(rows) == set(reference_sweep)
    assert len(table.read_text().splitlines()) == 1 + len(reference_sweep)
    for k, r in rows.items():
        for col in ("rms_pos_all_m", "rms_att_all_rad", "run_key"):
            assert r[col] == reference_sweep[k][col], (k, col)
    assert not list(out.rglob("*.part"))


def test_a_resume_under_other_settings_recomputes(tmp_path, reference_sweep):
    """The worst class: the same --out with another --set must not report the old runs."""
    out = tmp_path / "s"
    assert _sweep(out).returncode == 0
    before = _rows(out / "results.csv")
    res = _sweep(out, "--set", "load.mass_kg=3.0")
    assert res.returncode == 0 and "discarded" in res.stderr
    after = _rows(out / "results.csv")
    assert set(after) == set(before)
    for k in after:
        assert after[k]["run_key"] != before[k]["run_key"]
        assert after[k]["rms_pos_all_m"] != before[k]["rms_pos_all_m"]
    (out / "junk.part").write_text("left by a killed write")
    assert _sweep(out, "--set", "load.mass_kg=3.0").returncode == 0
    assert _rows(out / "results.csv") == after  # nothing redone, the leftover removed
    assert not (out / "junk.part").exists()


def test_a_full_disk_at_the_writer_loses_nothing_finished(tmp_path, monkeypatch):
    """ENOSPC injected at the table writer after two rows: the sweep stops (exit 4 in the CLI,
    an OSError here), the rows written are whole, and the resume completes the grid with equal
    results."""
    from coopmanip.experiments import sweep as sweep_mod

    args = ("paper", tmp_path / "s", ["disturbances.0.limit_nm=2,4,6"])
    sets = ("duration_s=0.3", "windows={all: {t0: 0, t1: 0.3}}", "disturbances.0.t_start_s=0.1",
            "disturbances.0.t_end_s=0.2")  # fmt: skip
    real = sweep_mod.append_csv_row
    calls = []

    def full_disk(path, names, row):
        calls.append(1)
        if len(calls) == 3:
            with open(path, "a") as f:  # half a row reached the disk
                f.write("6,False")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, names, row)

    monkeypatch.setattr(sweep_mod, "append_csv_row", full_disk)
    with pytest.raises(OSError, match="No space"):
        sweep_mod.sweep(*args, overrides=sets, jobs=1)
    monkeypatch.setattr(sweep_mod, "append_csv_row", real)
    dropped = []
    sweep_mod.sweep(*args, overrides=sets, jobs=1, on_discard=dropped.append)
    rows = _rows(tmp_path / "s" / "results.csv")
    assert sorted(rows) == ["2", "4", "6"] and dropped == [1]
    ref = sweep_mod.run_cell(args[0], {"disturbances.0.limit_nm": "6"}, sets)
    assert np.isclose(float(rows["6"]["rms_pos_all_m"]), ref["rms_pos_all_m"], rtol=1e-12)


def test_reproduce_resumed_under_other_settings_reruns(tmp_path):
    """reproduce --out D, then reproduce --out D --set load.mass_kg=3: every run is redone
    (its metrics carry the new key), none reported from the first settings."""
    import json

    from coopmanip.experiments.reproduce import reproduce, run_matrix
    from coopmanip.experiments.resume import run_key

    from .test_scenario import _short_reproduction

    out, scen = _short_reproduction(tmp_path)
    reproduce(out, jobs=1, scenarios=scen)
    first = json.loads((out / "paper" / "a-base" / "metrics.json").read_text())
    reproduce(out, jobs=1, scenarios=scen, overrides=("load.mass_kg=3.0",))
    second = json.loads((out / "paper" / "a-base" / "metrics.json").read_text())
    assert second["run_key"] != first["run_key"]
    for key, sc in run_matrix(("load.mass_kg=3.0",), scen):
        m = json.loads((out / key / "metrics.json").read_text())
        assert m["run_key"] == run_key(sc) and sc.load.mass_kg == 3.0
    assert Path(out / "claims.json").is_file() and not list(out.rglob("*.part"))


def _raise_config_error(_):
    from coopmanip.errors import ConfigError

    raise ConfigError("team.base_radius_m", 0.6, "a placement the arms can reach")


def test_a_config_error_in_a_worker_process_reaches_the_parent_as_itself():
    """A ConfigError raised in a pool worker (compare, targets, campaign runs) pickles with its
    field, value and what is allowed, so the command prints its one line (it was a
    BrokenProcessPool traceback: the default pickling re-called __init__ with the message)."""
    import pickle
    from concurrent.futures import ProcessPoolExecutor

    from coopmanip.errors import ConfigError

    e = pickle.loads(pickle.dumps(ConfigError("a.b", [1, 2], "positive")))
    assert (e.field, e.value, e.allowed) == ("a.b", [1, 2], "positive")
    assert str(e) == "a.b = [1, 2] is invalid: positive"
    with ProcessPoolExecutor(1) as pool, pytest.raises(ConfigError, match="base_radius_m = 0.6"):
        pool.submit(_raise_config_error, 0).result()
