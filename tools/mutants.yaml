# Semantic mutants (tools/mutants.py, `make mutants`): each a bug of a kind that has slipped past
# this suite before; each must be killed by the fast tests it names. Edits are exact texts of
# files under src/coopmanip (each `old` occurs exactly once); a law with a readable and a fast
# form is edited in both.
- id: rc-11b-sign
  kind: sign flip
  why: the rigid-chain law's tracking-error update (11b) flipped, both forms
  edits:
    - file: control/rigid_chain/controller.py
      old: "du[:6] = -self.gamma_w[:6] * (g + self.sigma_w[:6] * w_hat[:6])"
      new: "du[:6] = self.gamma_w[:6] * (g - self.sigma_w[:6] * w_hat[:6])"
    - file: control/rigid_chain/controller.py
      old: "du[k] = -gamma_w[k] * (g[k] + sigma_w[k] * w_hat[k])"
      new: "du[k] = gamma_w[k] * (g[k] - sigma_w[k] * w_hat[k])"
  tests: ["tests/test_rigid_chain.py::test_V_t_never_increases_on_the_rigid_chain"]
- id: rc-composite-sign
  kind: sign flip
  why: the composite (prediction-error) term flipped, both forms
  edits:
    - file: control/rigid_chain/controller.py
      old: "du[:6] -= self.prediction_rate * (w_tot - w_obs)"
      new: "du[:6] += self.prediction_rate * (w_tot - w_obs)"
    - file: control/rigid_chain/controller.py
      old: "du[k] -= k_o * (w_tot[k] - w_obs[k])"
      new: "du[k] += k_o * (w_tot[k] - w_obs[k])"
  tests: ["tests/test_rigid_chain.py::test_V_t_never_increases_on_the_rigid_chain"]
- id: rc-prediction-default
  kind: changed default
  why: the composite term's rate k_o 100 -> 20 1/s
  edits:
    - {file: control/rigid_chain/controller.py, old: "PREDICTION_RATE_DEFAULT = 100.0", new: "PREDICTION_RATE_DEFAULT = 20.0"}
  tests: ["tests/test_rigid_chain.py::test_the_default_composite_term_learns_a_load_wrench_in_tens_of_milliseconds"]
- id: rc-limit-hold-default
  kind: changed default
  why: the joint-stop hold turned off by default
  edits:
    - {file: control/rigid_chain/controller.py, old: "LIMIT_MARGIN_DEFAULT = 0.02", new: "LIMIT_MARGIN_DEFAULT = 0.0"}
  tests: ["tests/test_rigid_chain.py::test_the_default_holds_the_estimate_near_a_joint_stop"]
- id: rc-dead-zone-default
  kind: changed default
  why: the dead zone 1e-5 -> 1e-4 (lets a payload error through)
  edits:
    - {file: control/rigid_chain/controller.py, old: "DEAD_ZONE_DEFAULT = 1e-5", new: "DEAD_ZONE_DEFAULT = 1e-4"}
  tests: ["tests/test_rigid_chain.py::test_the_default_dead_zone_lets_little_of_a_payload_error_through"]
- id: rc-joint-bias-sign
  kind: sign flip
  why: the joint-bias estimate added to the command instead of subtracted, both forms
  edits:
    - {file: control/rigid_chain/controller.py, old: "tau = tau - tau_d  # so that", new: "tau = tau + tau_d  # so that"}
    - {file: control/rigid_chain/controller.py, old: "u[6 * n + k] -= w_hat[6 + k]", new: "u[6 * n + k] += w_hat[6 + k]"}
  tests: ["tests/test_rigid_chain.py::test_the_joint_bias_estimate_form_equals_the_readable_one"]
- id: rc-bound-projection
  kind: sign flip
  why: the estimate bound's projection stops the wrong direction, both forms
  edits:
    - {file: control/rigid_chain/controller.py, old: "(np.sign(d_est) == np.sign(est))", new: "(np.sign(d_est) != np.sign(est))"}
    - {file: control/rigid_chain/controller.py, old: "du[k] * w_hat[k] > 0:", new: "du[k] * w_hat[k] < 0:"}
  tests: ["tests/test_rigid_chain.py::test_the_joint_bias_estimate_form_equals_the_readable_one"]
- id: rc-filter-dropped
  kind: dropped term
  why: the composite term's filtered force f_f dropped from w_o, both forms
  edits:
    - {file: control/rigid_chain/controller.py, old: "return M_t @ dvf - ff, dvf", new: "return M_t @ dvf, dvf"}
    - {file: control/rigid_chain/controller.py, old: "w_obs = mv(Mt, dvf) - ff", new: "w_obs = mv(Mt, dvf)"}
  tests: ["tests/test_rigid_chain.py::test_V_t_never_increases_on_the_rigid_chain"]
- id: grasp-cross-swapped
  kind: swapped frame
  why: the grasp point's acceleration alpha x r written r x alpha, both forms
  edits:
    - {file: control/rigid_grasp.py, old: "np.cross(dv_L[3:], r)", new: "np.cross(r, dv_L[3:])"}
    - {file: control/fast.py, old: "rhs[:3] += cross3(dv[3:], ri)", new: "rhs[:3] += cross3(ri, dv[3:])"}
  tests: ["tests/test_rigid_chain.py::test_the_command_has_the_load_effect_asked_for"]
- id: grasp-dJ-dropped
  kind: dropped term
  why: the arms' dJ dgamma term dropped from the rigid-grasp torques, both forms
  edits:
    - {file: control/rigid_grasp.py, old: "rhs = a_grasp - q.dJ[6 * i : 6 * i + 6, sl] @ s.dq[sl]", new: "rhs = a_grasp"}
    - {file: control/fast.py, old: "rhs -= mv(dJ[6 * i : 6 * i + 6, a0:a1], dq[a0:a1])", new: "rhs -= 0.0 * dq[0]"}
  tests: ["tests/test_rigid_chain.py::test_the_command_has_the_load_effect_asked_for"]
- id: paper-sigma-dropped
  kind: dropped term
  why: the sigma-modification removed from the paper's update law (6), all three forms
  edits:
    - {file: control/law.py, old: "(t.Lambda_d.T @ (t.Gamma_a @ t.e) + sigma * u_hat)", new: "(t.Lambda_d.T @ (t.Gamma_a @ t.e))"}
    - {file: control/framework/kernels.py, old: "du[k] = -gamma_eff[k] * (g[k] + sigma[k] * u_hat[k])", new: "du[k] = -gamma_eff[k] * (g[k] + 0.0 * sigma[k])"}
    - {file: control/framework/kernels.py, old: "du = -gamma_eff * (g + sigma * u_hat)", new: "du = -gamma_eff * (g + 0.0 * sigma)"}
  tests: ["tests/test_lyapunov.py::test_sigma_modification_keeps_estimate_bounded"]
