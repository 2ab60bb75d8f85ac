"""Fault campaigns (coopmanip.experiments.campaign): seeded draws, a table per run that a kill
cannot tear, resume, the same rows from a local process pool, a Dask LocalCluster and a real
scheduler with two worker processes on loopback, and the CLI's names."""

import json
import socket
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from coopmanip.experiments.campaign import Campaign, campaign, draw, load_campaign, run_one

SMALL = {
    "name": "small",
    "scenario": "paper-nominal",
    "overrides": ["duration_s=1.0", "reference.blend_s=0.3", "windows={}"],
    "controllers": {
        "traditional": ["controller={kind: traditional}"],
        "traditional+sensed": [
            "controller={kind: traditional, allocation: sensed, allocation_calibration_s: 0.1}"
        ],
    },
    "faults": {"onset_s": [0.2, 0.5], "duration_s": [0.1, 0.4], "level": [0.0, 1.0]},
    "success_rms_m": 0.001,
    "seed": 7,
}


@pytest.fixture(scope="module")
def small():
    return Campaign.model_validate(SMALL)


def _table(out):
    t = pq.read_table(out / "results.parquet").to_pylist()
    for r in t:
        r.pop("wall_time_s")
    return t


def test_draws_are_seeded_and_inside_their_ranges(small):
    a = [draw(small, i, 2, [6, 6]) for i in range(50)]
    assert a == [draw(small, i, 2, [6, 6]) for i in range(50)]
    assert a != [draw(small.model_copy(update={"seed": 8}), i, 2, [6, 6]) for i in range(50)]
    for d in a:
        assert 0.2 <= d["onset_s"] <= 0.5 and 0.1 <= d["duration_s"] <= 0.4
        assert 0 <= d["arm"] < 2 and 0 <= d["joint"] < 6 and d["kind"] in small.faults.kinds
    assert len({d["kind"] for d in a}) == 3


@pytest.fixture(scope="module")
def local_run(small, tmp_path_factory):
    out = tmp_path_factory.mktemp("camp") / "local"
    campaign(small, out, runs=4, jobs=1)
    return out


def test_a_campaign_writes_a_row_per_run_and_resumes(small, local_run):
    rows = _table(local_run)
    assert len(rows) == 8 and {r["controller"] for r in rows} == set(SMALL["controllers"])
    assert sorted({r["draw"] for r in rows}) == [0, 1, 2, 3]
    assert (local_run / "summary.md").is_file() and (local_run / "ecdf.png").is_file()
    text = (local_run / "summary.md").read_text()
    assert "| traditional+sensed | all | 4 |" in text
    # any row re-run alone from its seed and index gives the same numbers
    peak = json.loads((local_run / "demand.json").read_text())["peak"]["traditional"]
    again = run_one(small, 2, "traditional", peak)
    row = next(r for r in rows if r["draw"] == 2 and r["controller"] == "traditional")
    assert again["rms_pos_m"] == pytest.approx(row["rms_pos_m"], rel=1e-12)
    # resume: a missing run file is redone, the others are not
    files = sorted((local_run / "runs").glob("*.json"))
    stamps = {f: f.stat().st_mtime_ns for f in files}
    files[0].unlink()
    campaign(small, local_run, runs=4, jobs=1)
    assert files[0].is_file()
    assert all(f.stat().st_mtime_ns == s for f, s in stamps.items() if f != files[0])
    assert _table(local_run) == rows
    # more draws keep the first ones
    campaign(small, local_run, runs=5, jobs=1)
    assert len(_table(local_run)) == 10
    assert "Every row ran on python" in (local_run / "summary.md").read_text()


def test_a_resume_on_another_install_redoes_every_row(small, tmp_path, monkeypatch):
    from coopmanip.experiments import resume

    out = tmp_path / "c"
    campaign(small, out, runs=1, jobs=1)
    before = {f.name for f in (out / "runs").glob("*.json")}
    monkeypatch.setattr(resume, "versions_hash", lambda: "000000000000")
    campaign(small, out, runs=1, jobs=1)
    after = {f.name for f in (out / "runs").glob("*.json")}
    assert len(before) == 2 and len(after - before) == 2  # both rows run again, new keys


def test_a_dask_local_cluster_gives_the_same_table(small, local_run, tmp_path):
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None, host="127.0.0.1") as cluster:  # fmt: skip
        campaign(small, tmp_path / "dask", runs=4, dask_address=cluster.scheduler_address)
    a, b = _table(local_run), _table(tmp_path / "dask")
    assert b == [r for r in a if r["draw"] < 4]


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_real_scheduler_and_two_worker_processes_on_loopback(small, local_run, tmp_path):
    from distributed import Client

    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", str(port), "--dashboard-address", ":0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    worker = None
    try:
        worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", addr, "--nworkers", "2",
             "--nthreads", "1", "--host", "127.0.0.1", "--dashboard-address", ":0"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )  # fmt: skip
        deadline = time.time() + 60
        while True:
            try:
                with Client(addr, timeout=5) as c:
                    if len(c.scheduler_info()["workers"]) >= 2:
                        break
            except OSError:
                pass
            assert time.time() < deadline, "the scheduler or the workers did not start"
            time.sleep(0.5)
        campaign(small, tmp_path / "remote", runs=4, dask_address=addr)
    finally:
        for p in (worker, sched):
            if p is not None:
                p.terminate()
                p.wait(timeout=30)
    assert _table(tmp_path / "remote") == [r for r in _table(local_run) if r["draw"] < 4]


