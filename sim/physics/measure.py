"""Figures of a run: the summary that verdicts and reports use (angles from MuJoCo's quaternions
come from rsplan.core.rotation).

All inputs are a :class:`sim.physics.result.SimResult` (SI units, radians); degrees appear only in
:meth:`Measured.report`, under ``_deg`` keys.

Where each figure comes from:

- momentum (Eq. 50-51), tilt and centre-of-mass drift: every physics step
  (``SimResult.step_max``, from MuJoCo's subtree sensors), so "throughout" means every step;
- base attitude, its difference from the prediction (Eq. 53), joint and end-effector errors: the
  recorded samples (every ``record_every`` steps), so that a recording of the same result shows
  exactly the report's extremes.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.planar.kinematics import wrap_angle


def unwrap_near(angles, start: float) -> np.ndarray:
    """Unwrap a series and shift it by whole turns so that it begins within pi of ``start``."""
    a = np.unwrap(np.asarray(angles, dtype=float))
    return a + 2.0 * np.pi * np.round((start - a[0]) / (2.0 * np.pi))


@dataclass(frozen=True)
class Measured:
    """Summary of a run, SI units and radians.

    Attributes:
      base_attitude_min, base_attitude_max: measured base yaw extremes, rad.
      tilt_max: largest tilt of the base out of the plane, rad.
      diff_from_predicted_max: max |measured - predicted| base attitude, rad.
      linear_momentum_max: max |P|, kg m/s; angular_momentum_max: max |L| about the CoM, kg m^2/s.
      com_drift_max: max displacement of the system CoM from its start, m.
      joint_error_max: max |theta - theta_ref| over joints, rad.
      ee_position_error_max: max end-effector position error in the CoM frame, m.
      ee_attitude_error_max: max end-effector attitude error, rad.
      t_of: time (s) at which each of the above (by attribute name) is reached.
      joint_rate_max, joint_torque_max: (n,) each joint's largest |theta_dot| (rad/s) and
        actuator |torque| (N m) over every physics step; None from a SimResult without them.
      base_attitude_final: the base attitude at the end of the run, rad;
      ee_position_error_final, ee_attitude_error_final: the end-effector's pose at the end of the
        run against the plan's end (the goal pose), m and rad.
      joint_limit_margin_min: for limited joints, the smallest distance of any joint to the
        nearer end of its range over every physics step, rad (negative: it went past); None
        when no joint of the executed model is limited.
      clearance: the plan's geom pairs over every physics step (sim.physics.clearance.ClearanceRun),
        None when the plan declares none; its keys join the report only when present.
    """

    base_attitude_min: float
    base_attitude_max: float
    tilt_max: float
    diff_from_predicted_max: float
    linear_momentum_max: float
    angular_momentum_max: float
    com_drift_max: float
    joint_error_max: float
    ee_position_error_max: float
    ee_attitude_error_max: float
    t_of: dict
    joint_limit_margin_min: float | None = None
    joint_rate_max: np.ndarray | None = None
    joint_torque_max: np.ndarray | None = None
    base_attitude_final: float | None = None
    ee_position_error_final: float | None = None
    ee_attitude_error_final: float | None = None
    clearance: object | None = None

    def report(self) -> dict:
        """The report's ``measured`` block (degrees under ``_deg`` keys); with geom pairs, also
        ``min_clearance_m``, ``clearance_m_by_pair`` and ``contacts``
        (sim.physics.clearance.ClearanceRun.measured)."""
        out = self._report()
        if self.clearance is not None:
            out.update(self.clearance.measured())
        return out

    def _report(self) -> dict:
        d = np.degrees
        return {
            "base_attitude_deg": {"min": float(d(self.base_attitude_min)), "max": float(d(self.base_attitude_max))},
            "tilt_deg_max": float(d(self.tilt_max)),
            "diff_from_predicted_deg_max": float(d(self.diff_from_predicted_max)),
            "linear_momentum_max": float(self.linear_momentum_max),
            "angular_momentum_max": float(self.angular_momentum_max),
            "com_drift_m_max": float(self.com_drift_max),
            "joint_error_deg_max": float(d(self.joint_error_max)),
            "ee_position_error_m_max": float(self.ee_position_error_max),
            "ee_attitude_error_deg_max": float(d(self.ee_attitude_error_max)),
            "joint_limit_margin_deg_min": (None if self.joint_limit_margin_min is None
                                           else float(d(self.joint_limit_margin_min))),
            "joint_rate_deg_s_max": (None if self.joint_rate_max is None
                                     else [float(x) for x in d(self.joint_rate_max)]),
            "joint_torque_nm_max": (None if self.joint_torque_max is None
                                    else [float(x) for x in self.joint_torque_max]),
            "final": {"base_attitude_deg": None if self.base_attitude_final is None else float(d(self.base_attitude_final)),
                      "ee_position_error_m": self.ee_position_error_final,
                      "ee_attitude_error_deg": (None if self.ee_attitude_error_final is None
                                                else float(d(self.ee_attitude_error_final)))},
            "units": {"linear_momentum_max": "kg m/s", "angular_momentum_max": "kg m^2/s"},
            "t_of_max_s": {k: float(v) for k, v in self.t_of.items()},
        }


def _argmax(t, x):
    i = int(np.argmax(x))
    return float(x[i]), float(t[i])


def measure(result) -> Measured:
    """Summarize ``result`` (see the module docstring for which figures use every step)."""
    t = result.t
    t_of = {}
    out = {}
    i_min = int(np.argmin(result.base_attitude))
    i_max = int(np.argmax(result.base_attitude))
    out["base_attitude_min"] = float(result.base_attitude[i_min])
    out["base_attitude_max"] = float(result.base_attitude[i_max])
    t_of["base_attitude_min"] = float(t[i_min])
    t_of["base_attitude_max"] = float(t[i_max])
    sm = result.step_max
    if "base_attitude_max" in sm:  # every physics step, not only the kept samples
        out["base_attitude_max"], t_of["base_attitude_max"] = float(sm["base_attitude_max"][0]), float(sm["base_attitude_max"][1])
        out["base_attitude_min"], t_of["base_attitude_min"] = (-float(sm["base_attitude_min_neg"][0]),
                                                               float(sm["base_attitude_min_neg"][1]))
    for key in ("tilt_max", "linear_momentum_max", "angular_momentum_max", "com_drift_max"):
        if key in sm:
            out[key], t_of[key] = float(sm[key][0]), float(sm[key][1])
    # Fall back on the samples (a SimResult made without per-step maxima).
    sampled = {
        "tilt_max": np.abs(result.base_tilt),
        "linear_momentum_max": np.linalg.norm(result.linear_momentum, axis=1),
        "angular_momentum_max": np.linalg.norm(result.angular_momentum, axis=1),
        "com_drift_max": np.linalg.norm(result.com - result.com[0], axis=1),
        "diff_from_predicted_max": np.abs(result.base_attitude - result.psi0_pred),
        "joint_error_max": np.abs(result.theta - result.theta_ref).max(axis=1),
        "ee_position_error_max": np.hypot(*(result.ee_pose[:, :2] - result.ee_ref[:, :2]).T),
        "ee_attitude_error_max": np.abs(wrap_angle(result.ee_pose[:, 2] - result.ee_ref[:, 2])),
    }
    for key, series in sampled.items():
        if key not in out:
            out[key], t_of[key] = _argmax(t, series)
    if "joint_limit_intrusion_max" in sm:
        out["joint_limit_margin_min"] = -float(sm["joint_limit_intrusion_max"][0])
        t_of["joint_limit_margin_min"] = float(sm["joint_limit_intrusion_max"][1])
    for key in ("joint_rate_max", "joint_torque_max"):
        if key in sm:
            out[key] = np.asarray(sm[key][0], float)
    out["base_attitude_final"] = float(result.base_attitude[-1])
    out["ee_position_error_final"] = float(np.hypot(*(result.ee_pose[-1, :2] - result.ee_ref[-1, :2])))
    out["ee_attitude_error_final"] = float(abs(wrap_angle(result.ee_pose[-1, 2] - result.ee_ref[-1, 2])))
    return Measured(t_of=t_of, clearance=getattr(result, "clearance", None), **out)
