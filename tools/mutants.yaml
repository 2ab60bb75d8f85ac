# Semantic mutants (tools/mutants.py, `make mutants`): each a bug of a kind that has slipped past
# this suite before; each must be killed by the fast tests it names. Edits are exact texts of
# files under src/coopmanip (each `old` occurs exactly once); a law with a readable and a fast
# form is edited in both.
- id: rc-11b-sign
  kind: sign flip
  why: the rigid-chain law's tracking-error update (11b) flipped, both forms
  edits:
    - file: control/rigid_chain.py
      old: "du[:6] = -self.gamma_w[:6] * (g + self.sigma_w[:6] * w_hat[:6])"
      new: "du[:6] = self.gamma_w[:6] * (g - self.sigma_w[:6] * w_hat[:6])"
    - file: control/rigid_chain.py
      old: "du[k] = -gamma_w[k] * (g[k] + sigma_w[k] * w_hat[k])"
      new: "du[k] = gamma_w[k] * (g[k] - sigma_w[k] * w_hat[k])"
  tests: ["tests/test_rigid_chain.py::test_V_t_never_increases_on_the_rigid_chain"]
- id: rc-composite-sign
  kind: sign flip
  why: the composite (prediction-error) term flipped, both forms
  edits:
    - file: control/rigid_chain.py
      old: "du[:6] -= self.prediction_rate * (w_tot - w_obs)"
      new: "du[:6] += self.prediction_rate * (w_tot - w_obs)"
    - file: control/rigid_chain.py
      old: "du[k] -= k_o * (w_tot[k] - w_obs[k])"
      new: "du[k] += k_o * (w_tot[k] - w_obs[k])"
  tests: ["tests/test_rigid_chain.py::test_V_t_never_increases_on_the_rigid_chain"]
