"""A property test draws the same examples whichever test files are collected with it.

Collecting more test files imports more rsplan/sim modules, and Hypothesis would mix the
literals of every imported project module into its draws (see tests/conftest.py). Here a small
derandomized property is run, a new project-like module full of in-range literals is imported,
and the property is run again: it must see exactly the same examples, none of them the new
literals."""
from __future__ import annotations

import importlib
import sys

from hypothesis import given, settings
from hypothesis import strategies as st

PROBE = "rsplan_probe_constants"
LITERALS = (0.123456789, -2.718281828, 0.987654321, 1.4142135, -0.577215664)


def test_examples_do_not_depend_on_the_imported_modules(tmp_path, monkeypatch):
    seen = []

    @settings(max_examples=50, deadline=None)  # derandomized by the conftest profile
    @given(st.lists(st.floats(-3.0, 3.0), min_size=4, max_size=4))
    def prop(xs):
        seen.append(tuple(xs))

    prop()
    before, seen[:] = list(seen), []
    assert len(before) == 50
    (tmp_path / f"{PROBE}.py").write_text("".join(f"C{i} = {v!r}\n" for i, v in enumerate(LITERALS)))
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, PROBE, raising=False)
    importlib.import_module(PROBE)
    try:
        prop()
    finally:
        sys.modules.pop(PROBE, None)
    assert seen == before
    assert not set(LITERALS) & {x for xs in seen for x in xs}
