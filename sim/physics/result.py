"""What a MuJoCo run measured: time series, all SI units and radians, frame at the system CoM.

Produced by sim.physics.execute.simulate(); consumed by sim.physics.verdict, the recorders and the reports.
Samples are taken every ``record_every`` physics steps (including t = 0 and the final time).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class SimResult:
    """Measured time series of one run.

    Attributes (k samples):
      t: (k,) simulation time, s.
      base_attitude: (k,) base yaw about z from the free joint's quaternion, unwrapped, rad.
      base_tilt: (k,) angle between the base z axis and the world z axis, rad.
      linear_momentum: (k, 3) system linear momentum, kg m/s (mj_subtreeVel on the base subtree).
      angular_momentum: (k, 3) system angular momentum about its centre of mass, kg m^2/s.
      com: (k, 3) system centre of mass in the world, m.
      theta: (k, n) measured joint angles, rad; theta_dot: (k, n) rad/s.
      theta_ref: (k, n) planned joint angles, rad; theta_dot_ref: (k, n) rad/s.
      torque: (k, n) joint torques applied by the actuators, N m.
      ee_pose: (k, 3) measured end-effector (x, y, Psi_e) relative to the measured CoM, rad unwrapped.
      ee_ref: (k, 3) planned end-effector pose on the path, rad.
      psi0_pred: (k,) planner's predicted base attitude, rad.
      body_pos: (k, nbody, 3) and body_quat: (k, nbody, 4, wxyz) of the chain's bodies
        (base first) for animation; site_pos: (k, 3) the end-effector site.
      integrator, timestep_s, steps (physics steps taken), wall_s (wall time of the whole of
        simulate(): building the plant, the control table, stepping and measuring).
      model_path: the MJCF that was executed.
      body_names: names of the bodies in body_pos / body_quat.
      record_every: physics steps between samples (the last sample is the final time).
      step_max: maxima over every physics step, each (value, t_s): "linear_momentum_max" (kg m/s),
        "angular_momentum_max" (kg m^2/s), "tilt_max" (rad), "com_drift_max" (m).
      timings_s: wall time of each stage of simulate() (build, control, step, measure).
      controller: how the joints were driven (kind, task gains kp / kd, torque gains).
      clearance: the plan's geom pairs over every physics step (sim.physics.clearance.ClearanceRun),
        or None when the plan declares none.
    """

    t: np.ndarray
    base_attitude: np.ndarray
    base_tilt: np.ndarray
    linear_momentum: np.ndarray
    angular_momentum: np.ndarray
    com: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    theta_ref: np.ndarray
    theta_dot_ref: np.ndarray
    torque: np.ndarray
    ee_pose: np.ndarray
    ee_ref: np.ndarray
    psi0_pred: np.ndarray
    body_pos: np.ndarray
    body_quat: np.ndarray
    site_pos: np.ndarray
    integrator: str
    timestep_s: float
    steps: int
    wall_s: float
    model_path: str
    body_names: tuple[str, ...] = ()
    record_every: int = 1
    step_max: dict = field(default_factory=dict)
    timings_s: dict = field(default_factory=dict)
    controller: dict = field(default_factory=dict)
    clearance: object | None = None

    @property
    def real_time_factor(self) -> float:
        return float(self.t[-1] / self.wall_s) if self.wall_s > 0 else float("inf")