- id: paper-update-sign
  kind: sign flip
  why: the paper's update law (6) flipped, all three forms
  edits:
    - {file: control/law.py, old: "out: Array = -gamma_d_eff *", new: "out: Array = gamma_d_eff *"}
    - {file: control/framework/kernels.py, old: "du[k] = -gamma_eff[k] * (g[k] + sigma[k] * u_hat[k])", new: "du[k] = gamma_eff[k] * (g[k] + sigma[k] * u_hat[k])"}
    - {file: control/framework/kernels.py, old: "du = -gamma_eff * (g + sigma * u_hat)", new: "du = gamma_eff * (g + sigma * u_hat)"}
  tests: ["tests/test_lyapunov.py::test_V_A_never_increases"]
- id: saturation-window-closed
  kind: off-by-one window
  why: a disturbance window read as closed [t0, t1], both forms
  edits:
    - {file: disturbances.py, old: "return bool(d.t_start_s <= t < d.t_end_s)", new: "return bool(d.t_start_s <= t <= d.t_end_s)"}
    - {file: disturbances.py, old: "if not (self.t_start_s <= t < self.t_end_s):\n            return u, effect", new: "if not (self.t_start_s <= t <= self.t_end_s):\n            return u, effect"}
    - {file: torque_rules.py, old: "if not (rules[r, 2] <= t < rules[r, 3]):", new: "if not (rules[r, 2] <= t <= rules[r, 3]):"}
  tests: ["tests/test_disturbances.py"]
- id: saturation-one-sided
  kind: dropped term
  why: a saturation that clips positive torques only, both forms
  edits:
    - {file: disturbances.py, old: "np.clip(u.tau[k], -self.limit_nm, self.limit_nm)", new: "min(u.tau[k], self.limit_nm)"}
    - {file: torque_rules.py, old: "out = min(max(tau[k], -value), value)", new: "out = min(tau[k], value)"}
  tests: ["tests/test_disturbances.py"]
- id: bias-sign
  kind: sign flip
  why: a torque bias subtracted instead of added, both forms
  edits:
    - {file: disturbances.py, old: "out.tau[k] += self.bias_nm", new: "out.tau[k] -= self.bias_nm"}
    - {file: torque_rules.py, old: "tau[k] += value\n", new: "tau[k] -= value\n"}
  tests: ["tests/test_disturbances.py"]
- id: allocation-correction-dropped
  kind: dropped term
  why: the allocation QP's correction D z not applied
  edits:
    - {file: control/allocation/qp.py, old: "return AllocationResult(tau_c + mv(D, z), z, STATUS_CORRECTED, 0.0)", new: "return AllocationResult(tau_c, z, STATUS_CORRECTED, 0.0)"}
  tests: ["tests/test_allocation.py::test_allocation_qp_matches_a_second_solver"]
- id: allocation-capacity-ignores-sensor
  kind: dropped term
  why: the sensed capacity ignores a measured shortfall
  edits:
    - {file: control/allocation/capacity.py, old: "capacity[k] = min(delivered, limits[k])", new: "capacity[k] = limits[k]"}
  tests: ["tests/test_allocation.py::test_capacity_tightens_on_a_shortfall_and_recovers_at_its_rate"]
- id: metrics-window-shifted
  kind: off-by-one window
  why: a metrics window read as (t0, t1]
  edits:
    - {file: analysis/metrics.py, old: "mask: np.ndarray = (t >= t0) & (t < t1) if", new: "mask: np.ndarray = (t > t0) & (t <= t1) if"}
  tests: ["tests/test_closed_loop.py::test_windows_and_rms_by_hand"]
- id: metrics-rms-as-mean
  kind: changed formula
  why: RMS computed as the mean absolute value
  edits:
    - {file: analysis/metrics.py, old: "return float(np.sqrt(np.mean(v**2))) if len(v)", new: "return float(np.mean(np.abs(v))) if len(v)"}
  tests: ["tests/test_closed_loop.py::test_windows_and_rms_by_hand"]
- id: campaign-success-at-bound
  kind: off-by-one bound
  why: the campaign's success rule admits an error at the bound
  edits:
    - {file: experiments/campaign.py, old: "rms_pos_m < bound_m", new: "rms_pos_m <= bound_m"}
  tests: ["tests/test_campaign.py::test_the_success_rule_is_strictly_below_the_bound_and_not_diverged"]
- id: campaign-ci-90
  kind: changed constant
  why: the bootstrap interval's percentiles 2.5 / 97.5 -> 5 / 95
  edits:
    - {file: experiments/campaign.py, old: "np.percentile(means, 2.5)), float(np.percentile(means, 97.5))", new: "np.percentile(means, 5.0)), float(np.percentile(means, 95.0))"}
  tests: ["tests/test_campaign.py::test_the_bootstrap_interval_is_the_binomial_one"]
- id: campaign-quantile
  kind: changed constant
  why: the summary's p90 computed as p80
  edits:
    - {file: experiments/campaign.py, old: "for q in (50, 90))", new: "for q in (50, 80))"}
  tests: ["tests/test_campaign.py::test_the_summary_statistics_by_hand"]
- id: campaign-diverged-counts
  kind: dropped term
  why: a diverged campaign run left out of the quantiles instead of counted as infinite
  edits:
    - {file: experiments/campaign.py, old: "err = np.array([r[\"rms_pos_m\"] if r[\"rms_pos_m\"] is not None else np.inf for r in sel])", new: "err = np.array([r[\"rms_pos_m\"] for r in sel if r[\"rms_pos_m\"] is not None])"}
  tests: ["tests/test_campaign.py::test_the_summary_statistics_by_hand"]
- id: targets-nan-passes
  kind: dropped check
  why: a missing or NaN value in a target claim not counted (max over the finite ratios)
  edits:
    - {file: experiments/targets.py, old: "                    missing.append(name)\n", new: "                    pass\n"}
  tests: ["tests/test_targets.py::test_a_missing_or_unscorable_value_fails_the_claim_wherever_it_is"]
