"""coopmanip targets: the plan (validated before any run), the verdicts from a table, resume."""

from __future__ import annotations

import csv

import pytest

from coopmanip.errors import ConfigError
from coopmanip.experiments import targets as T
from coopmanip.experiments.resume import KEY_FIELD


def _file(tmp_path, rows, name="t.yaml"):
    import yaml

    p = tmp_path / name
    p.write_text(
        yaml.safe_dump(
            {
                "name": "test",
                "overrides": ["controller={kind: rigid_chain}", "duration_s=0.2",
                              "windows={a: {t0: 0.0, t1: 0.1}, b: {t0: 0.1, t1: 0.2}}"],
                "test": ["controller.adaptive=true"],
                "reference": ["controller.adaptive=false"],
                "rows": rows,
            }
        )
    )  # fmt: skip
    return p


def test_the_builtin_file_plans_every_run_once():
    t = T.load_targets("rigid-chain")
    runs = T.plan(t)
    assert len(runs) == 2 * (4 + 6 + 4 + 4 + 4 + 1 + 1 + 3 + 2)  # (paper geometry: 2 x 3 grid)
    assert len({r["key"] for r in runs}) == len(runs)
    assert {r["variant"] for r in runs} == {"test", "reference"}


def test_a_bad_scene_is_rejected_before_any_run(tmp_path):
    scene = {"scenario": "paper-nominal", "set": ["team.base_radius_m=-1"]}
    bad = _file(tmp_path, [{"label": "x", "scenes": [scene], "windows": ["a"], "max_ratio": 1.0}])
    with pytest.raises(ConfigError, match=r"rows\[x\]"):
        T.plan(T.load_targets(str(bad)))
    win = _file(tmp_path, [{"label": "x", "scenes": [{"scenario": "paper-nominal"}],
                "windows": ["late"], "max_ratio": 1.0}], "w.yaml")  # fmt: skip
    with pytest.raises(ConfigError, match="windows"):
        T.plan(T.load_targets(str(win)))
    with pytest.raises(ConfigError, match="built-in"):
        T.load_targets("no-such-targets")


def _row(row, scene, variant, pos, att, diverged=False):
    return {"row": row, "scene": scene, "variant": variant, "diverged": str(diverged),
            "rms_pos_a_m": pos, "rms_att_a_rad": att,
            KEY_FIELD: f"{row}{scene}{variant}"}  # fmt: skip


def _keyed(rows, runs):
    """The rows with the plan's run keys (the table's rows are found by key, not by label)."""
    key = {(r["row"], r["scene"], r["variant"]): r["key"] for r in runs}
    return [{**r, KEY_FIELD: key[(r["row"], r["scene"], r["variant"])]} for r in rows]


def test_the_verdicts_follow_the_ratios(tmp_path):
    """holds = both ratios at most the bound and no run diverged; a missing run is not scored."""
    t = T.load_targets(
        str(
            _file(
                tmp_path,
                [{"label": "r", "windows": ["a"], "max_ratio": 0.5,
                  "scenes": [{"scenario": "paper-nominal", "label": s,
                              "set": [f"team.load_height_m={0.34 + 0.01 * i}"]}
                             for i, s in enumerate("pqrs")]}],
            )
        )
    )  # fmt: skip
    runs = T.plan(t)
    rows = [
        _row("r", "p", "test", 1.0, 1.0), _row("r", "p", "reference", 2.5, 2.0),  # 0.4 / 0.5
        _row("r", "q", "test", 1.0, 1.1), _row("r", "q", "reference", 2.5, 2.0),  # att 0.55
        _row("r", "r", "test", 0.1, 0.1, True), _row("r", "r", "reference", 2.5, 2.0),
        _row("r", "s", "test", 0.1, 0.1),  # no reference run
    ]  # fmt: skip
    rows = _keyed(rows, runs)
    names = sorted({k for r in rows for k in r})
    with open(tmp_path / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, names)
        w.writeheader()
        w.writerows(rows)
    cells = {c["scene"]: c for c in T.score(t, rows, runs)}
    assert cells["p"]["holds"] is True and cells["p"]["worst_ratio"] == pytest.approx(0.5)
    assert cells["q"]["holds"] is False and cells["q"]["worst_ratio"] == pytest.approx(0.55)
    assert cells["r"]["holds"] is False and cells["r"]["diverged"] == ["test"]
    assert cells["s"]["holds"] is None
    paths = T.summarize(t, tmp_path, runs)
    text = paths["summary.md"].read_text()
    assert "**1 of 3 scene claims hold** (1 not run yet)" in text


