"""One test over every registry (after dm_control's suite test): every built-in scenario, every
controller kind (with and without the allocation layer), every disturbance kind and every plant
kind runs a short episode whose outputs are finite and the same on a second run. A new entry is
tested the day it is added."""

import numpy as np
import pytest

from coopmanip.control.registry import CONTROLLER_KINDS
from coopmanip.disturbances import DISTURBANCE_KINDS
from coopmanip.plant.registry import PLANT_KINDS
from coopmanip.scenario.schema import builtin_names, load_scenario
from coopmanip.sim.build import build
from coopmanip.sim.runner import run_closed_loop

SHORT = ["duration_s=0.2", "windows={}"]


def _episode(name, overrides):
    sc = load_scenario(name, [*SHORT, *overrides])
    b = build(sc)
    log = run_closed_loop(
        b.plant, b.controller, sc.duration_s, sc.control_period_s, b.disturbances, loop=sc.loop
    )
    return log


def _assert_finite_and_repeatable(name, overrides):
    a, b = _episode(name, overrides), _episode(name, overrides)
    assert not a.meta["diverged"]
    assert len(a["t"]) == 200
    for key in ("x_L", "tau_cmd", "tau_sent", "tau_applied", "q", "dq", "u_hat", "V"):
        assert np.isfinite(a[key]).all(), key
    for key in a.data:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    return a


def _yaml_map(d):
    import json

    return json.dumps(d)


def _shrunk_windows(name):
    """Overrides that move each disturbance window of a scenario into the short episode, in
    proportion."""
    full = load_scenario(name)
    scale = 0.2 / full.duration_s
    out = []
    for i, d in enumerate(full.disturbances):
        if hasattr(d, "arm") or d.kind == "load_wrench":
            out += [
                f"disturbances.{i}.t_start_s={d.t_start_s * scale}",
                f"disturbances.{i}.t_end_s={d.t_end_s * scale}",
            ]
    if getattr(full.controller, "allocation", "none") not in ("none", "limits"):  # (a fault in it)
        out.append("controller.allocation_calibration_s=0")
    return out


@pytest.mark.parametrize("name", builtin_names())
def test_every_builtin_scenario_runs(name):
    _assert_finite_and_repeatable(name, _shrunk_windows(name))


@pytest.mark.parametrize("allocation", ["none", "sensed"])
@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_every_controller_kind_runs(kind, allocation):
    log = _assert_finite_and_repeatable(
        "paper",
        [
            *_shrunk_windows("paper"),
            # (a fault early in a short run: exact sensors trusted from the start)
            f"controller={{kind: {kind}, allocation: {allocation}"
            + (", allocation_calibration_s: 0}" if allocation != "none" else "}"),
        ],
    )
    assert log.meta["loop"] in ("compiled", "python")
    if allocation == "sensed":
        assert (log["alloc_status"] > 0).any()  # the saturation in the window was relieved


@pytest.mark.parametrize("kind", sorted(DISTURBANCE_KINDS))
def test_every_disturbance_kind_runs(kind):
    cls = DISTURBANCE_KINDS[kind]
    assert hasattr(cls, "example"), f"{kind}: give the class an example (ClassVar)"
    entry = {"kind": kind, **cls.example}
    log = _assert_finite_and_repeatable("paper-nominal", [f"disturbances=[{_yaml_map(entry)}]"])
    if kind in ("torque_saturation", "torque_bias"):
        assert np.abs(log["dist_effect"]).max() > 0  # it acted


@pytest.mark.parametrize("kind", sorted(PLANT_KINDS))
def test_every_plant_kind_runs(kind):
    overrides = ["disturbances=[]", f"plant={{kind: {kind}}}"]
    _assert_finite_and_repeatable("paper-nominal", overrides)


def _by_hand(kind, team, ref):
    """Each kind's controller as a user builds it in Python, with no options: the class its
    package exports (ControllerClass(team, reference)); the paper's law also takes its case."""
    from coopmanip import AdaptiveController
    from coopmanip.control.base import Controller
    from coopmanip.control.registry import kind_exports

    if kind == "framework":
        return AdaptiveController(team, "a", ref)
    (cls,) = [c for c in kind_exports().values()
              if isinstance(c, type) and issubclass(c, Controller) and c.kind == kind]  # fmt: skip
    return cls(team, ref)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_a_controller_built_by_hand_is_the_law_its_default_config_builds(paper, kind):
    """One source of defaults: the Python constructor with no options and the scenario's
    default configuration give the same command and estimate rate at random states."""
    from coopmanip.control.base import ControllerInternal
    from coopmanip.control.reference import Sinusoid

    from .conftest import random_state

    ref = Sinusoid.create(np.r_[paper.spec.load_position0_m, 0, 0, 0], [0.05] * 3 + [0.1] * 3,
                          5.0, 0.0, 1.0)  # fmt: skip
    cfg = CONTROLLER_KINDS[kind]().build(paper.model, ref)
    hand = _by_hand(kind, paper.model, ref)
    assert type(hand) is type(cfg)
    rng = np.random.default_rng(90)
    for _ in range(3):
        s = random_state(paper, rng, spread=0.1)
        internal = ControllerInternal(rng.normal(size=cfg.integral_size) * 0.01,
                                      rng.normal(size=cfg.estimate_size) * 0.5)  # fmt: skip
        a, dIa, dua = cfg.evaluate(s, 1.7, internal)
        b, dIb, dub = hand.evaluate(s, 1.7, internal)
        np.testing.assert_array_equal(a.u_c, b.u_c)
        np.testing.assert_array_equal(dua, dub)
        np.testing.assert_array_equal(dIa, dIb)


@pytest.mark.parametrize("kind", sorted(CONTROLLER_KINDS))
def test_the_estimates_a_controller_declares_are_its_own(paper, kind):
    """estimate_groups (what figures and reports plot) lie inside u^, do not overlap, and are
    empty for a controller that estimates nothing (no empty panel is drawn)."""
    from coopmanip.control.reference import Sinusoid

    ref = Sinusoid.create(np.r_[paper.spec.load_position0_m, 0, 0, 0], [0.05] * 6, 5.0, 0.0, 1.0)
    for adaptive in (True, False):
        cfg = CONTROLLER_KINDS[kind]()
        if "adaptive" in type(cfg).model_fields:
            cfg = cfg.model_copy(update={"adaptive": adaptive})
        c = cfg.build(paper.model, ref)
        groups = c.estimate_groups()
        used = np.zeros(c.estimate_size, bool)
        for label, a, b in groups:
            assert 0 <= a < b <= c.estimate_size and not used[a:b].any(), label
            used[a:b] = True
        assert bool(groups) == bool(c.adaptive)


def test_figure_labels_name_arms_and_joints_from_one_and_every_law():
    from coopmanip.analysis.figures import cell_label, joint_label, run_title

    meta = {"arm_starts": [0, 6], "scenario": "paper"}
    assert joint_label(meta, 2) == "arm 1 joint 3" and joint_label(meta, 6) == "arm 2 joint 1"
    a = run_title({**meta, "controller": "framework", "case": "a", "adaptive": False})
    assert a == "paper: case A base"
    rc = run_title({**meta, "controller": "rigid_chain", "adaptive": True, "allocation": "sensed"})
    assert rc == "paper: rigid-chain adaptive + sensed"
    assert run_title({**meta, "controller": "traditional"}) == "paper: traditional"
    for v in np.logspace(-4, 4, 200):
        text = cell_label(v)
        assert len(text) <= 4, (v, text)
        assert float(text.replace("k", "e3")) == pytest.approx(v, rel=0.06, abs=6e-4)
