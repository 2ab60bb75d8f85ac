"""What the command line tells a user who asks: --version, every field of the scenario with
its type, default and unit (``coopmanip schema``), and "did you mean" for a misspelt field,
kind or section."""

from __future__ import annotations

import pytest

from coopmanip import __version__
from coopmanip.control.registry import CONTROLLER_KINDS
from coopmanip.errors import ConfigError
from coopmanip.scenario.fields import describe, unit_of
from coopmanip.scenario.schema import Scenario, load_scenario

from .test_cli_errors import _refused, cli


def test_version():
    res = cli("--version")
    assert res.returncode == 0 and res.stdout.strip() == f"coopmanip {__version__}"
    from importlib.metadata import version

    assert __version__ == version("coopmanip")  # the package metadata's, defined once


def test_schema_lists_every_field_with_its_default_and_unit():
    top = describe()
    for name in Scenario.model_fields:
        assert f"| {name} |" in top, name
    ctrl = describe("controller")
    for kind in CONTROLLER_KINDS:
        assert f"## controller (kind: {kind})" in ctrl
    rc = describe("controller", "rigid_chain")
    assert "| prediction_rate | float | 100.0 |" in rc
    assert "| allocation_detect_nm | float | 0.02 | N m |" in rc
    assert "## controller (kind: framework)" not in rc
    assert "| limit_nm | float | (required) | N m |" in describe("disturbances")
    assert unit_of("twist_noise_rad_s") == "rad/s" and unit_of("mass_kg") == "kg"
    with pytest.raises(ConfigError, match="did you mean controller"):
        describe("contrller")
    with pytest.raises(ConfigError, match="did you mean rigid_chain"):
        describe("controller", "rigid_chan")
    assert cli("schema", "plant").returncode == 0


@pytest.mark.parametrize(
    "assignment,suggestion",
    [
        ("load.mass=3", "mass_kg"),
        ("plant.timestep=0.001", "timestep_s"),
        ("disturbances.0.limit=3", "limit_nm"),
        ("controller={kind: rigid_chain, prediction_rat: 5}", "prediction_rate"),
        ("controller.kind=rigid_chan", "rigid_chain"),
        ("plant.kind=mujocco", "mujoco"),
    ],
)
def test_a_misspelt_field_or_kind_is_answered_with_the_name_it_may_be(assignment, suggestion):
    with pytest.raises(ConfigError, match=f"did you mean {suggestion}"):
        load_scenario("paper", [assignment])


def test_did_you_mean_through_the_cli(tmp_path):
    _refused(cli("run", "paper", "--out", tmp_path, "--set", "load.mass=3"), 2,
             "load.mass", "did you mean mass_kg?")  # fmt: skip


def test_run_writes_under_out_by_default(tmp_path):
    import subprocess

    from .test_cli_errors import CLI, SHORT

    res = subprocess.run([*CLI, "run", "paper", *SHORT], cwd=tmp_path, capture_output=True,
                         text=True, timeout=300)  # fmt: skip
    _refused(res, 0)
    assert (tmp_path / "out" / "run" / "metrics.json").is_file()
