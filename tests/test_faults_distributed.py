"""Faults of the distributed engine and of long work, through the real command line: a Dask
worker killed in the middle of a campaign (a real scheduler and worker processes on loopback),
the campaign's own process killed and resumed, and a tune process killed mid-trial. Each ends
with every row once, the same table as uninterrupted work, and no trial left half-written."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
import yaml

CLI = [sys.executable, "-m", "coopmanip.cli"]
CAMPAIGN = {
    "name": "faulty",
    "scenario": "paper-nominal",
    "overrides": ["duration_s=0.6", "reference.blend_s=0.2", "windows={}"],
    "controllers": {"traditional": ["controller={kind: traditional}"],
                    "rigid-chain": ["controller={kind: rigid_chain}"]},
    "faults": {"onset_s": [0.1, 0.3], "duration_s": [0.1, 0.3], "level": [0.0, 1.0]},
    "seed": 3,
}  # fmt: skip
RUNS = 4


def _table(out: Path) -> list[dict]:
    rows = pq.read_table(out / "results.parquet").to_pylist()
    for r in rows:
        r.pop("wall_time_s")
    return rows


def _wait_for(pred, timeout, what):
    deadline = time.time() + timeout
    while not pred():
        assert time.time() < deadline, what
        time.sleep(0.1)


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("faulty")
    f = d / "c.yaml"
    f.write_text(yaml.safe_dump(CAMPAIGN))
    res = subprocess.run([*CLI, "campaign", str(f), "--runs", str(RUNS), "--out",
                          str(d / "whole"), "--jobs", "1"], capture_output=True, text=True,
                         timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stderr
    return f, _table(d / "whole")


def _done(out: Path) -> int:
    return len(list((out / "runs").glob("*.json"))) if (out / "runs").is_dir() else 0


def test_a_killed_campaign_resumes_to_the_uninterrupted_table(campaign_file, tmp_path):
    f, whole = campaign_file
    out = tmp_path / "o"
    p = subprocess.Popen([*CLI, "campaign", str(f), "--runs", str(RUNS), "--out", str(out),
                          "--jobs", "1"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)  # fmt: skip
    _wait_for(lambda: _done(out) >= 2, 300, "no run finished")
    os.killpg(p.pid, signal.SIGKILL)
    p.wait(timeout=30)
    assert 2 <= _done(out) < RUNS * 2 and not (out / "results.parquet").exists()
    res = subprocess.run([*CLI, "campaign", str(f), "--runs", str(RUNS), "--out", str(out),
                          "--jobs", "1"], capture_output=True, text=True, timeout=600)  # fmt: skip
    assert res.returncode == 0, res.stderr
    assert _table(out) == whole


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_a_worker_killed_mid_campaign_loses_and_repeats_nothing(campaign_file, tmp_path):
    from distributed import Client

    f, whole = campaign_file
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs: list[subprocess.Popen] = []

    def start(*args: str) -> subprocess.Popen:
        p = subprocess.Popen([sys.executable, "-m", *args], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
        procs.append(p)
        return p

    try:
        start("distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", str(port),
              "--dashboard-address", ":0")  # fmt: skip
        workers = [start("distributed.cli.dask_worker", addr, "--nthreads", "1", "--no-nanny",
                         "--host", "127.0.0.1", "--dashboard-address", ":0")
                   for _ in range(2)]  # fmt: skip

        def ready() -> bool:
            try:
                with Client(addr, timeout=5) as c:
                    return len(c.scheduler_info()["workers"]) >= 2
            except OSError:
                return False

        _wait_for(ready, 90, "the scheduler or the workers did not start")
        out = tmp_path / "o"
        driver = subprocess.Popen([*CLI, "campaign", str(f), "--runs", str(RUNS), "--out",
                                   str(out), "--dask", addr], stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)  # fmt: skip
        _wait_for(lambda: _done(out) >= 1, 300, "no run finished on the cluster")
        os.killpg(workers[0].pid, signal.SIGKILL)  # a worker dies with runs in flight
        _, err = driver.communicate(timeout=600)
        assert driver.returncode == 0, err
    finally:
        for p in procs:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
                p.wait(timeout=30)
    rows = _table(out)
    assert len({(r["draw"], r["controller"]) for r in rows}) == len(rows) == RUNS * 2
    assert rows == whole


def test_a_tune_process_killed_mid_trial_leaves_it_failed_not_running(tmp_path):
    import optuna

    from coopmanip.experiments.tune import GRACE_S

    args = [*CLI, "tune", "paper", "--out", str(tmp_path), "--param",
            "controller.gains_a.G2.load_pos=5:50", "--set", "duration_s=2.0", "--set",
            "windows={a: {t0: 0, t1: 2.0}}", "--set", "disturbances=[]"]  # fmt: skip
    url = f"sqlite:///{tmp_path / 'study.db'}"

    def states() -> list[str]:
        try:
            s = optuna.load_study(study_name="coopmanip", storage=url)
        except Exception:  # not made yet
            return []
        return [t.state.name for t in s.trials]

    killed = None
    for _ in range(5):  # a kill that lands between two trials is tried again
        a = subprocess.Popen([*args, "--trials", "200"], stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
        _wait_for(lambda: states().count("COMPLETE") >= 1 and states()[-1:] == ["RUNNING"],
                  300, "no trial ran")  # fmt: skip
        os.killpg(a.pid, signal.SIGKILL)
        a.wait(timeout=30)
        now = states()
        if "RUNNING" in now:
            killed = now.index("RUNNING")
            break
    assert killed is not None, "every kill landed between trials"
    time.sleep(GRACE_S + 1)  # its heartbeat stops; the next process finds it stale
    res = subprocess.run([*args, "--trials", "2"], capture_output=True, text=True, timeout=600)
    assert res.returncode == 0, res.stderr
    now = states()
    assert "RUNNING" not in now and now[killed] == "FAIL"
    assert now.count("COMPLETE") >= 3  # the study went on: A's trials and B's two
    history = (tmp_path / "history.csv").read_text()
    assert f"\n{killed},FAIL," in history
