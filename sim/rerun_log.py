"""The Rerun recording of a run (``.rrd``). Every call to the Rerun SDK in the project is here.

Written against rerun-sdk 0.41 (pinned ``>=0.41,<0.42`` in pyproject.toml): its logging API
(``send_columns``, ``TimeColumn``, ``Scalars``, ``SeriesLines``, ``Transform3D.columns``) and its
blueprint API change between minor versions, so an upgrade is a change to this one module.

Entities (timeline ``sim_time``: simulation time, a duration):

- ``/world``: the MuJoCo world frame (z up). The robot is a tree of entities, one per body,
  ``/world/base/link1/...``, each with its pose relative to its parent over time
  (``Transform3D`` columns) and its geoms from the MJCF as static children ``.../geoms/<name>``
  (``Boxes3D``, ``Capsules3D``, ``Cylinders3D``, ``Ellipsoids3D``); the end-effector site is
  ``.../end_effector``. ``/world/path``: the planned path in the plane.
- ``/rs``: the representation space, axes (x m, y m, Psi_e rad): ``/rs/pgrs`` the PGRS cell
  centres (``Points3D``, coloured by Psi_e, subsampled when large), ``/rs/path`` the planned path,
  ``/rs/ee`` the measured end-effector pose.
- ``/plots/...``: time series (``Scalars`` columns, styled with static ``SeriesLines``):
  ``base_attitude/{measured,predicted,limit_lo,limit_hi}`` (plus ``practical_lo/hi`` where the
  practical range differs from the limits), ``momentum/{linear,angular}``, ``drift/{tilt,com}``,
  ``tracking/{joint<i>,ee_position,ee_attitude,vs_predicted}``, ``joints/{<joint>,<joint>_ref}``.
- ``/run/task`` and ``/run/report``: the task file and the JSON report (``TextDocument``), and a
  recording property ``rsplan`` with the recording's metadata.

Bulk series go through ``send_columns`` (one call per entity, not per sample).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rsplan.jsonio import json_text as report_json

TIMELINE = "sim_time"

_PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
            (140, 86, 75), (227, 119, 194), (127, 127, 127)]


def _rgba8(rgba) -> list[int]:
    return [int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba]


def _psi_colors(psi: np.ndarray) -> np.ndarray:
    """A blue -> cyan -> yellow -> red ramp over Psi_e in [-pi, pi], with some transparency."""
    u = np.clip((np.asarray(psi, dtype=float) + np.pi) / (2 * np.pi), 0.0, 1.0)
    stops = np.array([[40, 60, 200], [40, 200, 220], [240, 220, 40], [220, 50, 40]], dtype=float)
    x = u * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[:, None]
    rgb = stops[i] * (1 - f) + stops[i + 1] * f
    return np.c_[rgb, np.full(len(u), 90.0)].astype(np.uint8)


def body_paths(data) -> list[str]:
    """Entity path of each recorded body (the robot's kinematic tree under /world)."""
    paths: list[str] = []
    for name, par in zip(data.bodies, data.parents):
        parent = "/world" if par < 0 else paths[par]
        paths.append(f"{parent}/{name}")
    return paths


def blueprint(data, *, time_panel=None):
    """The default layout: the two 3D views on the left, the time series on the right.

    ``time_panel`` replaces the default time panel (used to pose screenshots).
    """
    import rerun.blueprint as rrb

    plots = rrb.Vertical(
        rrb.TimeSeriesView(origin="/plots/base_attitude", name="Base attitude (deg) and limits"),
        rrb.TimeSeriesView(origin="/plots/momentum", name="Momentum (kg m/s, kg m²/s)"),
        rrb.Tabs(
            rrb.TimeSeriesView(origin="/plots/tracking", name="Tracking errors"),
            rrb.TimeSeriesView(origin="/plots/joints", name="Joint angles (deg)"),
            rrb.TimeSeriesView(origin="/plots/drift", name="Tilt (deg), CoM drift (m)"),
            active_tab=0,
        ),
        row_shares=[1.2, 1.0, 1.0],
    )
    reach = float(np.max(np.abs(data.waypoints[:, :2]))) if len(data.waypoints) else 5.0
    scenes = rrb.Vertical(
        rrb.Spatial3DView(origin="/world", name="Manipulator (world frame)",
                          eye_controls=rrb.EyeControls3D(position=[1.5, -1.0 * reach - 1, 1.0 * reach + 1],
                                                         look_target=[1.5, 0.3, 0.0], eye_up=[0.0, 0.0, 1.0])),
        rrb.Spatial3DView(origin="/rs", name="Representation space: PGRS and path (x, y, Ψe)",
                          eye_controls=rrb.EyeControls3D(position=[0.0, -13.0, 9.0], look_target=[0.0, 0.0, -0.5],
                                                         eye_up=[0.0, 0.0, 1.0])),
        rrb.TextDocumentView(origin="/run/report", name="Report"),
        row_shares=[1.4, 1.1, 0.35],
    )
    return rrb.Blueprint(
        rrb.Horizontal(scenes, plots, column_shares=[1.1, 1.0]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        time_panel or rrb.TimePanel(state="collapsed", timeline=TIMELINE),
    )


def _geom_archetype(rr, g):
    color = [_rgba8(g.rgba)]
    s = g.size
    if g.kind == "box":
        return rr.Boxes3D(half_sizes=[s[:3]], colors=color, fill_mode="solid")
    if g.kind == "capsule":
        return rr.Capsules3D(lengths=[2 * s[1]], radii=[s[0]], translations=[[0.0, 0.0, -s[1]]], colors=color)
    if g.kind == "cylinder":
        return rr.Cylinders3D(lengths=[2 * s[1]], radii=[s[0]], centers=[[0.0, 0.0, 0.0]], colors=color,
                              fill_mode="solid")
    half = s[:3] if g.kind == "ellipsoid" else [s[0]] * 3
    return rr.Ellipsoids3D(half_sizes=[half], colors=color, fill_mode="solid")


def _series(rr, rec, path, times, values, name, color, width=2.0):
    rec.log(path, rr.SeriesLines(names=name, colors=[color], widths=width), static=True)
    rec.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values, dtype=float)))


