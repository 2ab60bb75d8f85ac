"""The CI script reports each stage's time and stops, saying so, once past its budget."""

import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.skipif(
    not (ROOT / ".venv" / ".installed").exists() or not (ROOT / ".ci" / "run").exists(),
    reason="needs the Makefile's installed .venv (make install) in this checkout",
)
def test_ci_fails_with_a_message_past_its_budget():
    env = {**os.environ, "CI_BUDGET_S": "-1"}
    p = subprocess.run(["bash", ".ci/run"], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=300)  # fmt: skip
    assert p.returncode == 1
    assert "== ci: install took" in p.stdout
    assert "over budget" in p.stderr and "after install" in p.stderr
    assert "== ci: lint" not in p.stdout  # (stopped at the first stage past the budget)
