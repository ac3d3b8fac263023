"""What planning concludes: a path, or a reason why there is none (Eq. 23), as one value.

An unrealizable task is a normal outcome, not an error: every stage that can decide the task
returns an :class:`Outcome` (``realizable`` False, a stable ``reason`` and a ``detail``), and the
planner composes the stages without sniffing types. The reason strings are a contract: reports
and task suites compare against them.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

REASON_OK = "realizable"
REASON_START_MRS = "start outside MRS"
REASON_GOAL_MRS = "goal outside MRS"
REASON_EMPTY_RANGE = "empty practical range"
REASON_START_PGRS = "start outside PGRS"
REASON_GOAL_PGRS = "goal outside PGRS"
REASON_VIA_PGRS = "via pose outside PGRS"
REASON_NO_PATH = "no connected path in PGRS"
REASON_SINGULAR = "dynamic singularity on the path"
REASON_ATTITUDE = "no path found that keeps the base limit"
REASON_BUDGET = "attitude-aware search budget exhausted"
REASON_START_SIGMA = "start below the singular-value margin"
REASON_GOAL_SIGMA = "goal below the singular-value margin"
REASON_VIA_SIGMA = "via pose below the singular-value margin"
REASON_SIGMA_PATH = "the path leaves the singular-value margin"
REASON_START_LIMITS = "start outside the joint limits"
REASON_GOAL_LIMITS = "goal outside the joint limits"
REASON_VIA_LIMITS = "via pose outside the joint limits"
REASON_JOINT_LIMIT = "a joint leaves its range on the path"
REASON_HOLD = "no base-holding path found"
REASON_FINAL_ATTITUDE = "final base attitude outside the base limit"
REASON_FINAL_REACH = "goal unreachable at the final base attitude"
REASON_NOT_REORIENTABLE = "the base cannot be turned to the goal attitude"
# The spatial pipeline's own (rsplan.planners.spatial); the others it shares with the planar one.
REASON_SPATIAL_START = "start outside the spatial PGRS"
REASON_SPATIAL_GOAL = "goal outside the spatial PGRS"
REASON_SPATIAL_NO_PATH = "no connected path in the spatial PGRS"
REASON_SPATIAL_GOAL_IK = "goal not reached by inverse kinematics"  # at any practical base attitude, after restarts
REASON_SPATIAL_FINAL_IK = "goal not reached by inverse kinematics at the final base attitude"  # the hold planner's
REASON_COLLISION = "no collision-free path found"  # every path tried brings a pair of geoms within the margin

# A run's verdict (reports' ``verdict``, task files' ``[expect] verdict``), the same words everywhere.
PASS, FAIL, UNREALIZABLE = "pass", "fail", "unrealizable"
VERDICTS = (PASS, FAIL, UNREALIZABLE)

# What each reason is (the report's ``reason_kind``): a proof that no motion exists; what a
# search found (a grid at its resolution, an optimiser from its starts), which proves nothing;
# or a condition of the method that fails (the paper's PGRS, a margin, the path a law gives).
PROOFS = frozenset({REASON_START_MRS, REASON_GOAL_MRS, REASON_EMPTY_RANGE, REASON_START_LIMITS, REASON_GOAL_LIMITS,
                    REASON_FINAL_ATTITUDE, REASON_FINAL_REACH, REASON_NOT_REORIENTABLE})
SEARCHES = frozenset({REASON_NO_PATH, REASON_ATTITUDE, REASON_BUDGET, REASON_HOLD, REASON_SPATIAL_NO_PATH,
                      REASON_SPATIAL_GOAL_IK, REASON_SPATIAL_FINAL_IK, REASON_COLLISION})


def reason_kind(reason: str) -> str | None:
    """"proof", "search" or "condition" for a refusal; None for a realizable outcome."""
    if reason == REASON_OK:
        return None
    return "proof" if reason in PROOFS else "search" if reason in SEARCHES else "condition"


@dataclass(frozen=True)
class Outcome:
    """The planner's conclusion.

    Attributes:
      realizable: Eq. 23's verdict.
      reason: one of the REASON_* strings; detail: the figures behind it, in words.
      waypoints: (k, 3) corners of the path, when one was found (also for some refusals: the
        paper planner's path that meets a singularity, say).
      trajectory: the integrated trajectory of a realizable outcome.
      expanded: cells (or states) expanded by the searches that led here.
      hold: what the hold planner tried (rsplan.hold.stage.HoldSearch), when it ran.
    """

    realizable: bool
    reason: str
    detail: str = ""
    waypoints: np.ndarray | None = None
    trajectory: object | None = None
    expanded: int = 0
    hold: object | None = None


def refused(reason: str, detail: str = "", **kw) -> Outcome:
    """An unrealizable outcome."""
    return Outcome(False, reason, detail, **kw)


def found(waypoints, trajectory, expanded: int, detail: str = "") -> Outcome:
    """A realizable outcome: a path and its trajectory."""
    return Outcome(True, REASON_OK, detail, waypoints, trajectory, expanded)
