"""The physics of a sweep: one perturbed MjModel per sample, batched with ``mujoco.rollout``.

What the robot knows and what physics does are kept apart (rsplan sweep, docs/campaigns.md):

- the plan and the controller (:func:`sim.physics.control.control_table`, its feedforward and its PD
  gains) are computed once, on the nominal plant (:func:`sim.physics.plant.build_plant` of the task's
  planning model);
- each sample executes those same actuator inputs on its own model: a copy of the nominal plant's
  compiled model with its sample's masses, principal moments and centroids changed and the
  payload merged into the end-effector's body as a point mass (parallel-axis theorem, new
  principal axes), then ``mj_setConst`` for the constants the compiler derives from them. The
  models are edited compiled, not re-written to MJCF and compiled again, because MjSpec.to_xml
  keeps 6 significant digits: a round trip would move every body of every sample by ~1e-6 m;
- each sample starts from its own start state: the task's start joints and base attitude plus the
  sample's offsets, zero velocity, the perturbed system's centre of mass at the origin.

Every sample is rolled out in one piece from zero warmstart on whichever thread's MjData takes
it, so its figures do not depend on the batch, the worker count or the other samples. A sample
whose state becomes NaN or infinite is a failed sample ("diverged"), not an error of the sweep.
Per-sample measurement is sim.physics.execute's own (every-step extremes, samples every ``record_every``
steps and the final state: sim.physics.execute.step_extremes and sampled_result), judged by sim.physics.measure / sim.physics.verdict exactly as ``rsplan run``.
"""
from __future__ import annotations

import dataclasses
import math

import numpy as np

from rsplan.tasks.sweep import SweepSpec, draws

from sim.physics.control import control_table, set_gains
from sim.physics.execute import (DEFAULT_SAMPLE_INTERVAL_S, executed_start, kept_steps, perturbed_plant,
    sampled_result, start_state, step_extremes)
from sim.physics.measure import measure
from sim.physics.plant import Plant, build_plant
from sim.physics.result import SimResult
from sim.campaign.files import FIGURES, figures_of
from sim.physics.verdict import judge

BATCH_BYTES = 256 * 2 ** 20  # rollout output of one batch (states + sensors), bytes


def perturbed_model(plant: Plant, spec: SweepSpec, values: dict):
    """A copy of ``plant.model`` with the sample's ``values`` (rsplan.tasks.sweep.draws) applied
    (sim.physics.execute.perturbed_plant, which ``rsplan run`` uses for ``[sim.perturb]``)."""
    return perturbed_plant(plant, sample_changes(spec, values)).model


def sample_changes(spec: SweepSpec, values: dict) -> tuple:
    """The sample's model changes as (label, values) pairs in the order of ``spec.perturb``
    (``[sim.perturb]`` of its worst-sample task file); the start offsets are not among them."""
    return tuple((p.label, tuple(float(x) for x in values[p.label])) for p in spec.perturb if p.body is not None
                 or p.key == "payload_kg")


@dataclasses.dataclass(frozen=True)
class Outcome:
    """One sample's figures: passed, diverged, its ``rsplan run``-style measured block and verdict."""

    index: int
    values: dict
    passed: bool
    diverged: bool
    figures: dict
    failures: tuple
    # (len(Campaign.t_s),) base attitude, rad, at the recorded samples; None for a diverged sample
    # or one read back from a sweep's JSON lines (sim.campaign.resume). Only the overlay uses it.
    base_attitude_rad: np.ndarray | None = dataclasses.field(default=None, compare=False, repr=False)


@dataclasses.dataclass
class Rolled:
    """A batch rolled out (RolloutCampaign.simulate): the samples' indices, their (plant, drawn
    values), start states (k, nstate), what each start gave besides its state (the planar start's
    CoM; None for a spatial one), and the rollout's states and sensors."""

    indices: list
    plants: list
    state0: np.ndarray
    extra: list
    out: np.ndarray
    sens: np.ndarray


