"""Test-wide settings: property tests are derandomized, so every run (and CI) draws the same
examples and a red run can be reproduced; no example database is kept between runs.

Derandomizing fixes the seed (a digest of the test's source), but Hypothesis (>= 6.131) also mixes
in "local constants": literals it scans from every non-test module of this project found in
``sys.modules`` at the time of each draw. Which rsplan/sim modules are imported depends on which
test files are collected (and on lazy imports by tests that ran earlier), so the same test drew
different examples alone and in the full run. The pool of local constants is kept empty here; the
seed and Hypothesis's own built-in constants still decide every example.

The layers: tests/unit/ mirrors the packages (rsplan's core, model, tasks, planar, spatial, hold,
timing, planners; sim's physics, recording, campaign, cli) and runs in about a minute
(``pytest -m "not e2e"``); tests/e2e/ holds the end-to-end runs (the suites in MuJoCo, the CLI
as a user runs it, Ray clusters, the browser, the paper's reproduction, the hostile corpus),
each item marked ``e2e`` here."""
from pathlib import Path

import pytest
from hypothesis import settings
from hypothesis.internal.conjecture import providers as _providers
from hypothesis.internal.constants_ast import Constants as _Constants

settings.register_profile("rsplan", derandomize=True, database=None, print_blob=True)
settings.load_profile("rsplan")

# Private Hypothesis API (no public switch exists): HypothesisProvider._local_constants calls the
# module-level _get_local_constants(), so replacing it gives every draw the same (empty) pool.
# tests/unit/test_hypothesis_selection.py fails if this stops taking effect.
_NO_LOCAL_CONSTANTS = _Constants()
assert callable(getattr(_providers, "_get_local_constants", None)), \
    "hypothesis changed: update the local-constants pin in tests/conftest.py"
_providers._get_local_constants = lambda: _NO_LOCAL_CONSTANTS
_providers.CONSTANTS_CACHE.cache.clear()


E2E = Path(__file__).resolve().parent / "e2e"


def pytest_collection_modifyitems(config, items):
    """Every test under tests/e2e/ is marked ``e2e``."""
    for item in items:
        if E2E in Path(str(item.fspath)).resolve().parents:
            item.add_marker(pytest.mark.e2e)