- id: targets-floor-ignored
  kind: dropped term
  why: the noise floor left out of the ratio's denominator
  edits:
    - {file: experiments/targets.py, old: "den = max(y, floor)", new: "den = y"}
  tests: ["tests/test_targets.py::test_absolute_bounds_and_the_noise_floor"]
- id: targets-abs-bound-ignored
  kind: dropped check
  why: a target's absolute bound not applied
  edits:
    - {file: experiments/targets.py, old: "elif limit is not None and not x <= limit:", new: "elif False:"}
  tests: ["tests/test_targets.py::test_absolute_bounds_and_the_noise_floor"]
- id: rc-constructor-default
  kind: changed default
  why: the rigid-chain constructor's default k_o differs from the scenario's (another law by hand)
  edits:
    - {file: control/rigid_chain/controller.py, old: "prediction_rate: float = PREDICTION_RATE_DEFAULT,", new: "prediction_rate: float = 0.0,"}
  tests: ["tests/test_registry.py::test_a_controller_built_by_hand_is_the_law_its_default_config_builds"]
- id: realism-offset-not-subtracted
  kind: dropped term
  why: the sensed layer learns its torque sensors' offsets but does not subtract them
  edits:
    - {file: control/allocation/capacity.py, old: "signed = sensed[k] - off[k]", new: "signed = sensed[k] + 0.0 * off[k]"}
  tests: ["tests/test_realism.py::test_no_false_detection_undisturbed_and_the_dead_joint_found_at_once"]
- id: realism-ideal-response-only
  kind: dropped term
  why: the shortfall tested against the best-fitting response alone (a lagging or delayed healthy joint cascades into false detections after a jump)
  edits:
    - {file: control/allocation/capacity.py, old: "if err[p] <= RESPONSE_CONSISTENT * err[best]:", new: "if p == best:"}
  tests: ["tests/test_realism.py::test_a_lagging_delayed_healthy_joint_is_not_taken_for_faulty_when_torque_jumps_onto_it"]
- id: realism-friction-dropped
  kind: dropped term
  why: the plant's Coulomb friction not applied
  edits:
    - {file: plant/mujoco_plant.py, old: "frictionloss=self.realism.friction_coulomb_frac * float(team.effort_limit[k]),", new: "frictionloss=0.0 * float(team.effort_limit[k]),"}
  tests: ["tests/test_realism.py::test_the_plant_carries_the_drawn_errors_and_the_controller_never_sees_them"]
- id: realism-lag-doubled
  kind: changed constant
  why: the motor's lag time constant twice what was asked
  edits:
    - {file: plant/mujoco_plant.py, old: "prm[0] = self.realism.actuator_lag_s", new: "prm[0] = 2 * self.realism.actuator_lag_s"}
  tests: ["tests/test_realism.py::test_the_motor_lags_its_command_by_the_first_order_filter"]
- id: realism-delay-not-applied
  kind: dropped term
  why: the Python loop's delay buffered but the command applied at once (the plant's FIFO)
  edits:
    - {file: plant/mujoco_plant.py, old: "ctrl[:] = self._pending.pop(0)", new: "self._pending.pop(0)"}
  tests: ["tests/test_realism.py::test_both_loops_take_the_same_draws_on_lab_arms"]
- id: realism-delay-not-applied-compiled
  kind: dropped term
  why: the compiled loop's delay ring filled but the command applied at once
  edits:
    - {file: sim/compiled.py, old: "ctrl[:N] = ring[(k + 1) % (d + 1)] if k >= d else ring[0]", new: "ctrl[:N] = tau"}
  tests: ["tests/test_realism.py::test_the_loop_delays_each_command_by_whole_periods_and_the_encoders_quantise"]
- id: realism-sensor-gain-compiled
  kind: dropped term
  why: the compiled loop's torque sensors ignore their scale error (the Python loop's do not)
  edits:
    - {file: sim/compiled.py, old: "row[o + i] = table[k, c_gain + i] * act[i] + table[k, c_add + i]", new: "row[o + i] = act[i] + table[k, c_add + i]"}
  tests: ["tests/test_realism.py::test_both_loops_take_the_same_draws_on_lab_arms"]
- id: friction-compensation-sign
  kind: flipped sign
  why: the friction compensation subtracts what it should add (both loops share the kernel)
  edits:
    - {file: control/allocation/step.py, old: "tau[k] += coulomb[k] * math.tanh(dq[k] / eps) + viscous[k] * dq[k]", new: "tau[k] -= coulomb[k] * math.tanh(dq[k] / eps) + viscous[k] * dq[k]"}
  tests: ["tests/test_realism.py::test_friction_compensation_is_the_same_in_both_loops_and_checks_its_lists"]
- id: observer-residual-sign
  kind: flipped sign
  why: the fault estimator's residual adds the sent torque's load-space effect instead of subtracting it
  edits:
    - {file: control/allocation/fault_observer.py, old: "acc -= Ap[a, k] * sent_prev[k]", new: "acc += Ap[a, k] * sent_prev[k]"}
  tests: ["tests/test_fault_observer.py::test_a_dead_joint_on_the_rigid_chain_plant_is_isolated_and_estimated"]
- id: observer-no-isolation-margin
  kind: dropped term
  why: the bank isolates whichever joint explains most, however close the next one comes
  edits:
    - {file: control/allocation/fault_observer.py, old: "    return total - second >= margin * (total - E[k])\n", new: "    return True\n"}
  tests: ["tests/test_fault_observer.py::test_a_load_wrench_or_a_payload_error_is_not_a_joint_fault"]
- id: observer-margin-on-newest-column
  kind: wrong operand
  why: the margin fits the window's summed residual by the newest sample's columns alone, not by the columns summed over the same samples
  edits:
    - {file: control/allocation/fault_observer.py, old: "                S[a, k] += cols[j, a * N + k]\n", new: "                S[a, k] = cols[(slot - 1) % W, a * N + k]\n"}
  tests: ["tests/test_fault_observer.py::test_the_summed_fit_equals_the_readable_least_squares"]
- id: observer-reversal-short
  kind: off-by-one window
  why: a bound becomes an added torque on FOLLOW_SAMPLES of reversal, not a full window (a lab arm's transient after the bound's jump is taken for a bias)
  edits:
    - {file: control/allocation/fault_observer.py, old: "    if m < W:  # a full window", new: "    if m < FOLLOW_SAMPLES:  # a full window"}
  tests: ["tests/test_fault_observer.py::test_a_reversal_shorter_than_a_window_does_not_turn_a_bound_into_an_added_torque"]
