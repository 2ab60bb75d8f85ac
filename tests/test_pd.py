"""The joint-space PD with gravity compensation (coopmanip.control.pd), the kind added as one
package and one registry entry: its gains, its behaviour on MuJoCo, and that the rest of the
tool finds it from the registry alone."""

import numpy as np
import pytest

import coopmanip
from coopmanip.control.pd import PDConfig, PDController
from coopmanip.errors import ConfigError
from coopmanip.scenario.schema import load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop


def _run(overrides, duration=2.0):
    sc = load_scenario("paper", [f"duration_s={duration}", "windows={}", "disturbances=[]",
                                 *overrides])  # fmt: skip
    b = build(sc)
    log = run_closed_loop(b.plant, b.controller, sc.duration_s, sc.control_period_s)
    return b.controller, log


def _rms(log, cols, t0=1.0):
    e = log["e_P"][log["t"] >= t0][:, cols]
    return float(np.sqrt(np.mean(np.sum(e**2, axis=1))))


def test_the_gains_come_from_each_joints_inertia_at_the_start(paper):
    ctrl = PDConfig(natural_frequency_rad_s=40.0, damping_ratio=0.7).build(paper.model, None)
    assert ctrl.compiled_law() is None and "start" in ctrl.no_compiled_form()
    from coopmanip.model.team import TeamState

    s = TeamState(paper.q0, np.zeros(paper.model.N), np.asarray(paper.spec.load_position0_m),
                  np.zeros(3), np.zeros(6))  # fmt: skip
    ctrl.start(s)
    b = np.diag(paper.model.update(s).B)
    np.testing.assert_allclose(ctrl.kp, 1600.0 * b, rtol=1e-14)
    np.testing.assert_allclose(ctrl.kd, 56.0 * b, rtol=1e-14)
    law = ctrl.compiled_law()
    np.testing.assert_array_equal(law.params.kp, ctrl.kp)


def test_it_tracks_the_paper_path_and_needs_its_gravity_compensation():
    """Undisturbed, the paper's team and path (compiled loop): measured 0.032 mm / 1.14 mrad
    RMS over [1, 2) s at the defaults; without the compensation the load sags by millimetres
    (the PD alone must then hold the load's and the arms' weight by its error)."""
    ctrl, log = _run(["controller={kind: pd}"])
    assert isinstance(ctrl, PDController) and log.meta["loop"] == "compiled"
    assert not log.meta["diverged"]
    assert _rms(log, slice(0, 3)) < 0.05e-3
    assert _rms(log, slice(3, 6)) < 2e-3
    _, sag = _run(["controller={kind: pd, gravity_compensation: false}"])
    assert _rms(sag, slice(0, 3)) > 2e-3


def test_the_registry_is_all_the_rest_of_the_tool_needs():
    from coopmanip.experiments.compare import cell_scenario, grid

    assert coopmanip.PDController is PDController and "PDConfig" in dir(coopmanip)
    (cell,) = grid(["paper"], ["pd"], ["none"], 1)
    assert cell_scenario(cell).controller.kind == "pd"
    sc = load_scenario("paper", ["controller.kind=pd", "controller.natural_frequency_rad_s=20"])
    assert sc.controller.natural_frequency_rad_s == 20.0
    with pytest.raises(ConfigError, match="natural_frequency_rad_s"):
        load_scenario("paper", ["controller.kind=pd", "controller.natural_frequency_rad_s=-1"])
