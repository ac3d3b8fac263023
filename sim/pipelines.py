"""The sim side of each pipeline (rsplan.pipeline): how a plan of that pipeline is run in MuJoCo,
swept, tabulated and shown. Looked up by the pipeline's name (:func:`sim_pipeline`, from the
task or the plan: rsplan.pipeline.pipeline_of, the one choice); nothing else in sim asks which
kind a task is.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from rsplan.pipeline import pipeline_of

from sim import summary
from sim.runs import planar, spatial


@dataclass(frozen=True)
class SimPipeline:
    """One pipeline's execution and words.

    Attributes:
      name: "planar" or "spatial" (rsplan.pipeline.Pipeline.name).
      run: ``run(task, out_dir, *, planner, plan, record, progress, on_plan, shared) -> report``
        (sim.runs.planar.run, sim.runs.spatial.run).
      campaign: "module:Class" of its sweep's campaign (sim.campaign.batch.Campaign,
        sim.campaign.spatial.SpatialCampaign), imported when a sweep asks for it.
      peak: the peak figure of a report's ``predicted`` or ``measured`` block, deg: |Psi0| of a
        planar run, the base's rotation angle of a spatial one (verify's rows).
      peak_words: that figure in words.
      path_of: a report's path, in verify's words (``planner_choice.path`` of a planar plan).
      status: what the first status line says of the task's kind ("" or "spatial, ").
      plan_summary, run_summary: the console's lines (sim.summary) for ``rsplan plan`` and after
        ``rsplan run``; on_plan: what ``rsplan run`` prints once planned, or None.
    """

    name: str
    run: Callable[..., dict]
    campaign: str
    peak: Callable[[dict | None], float | None]
    peak_words: str
    path_of: Callable[[dict], str | None]
    status: str
    plan_summary: Callable[[dict], str]
    run_summary: Callable[..., str]
    on_plan: Callable[[dict], str] | None

    def campaign_class(self):
        """The campaign class of this pipeline's sweeps."""
        from rsplan.core.interrupts import heavy_import

        module, _, name = self.campaign.partition(":")
        return getattr(heavy_import(module), name)


def _planar_peak(block):
    if not block:
        return None
    b = block["base_attitude_deg"]
    return max(abs(b["min"]), abs(b["max"]))


def _spatial_peak(block):
    return None if not block else block["base_rotation_deg_max"]


PLANAR = SimPipeline("planar", planar.run, "sim.campaign.batch:Campaign", _planar_peak, "peak |Psi0|",
                     lambda report: (report.get("planner_choice") or {}).get("path"), "", summary.plan_summary,
                     summary.run_summary, summary.planar_plan_echo)
SPATIAL = SimPipeline("spatial", spatial.run, "sim.campaign.spatial:SpatialCampaign", _spatial_peak,
                      "peak base rotation", lambda report: "spatial", "spatial, ", summary.spatial_summary,
                      summary.spatial_run_summary, None)
SIM_PIPELINES = {p.name: p for p in (PLANAR, SPATIAL)}


def sim_pipeline(task_or_plan) -> SimPipeline:
    """The sim side of the pipeline of a task (rsplan.pipeline.pipeline_of) or of a plan
    (its ``pipeline``)."""
    name = getattr(task_or_plan, "pipeline", None)
    return SIM_PIPELINES[name if isinstance(name, str) else pipeline_of(task_or_plan).name]
