"""A run of a spatial task: rsplan.planners.spatial plans it, sim.physics.spatial executes the plan
in MuJoCo, and the report says what was predicted, what was measured and whether the base
stayed within its rotation limit (``rsplan run`` and ``sim.run``).

The report (``OUT/<name>.json``, ``<name>.<planner>.json`` for ``--planner``) is the plan's
(rsplan.reports.spatial) with ``measured``, ``verdict``, ``failures`` and ``sim``. ``measured``
holds ``base_rotation_deg_max``, ``final_base_rotation_deg`` and ``base_attitude_rpy_deg`` {min,
max} (deg), ``base_rotation_diff_from_predicted_deg_max`` (the angle between the measured and
the predicted base attitude), ``linear_momentum_max`` (kg m/s), ``angular_momentum_max``
(kg m^2/s) and ``ee_position_error_m_max``; where the plan declares geom pairs
(``plan.collision``), also ``min_clearance_m``, ``clearance_m_by_pair`` and ``contacts``, the
verdict's contact and margin checks, and ``sim.collision`` (the pairs checked, the margin:
sim.physics.clearance). With ``record`` the run also writes the recordings
``<name>.rrd`` and ``<name>.mcap`` (sim.recording.spatial).
"""
from __future__ import annotations


from rsplan.core.jsonio import json_text
from rsplan.core.outcome import FAIL, PASS, UNREALIZABLE
from rsplan.pipeline import with_planner

from sim.recording.files import RunFiles, run_name


def _sim_progress(progress, duration_s: float):
    from sim.runs.planar import SimProgress

    return SimProgress(progress, duration_s)


def run(task, out_dir, *, planner: str | None = None, plan=None, record: bool = True, progress=None,
        on_plan=None, shared=None) -> dict:
    """Plan (or take ``plan``, a rsplan.planners.spatial.SpatialPlan of it), execute and judge a
    spatial task with its own planner or ``planner``; write and return its report (``record``: and
    the recordings ``<name>.rrd`` and ``.mcap``), as one set of files. ``on_plan``: called with the
    plan's report before the simulation starts."""
    from rsplan.planners.spatial import plan_spatial

    from sim.physics.spatial import execute, judge, measured_of

    files = RunFiles(out_dir, run_name(task, planner))
    task = with_planner(task, planner)  # a planner the task's pipeline does not have: one line, before any work
    files.check()
    try:
        p = plan if plan is not None else plan_spatial(task, progress=progress, shared=shared)
        report = p.report()
        report.update(measured=None, verdict=UNREALIZABLE if not p.realizable else None, failures=[], sim=None)
        if on_plan is not None:
            on_plan(report)
        if p.trajectory is not None:
            if progress is not None:
                progress(f"simulating: {p.trajectory.duration_s:g} s in MuJoCo, {task.sim.integrator} at "
                         f"{task.sim.timestep_s * 1e3:g} ms")
            sim = task.sim
            r = execute(task.model_path, p.trajectory, integrator=sim.integrator, timestep_s=sim.timestep_s,
                        kp=sim.kp, kd=sim.kd, controller_path=sim.controller_model, changes=sim.perturb,
                        joint_offsets_deg=sim.start_joints_offset_deg, robot=task.robot,
                        progress=None if progress is None else _sim_progress(progress, p.trajectory.duration_s),
                        collision=getattr(p, "collision", None))
            measured = measured_of(r, task)
            failures = judge(p, measured, r.clearance)
            report.update(measured=measured, failures=failures, verdict=FAIL if failures else PASS,
                          sim={"integrator": sim.integrator, "timestep_s": r.timestep_s, "steps": r.steps,
                               "wall_s": r.wall_s, "real_time_factor": r.steps * r.timestep_s / r.wall_s,
                               "controller_model": None if sim.controller_model is None else str(sim.controller_model),
                               "perturb": {label: list(v) for label, v in sim.perturb},
                               "start_joints_offset_deg": (None if sim.start_joints_offset_deg is None
                                                           else list(sim.start_joints_offset_deg))})
            if r.passive:  # what acts inside the joints, compensated by the feedforward
                report["sim"]["joint_passive"] = r.passive
            if r.clearance is not None:  # the plan's geom pairs: contacts on, distances every step
                report["sim"]["collision"] = r.clearance.block()
        if record and report["measured"] is not None:
            from sim.physics.spatial import build_spatial_plant
            from sim.recording.spatial import write_spatial_mcap, write_spatial_rrd

            if progress is not None:
                progress("recording: the Rerun and MCAP files")
            report["logs"] = {"mcap": str(files.finals["mcap"]), "rrd": str(files.finals["rrd"])}
            plant = build_spatial_plant(task.model_path, p.chain, robot=task.robot)
            write_spatial_rrd(files.temp("rrd"), p, r, plant, report)
            write_spatial_mcap(files.temp("mcap"), p, r, plant, report)
        with open(files.temp("json"), "w", encoding="utf-8") as fh:
            fh.write(json_text(report))
        files.commit()
    except BaseException:
        files.discard()  # nothing half-written stays (the previous set of this name is kept)
        raise
    report["report"] = str(files.finals["json"])
    return report
