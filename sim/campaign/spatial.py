"""The physics of a spatial sweep (``rsplan sweep`` of a spatial task): sim.campaign.batch's
campaign for an arm whose base turns about three axes.

The same split as a planar sweep (sim.campaign.batch): the plan (rsplan.planners.spatial) and the
controller (sim.physics.control's feedforward and PD gains, sim.physics.spatial's plant) once, on the
nominal model; each sample's physics on a copy of the nominal plant's compiled model edited by its
draws (sim.physics.execute.perturbed_plant: masses, principal moments, centroids in x, y and z, a payload
at the end-effector site), from the plan's start with the sample's joint offsets, all samples of
a batch in one ``mujoco.rollout`` call. Each sample is measured and judged as ``rsplan run``
measures and judges a spatial run (sim.physics.spatial.measure_run, sim.physics.spatial.judge): its
figures are the base's peak rotation angle, measured - predicted, momentum and the end-effector
error. The worst sample's task file replays it with ``rsplan run`` through ``[sim]``
``controller_model``, ``[sim.perturb]`` and ``start_joints_offset_deg``
(sim.physics.spatial.execute), bit for bit.
"""
from __future__ import annotations

import math

import numpy as np

from rsplan.spatial.path import rotation_angle_deg
from rsplan.tasks.sweep import SweepSpec

from sim.physics.plant import Plant
from sim.physics.spatial import SAMPLE_INTERVAL_S, build_spatial_plant, executed_start, measure_run, start_state
from sim.physics.spatial import judge, measured_of
from sim.campaign.batch import Outcome, RolloutCampaign

FIGURES = {"base_rotation_deg_max": "deg", "base_rotation_diff_from_predicted_deg_max": "deg",
           "ee_position_error_m_max": "m", "linear_momentum_max": "kg m/s", "angular_momentum_max": "kg m^2/s"}


class SpatialCampaign(RolloutCampaign):
    """The nominal spatial plan, plant and controller of a sweep, and one MjData per worker
    thread (sim.campaign.batch.RolloutCampaign): the interface of sim.campaign.batch.Campaign that
    sim.campaign.sweep and sim.campaign.on_ray use."""

    figures = FIGURES
    peak = "base_rotation_deg_max"  # the figure that ranks the samples and fills the histogram
    quantity = "base rotation"  # the overlay's and the histogram's words
    symbol = "base rotation"
    centroid_axes = 3

    def __init__(self, plan, spec: SweepSpec, workers: int):
        task = plan.task
        plant = build_spatial_plant(task.model_path, plan.chain, integrator=task.sim.integrator,
                                    timestep_s=float(task.sim.timestep_s), robot=task.robot)
        self._prepare(plan, spec, plant, workers, SAMPLE_INTERVAL_S)
        traj = plan.trajectory
        self.limits_deg = (math.degrees(task.rotation_limit),)
        _, q = traj.state(np.minimum(self.t_s, traj.duration_s))
        self.predicted_deg = rotation_angle_deg(q, traj.quat[0])

    @staticmethod
    def figures_of(measured: dict) -> dict:
        """The sweep's figures of one sample's measured block (NaN for a diverged sample)."""
        if not measured:
            return {k: math.nan for k in FIGURES}
        return {k: float(measured[k]) for k in FIGURES}

    def start(self, plant: Plant, values: dict, d) -> tuple[np.ndarray, None]:
        """(the full physics state of the sample's start, None) (sim.physics.spatial.executed_start)."""
        return start_state(plant, d, *executed_start(self.plan.trajectory, values.get("start_joints_offset_deg"))), None

    def outcomes(self, batch) -> list[Outcome]:
        """The outcomes of a rolled-out batch (RolloutCampaign.simulate), in its order."""
        return [self._outcome(i, plant, values, batch.state0[k], batch.out[k], batch.sens[k])
                for k, (i, (plant, values)) in enumerate(zip(batch.indices, batch.plants))]

    def _outcome(self, index, plant, values, state0, out, sens) -> Outcome:
        vals = {k: [float(x) for x in v] for k, v in values.items()}
        if not (np.all(np.isfinite(out)) and np.all(np.isfinite(sens))):
            return Outcome(index, vals, False, True, {}, ("the simulation diverged (NaN or infinite state)",))
        r = measure_run(plant, self.plan.trajectory, np.vstack([state0[None], out]), sens, self.dt)
        measured = measured_of(r)
        failures = judge(self.plan, measured)
        return Outcome(index, vals, not failures, False, measured, tuple(failures),
                       np.radians(r.rotation_deg[self.keep]))
