"""The README's published numbers equal the saved results they cite (coopmanip.experiments.
publish): every block renders from docs/ alone and reads as the README has it."""

from __future__ import annotations

from pathlib import Path

import pytest

from coopmanip.errors import ConfigError
from coopmanip.experiments.publish import BLOCK, RENDERERS, publish, render

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]  # the README and the manual's pages


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_published_block_equals_the_saved_results(page):
    assert publish(page, check=True) == []


def test_the_pages_publish_each_kind_of_result():
    names = [m.group(1) for p in PAGES for m in BLOCK.finditer(p.read_text())]
    kinds = {n.partition(":")[0] for n in names}
    assert kinds == set(RENDERERS), sorted(set(RENDERERS) - kinds)
    assert BLOCK.search(README.read_text())  # the front door states measured numbers too


def test_a_block_that_drifted_is_found_and_rewritten(tmp_path):
    """A number edited by hand in a block is reported by --check and restored by publish."""
    (tmp_path / "docs").symlink_to(ROOT / "docs")
    name = "targets-held:rigid-chain"
    good = render(name, ROOT / "docs")
    f = tmp_path / "R.md"
    f.write_text(f"held: <!-- published: {name} -->99 of 99<!-- /published --> claims\n")
    assert publish(f, check=True) == [name]
    assert "99 of 99" in f.read_text()  # --check writes nothing
    assert publish(f) == [name]
    assert f.read_text() == f"held: <!-- published: {name} -->{good}<!-- /published --> claims\n"
    assert publish(f, check=True) == []


def test_an_unknown_block_or_missing_results_is_an_error(tmp_path):
    with pytest.raises(ConfigError, match="published block"):
        render("no-such-block", ROOT / "docs")
    with pytest.raises(ConfigError, match="saved results"):
        render("targets:no-such-targets", ROOT / "docs")


def test_the_mathematics_the_code_cites_is_in_the_repository():
    """Every "theory §N" and "theory (label)" a docstring or test cites is a section or an
    equation label of docs/theory.md, and nothing points outside the repository (the
    specification the project began from is not shipped)."""
    import re

    theory = (ROOT / "docs" / "theory.md").read_text()
    sections = set(re.findall(r"^## §(\d+) ", theory, re.M))
    labels = set(re.findall(r"\((\d+[a-z]?)\)\s*$", theory, re.M))
    files = [*(ROOT / "src").rglob("*.py"), *(ROOT / "src").rglob("*.yaml"),
             *(ROOT / "tests").glob("*.py"), *(ROOT / "docs").glob("*.md"), README]  # fmt: skip
    cited_s, cited_l = set(), set()
    for f in files:
        text = f.read_text()
        if f.name != "test_published.py":
            assert "../shared" not in text and "SPEC" not in text, f
        for a, b in re.findall(r"theory §(\d+)(?:-§(\d+))?", text):
            cited_s |= {a, b} - {""}
        cited_l |= set(re.findall(r"theory \((\d+[a-z]?)\)", text))
    assert cited_s and cited_s <= sections, sorted(cited_s - sections)
    assert cited_l and cited_l <= labels, sorted(cited_l - labels)


def _floats(x, path=""):
    """Every float of a JSON document with its path (the claims' measured values)."""
    if isinstance(x, dict):
        for k, v in x.items():
            yield from _floats(v, f"{path}.{k}")
    elif isinstance(x, list):
        for i, v in enumerate(x):
            yield from _floats(v, f"{path}[{i}]")
    elif isinstance(x, float):
        yield path, x


def test_the_saved_reproduction_is_the_codes_today(tmp_path):
    """A fresh `coopmanip reproduce` equals docs/reproduction/claims.json to 1e-9 (relative)
    and in every verdict: a change of the code that moves a published result fails here
    until the saved reproduction is made again (docs/results.md gives its command)."""
    import json
    import subprocess
    import sys

    res = subprocess.run(
        [sys.executable, "-m", "coopmanip.cli", "reproduce", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=900,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr
    saved = json.loads((ROOT / "docs" / "reproduction" / "claims.json").read_text())
    fresh = json.loads((tmp_path / "claims.json").read_text())
    a, b = dict(_floats(saved)), dict(_floats(fresh))
    assert a.keys() == b.keys()
    diffs = [(abs(a[k] - b[k]) / max(abs(a[k]), 1e-300), k) for k in a]
    worst = max(diffs, default=(0.0, ""))
    assert worst[0] <= 1e-9, worst
    verdicts = [(c["id"], c["holds"]) for key in ("claims", "claims_with_allocation")
                for c in saved[key]]  # fmt: skip
    assert verdicts == [(c["id"], c["holds"]) for key in ("claims", "claims_with_allocation")
                        for c in fresh[key]]  # fmt: skip