- id: observer-reversal-at-once
  kind: off-by-one window
  why: a bound becomes an added torque the first period a window's reversal is found, not W periods running (a grasp's ringing after the bound's jump is taken for a bias)
  edits:
    - {file: control/allocation/fault_observer.py, old: "    return head[REVERSAL_RUN] >= W\n", new: "    return head[REVERSAL_RUN] >= 1\n"}
  tests: ["tests/test_fault_observer.py::test_on_redundant_arms_a_dead_shoulder_is_bounded_not_taken_for_a_bias"]
- id: observer-baseline-learns-the-loud
  kind: dropped term
  why: the residual's baseline learns from every sample leaving the window, a push on the team or a loud residual too (whose end is then a step the bank finds)
  edits:
    - {file: control/allocation/fault_observer.py, old: " and head[STRUCK_BY] == NOT_STRUCK and head[LOUD] == 0.0)", new: ")"}
  tests: ["tests/test_fault_observer.py::test_the_baseline_learns_a_slow_error_and_not_a_push"]
- id: observer-surplus-as-bound
  kind: dropped rule
  why: a joint that delivers more than it is sent (a torque added) is taken as a shortfall to bound, never accommodated
  edits:
    - {file: control/allocation/fault_observer.py, old: "adds = abs(tau_k + f_hat) >= abs(tau_k)", new: "adds = False"}
  tests: ["tests/test_fault_observer.py::test_the_bank_takes_a_shortfall_at_once_and_a_surplus_after_a_window"]
- id: observer-surplus-at-once
  kind: off-by-one window
  why: a surplus is isolated the first period the bank finds it, not after W periods running (a weld's rebound is taken for a torque added)
  edits:
    - {file: control/allocation/fault_observer.py, old: "    return head[SURPLUS_RUN] >= W\n", new: "    return head[SURPLUS_RUN] >= 1\n"}
  tests: ["tests/test_fault_observer.py::test_the_bank_takes_a_shortfall_at_once_and_a_surplus_after_a_window"]
- id: observer-released-still-reported
  kind: dropped statement
  why: a hypothesis released the step it is isolated (its shortfall within the threshold, the joint at its limit) is still reported as a fault (the paper's collision's one false detection in the fused mode)
  edits:
    - {file: control/allocation/capacity.py, old: "            release(obs)\n            fault[k] = 0.0\n            return -1, False\n    return k, False\n", new: "            release(obs)\n    return k, False\n"}
  tests: ["tests/test_fault_observer.py::test_every_isolation_reported_acts_on_its_joint"]
- id: observer-reversal-held
  kind: dropped term
  why: a bounded joint that delivers the other sign than it is sent (a bias against the command larger than it) is held at its bound, never accommodated
  edits:
    - {file: control/allocation/fault_observer.py, old: "head, W, _reverses(ring, head, N, W, post, k, thr, zs, seen, n_sigma))", new: "head, W, False)"}
  tests: ["tests/test_fault_observer.py::test_a_bias_against_the_command_larger_than_it_is_cancelled_not_held"]
- id: observer-struck-ignored
  kind: dropped term
  why: a loud residual whose best hypothesis needs more than its joint's effort limit (a force on the links) strikes nothing; the bank goes on testing
  edits:
    - {file: control/allocation/fault_observer.py, old: "        return BY_FORCE  # no joint delivers that", new: "        return NOT_STRUCK  # no joint delivers that"}
  tests: ["tests/test_fault_observer.py::test_a_force_no_joint_can_deliver_strikes_the_team"]
- id: observer-unexplained-ignored
  kind: dropped term
  why: a loud residual over the whole window that no joint explains (a push within the limits) strikes nothing; the bank goes on testing and takes what follows for a joint fault
  edits:
    - {file: control/allocation/fault_observer.py, old: "onset == W and explained < EXPLAINED * energy:", new: "onset == W and explained < 0.0 * energy:"}
  tests: ["tests/test_fault_observer.py::test_a_moving_residual_no_joint_explains_strikes_the_team"]
- id: observer-steady-strikes
  kind: dropped term
  why: a steady residual no joint explains (a constant wrench, a payload error) strikes the team and is never released while it lasts, so no fault under it is found
  edits:
    - {file: control/allocation/fault_observer.py, old: "        if not steady:\n            return BY_MOTION", new: "        if True:\n            return BY_MOTION"}
    - {file: control/allocation/fault_observer.py, old: "(head[STRUCK_BY] == BY_MOTION and (steady or isolable))", new: "(head[STRUCK_BY] == BY_MOTION and isolable)"}
  tests: ["tests/test_fault_observer.py::test_a_steady_wrench_does_not_hide_a_joint_fault"]
- id: observer-struck-not-released-when-isolable
  kind: dropped term
  why: a team struck by a moving residual is released only when the residual is quiet or steady, so a fault that follows a push with no quiet between (or a dead joint's own residual at a near-zero command) is never found
  edits:
    - {file: control/allocation/fault_observer.py, old: "(head[STRUCK_BY] == BY_MOTION and (steady or isolable))", new: "(head[STRUCK_BY] == BY_MOTION and steady)"}
  tests: ["tests/test_fault_observer.py::test_a_moving_residual_no_joint_explains_strikes_the_team"]
- id: observer-no-floor
  kind: dropped term
  why: a fault of a thousandth of its joint's limit or less is reported (the mixed team's 0.03 N m at a 150 N m shoulder after the collision)
  edits:
    - {file: control/allocation/fault_observer.py, old: "    floor = max(detect, FLOOR * limits[best_k])\n", new: "    floor = detect\n"}
  tests: ["tests/test_fault_observer.py::test_a_fault_below_a_thousandth_of_its_limit_is_not_reported"]
- id: observer-struck-never-released
  kind: wrong condition
  why: a struck team is never released, so a real fault after a collision is never found
  edits:
    - {file: control/allocation/fault_observer.py, old: "    if head[QUIET] >= W:\n", new: "    if head[QUIET] >= 10 * W * W * W:\n"}
  tests: ["tests/test_fault_observer.py::test_a_force_no_joint_can_deliver_strikes_the_team"]
- id: rigid-chain-terms-no-arm-inertia
  kind: dropped term
  why: the compiled M_t leaves out A B A^T (the arms' reflected inertia)
  edits:
    - {file: model/rigid_chain.py, old: "                Mt[a, e] += acc\n", new: "                pass\n"}
  tests: ["tests/test_fault_observer.py::test_the_compiled_rigid_chain_terms_equal_the_readable_ones"]
- id: accommodation-sign
  kind: flipped sign
  why: the accommodation adds the estimated bias to the command instead of cancelling it
  edits:
    - {file: control/allocation/step.py, old: "return min(limit, max(-limit, tau - f))", new: "return min(limit, max(-limit, tau + f))"}
  tests: ["tests/test_fault_observer.py::test_a_bias_either_way_is_found_estimated_and_cancelled"]
- id: accommodation-dropped-compiled
  kind: dropped term
  why: the compiled loop's layer step finds the bias but never cancels it (the Python loop does)
  edits:
    - {file: control/allocation/capacity.py, old: "tau[kf] = accommodate(tau[kf], est[kf], limits[kf])", new: "pass"}
  tests: ["tests/test_compiled.py::test_compiled_loop_equals_python_loop"]
- id: residual-wrench-sign
  kind: sign flip
  why: the joint residual's J^T h flipped in its fast form (the wrist wrench taken as the load's on the arm)
  edits:
    - {file: control/allocation/joint_residual.py, old: "acc += JTp[i, j] * h[j]", new: "acc -= JTp[i, j] * h[j]"}
  tests: ["tests/test_joint_residual.py::test_the_fast_residual_equals_the_readable_one_through_its_filter"]
- id: residual-readable-wrench-sign
  kind: sign flip
  why: the readable residual's J^T h flipped (the form the plant test holds to the plant's fault)
  edits:
    - {file: control/allocation/joint_residual.py, old: "return B @ (np.asarray(dq) - dq_prev) / dt + b + J.T @ h - sent", new: "return B @ (np.asarray(dq) - dq_prev) / dt + b - J.T @ h - sent"}
  tests: ["tests/test_joint_residual.py::test_the_residual_is_the_plants_fault"]
