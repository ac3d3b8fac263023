"""rsplan.core.grid.sorted_unique is numpy's unique; rsplan.core.beside.Beside hands back the
result or the exception of work on another thread."""
from __future__ import annotations

import threading

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from rsplan.core.beside import Beside
from rsplan.core.grid import sorted_unique


@given(st.lists(st.floats(allow_nan=False, width=64, min_value=-1e6, max_value=1e6), max_size=60))
def test_sorted_unique_is_numpy_unique(values):
    x = np.array(values, dtype=float)
    assert np.array_equal(sorted_unique(x), np.unique(x))


def test_sorted_unique_of_repeated_grid_knots():
    pieces = [np.linspace(0.0, 20.0, 2001), np.linspace(20.0, 40.0, 2001)]
    assert np.array_equal(sorted_unique(np.concatenate(pieces)), np.unique(np.concatenate(pieces)))


def test_beside_runs_elsewhere_and_reraises():
    where = []
    job = Beside(lambda: where.append(threading.current_thread()) or 3)
    assert job.result() == 3 and where[0] is not threading.current_thread()
    bad = Beside(lambda: 1 / 0)
    try:
        bad.result()
    except ZeroDivisionError:
        pass
    else:
        raise AssertionError("the work's exception was not raised")
