"""The joint-torque disturbances mean what their docstrings say, in both forms (``apply`` and
the compiled rule): half-open windows [t_start_s, t_end_s) on the control clock, a saturation
clips both signs, a bias adds its sign, a free joint sends nothing. tests/test_compiled.py
holds the two forms equal; these hold each to the definition, so that a bug written into both
cannot pass."""

from __future__ import annotations

import numpy as np
import pytest

from coopmanip.disturbances import JointFailure, TorqueBias, TorqueSaturation
from coopmanip.plant.base import PlantInput
from coopmanip.torque_rules import apply_torque_rules

DT = 0.001  # the control period the windows are read on (t = k * DT)


def _both(d, team, t, tau):
    """(tau applied, effect) by apply and by the compiled rule."""
    u, eff = d.apply(t, PlantInput(tau.copy()), team)
    tau_k, eff_k = tau.copy(), np.zeros(team.N)
    apply_torque_rules(t, tau_k, np.array([d.torque_rule(team)], float), eff_k)
    return [(u.tau, eff), (tau_k, eff_k)]


@pytest.mark.parametrize(
    "d",
    [
        TorqueSaturation(arm=0, joint=2, limit_nm=1.0, t_start_s=0.004, t_end_s=0.006),
        TorqueBias(arm=0, joint=2, bias_nm=0.5, t_start_s=0.004, t_end_s=0.006),
        JointFailure(arm=0, joint=2, mode="free", t_start_s=0.004, t_end_s=0.006),
    ],
    ids=lambda d: d.kind,
)
def test_a_window_is_half_open_on_the_control_clock(paper, d):
    """[4, 6) ms at 1 kHz: steps 4 and 5 are disturbed, steps 3 and 6 are not."""
    tau = np.full(paper.model.N, 3.0)
    for k in range(2, 9):
        for applied, effect in _both(d, paper.model, k * DT, tau):
            assert (np.abs(effect).max() > 0) == (4 <= k < 6), (d.kind, k)
            assert (applied[2] != 3.0) == (4 <= k < 6)


def test_a_saturation_clips_both_signs_and_reports_what_it_removed(paper):
    tm = paper.model
    d = TorqueSaturation(arm=1, joint=1, limit_nm=2.0, t_start_s=0.0, t_end_s=1.0)
    k = tm.arm_slices[1].start + 1
    for sent, kept in ((5.0, 2.0), (-5.0, -2.0), (1.5, 1.5), (-0.5, -0.5)):
        tau = np.zeros(tm.N)
        tau[k] = sent
        for applied, effect in _both(d, tm, 0.5, tau):
            assert applied[k] == kept and effect[k] == pytest.approx(sent - kept)
            assert np.count_nonzero(applied) == 1


def test_a_bias_adds_its_signed_value_and_a_free_joint_sends_nothing(paper):
    tm = paper.model
    tau = np.linspace(-3.0, 3.0, tm.N)
    k = tm.arm_slices[1].start + 4
    for bias in (0.7, -1.2):
        d = TorqueBias(arm=1, joint=4, bias_nm=bias, t_start_s=0.0, t_end_s=1.0)
        for applied, effect in _both(d, tm, 0.2, tau):
            want = tau.copy()
            want[k] += bias
            np.testing.assert_array_equal(applied, want)
            assert effect[k] == bias
    d = JointFailure(arm=1, joint=4, mode="free", t_start_s=0.0, t_end_s=1.0)
    for applied, effect in _both(d, tm, 0.2, tau):
        assert applied[k] == 0.0 and effect[k] == tau[k]
        np.testing.assert_array_equal(np.delete(applied, k), np.delete(tau, k))