- id: fused-confirm-now
  kind: changed constant
  why: the fused mode bounds a joint the first period its residual is short (before the estimator's window has seen the fault alone)
  edits:
    - {file: control/allocation/capacity.py, old: "CONFIRM = 3  #", new: "CONFIRM = 0  #"}
  tests: ["tests/test_joint_residual.py::test_a_bias_either_way_is_cancelled_from_the_command"]
- id: fused-no-excess
  kind: dropped term
  why: the fused mode's test of a joint delivering more than expected (a bias along the command) removed
  edits:
    - {file: control/allocation/capacity.py, old: "along = hold[j] == 0.0 and d_raw * e > 0", new: "along = False and d_raw * e > 0"}
  tests: ["tests/test_joint_residual.py::test_the_residual_alone_finds_a_bias_along_the_command"]
- id: fused-residual-track
  kind: changed default
  why: the residual's offset tracked as slowly as a torque sensor's drift (5 s)
  edits:
    - {file: control/allocation/capacity.py, old: "RESIDUAL_TRACK_S = 0.2  #", new: "RESIDUAL_TRACK_S = 5.0  #"}
  tests: ["tests/test_joint_residual.py::test_on_lab_arms_the_residual_raises_no_false_alarm", "tests/test_joint_residual.py::test_on_lab_arms_a_dead_joint_is_found_by_the_residual", "tests/test_joint_residual.py::test_on_lab_arms_a_rate_reversal_is_no_fault"]
- id: fused-no-confirm
  kind: dropped rule
  why: the fused mode never uses the residual's own bound (the estimator alone, as observed)
  edits:
    - {file: control/allocation/capacity.py, old: "            capacity[j] = min(cap_o[j], cap_s[j])\n            fault[j] = r_j", new: "            capacity[j] = cap_o[j]\n            fault[j] = r_j"}
  tests: ["tests/test_joint_residual.py::test_on_lab_arms_a_dead_joint_is_found_by_the_residual"]
- id: fused-confirmed-in-the-transient
  kind: dropped rule
  why: the fused residual's test confirms another joint of the isolated joint's arm in the transient of its bound (the trio's arm 3 fourth joint, 2 periods after the shoulder's bound)
  edits:
    - {file: control/allocation/capacity.py, old: "                and not (k >= 0 and k // 6 == j // 6\n", new: "                and not (False and k // 6 == j // 6\n"}
  tests: ["tests/test_joint_residual.py::test_two_alike_columns_of_an_arm_give_one_detection_on_the_right_joint"]
- id: fused-veto-inverted
  kind: wrong test
  why: the contradiction looks at the isolated joint's own sign of shortfall the wrong way (a joint short of what it is expected to taken as delivering it)
  edits:
    - {file: control/allocation/capacity.py, old: "    if abs(sent_prev[k] + raw[k] - off[k] - expected[k]) > band[k]:\n        return False\n", new: "    if abs(sent_prev[k] + raw[k] - off[k] - expected[k]) <= band[k]:\n        return False\n"}
  tests: ["tests/test_joint_residual.py::test_contradicts_by_hand"]
- id: fused-no-flipped
  kind: dropped term
  why: the fused mode's test of a joint delivering the other sign than its command (a bias larger than the command) removed
  edits:
    - {file: control/allocation/capacity.py, old: "flipped = d_raw * e < 0 and abs(d_raw) > thr", new: "flipped = False"}
  tests: ["tests/test_joint_residual.py::test_a_bias_larger_than_the_command_is_cancelled_too"]
- id: fused-no-friction-allowance
  kind: dropped term
  why: the fused residual's test without the friction allowance (a lab arm's Coulomb friction at a rate reversal taken for a fault)
  edits:
    - {file: control/allocation/capacity.py, old: "a = 2.0 * frac * limits[j]", new: "a = 0.0 * frac * limits[j]"}
  tests: ["tests/test_joint_residual.py::test_on_lab_arms_a_rate_reversal_is_no_fault"]
