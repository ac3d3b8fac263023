"""The work a run may ask for, estimated before anything is allocated.

Every input inside its documented bounds must get an answer in bounded time and memory. The
work of a run grows with a few products of its inputs; each has a budget, checked as soon as
the inputs that decide it are known (most when the task file is read, the rest when the path
is known), and a task past one is refused with one line naming the key and the budget:

====================  =========================================  ===========  ==============
work                  estimate                                   budget       the paper task
====================  =========================================  ===========  ==============
CRS tests             grid cells x base attitudes (Eq. 16-22)    2e9          2.1e8
trajectory samples    segments x (segment_duration / interval)   200 000      801
physics steps         path duration / [sim] timestep_s           2 000 000    40 000
via poses             [path] via (consecutive repeats merged)    64           1
joints                hinges of the chain (rsplan.planar.chain)         8            3
ball attitudes        a spatial task's rotation ball samples     20 000       (181: spatial_6dof_reach)
exact 3-D membership  cells^3 x ball attitudes                   5e8          (5.9e6: the same)
sampled membership    samples x ball attitudes                   1e8          (8.4e5: spatial_7dof_reach)
====================  =========================================  ===========  ==============

On this 2-core machine the budgets keep a run under about a minute and 2 GB (measured in the
docs/cli.md, Reliability); the attitude-aware search has its own state budget
(rsplan.planar.attitude_search.MAX_EXPANSIONS).
"""
from __future__ import annotations

import math

MAX_CRS_TESTS = 2_000_000_000
MAX_SAMPLES = 200_000
MAX_PHYSICS_STEPS = 2_000_000
MAX_VIA = 64
MAX_JOINTS = 8
MAX_BALL = 20_000  # sampled base attitudes of a spatial task's rotation ball ([grid] ball_axes, ball_levels)
MAX_SHELL_TESTS = 500_000_000  # exact spatial membership: cells^3 x ball attitudes (0.72 s at 2e7 here)
MAX_SAMPLED_TESTS = 100_000_000  # sampled spatial membership: samples x ball attitudes (2.1 s at 7.2e6 here)


def ball_size(axes: int, levels: int) -> int:
    """The rotation ball's sample count (rsplan.spatial.spaces.rotation_ball), without building it."""
    return 1 + sum(max(4, math.ceil(axes * (i / levels) ** 2)) for i in range(1, levels + 1))


def attitude_samples(base_step_rad: float) -> int:
    """How many base attitudes MRS, GRS and PGRS are sampled at (at most: the whole circle, its
    two ends, and the practical range's two ends)."""
    return int(math.ceil(2 * math.pi / base_step_rad)) + 3


def crs_tests(cells: int, base_step_rad: float) -> float:
    return float(cells) * attitude_samples(base_step_rad)


def samples_per_segment(duration_s: float, interval_s: float) -> float:
    return duration_s / interval_s + 1


def physics_steps(duration_s: float, timestep_s: float) -> float:
    return duration_s / timestep_s


def over(what: str, value: float, budget: float) -> str:
    """The refusal's words: the estimate and the budget."""
    return f"{what} {value:.3g} is over the budget of {budget:.3g}"
