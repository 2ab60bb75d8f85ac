"""Options that do not apply, fields beyond their physical bounds and campaign draws that
their scenario refuses: each an error through the CLI's entry point (exit 2, the field and its
value named, before any simulation), never ignored or run; and a plant that does not move is
not scored as tracking."""

from __future__ import annotations

import numpy as np
import pytest

from coopmanip.experiments.job import STALL_SHARE, stalled
from coopmanip.plant.mujoco_plant import MujocoSettings
from coopmanip.plant.realism import PROFILES
from coopmanip.runlog import RunLog
from coopmanip.scenario.fields import describe
from coopmanip.scenario.schema import load_scenario, ordered_overrides

from .test_cli_errors import _refused, cli
from .test_cli_errors_experiments import _campaign_file

RUN = ["run", "paper-nominal", "--set", "duration_s=0.2", "--set", "windows={}"]
RC = "controller={kind: rigid_chain, allocation: %s}"


@pytest.mark.parametrize(
    "sets,needles",
    [
        (["plant.mass_error=1.5"], ["plant.mass_error", "less than or equal to 0.9"]),
        (["plant.friction_viscous_nms=1e9"], ["plant.friction_viscous_nms", "20"]),
        (["plant.com_error_m=0.5"], ["plant.com_error_m", "0.2"]),
        (["controller={kind: rigid_chain, friction_coulomb_nm: -1}"],
         ["controller.friction_coulomb_nm = -1", ">= 0"]),
        (["controller={kind: rigid_chain, friction_viscous_nms: [0.1, -0.2]}"],
         ["controller.friction_viscous_nms", ">= 0"]),
        # options that do not apply
        (["plant.wrench_noise_n=0.2"], ["plant.wrench_noise_n = 0.2", "wrist_force_torque"]),
        ([RC % "observed" + "", "controller.allocation_friction_frac=0.05"],
         ["controller.allocation_friction_frac = 0.05", "fused only"]),
        ([RC % "sensed", "controller.allocation_window_s=0.02"],
         ["controller.allocation_window_s", "observed / fused only"]),
        ([RC % "none", "controller.allocation_calibration_s=0.1"],
         ["controller.allocation_calibration_s", "sensed / observed / fused"]),
        # a --set kept across --plant's switch of kind: refused by the new kind, not dropped
        (["plant.wrist_force_torque=true", "--plant", "ideal"],
         ["plant.wrist_force_torque", "Extra inputs"]),
    ],
)  # fmt: skip
def test_a_field_out_of_bounds_or_that_does_not_apply_is_refused(tmp_path, sets, needles):
    args = []
    for s in sets:
        args += [s] if s.startswith("--") or args[-1:] == ["--plant"] else ["--set", s]
    res = cli(*RUN[:2], "--out", tmp_path / "r", *RUN[2:], *args)
    _refused(res, 2, *needles)
    assert not (tmp_path / "r" / "log.npz").exists()


def test_the_same_options_that_apply_are_taken():
    """The counterparts of the refusals load: each setting under the mode that reads it."""
    sc = load_scenario(
        "paper-nominal",
        [RC % "fused", "controller.allocation_friction_frac=0.05",
         "plant.wrist_force_torque=true", "plant.wrench_noise_n=0.2"],
    )  # fmt: skip
    assert sc.controller.allocation_friction_frac == 0.05
    assert sc.plant.wrench_noise_n == 0.2


def test_a_block_kind_is_applied_before_the_options_given_beside_it():
    over = ["controller.adaptive=false", "plant.kind=ideal", "controller.kind=rigid_chain",
            "controller={kind: framework}", "disturbances.0.kind=torque_bias"]  # fmt: skip
    assert ordered_overrides(over) == [
        "controller={kind: framework}", "plant.kind=ideal", "controller.kind=rigid_chain",
        "controller.adaptive=false", "disturbances.0.kind=torque_bias",
    ]  # fmt: skip
    sc = load_scenario(
        "paper-nominal", ["controller.adaptive=false", "controller.kind=rigid_chain"]
    )
    assert sc.controller.kind == "rigid_chain" and sc.controller.adaptive is False