def test_a_run_resumes_without_redoing_finished_rows(tmp_path):
    t = T.load_targets(
        str(_file(tmp_path, [{"label": "r", "windows": ["every"], "max_ratio": 2.0,
                              "scenes": [{"scenario": "paper-nominal"}]}]))
    )  # fmt: skip
    out = tmp_path / "out"
    T.targets(t, out, jobs=1)
    first = (out / "results.csv").read_text()
    assert len(first.strip().splitlines()) == 3  # header + test + reference
    seen = []
    T.targets(t, out, jobs=1, on_done=lambda r, k, n: seen.append(k))
    assert seen == [] and (out / "results.csv").read_text() == first
    cell = T.score(t, list(csv.DictReader(open(out / "results.csv"))), T.plan(t))[0]
    assert cell["holds"] is not None and set(cell["ratios"]) == {"a_pos", "a_att", "b_pos", "b_att"}


def _scored(tmp_path, rows, **bounds):
    spec = {"label": "r", "windows": ["a"], "max_ratio": 0.5, **bounds,
            "scenes": [{"scenario": "paper-nominal", "label": s,
                        "set": [f"team.load_height_m={0.34 + 0.01 * i}"]}
                       for i, s in enumerate(sorted({r['scene'] for r in rows}))]}  # fmt: skip
    t = T.load_targets(str(_file(tmp_path, [spec])))
    runs = T.plan(t)
    return {c["scene"]: c for c in T.score(t, _keyed(rows, runs), runs)}


def test_a_missing_or_unscorable_value_fails_the_claim_wherever_it_is(tmp_path):
    """NaN anywhere (the first ratio or a later one), an empty value or a zero reference: the
    claim fails and names the value, whatever the other ratios say."""
    rows = [
        _row("r", "p", "test", "", 0.1), _row("r", "p", "reference", 2.0, 2.0),  # pos missing
        _row("r", "q", "test", 0.1, "nan"), _row("r", "q", "reference", 2.0, 2.0),  # att NaN
        _row("r", "s", "test", 0.1, 0.1), _row("r", "s", "reference", 0.0, 2.0),  # zero ref
        _row("r", "u", "test", 0.1, 0.1), _row("r", "u", "reference", 2.0, "inf"),
        _row("r", "v", "test", 0.1, 0.1), _row("r", "v", "reference", 2.0, 2.0),  # holds
    ]  # fmt: skip
    cells = _scored(tmp_path, rows)
    for scene, name in (("p", "a_pos"), ("q", "a_att"), ("s", "a_pos"), ("u", "a_att")):
        assert cells[scene]["holds"] is False, scene
        assert cells[scene]["missing"] == [name]
    assert cells["v"]["holds"] is True and cells["v"]["missing"] == []


def test_absolute_bounds_and_the_noise_floor(tmp_path):
    """max_pos_m / max_att_rad bound the test run itself; the floor makes two noise-level
    errors a ratio of 1 and leaves errors above it as they are."""
    rows = [
        _row("r", "p", "test", 0.002, 0.001), _row("r", "p", "reference", 0.01, 0.01),  # 0.2
        _row("r", "q", "test", 0.0005, 0.001), _row("r", "q", "reference", 0.01, 0.01),
    ]  # fmt: skip
    cells = _scored(tmp_path, rows, max_pos_m=0.001, max_att_rad=0.002)
    assert cells["p"]["holds"] is False and cells["p"]["over"] == ["a_pos"]
    assert cells["q"]["holds"] is True and cells["q"]["over"] == []
    noise = [
        _row("r", "p", "test", 1e-6, 1e-6), _row("r", "p", "reference", 1e-7, 1e-7),  # 10 x
        _row("r", "q", "test", 0.004, 1e-6), _row("r", "q", "reference", 0.01, 1e-7),
    ]  # fmt: skip
    plain = _scored(tmp_path, noise)
    assert plain["p"]["holds"] is False and plain["p"]["worst_ratio"] == pytest.approx(10.0)
    cells = _scored(tmp_path, noise, max_ratio=1.2, floor_pos_m=1e-5, floor_att_rad=1e-5)
    assert cells["p"]["worst_ratio"] == pytest.approx(1.0) and cells["p"]["holds"] is True
    assert cells["q"]["ratios"]["a_pos"]["ratio"] == pytest.approx(0.4)


