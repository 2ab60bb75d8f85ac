"""Joint-torque disturbances as compiled rules (numba), for the compiled loop: each row of
``rules`` is one disturbance's ``torque_rule`` (coopmanip.disturbances), held to their
``apply`` chain by tests/test_compiled.py.
"""

from __future__ import annotations

from numba import njit

# Torque rules: the joint-torque disturbances in compiled form, one row each of
# (kind, joint index k in gamma, t_start_s, t_end_s, value), applied in order.
RULE_SATURATE = 0  # tau_k <- clip(tau_k, -value, value); effect: the torque removed
RULE_BIAS = 1  # tau_k <- tau_k + value; effect: value
RULE_ZERO = 2  # tau_k <- 0 (a free joint failure); effect: the commanded torque
RULE_RECORD = 3  # tau_k unchanged (a locked joint: it acts against the brake); effect: tau_k


@njit(cache=True)
def apply_torque_rules(t, tau, rules, effect):
    """Apply the active rules (rows of ``rules``, (R, 5)) to tau (N,) in place, in order, and
    add each one's effect into ``effect`` (N,). Holds coopmanip.disturbances' ``apply`` chain
    (tested)."""
    for r in range(rules.shape[0]):
        if not (rules[r, 2] <= t < rules[r, 3]):
            continue
        kind, k, value = int(rules[r, 0]), int(rules[r, 1]), rules[r, 4]
        if kind == RULE_SATURATE:
            out = min(max(tau[k], -value), value)
            effect[k] += tau[k] - out
            tau[k] = out
        elif kind == RULE_BIAS:
            tau[k] += value
            effect[k] += value
        elif kind == RULE_ZERO:
            effect[k] += tau[k]
            tau[k] = 0.0
        else:
            effect[k] += tau[k]
