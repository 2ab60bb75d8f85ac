"""Saved results read through their guards (coopmanip.saved, coopmanip.analysis.runfolder),
through the CLI's entry point: a cut, corrupted, foreign, partial, empty or inconsistent file
given to plot, video, report, publish or identify-friction exits 2 naming the file and what is
wrong, never with a traceback and never with a page or figure made from it."""

from __future__ import annotations

import shutil

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from coopmanip.errors import SavedFileError
from coopmanip.runlog import LogError, RunLog
from coopmanip.saved import NUM, NUM_OR_NONE, check_shape, read_csv, read_json

from .test_cli_errors import SHORT, _refused, cli


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """A short run of the paper's team (2 arms) and of the trio (3 arms), each a run folder."""
    root = tmp_path_factory.mktemp("saved")
    for scene in ("paper-nominal", "trio"):
        res = cli("run", scene, "--out", root / scene, *SHORT)
        assert res.returncode == 0, res.stderr
    return root


def _copy(runs, tmp_path, scene="paper-nominal"):
    d = tmp_path / "run"
    shutil.copytree(runs / scene, d)
    return d


def test_a_whole_run_folder_is_read(runs, tmp_path):
    d = _copy(runs, tmp_path)
    res = cli("report", d)
    assert res.returncode == 0, res.stderr
    assert (d / "report.html").is_file()


def test_a_cut_metrics_file_is_refused(runs, tmp_path):
    d = _copy(runs, tmp_path)
    (d / "metrics.json").write_text((d / "metrics.json").read_text()[:100])
    _refused(cli("report", d), 2, "metrics.json", "not whole, well-formed JSON")
    assert not (d / "report.html").exists()


@pytest.mark.parametrize("command", ["plot", "report", "video"])
def test_a_log_beside_another_runs_scenario_is_refused(runs, tmp_path, command):
    """A log of 2 arms beside a scenario of 3: refused before anything is drawn."""
    d = _copy(runs, tmp_path)
    shutil.copy(runs / "trio" / "scenario.yaml", d / "scenario.yaml")
    args = ["--out", tmp_path / "v.gif"] if command == "video" else []
    _refused(cli(command, d, *args), 2, "not of one run", "arms 2 in the log, 3 in the scenario")


@pytest.mark.parametrize("command", ["plot", "report", "video"])
def test_a_log_without_the_series_its_reader_needs_is_refused(runs, tmp_path, command):
    d = _copy(runs, tmp_path)
    log = RunLog.load(d / "log.npz")
    keep = {"t", "x_L", "x_r"}
    RunLog({k: v for k, v in log.data.items() if k in keep}, log.meta).save(d / "log.npz")
    args = ["--out", tmp_path / "v.gif"] if command == "video" else []
    _refused(cli(command, d, *args), 2, "log.npz", "has no series", "needs them")


def test_a_log_whose_series_disagree_is_refused(runs, tmp_path):
    """One series cut short (rows), and a joint series narrower than its meta says."""
    d = _copy(runs, tmp_path)
    log = RunLog.load(d / "log.npz")
    cut = dict(log.data, tau_cmd=log.data["tau_cmd"][:-5])
    RunLog(cut, log.meta).save(d / "log.npz")
    _refused(cli("plot", d), 2, "log.npz", "'tau_cmd' has", "rows for")
    narrow = dict(log.data, q=log.data["q"][:, :-1])
    RunLog(narrow, log.meta).save(d / "log.npz")
    _refused(cli("plot", d), 2, "'q' is (11,) wide", "n_joints = 12")