- id: fused-allowance-no-decay
  kind: dropped term
  why: the friction allowance kept at 2F while the joint slides (the offset's tracking not followed)
  edits:
    - {file: control/allocation/capacity.py, old: "allow[j] = a * math.exp(-slid[j] / RESIDUAL_TRACK_S)", new: "allow[j] = a"}
  tests: ["tests/test_joint_residual.py::test_the_friction_allowance_is_twice_the_coulomb_bound_while_stuck_then_decays"]
- id: fused-friction-not-learned
  kind: dropped rule
  why: the friction allowance never learned (the prior's 2F kept on arms without friction)
  edits:
    - {file: control/allocation/capacity.py, old: "learned[j] = max(learned[j], FRICTION_LEARN_MARGIN * peak[j])", new: "learned[j] = -1.0"}
  tests: ["tests/test_joint_residual.py::test_on_exact_arms_the_learned_allowance_keeps_a_bias_at_a_reversal_on_its_joint"]
- id: fused-struck-ignored
  kind: dropped rule
  why: an arm whose joints leave their bands together (a collision) is never taken as struck
  edits:
    - {file: control/allocation/capacity.py, old: "if (out >= 2 and free and not isolated) or (out > 0 and was):", new: "if False:"}
  tests: ["tests/test_joint_residual.py::test_the_collision_is_no_joint_fault"]
- id: fused-struck-while-busy
  kind: dropped rule
  why: an arm with a bounded joint can be taken as struck (its neighbours' deviations after the bound)
  edits:
    - {file: control/allocation/capacity.py, old: "            if busy[j]:\n                free = False", new: "            if busy[j]:\n                free = True"}
  tests: ["tests/test_joint_residual.py::test_on_lab_arms_a_joint_dead_while_it_sticks_is_still_found", "tests/test_joint_residual.py::test_an_arm_is_struck_when_two_of_its_joints_leave_their_bands_unexplained"]
- id: fused-struck-explained
  kind: dropped term
  why: two joints outside their bands strike the arm even when one of them explains it
  edits:
    - {file: control/allocation/capacity.py, old: "if (out >= 2 and free and not isolated)", new: "if (out >= 2 and free)"}
  tests: ["tests/test_joint_residual.py::test_an_arm_is_struck_when_two_of_its_joints_leave_their_bands_unexplained"]
- id: posture-dropped
  kind: dropped term
  why: the null-space posture task of redundant arms turned off (gains 0)
  edits:
    - {file: control/gains.py, old: "POSTURE_KP_PER_S2 = 25.0", new: "POSTURE_KP_PER_S2 = 0.0"}
    - {file: control/gains.py, old: "POSTURE_KD_PER_S = 10.0", new: "POSTURE_KD_PER_S = 0.0"}
  tests: ["tests/test_redundant.py::test_the_posture_task_is_a_null_space_torque"]
- id: posture-not-projected
  kind: dropped term
  why: the posture task's acceleration not projected into the null space (it then moves the load), both forms
  edits:
    - {file: control/rigid_grasp.py, old: "ddq = np.asarray(Jbar @ rhs + d0 - Jbar @ (Ji @ d0), dtype=np.float64)", new: "ddq = np.asarray(Jbar @ rhs + d0, dtype=np.float64)"}
    - {file: control/fast.py, old: "            ddq += d0 - mv(Jbar, Jd0)", new: "            ddq += d0"}
  tests: ["tests/test_redundant.py::test_the_posture_task_is_a_null_space_torque", "tests/test_redundant.py::test_the_posture_task_holds_the_self_motion"]
- id: augmented-min-norm
  kind: swapped operator
  why: the minimum-norm pseudo-inverse in place of the dynamically consistent inverse (B dropped) in (14a), both forms
  edits:
    - {file: model/rigid_chain.py, old: "    BiJt = np.linalg.solve(Bi, Ji.T)", new: "    BiJt = Ji.T.copy()"}
    - {file: linalg.py, old: "    L = cholesky(Bi)\n", new: "    L = cholesky(np.eye(m))\n"}
  tests: ["tests/test_redundant.py::test_the_augmented_object_on_redundant_arms"]
- id: null-space-cost-zero
  kind: changed default
  why: null-space torques at the internal wrenches' cost in the allocation QP
  edits:
    - {file: control/allocation/qp.py, old: "NULL_SPACE_COST = 1000.0", new: "NULL_SPACE_COST = 0.0"}
  tests: ["tests/test_redundant.py::test_a_dead_panda_joint_is_relieved_by_internal_wrenches_first"]
- id: null-space-basis-wrong
  kind: dropped term
  why: the allocation's null-space columns taken from the identity instead of N^T (they then move the load)
  edits:
    - {file: control/allocation/qp.py, old: "        Nr = np.eye(m) - mm(Jbar, np.ascontiguousarray(Ji))", new: "        Nr = np.eye(m) + 0.0 * mm(Jbar, np.ascontiguousarray(Ji))"}
  tests: ["tests/test_redundant.py::test_the_allocation_map_spans_both_freedoms"]
- id: redundant-plant-wrench-sign
  kind: sign flip
  why: the redundant rigid-chain plant's grasp wrench with the acceleration term's sign flipped
  edits:
    - {file: plant/rigid_chain_plant.py, old: "            h = Jbar.T @ free - Lam @ a", new: "            h = Jbar.T @ free + Lam @ a"}
  tests: ["tests/test_redundant.py::test_the_redundant_rigid_chain_plant_keeps_its_constraints"]
- id: locked-joint-counted
  kind: dropped rule
  why: gripper joints off the grasp chain left movable (the Panda's fingers then stop the build)
  edits:
    - {file: model/arms.py, old: "        if joint.get(\"type\") in _MOVABLE and joint.get(\"name\") not in chain:\n            _lock(joint)", new: "        if False:\n            _lock(joint)"}
  tests: ["tests/test_redundant.py::test_builtin_arms_have_the_joints_of_their_grasp_chain"]
- id: compiled-allocation-correction-dropped
  kind: dropped term
  why: the compiled loop's allocation step sends tau_c without the QP's correction D z
  edits:
    - {file: sim/compiled.py, old: "    tau = scratch[:N] + matvec(D, z)\n", new: "    tau = scratch[:N] + 0.0 * matvec(D, z)\n"}
  tests: ["tests/test_compiled.py::test_compiled_loop_equals_python_loop[rigid-chain-matched-joint-bias-two-stage-sensed]"]
- id: compiled-internal-wrench-moment-dropped
  kind: dropped term
  why: the logged internal wrench N_G z without the moment of arm j's force about arm 1's grasp
  edits:
    - {file: model/rigid_chain.py, old: "            out[3 + a] -= m[a] + dxf[a]\n", new: "            out[3 + a] -= m[a]\n"}
  tests: ["tests/test_allocation.py::test_the_compiled_internal_wrench_is_n_g_z"]
- id: feasibility-dynamics-dropped
  kind: dropped term
  why: the LP's required wrench without the load's acceleration (M_t dv_r), the bias alone
  edits:
    - {file: analysis/feasibility.py, old: "    return rc.A, rc.M_t @ dv + rc.b_t\n", new: "    return rc.A, 0.0 * dv + rc.b_t\n"}
  tests: ["tests/test_feasibility.py::test_the_required_wrench_is_what_the_plant_delivers"]
- id: feasibility-dead-joint-free
  kind: dropped rule
  why: the LP lets the dead joint deliver torque (every fault then looks survivable)
  edits:
    - {file: analysis/feasibility.py, old: "        bounds[dead] = (0.0, 0.0)\n", new: "        bounds[dead] = (None, None)\n"}
  tests: ["tests/test_feasibility.py::test_the_lp_verdict_is_the_allocation_qps"]
- id: kernel-rebinding-accepted
  kind: dropped rule
  why: a parameter record already bound to one law's kernel is silently bound to another (the loop would then run whichever kernel was bound first)
  edits:
    - {file: control/compiled_law.py, old: "    if bound is not kernel:\n", new: "    if False:\n"}
  tests: ["tests/test_compiled.py::test_the_loop_runs_the_kernel_its_controller_hands_it"]
- id: unbound-record-runs-a-kernel
  kind: dropped rule
  why: a record bound to no kernel compiles to the first kernel bound (the old silent fall-through, by type instead of by code)
  edits:
    - {file: control/compiled_law.py, old: "    kernel = _KERNELS.get(getattr(P, \"instance_class\", type(None)))\n", new: "    kernel = _KERNELS.get(getattr(P, \"instance_class\", type(None))) or next(iter(_KERNELS.values()))\n"}
  tests: ["tests/test_compiled.py::test_the_loop_runs_the_kernel_its_controller_hands_it"]
- id: pd-damping-sign
  kind: sign
  why: the joint-space PD's compiled form damps with the wrong sign (its readable form right)
  edits:
    - {file: control/pd/kernel.py, old: "P.kd[a + j] * (dq_r[j] - dq[a + j])", new: "P.kd[a + j] * (dq[a + j] - dq_r[j])"}
  tests: ["tests/test_compiled_laws.py::test_every_compiled_law_equals_its_controller"]
- id: warm-qp-stale-problem
  kind: dropped term
  why: the warm-started allocation QP updates its bounds but keeps the first step's cost and columns
  edits:
    - {file: control/allocation/qp.py, old: "self._model.update(H=H, f=f, A=D, bupper=upper, blower=lower)", new: "self._model.update(f=f, bupper=upper, blower=lower)"}
  tests: ["tests/test_allocation.py::test_the_warm_qp_solves_what_a_cold_solve_does"]
- id: effect-delay-from-onset
  kind: wrong origin
  why: the detection delay from the fault's first effect counted from the window's start instead
  edits:
    - {file: analysis/metrics.py, old: "out[\"detection_delay_effect_s\"] = float(inside[0][\"t_s\"] - t[acts[0]])", new: "out[\"detection_delay_effect_s\"] = float(inside[0][\"t_s\"] - t0)"}
  tests: ["tests/test_fault_observer.py::test_the_diagnosis_scores_detections_against_the_fault"]
- id: rc-reused-inverse-wrong-arm
  kind: wrong index
  why: M_t of the rigid-chain law's fast form takes every redundant arm's X_i from the first arm's consistent inverse
  edits:
    - {file: control/rigid_chain/controller.py, old: "X = mm(Jbars[a0:a1], GiT)", new: "X = mm(Jbars[: a1 - a0], GiT)"}
  tests: ["tests/test_rigid_chain.py::test_the_command_has_the_load_effect_asked_for"]
- id: agents-split-drops-s
  kind: omitted term
  why: case A split by arm forgets the exchanged s = sum_j G_j d^_j in its grasp wrench and torque
  edits:
    - {file: agents/partition.py, old: "h = Gp_i @ (load - (s if self.exchanges else np.zeros(6)))", new: "h = Gp_i @ load"}
  tests: ["tests/test_agents.py::test_case_a_split_by_arm_equals_the_centralized_law"]
- id: agents-split-update-sign
  kind: sign flip
  why: the split update law's grasp-point term of dd^_i/dt flipped (the transpose of Lambda_d's -J_p B^-1 J^T)
  edits:
    - {file: agents/partition.py, old: "- J_i @ Binv_Jpt_zp", new: "+ J_i @ Binv_Jpt_zp"}
  tests: ["tests/test_agents.py::test_case_a_split_by_arm_equals_the_centralized_law"]
- id: agents-guard-any-run
  kind: missing check
  why: the message guard reads a message of another run as data
  edits:
    - {file: agents/messages.py, old: "if rid is not None and got_rid != rid", new: "if False and got_rid != rid"}
  tests: ["tests/test_agents.py::test_messages_round_trip_and_guard"]
- id: agents-loss-rate-inverted
  kind: inverted comparison
  why: a message is lost with probability 1 - p instead of p
  edits:
    - {file: agents/setup.py, old: "return bool(rng.random() < settings.loss)", new: "return bool(rng.random() >= settings.loss)"}
  tests: ["tests/test_agents.py::test_losses_are_seeded_order_free_and_at_their_rate"]
- id: saved-bool-taken-for-number
  kind: missing check
  why: a saved file's true/false is read as a number (JSON's true is Python's 1)
  edits:
    - {file: saved.py, old: "        return bool in types\n", new: "        return True\n"}
  tests: ["tests/test_saved_files.py::test_check_shape_names_the_entry_and_refuses_a_bool_for_a_number"]
- id: runlog-rows-unchecked
  kind: missing check
  why: a log whose series have other numbers of rows than its time is read as whole
  edits:
    - {file: runlog.py, old: "if v.ndim == 0 or v.shape[0] != len(t):", new: "if v.ndim == 0:"}
  tests: ["tests/test_saved_files.py::test_a_log_whose_series_disagree_is_refused"]
- id: stall-share-inverted
  kind: inverted comparison
  why: a load that follows its reference is taken for a stalled plant and a frozen one is scored
  edits:
    - {file: experiments/job.py, old: "load < STALL_SHARE * ref", new: "load > STALL_SHARE * ref"}
  tests: ["tests/test_options_apply.py::test_a_plant_that_does_not_follow_a_moving_reference_is_stalled"]
- id: campaign-seed-overwritten
  kind: wrong value
  why: a campaign draw's arms seed overwrites the user's plant.model_error_seed instead of adding to it
  edits:
    - {file: experiments/campaign.py, old: "{sc0.plant.model_error_seed + d['draw']}", new: "{d['draw']}"}
  tests: ["tests/test_options_apply.py::test_a_campaign_draw_runs_on_the_users_arms_seed_plus_its_index"]
- id: allocation-setting-applies-anywhere
  kind: missing check
  why: an allocation setting under a mode that does not read it is ignored without a word
  edits:
    - {file: control/allocation/settings.py, old: "if self.allocation not in modes and", new: "if False and"}
  tests: ["tests/test_options_apply.py::test_an_allocation_setting_under_a_mode_that_does_not_read_it_is_refused"]
- id: overrides-unordered
  kind: wrong order
  why: a block's kind applied after the options given beside it clears them without a word
  edits:
    - {file: scenario/schema.py, old: "for o in ordered_overrides(overrides):", new: "for o in overrides:"}
  tests: ["tests/test_options_apply.py::test_a_block_kind_is_applied_before_the_options_given_beside_it"]
- id: agents-resend-only-while-waiting
  kind: missing case
  why: an agent that has sent its command stops resending its state, which a peer that lost it waits for
  edits:
    - {file: agents/runtime.py, old: "            if recent and not handed_over:\n", new: "            if k in own and recent and not handed_over:\n"}
  tests: ["tests/test_agents.py::test_a_state_lost_before_the_peer_subscribed_is_sent_again"]
- id: observer-strike-limit-tenfold
  kind: changed threshold
  why: the strike rule's force test needs ten times the joint's effort limit (a threshold moved tenfold passed every fault test before its piece had a test of its own)
  edits:
    - {file: control/allocation/fault_observer.py, old: "    if loud and abs(delivered) > limit + thr:", new: "    if loud and abs(delivered) > 10.0 * limit + thr:"}
  tests: ["tests/test_fault_observer.py::test_the_strike_rule_at_its_thresholds"]
- id: observer-explained-tenfold
  kind: changed threshold
  why: the share of the window's energy below which a moving residual strikes the team, 0.5 -> 0.05
  edits:
    - {file: control/allocation/fault_observer.py, old: "EXPLAINED = 0.5  #", new: "EXPLAINED = 0.05  #"}
  tests: ["tests/test_fault_observer.py::test_the_strike_rule_at_its_thresholds"]
- id: observer-steady-tenfold
  kind: changed threshold
  why: the steady residual's spread bound 6 -> 60 (W n_sigma^2 s_1^2)
  edits:
    - {file: control/allocation/fault_observer.py, old: "STEADY = 6.0  #", new: "STEADY = 60.0  #"}
  tests: ["tests/test_fault_observer.py::test_a_steady_residual_at_its_threshold"]
- id: diagnosis-window-before-onset
  kind: moved window edge
  why: a detection up to 20 ms before the fault's onset counts as its detection (and as no false alarm)
  edits:
    - {file: analysis/metrics.py, old: "inside = [d for d in detections if t0 <= d[\"t_s\"] < t1]", new: "inside = [d for d in detections if t0 - 0.02 <= d[\"t_s\"] < t1]"}
    - {file: analysis/metrics.py, old: "return t0 <= d[\"t_s\"] < t1 + FALSE_ALARM_GRACE_S", new: "return t0 - 0.02 <= d[\"t_s\"] < t1 + FALSE_ALARM_GRACE_S"}
  tests: ["tests/test_fault_observer.py::test_the_diagnosis_window_edges"]
- id: observer-bounded-tenfold-down
  kind: changed threshold
  why: the slope of delivered on sent below which an accommodated joint is bounded again, 0.5 -> 0.05 (a joint delivering a quarter of its command's swing stays accommodated)
  edits:
    - {file: control/allocation/fault_observer.py, old: "BOUNDED = 0.5  #", new: "BOUNDED = 0.05  #"}
  tests: ["tests/test_fault_observer.py::test_every_transition_of_the_estimator_is_in_its_table_and_each_is_taken"]
- id: observer-bounded-tenfold-up
  kind: changed threshold
  why: the same slope 0.5 -> 5 (an accommodated joint that follows its command is bounded again)
  edits:
    - {file: control/allocation/fault_observer.py, old: "BOUNDED = 0.5  #", new: "BOUNDED = 5.0  #"}
  tests: ["tests/test_fault_observer.py::test_every_transition_of_the_estimator_is_in_its_table_and_each_is_taken"]
- id: observer-keeps-offset-ignored
  kind: dropped term
  why: a bound whose fault keeps its offset as the command moves (a bias against the command) is never taken for an added torque
  edits:
    - {file: control/allocation/fault_observer.py, old: "keeps = post <= W and _keeps_offset(", new: "keeps = False and _keeps_offset("}
  tests: ["tests/test_fault_observer.py::test_every_transition_of_the_estimator_is_in_its_table_and_each_is_taken"]
- id: fused-residual-settle-tenfold
  kind: changed threshold
  why: the fused residual's findings count only after 50 time constants 1/K, not 5 (an added torque it should cancel is left)
  edits:
    - {file: control/allocation/capacity.py, old: "RESIDUAL_SETTLE = 5.0  #", new: "RESIDUAL_SETTLE = 50.0  #"}
  tests: ["tests/test_joint_residual.py::test_the_residual_alone_finds_a_bias_along_the_command"]
- id: kernel-pack-never-seeds
  kind: dropped step
  why: a wheel's kernel pack is never copied into an empty cache (a fresh install's first run compiles every kernel again)
  edits:
    - {file: kernelcache.py, old: "    if pack is None or where.exists():", new: "    if True or pack is None or where.exists():"}
  tests: ["tests/test_codehash.py::test_a_shipped_pack_is_loaded_not_compiled_and_never_serves_other_sources"]
- id: compile-lock-never-taken
  kind: dropped step
  why: processes that need one kernel at once each compile it (a cold agents run or campaign compiles everything once per process, on the same cores)
  edits:
    - {file: kernelcache.py, old: "    _lock_compiles(ClosureLocator)\n", new: "\n"}
  tests: ["tests/test_codehash.py::test_processes_that_need_one_kernel_at_once_compile_it_once"]
- id: kernel-index-unlocked
  kind: dropped step
  why: two processes saving two signatures of one kernel at once each rewrite its index from the same read (one entry lost, or naming the other's code)
  edits:
    - {file: kernelcache.py, old: "    setattr(Cache, \"save_overload\", save_overload)  # noqa: B010\n", new: "\n"}
  tests: ["tests/test_codehash.py::test_two_signatures_saved_at_once_keep_their_own_entries"]
