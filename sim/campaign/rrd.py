"""The sweep's Rerun recording (``<name>.sweep.rrd``): every sample's base attitude on one plot.

Written against rerun-sdk 0.41, as sim/recording/rrd.py (which holds the calls of a single run's
recording; these are the sweep's). Timeline ``sim_time`` (sim.recording.rrd.TIMELINE), one plot:

- ``/sweep/base_attitude/samples/<index>``: the first :data:`OVERLAY_SAMPLES` samples (by index,
  so the same ones whatever the worker count), blue when the sample passed, orange when not;
- ``/sweep/base_attitude/worst``: the worst sample (sim.campaign.sweep), red and wider;
- ``/sweep/base_attitude/predicted``: the plan's prediction on the nominal model, black;
- ``/sweep/base_attitude/limit_lo``, ``limit_hi``: the task's limits, grey;
- for a spatial sweep the same under ``/sweep/base_rotation`` (the base's rotation angle from its
  start) with one ``limit``;
- ``/sweep/report``: the ``.sweep.json`` report (``TextDocument``).

The recording is streamed: each series is sent (``send_columns``) as its sample finishes and the
file sink writes it out, so memory does not grow with the number of samples; at most
:data:`OVERLAY_SAMPLES` + 1 series are drawn however many samples run (a viewer with thousands of
lines on one plot is of no use). Every series is at most :data:`MAX_POINTS` points (every k-th
recorded sample, the last always kept).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from sim.recording.rrd import TIMELINE

OVERLAY_SAMPLES = 100
MAX_POINTS = 1000
PASS, FAIL, WORST, PREDICTED, LIMIT = (31, 119, 180, 110), (255, 127, 14, 170), (214, 39, 40), (0, 0, 0), (127, 127, 127)


def stride_of(n_points: int) -> int:
    """Every how many recorded samples the overlay keeps one."""
    return max(1, int(math.ceil(n_points / MAX_POINTS)))


def thin(values, stride: int) -> np.ndarray:
    """``values`` (m,) every ``stride``-th, with the last kept: the overlay's points."""
    v = np.asarray(values, float)
    keep = np.zeros(len(v), bool)
    keep[::stride] = True
    keep[-1] = True
    return v[keep]


class Overlay:
    """One ``.rrd`` file of the sweep, open from the first sample to :meth:`finish`."""

    def __init__(self, path: Path, name: str, t_s, limits_deg, predicted_deg, *, samples: int,
                 quantity: str = "base attitude"):
        """``t_s`` (m,) the recorded times of every sample (sim.campaign.batch.Campaign.t_s),
        ``predicted_deg`` (m,) the plan's base attitude at those times, ``limits_deg`` (lo, hi);
        ``quantity``: what is drawn, "base attitude" (planar) under ``/sweep/base_attitude``, or
        "base rotation" (spatial: the rotation angle from the start, one limit) under
        ``/sweep/base_rotation``."""
        import rerun as rr
        import rerun.blueprint as rrb

        self.rr, self.stride = rr, stride_of(len(t_s))
        self.root = "/sweep/" + quantity.replace(" ", "_")
        t = thin(t_s, self.stride)
        self.times = rr.TimeColumn(TIMELINE, duration=np.round(t * 1e9).astype("int64").astype("timedelta64[ns]"))
        shown = min(samples, OVERLAY_SAMPLES)
        view = rrb.TimeSeriesView(
            origin=self.root, name=f"{quantity.capitalize()} (deg): {shown} of {samples} samples (blue pass, orange fail), "
                              "worst red, plan black, limits grey", plot_legend=rrb.PlotLegend(visible=False))
        bp = rrb.Blueprint(rrb.Vertical(view, rrb.TextDocumentView(origin="/sweep/report", name="Report"),
                                        row_shares=[3.0, 1.0]),
                           rrb.BlueprintPanel(state="collapsed"), rrb.SelectionPanel(state="collapsed"),
                           rrb.TimePanel(state="collapsed", timeline=TIMELINE))
        self.rec = rr.RecordingStream("rsplan", send_properties=True)
        self.rec.save(str(path), default_blueprint=bp)
        self.rec.send_recording_name(f"{name} sweep")
        self._series(f"{self.root}/predicted", thin(predicted_deg, self.stride), "plan (nominal model)", PREDICTED, 2.0)
        for side, lim in zip(("lo", "hi") if len(limits_deg) == 2 else ("",), limits_deg):
            self._series(f"{self.root}/limit" + (f"_{side}" if side else ""), np.full(len(t), float(lim)),
                         f"limit {side}".strip(), LIMIT, 1.5)

    def _series(self, path: str, values_deg, name: str, color, width: float):
        rr = self.rr
        self.rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=width), static=True)
        self.rec.send_columns(path, indexes=[self.times], columns=rr.Scalars.columns(scalars=values_deg))

    def add(self, index: int, passed: bool, points_deg) -> None:
        """Sample ``index``'s overlay points (:func:`thin` of its base attitude, deg); a diverged
        sample (NaN points) is not drawn."""
        v = np.asarray(points_deg, float)
        if np.all(np.isfinite(v)):
            self._series(f"{self.root}/samples/{index}", v, f"sample {index}", PASS if passed else FAIL, 1.0)

    def finish(self, worst_index: int, worst_points_deg, report: dict) -> None:
        """The worst sample, the report; the file written out and closed."""
        rr = self.rr
        if worst_points_deg is not None:
            self._series(f"{self.root}/worst", np.asarray(worst_points_deg, float), f"worst: sample {worst_index}",
                         WORST, 3.0)
        self.rec.log("/sweep/report", rr.TextDocument(f"```json\n{json.dumps(report, indent=2)}\n```",
                                                      media_type="text/markdown"), static=True)
        self.close()

    def close(self) -> None:
        try:
            self.rec.flush()
        finally:
            self.rec.disconnect()
