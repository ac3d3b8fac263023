"""rsplan.planner.SharedStages: a task's planners share the stages they compute alike, and the
plans are those of planning each alone (rsplan verify runs a task's planners in turn)."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import pytest

from rsplan.planner import SharedStages, plan
from rsplan.report import plan_report
from rsplan.task import load_task

ROOT = Path(__file__).resolve().parents[1]


def _untimed(p) -> str:
    r = plan_report(p)
    r.pop("timings_s")
    r.pop("stages_reused")
    return json.dumps(r, sort_keys=True, default=str)


def test_shared_plans_are_the_plans_made_alone():
    # tight_limit: the paper planner's shortest path leaves the limit, the attitude-aware one
    # reroutes on the same domain; the hold planner is planned from the same ranges.
    task = load_task(ROOT / "tasks" / "tight_limit.toml")
    shared = SharedStages()
    order = ("paper", "attitude", "hold")
    together = [plan(dataclasses.replace(task, planner=pl), shared=shared) for pl in order]
    alone = [plan(dataclasses.replace(task, planner=pl)) for pl in order]
    for a, b in zip(together, alone):
        assert _untimed(a) == _untimed(b)
    assert together[0].stages_reused == () and alone[1].stages_reused == ()
    assert {"model", "ranges", "spaces", "cross_check", "path"} <= set(together[1].stages_reused)
    assert "spaces" not in together[1].timings_s or together[1].timings_s["spaces"] < alone[1].timings_s["spaces"]
    assert together[1].timings_s.get("attitude_search") is not None  # computed, not shared


def test_another_task_cannot_use_them():
    a = load_task(ROOT / "tasks" / "paper_3dof.toml")
    shared = SharedStages()
    plan(a, shared=shared)
    with pytest.raises(ValueError, match="not the task"):
        plan(load_task(ROOT / "tasks" / "tight_limit.toml"), shared=shared)
    with pytest.raises(ValueError, match="not the task"):  # equal, but another load: not the same objects
        plan(load_task(ROOT / "tasks" / "paper_3dof.toml"), shared=shared)
