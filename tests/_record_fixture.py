"""A SimResult from real MuJoCo physics (sim.physics.execute.simulate on the paper plan), for the
recorder tests, and the report a run would write beside it."""
from __future__ import annotations

import numpy as np

from sim.physics.execute import simulate


def simulate_plan(p):
    """SimResult of plan ``p``, simulated in MuJoCo."""
    return simulate(p)


def report_for(p, result) -> dict:
    """The plan report plus the ``measured`` block a run adds (its base-attitude extremes)."""
    from rsplan.reports.planar import plan_report

    rep = plan_report(p)
    rep["measured"] = {"base_attitude_deg": {"min": float(np.degrees(result.base_attitude.min())),
                                             "max": float(np.degrees(result.base_attitude.max()))}}
    rep["verdict"] = "pass"
    return rep