def write_rrd(data, path: Path) -> None:
    """Write the RRD for ``data`` (a :class:`sim.rundata.RunData`) to ``path``, with the blueprint."""
    import rerun as rr

    rec = rr.RecordingStream("rsplan", send_properties=True)  # a fresh recording id per run
    rec.save(str(path), default_blueprint=blueprint(data))
    try:
        _log_all(rr, rec, data)
        rec.flush()
    finally:
        rec.disconnect()


def _log_all(rr, rec, data):
    rec.send_recording_name(data.name)
    rec.send_property("rsplan", rr.AnyValues(**{k.replace(" ", "_"): v for k, v in data.metadata().items()}))
    t = np.asarray(data.t, dtype=float)
    times = rr.TimeColumn(TIMELINE, duration=data.t_ns.astype("timedelta64[ns]"))
    s = data.series

    # --- the manipulator, geometry from the MJCF ------------------------------------------------
    rec.log("/world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    paths = body_paths(data)
    for i, p in enumerate(paths):
        rec.send_columns(p, indexes=[times],
                         columns=rr.Transform3D.columns(translation=data.rel_pos[:, i], quaternion=data.rel_quat[:, i]))
    for g in data.geoms:
        gp = f"{paths[g.body]}/geoms/{g.name}"
        rec.log(gp, rr.Transform3D(translation=g.pos, quaternion=g.quat), static=True)
        rec.log(gp, _geom_archetype(rr, g), static=True)
    ee = f"{paths[data.ee_body]}/{data.ee_name}"
    rec.log(ee, rr.Transform3D(translation=data.ee_pos, quaternion=data.ee_quat), static=True)
    rec.log(ee, rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.12], colors=[(230, 30, 30)]), rr.TransformAxes3D(0.5),
            static=True)
    w = data.waypoints
    if len(w):
        plane = np.c_[w[:, :2], np.zeros(len(w))]
        rec.log("/world/path", rr.LineStrips3D([plane], radii=[0.03], colors=[(250, 210, 30)]),
                rr.Points3D(plane, radii=[0.08], colors=[(250, 210, 30)]), static=True)
    ee_xy = np.c_[data.ee_rs[:, :2], np.zeros(len(t))]
    rec.send_columns("/world/ee_xy", indexes=[times],
                     columns=rr.Points3D.columns(positions=ee_xy, radii=np.full(len(t), 0.06)))

    # --- the representation space ----------------------------------------------------------------
    rec.log("/rs", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    pts = data.pgrs_points
    if len(pts):
        r = 0.25 * float(np.min(data.pgrs_cell[:2])) * data.pgrs_every
        rec.log("/rs/pgrs", rr.Points3D(pts, radii=[r], colors=_psi_colors(pts[:, 2])), static=True)
    if len(w):
        rec.log("/rs/path", rr.LineStrips3D([w], radii=[0.04], colors=[(250, 210, 30)]),
                rr.Points3D(w, radii=[0.1], colors=[(250, 210, 30)]), static=True)
    rec.log("/rs/ee", rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.15], colors=[(230, 30, 30)]), static=True)
    rec.send_columns("/rs/ee", indexes=[times], columns=rr.Transform3D.columns(translation=data.ee_rs))

    # --- time series -----------------------------------------------------------------------------
    ends = rr.TimeColumn(TIMELINE, duration=data.t_ns[[0, -1]].astype("timedelta64[ns]"))
    _series(rr, rec, "/plots/base_attitude/measured", times, s["base_attitude_deg"], "measured", (31, 119, 180), 2.5)
    _series(rr, rec, "/plots/base_attitude/predicted", times, s["predicted_deg"], "predicted", (255, 127, 14), 1.5)
    lo, hi = data.limits_deg
    _series(rr, rec, "/plots/base_attitude/limit_lo", ends, [lo, lo], "limit (low)", (214, 39, 40))
    _series(rr, rec, "/plots/base_attitude/limit_hi", ends, [hi, hi], "limit (high)", (214, 39, 40))
    pr = data.practical_deg
    if pr is not None and not np.allclose(pr, data.limits_deg):
        _series(rr, rec, "/plots/base_attitude/practical_lo", ends, [pr[0]] * 2, "practical (low)", (148, 103, 189))
        _series(rr, rec, "/plots/base_attitude/practical_hi", ends, [pr[1]] * 2, "practical (high)", (148, 103, 189))
    _series(rr, rec, "/plots/momentum/linear", times, s["linear_momentum_norm"], "|p| kg m/s", (44, 160, 44))
    _series(rr, rec, "/plots/momentum/angular", times, s["angular_momentum_norm"], "|L| kg m²/s", (148, 103, 189))
    _series(rr, rec, "/plots/drift/tilt", times, s["tilt_deg"], "base tilt deg", (140, 86, 75))
    _series(rr, rec, "/plots/drift/com", times, s["com_drift_m"], "CoM drift m", (127, 127, 127))
    for j, jn in enumerate(data.joint_names):
        c = _PALETTE[j % len(_PALETTE)]
        _series(rr, rec, f"/plots/tracking/{jn}", times, s["joint_error_deg"][:, j], f"{jn} error deg", c)
        _series(rr, rec, f"/plots/joints/{jn}", times, s["theta_deg"][:, j], jn, c)
        _series(rr, rec, f"/plots/joints/{jn}_ref", times, s["theta_ref_deg"][:, j], f"{jn} planned", c, 1.0)
    _series(rr, rec, "/plots/tracking/ee_position", times, s["ee_position_error_m"], "EE position error m",
            (214, 39, 40))
    _series(rr, rec, "/plots/tracking/ee_attitude", times, s["ee_attitude_error_deg"], "EE attitude error deg",
            (227, 119, 194))
    _series(rr, rec, "/plots/tracking/vs_predicted", times, s["diff_from_predicted_deg"],
            "base attitude - predicted deg", (31, 119, 180))

    # --- the complete record -------------------------------------------------------------------
    rec.log("/run/task", rr.TextDocument(f"```toml\n{data.task_text}\n```", media_type="text/markdown"), static=True)
    rec.log("/run/report", rr.TextDocument(f"```json\n{report_json(data.report)}```", media_type="text/markdown"),
            static=True)

