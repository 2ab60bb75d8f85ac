"""tools/ab.py (the speed A/B between two commits) refuses bad arguments, before any worktree
is made or (a scene no commit has) from the first child's error: exit 2 with the reason, no
traceback."""

import subprocess
import sys
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "ab.py"


@pytest.mark.parametrize(
    "args,needle",
    [
        (["HEAD", "no-such-rev-x"], "'no-such-rev-x' is not a commit"),
        (["HEAD", "HEAD", "--rounds", "0"], "--rounds must be >= 1"),
        (["HEAD", "HEAD", "--rounds", "1", "--scenes", "no-such-scene"], "no-such-scene"),
    ],
)
def test_ab_refuses_bad_arguments(args, needle):
    res = subprocess.run([sys.executable, str(TOOL), *args], capture_output=True, text=True,
                         cwd=TOOL.parents[1])  # fmt: skip
    assert res.returncode == 2, res.stderr
    assert needle in res.stderr
    assert "Traceback" not in res.stderr
