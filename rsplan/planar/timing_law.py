"""The path timed by the task's law: ``[timing] law = "quintic"`` (the paper's, per segment,
Eq. 35-40: rsplan.planar.trajectory) or ``"limits"`` (as fast as the joints allow: rsplan.planar.toppra).
Either way the joint path, and so the predicted base attitude, is the same (the system is
driftless at zero momentum, Eq. 53-55); only the time along it differs."""
from __future__ import annotations

from rsplan.planar.kinematics import Kinematics
from rsplan.planar.trajectory import Trajectory, timed_trajectory as quintic_trajectory


def timed_trajectory(kin: Kinematics, waypoints, timing, theta0, psi0_start: float, limits=None,
                     quantum_s: float = 0.0) -> Trajectory:
    """The path through ``waypoints`` from (theta0, psi0_start), timed by the quintic of
    ``timing`` or, given ``limits`` (rsplan.planar.toppra.JointLimits), by the ``limits`` law.
    The planner searches and judges paths by the quintic and re-times the one it returns when
    the task's law is ``limits`` (rsplan.planners.planar.law_stage); ``quantum_s``: the limits law's
    segment durations are whole multiples of it (the task's physics step)."""
    if limits is not None:
        from rsplan.planar.toppra import limits_trajectory

        return limits_trajectory(kin, waypoints, theta0, psi0_start, limits, timing.interval_s, quantum_s)
    return quintic_trajectory(kin, waypoints, timing, theta0, psi0_start)