def test_the_builtin_campaign_through_the_cli(tmp_path):
    c = load_campaign("paper-faults")
    assert len(c.controllers) >= 6
    res = subprocess.run(
        [sys.executable, "-m", "coopmanip.cli", "campaign", "paper-faults", "--runs", "1",
         "--out", str(tmp_path / "d"), "--jobs", "2"],
        capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    rows = pq.read_table(tmp_path / "d" / "results.parquet").to_pylist()
    assert len(rows) == len(c.controllers) and all("seed" in r for r in rows)
    assert (tmp_path / "d" / "summary.md").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**SMALL, "faults": {"onset_s": [3, 1]}}))
    args = ["campaign", str(bad), "--runs", "1", "--out", str(tmp_path / "e")]
    res = subprocess.run([sys.executable, "-m", "coopmanip.cli", *args], capture_output=True,
                         text=True)  # fmt: skip
    assert res.returncode == 2 and "faults.onset_s" in res.stderr and "Traceback" not in res.stderr


# -- the scoring behind the summary, against values computed by hand --------------------------


def test_the_success_rule_is_strictly_below_the_bound_and_not_diverged():
    from coopmanip.experiments.campaign import succeeded

    assert succeeded(False, 0.000999, 0.001)
    assert not succeeded(False, 0.001, 0.001)  # at the bound: not below it
    assert not succeeded(False, 0.0011, 0.001)
    assert not succeeded(True, 0.0001, 0.001)  # a diverged run never succeeds
    assert not succeeded(False, None, 0.001)  # nor one without a score
    assert not succeeded(False, float("nan"), 0.001)


def test_the_bootstrap_interval_is_the_binomial_one():
    """The rate of n resamples of k successes of n is Binomial(n, k/n)/n, so the 2.5 and
    97.5 percentiles of 2000 resamples are its quantiles (at least 5 sampling standard
    deviations from the neighbouring ranks here): 18 of 20 gives [15/20, 20/20] (the 5 and
    95 percentiles would give 16/20), 9 of 10 [7/10, 1], all or none a point."""
    from scipy.stats import binom

    from coopmanip.experiments.campaign import bootstrap_ci

    for k, n in ((18, 20), (9, 10), (2, 4)):
        s = np.array([1.0] * k + [0.0] * (n - k))
        lo, hi = bootstrap_ci(s)
        assert lo == pytest.approx(binom.ppf(0.025, n, k / n) / n)
        assert hi == pytest.approx(binom.ppf(0.975, n, k / n) / n)
    assert bootstrap_ci(np.ones(5)) == (1.0, 1.0)
    assert bootstrap_ci(np.zeros(7)) == (0.0, 0.0)
    assert bootstrap_ci(np.array([1.0, 1.0, 0.0]), seed=3) == bootstrap_ci(
        np.array([1.0, 1.0, 0.0]), seed=3
    )


def test_the_summary_statistics_by_hand():
    """Rates, nearest-rank quantiles with a diverged run as an infinite error, per kind."""
    from coopmanip.experiments.campaign import statistics

    def row(ctrl, kind, rms, ok):
        return {"controller": ctrl, "kind": kind, "rms_pos_m": rms, "success": ok}

    rows = [
        row("a", "bias", 0.0004, True), row("a", "bias", 0.0001, True),
        row("a", "dead", 0.0003, True), row("a", "dead", None, False),
        row("a", "dead", 0.0002, True), row("b", "dead", 0.002, False),
    ]  # fmt: skip
    st = {(s["controller"], s["kind"]): s for s in statistics(rows, ["a", "b"], ["bias", "dead"])}
    assert set(st) == {("a", "all"), ("a", "bias"), ("a", "dead"), ("b", "all"), ("b", "dead")}
    a = st[("a", "all")]
    assert a["runs"] == 5 and a["success_rate"] == pytest.approx(0.8)
    # sorted errors 0.1, 0.2, 0.3, 0.4, inf mm: the median is the 3rd, p90 (rank 3.6 -> 4) inf
    assert a["median_rms_pos_m"] == pytest.approx(0.0003) and a["p90_rms_pos_m"] == np.inf
    d = st[("a", "dead")]  # 0.2, 0.3, inf: median 0.3 mm, p90 (rank 1.8 -> 2) inf
    assert d["runs"] == 3 and d["success_rate"] == pytest.approx(2 / 3)
    assert d["median_rms_pos_m"] == pytest.approx(0.0003) and d["p90_rms_pos_m"] == np.inf
    bias = st[("a", "bias")]  # 0.1, 0.4: median rank 0.5 -> 0 (half to even), p90 rank 0.9 -> 1
    assert bias["median_rms_pos_m"] == pytest.approx(0.0001)
    assert bias["p90_rms_pos_m"] == pytest.approx(0.0004)
    assert (bias["ci_low"], bias["ci_high"]) == (1.0, 1.0)
    assert st[("b", "all")]["success_rate"] == 0.0
