"""coopmanip sweep: grid parsing, rows, resume, bad input."""

import csv

import pytest

from coopmanip.errors import ConfigError
from coopmanip.experiments.sweep import cells, parse_vary, split_values, sweep

SHORT = ["duration_s=0.3", "windows={all: {t0: 0.0, t1: 0.3}, late: {t0: 0.15, t1: 0.3}}"]


def test_values_split_outside_brackets():
    assert split_values("4, 5.5,[1, 2],{a: 1, b: 2}") == ["4", "5.5", "[1, 2]", "{a: 1, b: 2}"]
    axes = parse_vary(["controller.case=a,b", "load.mass_kg=2,3,4"])
    grid = cells(axes)
    assert len(grid) == 6 and grid[0] == {"controller.case": "a", "load.mass_kg": "2"}
    assert grid[-1] == {"controller.case": "b", "load.mass_kg": "4"}


@pytest.mark.parametrize(
    "vary,match",
    [
        ([], "at least one"),
        (["load.mass_kg"], "key=v1"),
        (["load.mass_kg=2,,3"], "key=v1"),
        (["load.mass_kg=2", "load.mass_kg=3"], "varied twice"),
        (["load.mass_kg=2,2"], "each value once"),
    ],
)
def test_bad_vary_is_a_clear_error(vary, match):
    with pytest.raises(ConfigError, match=match):
        parse_vary(vary)


def test_a_bad_value_fails_before_any_run(tmp_path):
    with pytest.raises(ConfigError, match="load.mass_kg"):
        sweep("paper-nominal", tmp_path, ["load.mass_kg=2,-1"], tuple(SHORT), jobs=1)
    assert not (tmp_path / "results.csv").exists()


def test_sweep_writes_one_row_per_run_and_resumes(tmp_path):
    vary = ["controller.case=a,b", "controller.adaptive=false"]
    table = sweep("paper-nominal", tmp_path, vary, tuple(SHORT), jobs=1)
    rows = list(csv.DictReader(open(table)))
    assert [(r["controller.case"], r["controller.adaptive"]) for r in rows] == [
        ("a", "false"),
        ("b", "false"),
    ]
    for r in rows:
        assert r["diverged"] == "False" and r["loop"] == "compiled"
        assert 0 < float(r["rms_pos_all_m"]) < 0.05 and float(r["peak_att_late_rad"]) > 0
    rows[1]["rms_pos_all_m"] = "marker"  # a finished row is never rerun
    with open(table, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    sweep("paper-nominal", tmp_path, vary, tuple(SHORT), jobs=1)
    again = list(csv.DictReader(open(table)))
    assert len(again) == 2 and again[1]["rms_pos_all_m"] == "marker"
    summary = (tmp_path / "summary.md").read_text()
    assert summary.count("\n| a |") + summary.count("\n| b |") == 2
    assert not (tmp_path / "summary.png").exists()  # the first varied field is not numeric
    with pytest.raises(ConfigError, match="columns differ"):
        sweep("paper-nominal", tmp_path, ["load.mass_kg=2"], tuple(SHORT), jobs=1)


def test_numeric_sweep_draws_its_figure(tmp_path):
    sweep("paper-nominal", tmp_path, ["load.mass_kg=2.0,2.5"], tuple(SHORT), jobs=1)
    assert (tmp_path / "summary.png").stat().st_size > 1000
    assert "| 2.5 |" in (tmp_path / "summary.md").read_text()
