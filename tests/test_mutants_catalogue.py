"""The mutant catalogue (tools/mutants.yaml, `make mutants`) against the code as it is: every
edit's old text occurs exactly once in its file and every test it names exists, so that a
change to the code that a mutant edits is caught by `make test` in seconds, not by the mutant
run's check at the end of CI (a refactor of allocation_map once left a mutant's text stale)."""

from __future__ import annotations

import ast
import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _mutants_module():
    spec = importlib.util.spec_from_file_location(
        "coopmanip_mutants", ROOT / "tools" / "mutants.py"
    )
    assert spec is not None and spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # (dataclasses look their module up)
    spec.loader.exec_module(mod)
    return mod


MUTANTS = _mutants_module()
CATALOGUE = MUTANTS.load()


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}


@pytest.mark.parametrize("m", CATALOGUE, ids=[m.id for m in CATALOGUE])
def test_every_mutant_applies_to_the_code_and_names_real_tests(m):
    MUTANTS.apply(m, ROOT / "src", dry_run=True)  # ValueError: a stale or ambiguous text
    assert m.tests, m.id
    for node in m.tests:
        file, _, name = node.partition("::")
        path = ROOT / file
        assert path.is_file(), (m.id, file)
        if name:
            assert name.split("[")[0] in _test_names(path), (m.id, node)


def test_the_catalogue_checks_bite():
    """A text that is not in the code is refused (the check above can fail)."""
    bad = MUTANTS.Mutant(
        "x", "k", "w", [{"file": "control/allocation/qp.py", "old": "no such text", "new": "y"}],
        ["tests/test_redundant.py"],
    )  # fmt: skip
    with pytest.raises(ValueError, match="occurs 0 times"):
        MUTANTS.apply(bad, ROOT / "src", dry_run=True)
