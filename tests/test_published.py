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
