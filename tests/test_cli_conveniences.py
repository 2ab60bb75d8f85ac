"""The command line's conveniences: ``--duration`` clips a scenario's disturbances and windows
(each change noted) where ``--set duration_s`` refuses them; ``--list`` names the built-in
campaign and targets files; each through the command line's entry point."""

from __future__ import annotations

import json
import math

import pytest

from coopmanip.errors import ConfigError
from coopmanip.scenario.schema import load_scenario_clipped

from .test_cli_errors import _refused, cli


def test_duration_clips_the_disturbances_and_windows_and_says_so():
    sc, notes = load_scenario_clipped("paper", [], 5.0)
    assert sc.duration_s == 5.0
    (d,) = sc.disturbances
    assert (d.t_start_s, d.t_end_s) == (4.0, 5.0)
    assert set(sc.windows) == {"before", "during", "all"}  # late [7, 10) dropped
    assert sc.windows["during"].t1 == 5.0 and sc.windows["before"].t1 == 4.0
    assert any("windows.late" in n and "dropped" in n for n in notes)
    assert any("disturbances.0" in n and "ended at 5 s" in n for n in notes)
    sc, notes = load_scenario_clipped("paper", [], 2.0)
    assert sc.disturbances == [] and any("starts after the end" in n for n in notes)
    assert load_scenario_clipped("paper", [], 10.0)[1] == []  # nothing to clip: no note
    for bad in (0.0, -1.0, math.inf):
        with pytest.raises(ConfigError, match="--duration"):
            load_scenario_clipped("paper", [], bad)


def test_run_duration_through_the_cli(tmp_path):
    res = cli("run", "paper", "--duration", "0.3", "--out", tmp_path / "r")
    assert res.returncode == 0, res.stderr
    assert "note: windows.late" in res.stderr
    m = json.loads((tmp_path / "r" / "metrics.json").read_text())
    assert set(m["windows"]) == {"before", "all"}
    res = cli("run", "paper", "--duration", "0.3", "--set", "duration_s=1", "--out", tmp_path)
    _refused(res, 2, "--duration", "not both")


def test_list_names_the_built_in_files():
    from coopmanip.experiments.campaign import builtin_campaigns
    from coopmanip.experiments.targets import builtin_targets

    for command, names in (("campaign", builtin_campaigns()), ("targets", builtin_targets())):
        res = cli(command, "--list")
        assert res.returncode == 0, res.stderr
        listed = [ln.split()[0] for ln in res.stdout.splitlines() if ln.strip()]
        assert listed == names
    _refused(cli("campaign", "--list", "--runs", "3"), 2, "--runs", "beside --list")
    _refused(cli("campaign", "paper-faults"), 2, "--runs")
    _refused(cli("targets"), 2, "NAME", "--list")


def test_the_scenario_reference_has_every_section_and_kind():
    """The manual's scenario reference (a published block, so tests/test_published.py holds
    the page to the schema) lists every registry kind and every field of each model."""
    from coopmanip.control.registry import CONTROLLER_KINDS
    from coopmanip.scenario.fields import reference, section_models, sections

    text = reference()
    for kind in CONTROLLER_KINDS:
        assert f"## controller (kind: {kind})" in text
    for sec in sections():
        for m in section_models(sec):
            for name in m.model_fields:
                assert f"\n| {name} |" in text, (sec, name)
