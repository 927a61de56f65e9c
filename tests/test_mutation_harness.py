"""The mutation harness (tests/mutations.py) still matches the code: each mutation's text occurs exactly once,
each family of methods has one, and applying it changes the file."""

import importlib.util
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
spec = importlib.util.spec_from_file_location("mutations", HERE / "mutations.py")
mutations = importlib.util.module_from_spec(spec)
sys.modules["mutations"] = mutations  # dataclasses look their module up
spec.loader.exec_module(mutations)


def test_one_mutation_per_family():
    families = [m.family for m in mutations.MUTATIONS]
    assert sorted(families) == sorted({"BC/DAgger", "adversarial", "IQ-Learn/P2IL", "sample-based IRL", "rank-game",
                                       "moment matching", "CSIL", "tabular"})


@pytest.mark.parametrize("mutation", mutations.MUTATIONS, ids=[m.family for m in mutations.MUTATIONS])
def test_mutation_applies_once(mutation, tmp_path):
    source = HERE.parent / mutation.path
    copy = tmp_path / mutation.path
    copy.parent.mkdir(parents=True)
    copy.write_text(source.read_text())
    mutations.apply(mutation, tmp_path)
    changed = copy.read_text()
    assert changed != source.read_text() and mutation.new in changed
