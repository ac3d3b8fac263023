"""The paper's 3-DOF example (§IV.D, Tables 1-4) end to end.

Numbers that do not reproduce are pinned to the exact value with the reason beside them.
"""
from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np
import pytest

from rs_helpers import ROOT, paper_plan
from rsplan.tasks.examples import paper_task
from rsplan.planners.planar import plan

DEG = math.pi / 180


@functools.lru_cache(maxsize=None)
def plan_with(planner):
    if planner == "default":
        return paper_plan()
    return plan(dataclasses.replace(paper_task(), planner=planner))


PLANNERS = ["default", "paper"]


def test_vm_parameters():
    vm = paper_plan().kin.vm
    np.testing.assert_allclose(vm.lengths, [10 / 7, 122 / 63, 122 / 63, 125 / 63], rtol=0, atol=1e-12)


def test_start_pose():
    p = paper_plan().start_pose
    # Eq. 27-28 by hand, with the VM lengths printed after Table 2.
    b0, l1, l2, l3 = 10 / 7, 122 / 63, 122 / 63, 125 / 63
    x = b0 + l1 * math.cos(30 * DEG) + l2 * math.cos(120 * DEG) + l3 * math.cos(90 * DEG)
    y = l1 * math.sin(30 * DEG) + l2 * math.sin(120 * DEG) + l3 * math.sin(90 * DEG)
    np.testing.assert_allclose(p, [x, y, 90 * DEG], atol=1e-12)
    assert p[0] == pytest.approx(2.137383, abs=5e-7)
    assert p[1] == pytest.approx(4.629446, abs=5e-7)
    assert round(p[1], 4) == 4.6294  # as printed
    # The paper prints x = 2.1347: the digits of 2.1374 with the last two transposed.
    assert round(p[0], 4) == 2.1374


def test_base_attitude_ranges():
    pl = paper_plan()
    (lo, hi), = pl.start_ranges
    # Paper: [-47 deg, 149 deg]; exactly [-47.1819, 149.3064] deg.
    assert (round(math.degrees(lo)), round(math.degrees(hi))) == (-47, 149)
    assert math.degrees(lo) == pytest.approx(-47.1819, abs=1e-4)
    assert math.degrees(hi) == pytest.approx(149.3064, abs=1e-4)
    assert pl.goal_ranges == [(-np.pi, np.pi)]  # every attitude
    assert pl.practical == pytest.approx((-20 * DEG, 20 * DEG), abs=1e-15)


@pytest.mark.parametrize("planner", PLANNERS)
def test_realizable_with_two_segments(planner):
    pl = plan_with(planner)
    assert pl.realizable, pl.reason
    w = pl.waypoints
    assert len(w) == 3  # "The path consists of two segments"
    np.testing.assert_allclose(w[0], pl.start_pose, atol=0)
    np.testing.assert_allclose(w[1], [2.1, 0.7, -12.5363 * DEG], atol=1e-15)  # Table 3
    np.testing.assert_allclose(w[2], [0.0, -4.0, -90 * DEG], atol=1e-15)


@pytest.mark.parametrize("planner", PLANNERS)
def test_table4(planner):
    segs = plan_with(planner).trajectory.segments
    assert [round(s.d_linear, 4) for s in segs] == [3.9296, 5.1478]
    assert [round(math.degrees(s.d_angular), 4) for s in segs] == [102.5363, 77.4637]
    for s in segs:
        assert s.profile.duration_s == 20.0
        assert int(round(s.profile.duration_s / 0.05)) == 400
    a1, a2 = (s.profile.coefficients for s in segs)
    assert a1[0] == a1[1] == a2[0] == a2[1] == 0.0 and a1[5] == a2[5] == 0.0
    assert (round(a1[2], 4), round(a1[3], 4)) == (0.0147, -0.0015)
    assert a1[4] == pytest.approx(3.6840e-5, abs=5e-10)
    assert (round(a2[2], 4), round(a2[3], 4)) == (0.0193, -0.0019)
    # Pinned: the paper prints 4.8140e-5 (a typo; a4 = a2 / te^2 at a5 = 0), exact 4.8261e-5.
    assert a2[4] == pytest.approx(4.8261e-5, abs=5e-10)


@pytest.mark.parametrize("planner", PLANNERS)
def test_base_attitude_within_3_degrees(planner):
    tr = plan_with(planner).trajectory
    assert np.degrees(np.abs(tr.psi0)).max() < 3.0  # Fig. 45
    assert np.degrees(tr.psi0.min()) == pytest.approx(-2.1157, abs=1e-3)  # pinned
    assert np.degrees(tr.psi0.max()) == pytest.approx(0.1793, abs=1e-3)  # pinned


def test_the_docs_reproduction_table_is_fresh():
    """docs/method.md's table of the paper's numbers (docs/figures.py) is what the code computes now."""
    import sys

    sys.path.insert(0, str(ROOT / "docs"))
    import figures

    assert figures.stale(["reproduction"], figures.Sources()) == []