class RolloutCampaign:
    """What every campaign (:class:`Campaign`, sim.campaign.spatial.SpatialCampaign) sets up and does
    alike: the control table and gains on the nominal plant, one MjData per worker thread, the
    batch size, the recorded times, each sample's perturbed plant, one ``mujoco.rollout`` call per
    batch, and the pickling for sim.campaign.on_ray. A subclass builds its nominal plant and calls
    :meth:`_prepare`."""

    centroid_axes = 2

    def _prepare(self, plan, spec: SweepSpec, plant: Plant, workers: int, sample_interval_s: float):
        import mujoco

        task = plan.task
        self.plan, self.spec, self.plant = plan, spec, plant
        self.dt = float(task.sim.timestep_s)
        self.nsteps = max(1, int(math.ceil(float(plan.trajectory.duration_s) / self.dt - 1e-9)))
        self.every = max(1, int(round(sample_interval_s / self.dt)))
        self.table = control_table(plant, plan.trajectory, self.dt, self.nsteps, task.sim.kp, task.sim.kd)
        set_gains(plant, self.table.Kp, self.table.Kd)  # copied into every sample's model
        self.datas = [mujoco.MjData(plant.model) for _ in range(max(1, int(workers)))]
        self.measure_data = mujoco.MjData(plant.model)  # the measuring's own (beside a rollout's)
        m = plant.model
        self.nstate = mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        per_sample = self.nsteps * (self.nstate + m.nsensordata) * 8
        self.batch = int(max(1, min(4 * len(self.datas), BATCH_BYTES // max(1, per_sample))))
        self.keep = kept_steps(self.every, self.nsteps)  # the recorded steps, as a run keeps them
        self.t_s = self.keep * self.dt  # the recorded times

    def __getstate__(self):
        """Pickled for another process (sim.campaign.on_ray): everything but the MjData, which are per
        thread; an unpickled campaign runs on one thread (the Ray backend's one task per CPU)."""
        return {k: v for k, v in self.__dict__.items() if k not in ("datas", "measure_data")}

    def __setstate__(self, state):
        import mujoco

        self.__dict__.update(state)
        self.datas = [mujoco.MjData(self.plant.model)]
        self.measure_data = mujoco.MjData(self.plant.model)

    def sample_plant(self, index: int) -> tuple[Plant, dict]:
        """Sample ``index``'s plant and its drawn values."""
        values = draws(self.spec, index, self.plant.n, centroid_axes=self.centroid_axes)
        return perturbed_plant(self.plant, sample_changes(self.spec, values)), values

    def run(self, indices) -> list[Outcome]:
        """Roll out the samples ``indices`` as one batch; their outcomes in the same order."""
        return self.outcomes(self.simulate(indices))

    def simulate(self, indices) -> Rolled:
        """The physics of the samples ``indices``: their plants and start states, then one
        rollout of the batch. Touches only the rollout's MjData (``datas``), so that the local
        runner measures one batch (:meth:`outcomes`, with ``measure_data``) while the next one
        is rolled out."""
        plants = [self.sample_plant(i) for i in indices]
        starts = [self.start(p, v, self.datas[0]) for p, v in plants]
        state0 = np.stack([st for st, _ in starts])
        out, sens = self.rollout([p.model for p, _ in plants], state0)
        return Rolled(list(indices), plants, state0, [x for _, x in starts], out, sens)

    def rollout(self, models, state0) -> tuple[np.ndarray, np.ndarray]:
        """(states (k, nsteps, nstate), sensors (k, nsteps, nsensordata)) of the samples' models
        from their start states ``state0`` (k, nstate), the control table, zero warmstart."""
        import mujoco
        import mujoco.rollout

        return mujoco.rollout.rollout(list(models), self.datas, state0, self.table.ctrl[None],
                                      control_spec=int(mujoco.mjtState.mjSTATE_CTRL), nstep=self.nsteps,
                                      initial_warmstart=np.zeros((len(state0), self.plant.model.nv)))


class Campaign(RolloutCampaign):
    """The nominal plan, plant and controller of a sweep, and one MjData per worker thread.

    What sim.campaign.sweep asks of a campaign besides running samples (sim.campaign.spatial's answers for a
    spatial plan): its ``figures`` (name -> unit) and ``figures_of`` a measured block, the ``peak``
    figure that ranks samples and fills the histogram, its words (``quantity``, ``symbol``), the
    ``centroid_axes`` a centroid draw has, the limits and the plan's prediction at ``t_s``."""

    figures = FIGURES
    peak = "peak_base_attitude_deg"
    quantity = "base attitude"
    symbol = "|Ψ0|"
    figures_of = staticmethod(figures_of)

    def __init__(self, plan, spec: SweepSpec, workers: int):
        task = plan.task
        plant = build_plant(task.model_path, plan.kin.chain, integrator=task.sim.integrator,
                            timestep_s=float(task.sim.timestep_s), robot=task.robot)
        self._prepare(plan, spec, plant, workers, DEFAULT_SAMPLE_INTERVAL_S)

    @property
    def limits_deg(self) -> tuple:
        """The task's base-attitude limits (lo, hi), deg."""
        return tuple(float(x) for x in np.degrees(self.plan.task.limits))

    @property
    def predicted_deg(self) -> np.ndarray:
        """The plan's base attitude at the recorded times ``t_s``, deg."""
        traj = self.plan.trajectory
        return np.degrees(traj.evaluate(np.minimum(self.t_s, float(traj.duration_s)))[2])

    def start(self, plant: Plant, values: dict, d):
        """(full physics state, CoM) of the sample's start, as sim.physics.execute starts a run."""
        task = self.plan.task
        psi_off = values.get("start_base_attitude_offset_deg")
        theta, psi = executed_start(task.start_joints, task.start_base_attitude, values.get("start_joints_offset_deg"),
                                    None if psi_off is None else psi_off[0])
        return start_state(plant, d, theta, psi)

    def outcomes(self, batch: Rolled) -> list[Outcome]:
        """The outcomes of a rolled-out batch (:meth:`simulate`), in its order."""
        return [self._outcome(i, plant, values, batch.state0[k], com0, batch.out[k], batch.sens[k])
                for k, (i, (plant, values), com0) in enumerate(zip(batch.indices, batch.plants, batch.extra))]

    def _outcome(self, index, plant, values, state0, com0, out, sens) -> Outcome:
        vals = {k: [float(x) for x in v] for k, v in values.items()}
        if not (np.all(np.isfinite(out)) and np.all(np.isfinite(sens))):
            return Outcome(index, vals, False, True, {}, ("the simulation diverged (NaN or infinite state)",))
        result = self._result(plant, com0, np.vstack([state0[None], out]), sens, self._final(plant, out[-1]))
        measured = measure(result)
        v = judge(self.plan, measured)
        return Outcome(index, vals, v.passed, False, measured.report(), tuple(v.failures),
                       np.asarray(result.base_attitude, float))

    def _final(self, plant: Plant, state) -> np.ndarray:
        """Sensors of the final state (the sample after the last step)."""
        import mujoco

        d = self.measure_data
        mujoco.mj_setState(plant.model, d, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        d.ctrl[:] = self.table.ctrl[-1]
        mujoco.mj_forward(plant.model, d)
        return np.array(d.sensordata)

    def _result(self, plant: Plant, com0, states, sens, final_sens) -> SimResult:
        """The SimResult of one sample: ``states`` (nsteps + 1, nstate) from the start, ``sens``
        (nsteps, nsensor) of the states before each step, ``final_sens`` after the last."""
        sens = np.vstack([sens, final_sens[None]])
        return sample_result(self.plan, plant, states, sens, com0, self.dt, self.every)


def sample_result(plan, plant: Plant, states, sens, com0, dt: float, every: int) -> SimResult:
    """A SimResult from every step's state and sensors (``states``, ``sens``: (nsteps + 1, .)),
    kept every ``every`` steps and at the end, as sim.physics.execute keeps them (its
    :func:`sim.physics.execute.sampled_result` and :func:`sim.physics.execute.step_extremes`)."""
    task = plan.task
    nsteps = len(states) - 1
    keep = kept_steps(every, nsteps)
    return sampled_result(plan, plant, states[keep], sens[keep], keep * dt, integrator=task.sim.integrator,
                          timestep_s=dt, steps=nsteps, model_path=str(plant.path), record_every=every,
                          step_max=step_extremes(plant, com0, states, sens, dt, float(task.start_base_attitude)))
