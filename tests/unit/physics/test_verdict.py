"""sim.physics.verdict: the paper run passes; every limit can fail, and says by how much.

The figures judged come from real runs (the paper run, a run with an external base torque); the
limits are changed around them.
"""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from rsplan.tasks.planar import SimSpec
from sim.physics.execute import simulate
from sim.physics.measure import measure
from sim.physics.verdict import FAIL, PASS, UNREALIZABLE, Tolerances, judge, precheck
from sim_helpers import paper_plan, paper_run

DEG = math.pi / 180.0


def _with_limits(p, lo_deg, hi_deg):
    """The same plan (same path and trajectory) judged under other limits; the practical range
    is the limits here (the start's range [-47, 149] deg and the goal's full circle contain them)."""
    lim = (lo_deg * DEG, hi_deg * DEG)
    return dataclasses.replace(p, task=dataclasses.replace(p.task, limits=lim), practical=lim)


def test_paper_run_passes_under_the_paper_limits():
    p = paper_plan()
    assert precheck(p) is None
    v = judge(p, measure(paper_run()))
    assert v.status == PASS and v.failures == ()
    assert all(c.ok for c in v.checks)
    assert [c.figure for c in v.checks] == [
        "measured base attitude min", "measured base attitude max", "linear momentum max", "angular momentum max",
        "end-effector position error max", "end-effector attitude error max"]


def test_default_tolerances_are_the_task_defaults():
    assert Tolerances.from_spec(SimSpec()) == Tolerances()


def test_measured_attitude_tighter_than_its_drift_fails_and_says_by_how_much():
    p = paper_plan()
    m = measure(paper_run())
    tight = _with_limits(p, -1.0, 20.0)
    v = judge(tight, m)
    assert v.status == FAIL
    assert len(v.failures) == 1
    line = v.failures[0]
    assert line.startswith("measured base attitude min")
    assert "allowed deflection [-1.0000, 20.0000] deg" in line
    by = float(re.search(r"by ([0-9.]+) deg", line).group(1))
    assert by == pytest.approx(-1.0 - math.degrees(m.base_attitude_min), abs=1e-4)
    assert by > 1.0  # the measured drift is about -2.1 deg


def test_both_ends_can_fail():
    v = judge(_with_limits(paper_plan(), -1.0, 0.1), measure(paper_run()))
    assert [f.split(" deg")[0].rsplit(" ", 1)[0] for f in v.failures] == [
        "measured base attitude min", "measured base attitude max"]


def test_practical_range_tighter_than_the_limits_is_named():
    p = paper_plan()
    tight = dataclasses.replace(p, practical=(-1.5 * DEG, 20 * DEG))
    v = judge(tight, measure(paper_run()))
    assert v.status == FAIL
    assert "practical range [-1.5000, 20.0000] deg" in v.failures[0]


def test_predicted_attitude_outside_the_limits_fails_before_simulation():
    p = _with_limits(paper_plan(), -1.0, 20.0)
    v = precheck(p)
    assert v is not None and v.status == FAIL and not v.simulated
    assert len(v.failures) == 1 and v.failures[0].startswith("predicted base attitude min")
    by = float(re.search(r"by ([0-9.]+) deg", v.failures[0]).group(1))
    assert by == pytest.approx(-1.0 - math.degrees(p.trajectory.psi0.min()), abs=1e-4)


def test_unrealizable_plan_is_reported_as_such():
    p = dataclasses.replace(paper_plan(), realizable=False, reason="goal outside MRS", trajectory=None)
    v = precheck(p)
    assert v.status == UNREALIZABLE and "goal outside MRS" in v.failures[0]


def test_momentum_check_fails_when_the_base_is_pushed():
    p = paper_plan()
    r = simulate(p, base_disturbance_nm=1e-3)
    v = judge(p, measure(r))
    assert v.status == FAIL
    ang = [f for f in v.failures if f.startswith("angular momentum max")]
    assert len(ang) == 1 and "exceeds its tolerance 1e-06 kg m^2/s" in ang[0]
    assert not any(f.startswith("linear momentum") for f in v.failures)


@pytest.mark.parametrize("field, tol_field, figure", [
    ("linear_momentum_max", "linear_momentum", "linear momentum max"),
    ("ee_position_error_max", "ee_position_m", "end-effector position error max"),
    ("ee_attitude_error_max", "ee_attitude", "end-effector attitude error max"),
])
def test_each_tolerance_can_fail(field, tol_field, figure):
    """A tolerance just below the measured value fails; one just above passes."""
    p = paper_plan()
    m = measure(paper_run())
    value = getattr(m, field)
    assert value > 0
    below = dataclasses.replace(Tolerances(), **{tol_field: value / 2})
    above = dataclasses.replace(Tolerances(), **{tol_field: value * 2})
    v = judge(p, m, below)
    assert v.status == FAIL and len(v.failures) == 1 and v.failures[0].startswith(figure)
    assert "2 times the tolerance" in v.failures[0]
    assert judge(p, m, above).status == PASS


def test_every_failed_figure_is_named():
    p = _with_limits(paper_plan(), -1.0, 20.0)
    m = measure(paper_run())
    tol = Tolerances(linear_momentum=1e-12, angular_momentum=1e-12, ee_position_m=1e-12, ee_attitude=1e-15)
    v = judge(p, m, tol)
    figures = {f.split(" ")[0] + " " + f.split(" ")[1] for f in v.failures}
    assert figures == {"measured base", "linear momentum", "angular momentum", "end-effector position",
                       "end-effector attitude"}
    assert np.all([("by" in f) for f in v.failures])