def test_the_builtin_scene_sets_are_labelled_and_share_no_run():
    """Selection sets (the defaults were chosen there) and the held-out set (nothing was):
    each built-in file says which it is, and no run of one is a run of another."""
    roles = {n: T.load_targets(n).role for n in T.builtin_targets()}
    assert roles == {"rigid-chain": "selection", "rigid-chain-more": "selection",
                     "rigid-chain-heldout": "held-out", "rigid-chain-lab": "selection",
                     "rigid-chain-lab-heldout": "held-out", "observed": "selection",
                     "observed-heldout": "held-out", "observed-lab": "selection",
                     "observed-redundant": "selection",
                     "fused": "selection", "fused-heldout": "held-out", "redundant": "selection",
                     "redundant-heldout": "held-out"}  # fmt: skip
    keys: dict[str, str] = {}
    for name in roles:
        mine: dict[str, str] = {}
        for r in T.plan(T.load_targets(name)):
            where = f"{name}: {r['row']} / {r['scene']} / {r['variant']}"
            assert r["key"] not in keys, f"{where} is {keys.get(r['key'])}"
            # inside one file only a reference may serve several claims
            assert r["key"] not in mine or r["variant"] == "reference", where
            mine.setdefault(r["key"], where)
        keys.update(mine)


def test_a_row_of_absolute_bounds_runs_no_reference_and_counts_detections(tmp_path):
    """A row without max_ratio runs its test variant only and holds on its absolute bounds;
    max_detections bounds the run's fault detections (a false alarm fails the claim)."""
    spec = {"label": "r", "windows": ["a"], "max_pos_m": 1e-3, "max_detections": 0,
            "scenes": [{"scenario": "paper-nominal", "label": s,
                        "set": [f"team.load_height_m={0.34 + 0.01 * i}"]}
                       for i, s in enumerate(["p", "q", "u"])]}  # fmt: skip
    t = T.load_targets(str(_file(tmp_path, [spec])))
    runs = T.plan(t)
    assert {r["variant"] for r in runs} == {"test"}
    rows = [{**_row("r", "p", "test", 5e-4, 1e-3), "fault_detections": "0"},
            {**_row("r", "q", "test", 5e-4, 1e-3), "fault_detections": "2"},
            {**_row("r", "u", "test", 2e-3, 1e-3), "fault_detections": "0"}]  # fmt: skip
    cells = {c["scene"]: c for c in T.score(t, _keyed(rows, runs), runs)}
    assert cells["p"]["holds"] is True
    assert cells["q"]["holds"] is False and cells["q"]["over"] == ["fault_detections"]
    assert cells["u"]["holds"] is False and cells["u"]["over"] == ["a_pos"]
    with pytest.raises(ConfigError, match="max_ratio"):
        T.load_targets(str(_file(tmp_path, [{**spec, "max_pos_m": None}])))


def test_a_row_bounds_the_peak_and_the_detections_not_of_the_fault(tmp_path):
    """max_peak_pos_m bounds the test run's peak in every window; max_wrong_detections the
    detections that are not of the run's joint fault; a missing value fails the claim."""
    spec = {"label": "r", "windows": ["a"], "max_pos_m": 1e-3, "max_peak_pos_m": 2e-3,
            "max_wrong_detections": 0,
            "scenes": [{"scenario": "paper-nominal", "label": s,
                        "set": [f"team.load_height_m={0.34 + 0.01 * i}"]}
                       for i, s in enumerate(["p", "q", "u", "v"])]}  # fmt: skip
    t = T.load_targets(str(_file(tmp_path, [spec])))
    runs = T.plan(t)
    rows = [{**_row("r", "p", "test", 5e-4, 1e-3), "peak_pos_a_m": 1e-3, "wrong_detections": "0"},
            {**_row("r", "q", "test", 5e-4, 1e-3), "peak_pos_a_m": 3e-3, "wrong_detections": "0"},
            {**_row("r", "u", "test", 5e-4, 1e-3), "peak_pos_a_m": 1e-3, "wrong_detections": "1"},
            {**_row("r", "v", "test", 5e-4, 1e-3), "peak_pos_a_m": 1e-3}]  # fmt: skip
    cells = {c["scene"]: c for c in T.score(t, _keyed(rows, runs), runs)}
    assert cells["p"]["holds"] is True
    assert cells["q"]["holds"] is False and cells["q"]["over"] == ["a_peak_pos"]
    assert cells["u"]["holds"] is False and cells["u"]["over"] == ["wrong_detections"]
    assert cells["v"]["holds"] is False and cells["v"]["missing"] == ["wrong_detections"]