def test_a_bit_flipped_log_is_refused(runs, tmp_path):
    d = _copy(runs, tmp_path)
    raw = bytearray((d / "log.npz").read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    (d / "log.npz").write_bytes(bytes(raw))
    _refused(cli("plot", d), 2, "log.npz", "cannot be read as a run log")


def test_a_flipped_byte_anywhere_in_a_log_is_refused_or_harmless(runs, tmp_path):
    """A byte flipped at 300 places across the file: each read either refuses with LogError
    or gives back the very same log (a flip in a zip field nobody reads). Another exception
    class (zlib.error was one, at 10 of 400 places) would reach the user as a traceback."""
    source = runs / "paper-nominal" / "log.npz"
    raw0, orig = source.read_bytes(), RunLog.load(source)
    path, outcomes = tmp_path / "log.npz", {"refused": 0, "same": 0}
    for pos in np.linspace(0, len(raw0) - 1, 300).astype(int):
        raw = bytearray(raw0)
        raw[pos] ^= 0xFF
        path.write_bytes(bytes(raw))
        try:
            log = RunLog.load(path)
        except LogError:
            outcomes["refused"] += 1
            continue
        assert log.meta == orig.meta and set(log.data) == set(orig.data), pos
        for k, v in orig.data.items():
            assert np.array_equal(log.data[k], v, equal_nan=True), (pos, k)
        outcomes["same"] += 1
    assert outcomes["refused"] > 250, outcomes


def test_metrics_of_another_run_beside_a_log_are_refused(runs, tmp_path):
    d = _copy(runs, tmp_path)
    shutil.copy(runs / "trio" / "metrics.json", d / "metrics.json")
    _refused(cli("report", d), 2, "metrics.json", "'trio'", "files of two runs")


def test_a_campaign_table_that_is_not_parquet_or_lacks_columns_is_refused(tmp_path):
    d = tmp_path / "campaign"
    d.mkdir()
    (d / "results.parquet").write_bytes(np.random.default_rng(1).bytes(3000))
    _refused(cli("report", d), 2, "results.parquet", "not a readable Parquet table")
    pq.write_table(pa.table({"controller": ["a"], "kind": ["x"]}), d / "results.parquet")
    _refused(cli("report", d), 2, "results.parquet", "no column 'success'")
    pq.write_table(
        pa.table({"controller": ["a"], "kind": ["x"], "success": [True], "rms_pos_m": ["1"]}),
        d / "results.parquet",
    )
    _refused(cli("report", d), 2, "row 0 column 'rms_pos_m'", "expected")


def test_a_comparison_with_only_its_header_is_refused(tmp_path):
    d = tmp_path / "cmp"
    d.mkdir()
    (d / "results.csv").write_text(
        "team,controller,disturbance,diverged,rms_pos_during_m,rms_att_during_rad\n"
    )
    _refused(cli("report", d), 2, "results.csv", "holds no rows")
    assert not (d / "report.html").exists()


def test_a_cut_targets_or_claims_file_is_refused(tmp_path):
    d = tmp_path / "t"
    d.mkdir()
    (d / "targets.json").write_text('{"name": "t", "held": 1, "scored": 2, "cells": [{"row"')
    _refused(cli("report", d), 2, "targets.json", "not whole")
    (d / "targets.json").write_text('{"name": "t", "held": "1", "scored": 2, "cells": []}')
    _refused(cli("report", d), 2, "targets.json.held = '1'", "an integer")
    e = tmp_path / "r"
    e.mkdir()
    (e / "claims.json").write_text('{"claims": [{"id": "x", "statement": "s"}]}')
    _refused(cli("report", e), 2, "claims.json.claims[0]", "'holds'")


def test_publish_refuses_a_page_not_utf8_and_a_block_never_closed(tmp_path):
    page = tmp_path / "page.md"
    page.write_bytes(b"# t\n\xff\xfe\n")
    _refused(cli("publish", page), 2, "page.md", "not UTF-8")
    page.write_text("# t\n\n<!-- published: mutants -->\nold text\n")
    _refused(cli("publish", page, "--check"), 2, "line 3", "opened and never closed")
    assert page.read_text().endswith("old text\n")


def test_identify_friction_checks_its_output_before_the_fit(runs, tmp_path):
    (tmp_path / "taken").mkdir()
    res = cli("identify-friction", runs / "paper-nominal", "--out", tmp_path / "taken")
    _refused(res, 2, "--out", "existing folder")


# -- the shapes, by hand --------------------------------------------------------------------


def test_check_shape_names_the_entry_and_refuses_a_bool_for_a_number():
    shape = {"a": int, "b": [{"c": NUM_OR_NONE}], "d": NUM}
    check_shape({"a": 1, "b": [{"c": None}, {"c": 2.5}], "d": 3, "extra": "x"}, shape, "f")
    for doc, needle in [
        ({"a": True, "b": [], "d": 1.0}, "f.a = True"),
        ({"a": 1, "b": [{"c": "x"}], "d": 1.0}, "f.b[0].c"),
        ({"a": 1, "b": {}, "d": 1.0}, "f.b: is dict"),
        ({"a": 1, "b": []}, "no entry 'd'"),
        ({"a": 1, "b": [], "d": False}, "f.d = False"),
        ([], "expected a mapping"),
    ]:
        with pytest.raises(SavedFileError, match=None) as info:
            check_shape(doc, shape, "f")
        assert needle in str(info.value), (needle, str(info.value))


def test_read_json_and_read_csv_guard_their_files(tmp_path):
    f = tmp_path / "x.json"
    f.write_text('{"a": 1}')
    assert read_json(f, {"a": int}) == {"a": 1}
    with pytest.raises(SavedFileError, match="no such file"):
        read_json(tmp_path / "none.json")
    c = tmp_path / "x.csv"
    c.write_text("a,b\n1,2\n3\n")
    with pytest.raises(SavedFileError, match="row 2 has another number of cells"):
        read_csv(c, ["a"])
    c.write_text("a,b\n1,x\n")
    with pytest.raises(SavedFileError, match="row 1 column 'b' = 'x': expected a number"):
        read_csv(c, {"a": "a number", "b": "a number"})
    assert read_csv(c, ["a", "b"]) == [{"a": "1", "b": "x"}]


@pytest.mark.parametrize(
    "args", [["run", "{f}", "--out", "{o}"], ["campaign", "{f}", "--runs", "1", "--out", "{o}"],
             ["run", "paper", "--gains", "{f}", "--out", "{o}"]],
)  # fmt: skip
def test_a_yaml_file_that_is_not_utf8_is_refused(tmp_path, args):
    f = tmp_path / "x.yaml"
    f.write_bytes(b"name: x\n\xff\xfe\n")
    res = cli(*[a.format(f=f, o=tmp_path / "out") for a in args])
    _refused(res, 2, "x.yaml", "not UTF-8")


def test_a_flipped_byte_anywhere_in_a_campaign_table_is_refused_or_harmless(tmp_path):
    """campaign.table writes page checksums and read_results verifies them: without them
    (pyarrow's default) 1917 of 3736 flips read back as other numbers, silently."""
    from coopmanip.experiments.campaign import read_results, table

    rng = np.random.default_rng(0)
    rows = [
        {"controller": f"c{i % 3}", "kind": "bias", "success": bool(x > 0.5), "rms_pos_m": x}
        for i, x in enumerate(rng.random(120))
    ]
    source = table(rows, tmp_path / "results.parquet")
    raw0, path, refused = source.read_bytes(), tmp_path / "flipped.parquet", 0
    for pos in np.linspace(0, len(raw0) - 1, 400).astype(int):
        raw = bytearray(raw0)
        raw[pos] ^= 0xFF
        path.write_bytes(bytes(raw))
        try:
            assert read_results(path) == rows, pos
        except SavedFileError:
            refused += 1
    assert refused > 300, refused
