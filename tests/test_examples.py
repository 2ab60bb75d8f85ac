"""The examples run alone, and the flat public API resolves every name it lists."""

import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.mark.parametrize(
    "script,arg,expect",
    [
        ("controller_in_your_loop.py", "0.3", "controller.step: median"),
        ("sweep_payload.py", "0.3", "1.50 | True"),
        ("quickstart.py", "0.3", "RMS load error:"),
    ],
)
def test_example_runs(script, arg, expect):
    res = subprocess.run(
        [sys.executable, str(EXAMPLES / script), arg], capture_output=True, text=True, timeout=300
    )
    assert res.returncode == 0, res.stderr
    assert expect in res.stdout


def test_public_api_resolves():
    import coopmanip

    for name in coopmanip.__all__:
        assert getattr(coopmanip, name) is not None, name
    with pytest.raises(AttributeError, match="no attribute"):
        coopmanip.NoSuchThing  # noqa: B018


@pytest.mark.parametrize("page", ["getting-started.md", "howto.md", "../README.md"])
def test_the_python_in_the_manual_runs(page, tmp_path):
    """Every ```python block of the page, as a reader would paste it (in a fresh folder)."""
    import re

    text = (EXAMPLES.parent / "docs" / page).read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks
    for code in blocks:
        res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                             text=True, timeout=600)  # fmt: skip
        assert res.returncode == 0, res.stderr
