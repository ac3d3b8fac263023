"""Warnings a plan carries: what a realizable path does that a user should know before running
it on hardware (the report's ``warnings``, printed under the verdict).

- Near a dynamic singularity: sigma_min(J_g) along the path below SIGMA_WARN times the Virtual
  Manipulator's reach L (J_g's position rows scale with length, so the ratio compares models).
  Joint rates there are about |xi_dot| / sigma_min. The level was chosen by measurement over the
  suite's paths (docs/planar.md, "Real arms"): every path that MuJoCo executes within its tolerances
  keeps sigma_min / L >= 0.018 (the light-base reach, rerouted), the paper's path 0.057; the
  light-base arm's straight path, whose base turns 461 deg, has 0.006.
- A base that turns more than half a turn (SPIN_WARN_DEG) along the path: nothing on a real
  spacecraft allows it, even where the limits given do.
"""
from __future__ import annotations

import numpy as np

SIGMA_WARN = 0.01  # sigma_min(J_g) / reach below which a path is flagged
SPIN_WARN_DEG = 180.0


def plan_warnings(kin, traj, psi0_start: float) -> tuple[str, ...]:
    """The warnings of a trajectory (empty when there is none)."""
    if traj is None:
        return ()
    out = []
    reach = float(np.sum(kin.vm.lengths))
    i = int(np.argmin(traj.sigma_min))
    s = float(traj.sigma_min[i])
    held = getattr(traj, "path", None) is not None  # a hold path (rsplan.hold.stage): planned in joint space
    if s < SIGMA_WARN * reach:
        out.append(f"the path passes near a dynamic singularity: sigma_min(J_g) = {s:.4g} at t = {traj.t[i]:.2f} s, "
                   f"{s / reach:.3g} of the reach ({reach:.3f} m), below the warning level {SIGMA_WARN:g}; "
                   + ("the hold planner's path is a joint path, followed without inverting J_g, so the joint rates "
                      "stay as planned, but the end-effector cannot be steered in every direction there" if held else
                      "joint rates there are about 1/sigma_min times the end-effector rate"))
    spin = float(np.degrees(np.max(np.abs(traj.psi0 - psi0_start))))
    if spin > SPIN_WARN_DEG:
        out.append(f"the base turns {spin:.1f} deg along the path (more than half a turn)")
    return tuple(out)
