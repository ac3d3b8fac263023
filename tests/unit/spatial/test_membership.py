"""Membership never refuses what it can reach: start and goal are decided by inverse kinematics
(rsplan.spatial.ik, a joint solution is the certificate), the sampled map is for cells only, and
a straight line that inverse kinematics follows is certified even where the map misses cells.

The regression: on the 7-DOF arm (sampled membership) a goal 0.24 m from the start, reached by
inverse kinematics at every point of the straight line, was refused as "reachable at none of the
sampled base attitudes" because the sampled map was used as a proof."""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from rsplan.core import rotation
from rsplan.core.outcome import REASON_SPATIAL_GOAL, REASON_SPATIAL_GOAL_IK, REASON_SPATIAL_NO_PATH, reason_kind
from rsplan.planners.spatial import load_chain, plan_spatial
from rsplan.spatial import ik
from rsplan.spatial import spaces as ss
from rsplan.spatial.chain import frames
from rsplan.tasks.spatial import parse_spatial_task

ROOT = Path(__file__).resolve().parents[3]
REACH = (ROOT / "tasks" / "spatial" / "spatial_7dof_reach.toml").read_text().replace(
    'model = "../../mjcf/', f'model = "{ROOT}/mjcf/')
MEMBERSHIP_REFUSALS = {REASON_SPATIAL_GOAL, REASON_SPATIAL_GOAL_IK, REASON_SPATIAL_NO_PATH}


def _task(goal, *, cells=16, samples=2000):
    text = REACH.replace("position_m = [0.3047, 2.6456, 0.8112]", f"position_m = [{float(goal[0])!r}, {float(goal[1])!r}, {float(goal[2])!r}]")
    text = text.replace("cells = 24", f"cells = {cells}").replace("samples = 40000", f"samples = {samples}")
    return dataclasses.replace(parse_spatial_task(text, "reach.toml", ROOT), planner="paper")


def _line_by_ik(chain, theta0, quat, a, b, R, points=25):
    """Whether inverse kinematics follows the straight line a -> b at base attitude ``quat``."""
    theta = np.asarray(theta0, dtype=float)[None]
    for p in np.linspace(a, b, points)[1:]:
        sol = ik.solve(chain, np.asarray(quat)[None], p, R, theta)
        if not sol.ok.all():
            return False
        theta = sol.theta
    return True


def _goals(count=6, length=0.24, seed=3):
    """Goals ``length`` from the 7-DOF's start along random directions that inverse kinematics
    follows in a straight line with the start's attitude held, at the start's base attitude."""
    task = _task([0.3047, 2.6456, 0.8112])
    chain = load_chain(task)
    f = frames(chain, task.start_joints, task.start_quat)
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        d = rng.standard_normal(3)
        goal = f.ee_pos + length * d / np.linalg.norm(d)
        if _line_by_ik(chain, task.start_joints, task.start_quat, f.ee_pos, goal, f.ee_rot):
            out.append(goal)
    return out


@pytest.fixture(scope="module")
def goals():
    return _goals()


def test_a_goal_the_straight_line_reaches_is_not_refused_by_membership(goals):
    """On a coarse sampled map (16^3 cells, 2000 samples) that misses most cells: each goal a
    straight line reaches is planned or refused for what the path does, never for membership."""
    for goal in goals:
        p = plan_spatial(_task(goal))
        assert p.reason not in MEMBERSHIP_REFUSALS, (goal, p.reason, p.detail)


def test_the_sampled_map_alone_would_have_refused_some_of_them(goals):
    """The check above would have caught the bug: the sampled map misses the goal's cell at some
    practical base attitude for at least one of these goals, which the old planner took as a
    refusal."""
    task = _task(goals[0])
    chain = load_chain(task)
    f = frames(chain, task.start_joints, task.start_quat)
    reach = ss.sampled_reach(chain, f.ee_rot, task.samples)
    grid = ss.workspace_grid(chain, task.start_quat, cells=task.cells)
    ball = ss.rotation_ball(task.start_quat, task.rotation_limit, axes=task.ball_axes, levels=task.ball_levels)
    missed = [not reach.member_points(np.asarray(g)[None], q, grid).all() for g in goals for q in ball.quats]
    assert any(missed)


def test_inverse_kinematics_certifies_and_fails_honestly():
    """A solution is a certificate (its pose error is below the tolerance, checked here with the
    forward kinematics); an out-of-reach goal fails after the restarts, labelled a search result."""
    task = _task([0.3047, 2.6456, 0.8112])
    chain = load_chain(task)
    f = frames(chain, task.start_joints, task.start_quat)
    goal = f.ee_pos + np.array([0.0, -0.1, 0.05])
    q = rotation.exp([0.02, -0.03, 0.01])
    sol = ik.reach(chain, q[None], goal, f.ee_rot, task.start_joints[None])
    assert sol.ok.all()
    fk = frames(chain, sol.theta[0], q)
    assert np.linalg.norm(fk.ee_pos - goal) < 1e-6 and np.abs(fk.ee_rot - f.ee_rot).max() < 1e-6
    lo, hi = chain.joint_ranges[:, 0], chain.joint_ranges[:, 1]
    assert np.all((sol.theta >= lo) & (sol.theta <= hi))
    far = plan_spatial(_task(f.ee_pos + np.array([0.0, 5.0, 0.0])))
    assert far.reason == REASON_SPATIAL_GOAL_IK and reason_kind(far.reason) == "search"
    assert "not a proof" in far.detail
