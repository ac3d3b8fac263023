"""rsplan.planners.shared.SharedStages: a task's planners share the stages they compute alike, and the
plans are those of planning each alone (rsplan verify runs a task's planners in turn)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from rsplan.planners.planar import plan
from rsplan.planners.shared import SharedStages
from rsplan.reports.planar import plan_report
from rsplan.tasks.planar import load_task

ROOT = Path(__file__).resolve().parents[3]


def _untimed(p) -> str:
    r = plan_report(p)
    r.pop("timings_s")
    r.pop("stages_reused")
    return json.dumps(r, sort_keys=True, default=str)


@pytest.mark.parametrize("name, order, reused", [
    # the paper planner's shortest path leaves the limit; the attitude-aware one reroutes on the
    # same domain
    ("tight_limit", ("paper", "attitude"), {"model", "ranges", "spaces", "cross_check", "path"}),
    # no grid path keeps the base: the attitude-aware planner falls back to the hold planner, whose
    # own run then takes that stage too
    ("paper_3dof_hold", ("attitude", "hold"), {"model", "ranges", "spaces", "cross_check", "hold"}),
])
def test_shared_plans_are_the_plans_made_alone(name, order, reused):
    task = load_task(ROOT / "tasks" / f"{name}.toml")
    shared = SharedStages()
    together = [plan(dataclasses.replace(task, planner=pl), shared=shared) for pl in order]
    alone = [plan(dataclasses.replace(task, planner=pl)) for pl in order]
    for a, b in zip(together, alone):
        assert _untimed(a) == _untimed(b)
    assert together[0].stages_reused == () and alone[1].stages_reused == ()
    assert reused <= set(together[1].stages_reused), together[1].stages_reused
    assert "spaces" not in together[1].timings_s and "spaces" in alone[1].timings_s  # not timed where not computed
    assert set(together[1].timings_s) | set(together[0].timings_s) >= set(alone[1].timings_s) - {"attitude_search"}


def test_another_task_cannot_use_them():
    a = load_task(ROOT / "tasks" / "paper_3dof.toml")
    shared = SharedStages()
    plan(a, shared=shared)
    with pytest.raises(ValueError, match="not the task"):
        plan(load_task(ROOT / "tasks" / "tight_limit.toml"), shared=shared)
    with pytest.raises(ValueError, match="not the task"):  # equal, but another load: not the same objects
        plan(load_task(ROOT / "tasks" / "paper_3dof.toml"), shared=shared)


@pytest.mark.parametrize("name", ["spatial_6dof_tight_limit", "spatial_6dof_goal_outside_pgrs"])
def test_a_spatial_tasks_planners_share_stages_1_to_5_and_plan_as_alone(name):
    """The paper planner refuses the tight task's path, the attitude-aware one keeps it by the null
    space: different plans from the same stages 1-5; a refusal before them is shared too."""
    from rsplan.planners.spatial import SHARED_LAPS, plan_spatial
    from rsplan.tasks.spatial import load_spatial_task
    from rsplan.reports.spatial import plan_report as spatial_report

    def untimed(p):
        r = spatial_report(p)
        r.pop("timings_s"), r.pop("stages_reused")
        return json.dumps(r, sort_keys=True, default=str)

    task = load_spatial_task(ROOT / "tasks" / "spatial" / f"{name}.toml")
    shared = SharedStages()
    together = [plan_spatial(dataclasses.replace(task, planner=pl), shared=shared) for pl in ("paper", "attitude")]
    alone = [plan_spatial(dataclasses.replace(task, planner=pl)) for pl in ("paper", "attitude")]
    for a, b in zip(together, alone):
        assert untimed(a) == untimed(b)
    assert together[0].stages_reused == ()
    # the tight task's path is planned, and its check of the model's pairs is shared too
    assert together[1].stages_reused == (SHARED_LAPS if name.endswith("tight_limit") else ("model", "spaces"))
    assert "spaces" in together[0].timings_s and "spaces" not in together[1].timings_s
    if name.endswith("tight_limit"):
        assert together[0].redundancy == "pinv" and together[1].redundancy == "min_base_rotation"
        assert "attitude" in together[1].timings_s  # the null-space integration is its own
    with pytest.raises(ValueError, match="not the task"):
        plan_spatial(load_spatial_task(ROOT / "tasks" / "spatial" / f"{name}.toml"), shared=shared)