def test_every_realism_profile_lies_within_the_fields_bounds():
    """A profile's values are ones a user could give field by field (else a bound is wrong)."""
    for name, r in PROFILES.items():
        MujocoSettings(realism=name, wrist_force_torque=True, **r.as_dict())


def test_schema_states_the_bounds():
    text = describe("plant", "mujoco")
    line = next(ln for ln in text.splitlines() if ln.startswith("| mass_error |"))
    assert ">= 0, <= 0.9" in line
    assert "| bounds |" in text


def test_a_campaign_draw_its_scenario_refuses_is_named_before_any_run(tmp_path):
    """An onset inside the observed allocation's calibration: the campaign's faults.onset_s is
    named, before any simulation (the folder is not even made)."""
    f = _campaign_file(
        tmp_path, controllers={"obs": ["controller={kind: rigid_chain, allocation: observed}"]}
    )
    res = cli("campaign", f, "--runs", "2", "--out", tmp_path / "out")
    _refused(res, 2, "faults.onset_s = [0.2, 0.5]", "calibration", "controller 'obs'")
    assert not (tmp_path / "out").exists()
    res = cli("campaign", f, "--runs", "2", "--out", tmp_path / "out", "--seed", 2**63)
    _refused(res, 2, "--seed", "2^63")


def test_a_campaign_draw_runs_on_the_users_arms_seed_plus_its_index():
    from coopmanip.experiments.campaign import Campaign, draw, run_spec

    c = Campaign(name="c", controllers={"a": []}, overrides=["plant.model_error_seed=40"])
    d = draw(c, 3, 2, [6, 6])
    over = run_spec(c, d, "a", [1.0] * 12)
    assert over[-1] == "plant.model_error_seed=43"
    assert load_scenario(c.scenario, over).plant.model_error_seed == 43


def _log(x_L: np.ndarray, x_r: np.ndarray) -> RunLog:
    return RunLog({"t": np.arange(len(x_L)) * 1e-3, "x_L": x_L, "x_r": x_r}, {})


def test_a_plant_that_does_not_follow_a_moving_reference_is_stalled():
    t = np.linspace(0, 2, 2001)
    xr = np.zeros((len(t), 6))
    xr[:, 0] = 0.1 * np.sin(2 * np.pi * t)
    assert stalled(_log(xr.copy(), xr)) is None
    frozen = stalled(_log(np.zeros_like(xr), xr))
    assert frozen is not None and frozen["unit"] == "m" and frozen["load_path"] == 0.0
    assert frozen["reference_path"] == pytest.approx(0.8, rel=1e-3)
    # a load that moves a little more than STALL_SHARE of the reference's path is not stalled
    assert stalled(_log(xr * (STALL_SHARE * 1.1), xr)) is None
    assert stalled(_log(xr * (STALL_SHARE * 0.9), xr)) is not None
    # a reference that holds (under the floor) never makes a stall
    assert stalled(_log(np.zeros_like(xr), xr * 0.01)) is None
    turn = np.zeros_like(xr)
    turn[:, 5] = 0.3 * t
    assert stalled(_log(np.zeros_like(xr), turn))["unit"] == "rad"


def test_an_allocation_setting_under_a_mode_that_does_not_read_it_is_refused():
    from coopmanip.control.allocation.settings import APPLIES_TO, WithAllocation
    from coopmanip.errors import ConfigError

    for name, modes in APPLIES_TO.items():
        default = WithAllocation.model_fields[name].default
        value = 1.5 * default if default else 0.01  # (within every field's bounds)
        for mode in ("none", "limits", "sensed", "observed", "fused"):
            over = [RC % mode, f"controller.{name}={value}", "plant.wrist_force_torque=true"]
            if mode in modes:
                assert getattr(load_scenario("paper-nominal", over).controller, name) == value
            else:
                with pytest.raises(
                    ConfigError, match=f"{name} = {value} is invalid: it is read by"
                ):
                    load_scenario("paper-nominal", over)
