"""rsplan.planners.planar.plan_checks_later: the plan without its cross-checks, then the whole plan,
the one plan() returns (rsplan run computes the checks beside its simulation, sim.runs.planar)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from rsplan.planners.planar import plan, plan_checks_later
from rsplan.planners.shared import SharedStages
from rsplan.reports.planar import plan_report
from rsplan.tasks.planar import load_task

ROOT = Path(__file__).resolve().parents[3]


def _untimed(p) -> str:
    r = plan_report(p)
    r.pop("timings_s")
    return json.dumps(r, sort_keys=True, default=str)


@pytest.mark.parametrize("name", ["paper_3dof", "ffsm_4dof_limits", "goal_outside_mrs"])
def test_the_finished_plan_is_plans(name):
    """A task without limits, one with them (its membership check is a cross-check too), one refused."""
    task = load_task(ROOT / "tasks" / f"{name}.toml")
    early, finish = plan_checks_later(task)
    assert early.cross_check is None and "cross_check" not in early.timings_s  # not computed yet: not timed
    whole = finish()
    alone = plan(task)
    assert _untimed(whole) == _untimed(alone)
    assert list(whole.timings_s) == list(alone.timings_s)  # the same stages, in the same order
    assert whole.cross_check is not None and whole.cross_check == alone.cross_check
    if alone.joint_limits is not None:
        assert alone.joint_limits.membership is not None
        assert early.joint_limits.membership is None
        assert whole.joint_limits.membership == alone.joint_limits.membership
    # what the run decides on before the checks are done is the plan's already
    assert early.realizable == alone.realizable and early.reason == alone.reason
    assert (early.trajectory is None) == (alone.trajectory is None)


def test_shared_checks_are_reused_and_not_timed():
    """rsplan verify runs a task's planners in turn: the second run takes the checks from the first,
    as plan() does, and its report says so."""
    task = load_task(ROOT / "tasks" / "tight_limit.toml")
    shared = SharedStages()
    first = plan_checks_later(dataclasses.replace(task, planner="paper"), shared=shared)[1]()
    second = plan_checks_later(dataclasses.replace(task, planner="attitude"), shared=shared)[1]()
    shared_alone = SharedStages()
    plan(dataclasses.replace(task, planner="paper"), shared=shared_alone)
    reference = plan(dataclasses.replace(task, planner="attitude"), shared=shared_alone)
    assert _untimed(second) == _untimed(reference)
    assert "cross_check" in second.stages_reused and "cross_check" not in second.timings_s
    assert "cross_check" in first.timings_s and "cross_check" not in first.stages_reused
    assert second.stages_reused == reference.stages_reused
