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
  ``tracking/{joint<i>,ee_position,ee_attitude,vs_predicted}``, ``joints/{<joint>,<joint>_ref}``;
  where the plan declares geom pairs, ``clearance/{pair<i>_<label>,margin}`` (m), the first tab.
- ``/world/clearance/closest`` (with geom pairs): the closest pair's closest points and the line
  between them, logged at the moment of the smallest clearance, labelled with the pair and value.
- ``/run/task`` and ``/run/report``: the task file and the JSON report (``TextDocument``), and a
  recording property ``rsplan`` with the recording's metadata.

Bulk series go through ``send_columns`` (one call per entity, not per sample).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from rsplan.core.jsonio import json_text as report_json
from rsplan.core.jsonio import without_wall_times

from sim.recording.rundata import psi_colors

TIMELINE = "sim_time"

_PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
            (140, 86, 75), (227, 119, 194), (127, 127, 127)]


def _rgba8(rgba) -> list[int]:
    return [int(round(255 * float(np.clip(c, 0.0, 1.0)))) for c in rgba]


def _psi_colors(psi) -> np.ndarray:
    return psi_colors(psi)


def body_paths(data) -> list[str]:
    """Entity path of each recorded body (the robot's kinematic tree under /world)."""
    paths: list[str] = []
    for name, par in zip(data.bodies, data.parents):
        parent = "/world" if par < 0 else paths[par]
        paths.append(f"{parent}/{name}")
    return paths


def task_points(data) -> np.ndarray:
    """(k, 3) world points the manipulator view must show: the start and goal (the path's first
    and last corners), every corner, the measured end-effector track and the base's track, in the
    plane (the motion is planar; the CoM starts at the origin of /world)."""
    parts = [np.zeros((1, 3))]
    if len(data.waypoints):
        parts.append(np.c_[data.waypoints[:, :2], np.zeros(len(data.waypoints))])
    if len(data.ee_rs):
        parts.append(np.c_[data.ee_rs[:, :2], np.zeros(len(data.ee_rs))])
    if data.rel_pos.size:
        parts.append(np.asarray(data.rel_pos[:, 0], dtype=float))  # the base's parent is the world
    return np.vstack(parts)


def framing(points, *, margin_m: float = 0.5, direction=(0.3, -1.0, 1.1), fov_deg: float = 60.0):
    """An eye position and look target from which every point of ``points`` (k, 3) is in view:
    the bounding sphere (plus ``margin_m``) seen from ``direction`` at the distance where it fills
    a ``fov_deg`` cone (a little narrower than Rerun's default field of view, so nothing touches
    the edge)."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    centre = (lo + hi) / 2
    radius = float(np.linalg.norm(hi - lo)) / 2 + margin_m
    d = np.asarray(direction, dtype=float)
    d /= np.linalg.norm(d)
    dist = radius / np.sin(np.radians(fov_deg) / 2)
    return (centre + dist * d).tolist(), centre.tolist()


def legend_corner(t, series, *, span=None) -> str:
    """The plot corner that the data leave emptiest, for the legend: the samples of all ``series``
    (each an (m,) array over ``t``) in each corner box (the outer 35% of time, and of the value
    range ``span``, default the data's own, as much as a legend of that many lines is tall),
    first of RightTop, LeftTop, RightBottom, LeftBottom on a tie."""
    t = np.asarray(t, dtype=float)
    ys = [np.asarray(v, dtype=float) for v in series]
    lo, hi = span if span is not None else (min(float(np.nanmin(y)) for y in ys), max(float(np.nanmax(y)) for y in ys))
    tt = (t - t[0]) / max(t[-1] - t[0], 1e-12)
    tall = min(0.9, 0.1 + 0.08 * len(ys))  # a legend line is about 8% of a plot's height
    score = {}
    for corner, right, top in (("RightTop", True, True), ("LeftTop", False, True),
                               ("RightBottom", True, False), ("LeftBottom", False, False)):
        in_t = tt >= 0.65 if right else tt <= 0.35
        n = 0
        for y in ys:
            u = (y - lo) / max(hi - lo, 1e-12) if hi > lo else np.full(len(y), 0.5)
            n += int(np.count_nonzero(in_t & ((u >= 1 - tall) if top else (u <= tall))))
        score[corner] = n
    return min(score, key=lambda c: score[c])  # dicts keep order: ties go to the first


def _plot(rrb, name, origin, contents=None, corner=None, y_range=None):
    legend = rrb.PlotLegend(visible=False) if corner is None else rrb.PlotLegend(corner=corner, visible=True)
    axis = rrb.ScalarAxis(range=y_range) if y_range is not None else None
    return rrb.TimeSeriesView(origin=origin, contents=contents or "$origin/**", name=name, plot_legend=legend,
                              axis_y=axis)


def _attitude_span(data):
    s = data.series
    vals = [np.nanmin(s["base_attitude_deg"]), np.nanmax(s["base_attitude_deg"]), *data.limits_deg]
    lo, hi = float(min(vals)), float(max(vals))
    pad = 0.35 * (hi - lo) + 1e-9  # room above and below the limit lines for the legend
    return lo - pad, hi + pad


def _plots(rrb, data):
    """The time series, one unit per plot, the unit in the plot's name (Rerun 0.41 has no axis
    title), a legend only where a plot has more than one series, in its emptiest corner."""
    s, t = data.series, data.t
    span = _attitude_span(data)
    att = [s["base_attitude_deg"], s["predicted_deg"], np.full(len(t), data.limits_deg[0]),
           np.full(len(t), data.limits_deg[1])]
    joints = [s["theta_deg"][:, j] for j in range(s["theta_deg"].shape[1])] if len(t) else []
    errs = [s["joint_error_deg"][:, j] for j in range(s["joint_error_deg"].shape[1])] if len(t) else []
    first = []
    if data.clearance is not None:  # the plan's geom pairs: their clearance, the first tab
        cl = np.asarray(s["clearance_m"], dtype=float).reshape(len(t), -1)
        lines = [cl[:, i] for i in range(cl.shape[1])] + [np.full(len(t), data.clearance["margin_m"])]
        first = [_plot(rrb, "Clearance (m): each geom pair, the margin", "/plots/clearance",
                       corner=legend_corner(t, lines) if len(t) else "RightTop")]
    return rrb.Vertical(
        _plot(rrb, "Base attitude, measured − predicted (deg)", "/plots/tracking",
              "/plots/tracking/vs_predicted"),
        _plot(rrb, "Base attitude (deg): measured, predicted, limits", "/plots/base_attitude",
              corner=legend_corner(t, att, span=span) if len(t) else "RightTop", y_range=span),
        rrb.Tabs(
            *first,
            _plot(rrb, "Joint angles (deg)", "/plots/joints", corner=legend_corner(t, joints) if joints else None),
            _plot(rrb, "Joint tracking errors (deg)", "/plots/tracking",
                  [f"/plots/tracking/{jn}" for jn in data.joint_names],
                  corner=legend_corner(t, errs) if len(errs) > 1 else None),
            _plot(rrb, "End-effector position error (m)", "/plots/tracking", "/plots/tracking/ee_position"),
            _plot(rrb, "End-effector attitude error (deg)", "/plots/tracking", "/plots/tracking/ee_attitude"),
            _plot(rrb, "Linear momentum |p| (kg m/s)", "/plots/momentum", "/plots/momentum/linear"),
            _plot(rrb, "Angular momentum |L| (kg m²/s)", "/plots/momentum", "/plots/momentum/angular"),
            _plot(rrb, "Base tilt (deg)", "/plots/drift", "/plots/drift/tilt"),
            _plot(rrb, "CoM drift (m)", "/plots/drift", "/plots/drift/com"),
            active_tab=0,
        ),
        row_shares=[1.0, 1.2, 1.1],
    )


def blueprint(data, *, time_panel=None):
    """The default layout: the report's verdict and the two 3D views on the left, the time series
    on the right (measured − predicted base attitude on top).

    ``time_panel`` replaces the default time panel (used to pose screenshots).
    """
    import rerun.blueprint as rrb

    eye, target = framing(task_points(data))
    rs_eye, rs_target = framing(_rs_extent(data), margin_m=0.0, direction=(0.25, -1.0, 0.7))
    scenes = rrb.Vertical(
        rrb.TextDocumentView(origin="/run/report", name="Report: verdict first"),
        rrb.Spatial3DView(origin="/world", name="Manipulator (world frame): start, goal, path",
                          eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0.0, 0.0, 1.0])),
        rrb.Spatial3DView(origin="/rs", name="Representation space: x (m), y (m), Ψe (deg); PGRS coloured by Ψe",
                          eye_controls=rrb.EyeControls3D(position=rs_eye, look_target=rs_target,
                                                         eye_up=[0.0, 0.0, 1.0])),
        row_shares=[0.45, 1.4, 1.1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(scenes, _plots(rrb, data), column_shares=[1.1, 1.0]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        time_panel or rrb.TimePanel(state="collapsed", timeline=TIMELINE),
    )


def _rs_extent(data) -> np.ndarray:
    """Corners of the drawn representation space: the PGRS, the path and Psi_e's axis (+-pi)."""
    parts = [np.array([[0.0, 0.0, -np.pi], [0.0, 0.0, np.pi]])]
    for a in (data.pgrs_points, data.waypoints):
        if len(a):
            parts.append(np.asarray(a, dtype=float))
    return np.vstack(parts)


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
    """Write the RRD for ``data`` (a :class:`sim.recording.rundata.RunData`) to ``path``, with the blueprint."""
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
    times = rr.TimeColumn(TIMELINE, duration=data.t_ns.astype("timedelta64[ns]"))
    _log_robot(rr, rec, data, times)
    _log_rs(rr, rec, data, times)
    _log_rs_axes(rr, rec, data)
    _log_series(rr, rec, data, times)
    rec.log("/run/task", rr.TextDocument(f"```toml\n{data.task_text}\n```", media_type="text/markdown"), static=True)
    rec.log("/run/report", rr.TextDocument(report_markdown(without_wall_times(data.report)), media_type="text/markdown"), static=True)


def _log_robot(rr, rec, data, times):
    """The manipulator, geometry from the MJCF, and the planned path in the world plane."""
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
        labels = ["start"] + [""] * (len(w) - 2) + ["goal"] if len(w) >= 2 else ["start"]
        rec.log("/world/path", rr.LineStrips3D([plane], radii=[0.03], colors=[(250, 210, 30)]),
                rr.Points3D(plane, radii=[0.08], colors=[(250, 210, 30)], labels=labels, show_labels=True),
                static=True)
    ee_xy = np.c_[data.ee_rs[:, :2], np.zeros(len(data.t))]
    rec.send_columns("/world/ee_xy", indexes=[times],
                     columns=rr.Points3D.columns(positions=ee_xy, radii=np.full(len(data.t), 0.06)))


def _log_rs(rr, rec, data, times):
    """The representation space: PGRS cells coloured by Psi_e, the path, the measured pose."""
    rec.log("/rs", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    pts = data.pgrs_points
    if len(pts):
        r = 0.25 * float(np.min(data.pgrs_cell[:2])) * data.pgrs_every
        rec.log("/rs/pgrs", rr.Points3D(pts, radii=[r], colors=_psi_colors(pts[:, 2])), static=True)
    w = data.waypoints
    if len(w):
        rec.log("/rs/path", rr.LineStrips3D([w], radii=[0.04], colors=[(250, 210, 30)]),
                rr.Points3D(w, radii=[0.1], colors=[(250, 210, 30)]), static=True)
    rec.log("/rs/ee", rr.Points3D([[0.0, 0.0, 0.0]], radii=[0.15], colors=[(230, 30, 30)]), static=True)
    rec.send_columns("/rs/ee", indexes=[times], columns=rr.Transform3D.columns(translation=data.ee_rs))


PSI_TICKS_DEG = (-180, -90, 0, 90, 180)


def rs_axes(data):
    """The representation space's axes, drawn: where they start (the PGRS's low x, y corner,
    Psi_e = -180 deg), their three vectors and names, and the Psi_e ticks in degrees. The
    vertical axis is Psi_e in rad (1 unit = 57.3 deg, in proportion with x and y in metres); its
    labels are degrees, like every other angle of the run."""
    pts = data.pgrs_points if len(data.pgrs_points) else np.zeros((1, 3))
    lo = np.asarray(pts, dtype=float).min(axis=0)
    hi = np.asarray(pts, dtype=float).max(axis=0)
    origin = np.array([lo[0] - 1.0, lo[1] - 1.0, -np.pi])
    vectors = np.array([[hi[0] - lo[0] + 2.0, 0.0, 0.0], [0.0, hi[1] - lo[1] + 2.0, 0.0], [0.0, 0.0, 2 * np.pi]])
    names = ["x (m)", "y (m)", ""]  # Psi_e's name is above its colour bar (rs_axes' ticks)
    ticks = np.array([[origin[0], origin[1], np.radians(d)] for d in PSI_TICKS_DEG]
                     + [[origin[0], origin[1], np.pi + 0.9]])
    tick_labels = [f"{d:+d}°" if d else "0°" for d in PSI_TICKS_DEG] + ["Ψe (deg)"]
    return origin, vectors, names, ticks, tick_labels


def _log_rs_axes(rr, rec, data):
    """Named axes and the colour legend of Psi_e: the vertical axis is a colour bar in the PGRS's
    own ramp, with ticks labelled in degrees."""
    origin, vectors, names, ticks, tick_labels = rs_axes(data)
    rec.log("/rs/axes", rr.Arrows3D(origins=[origin] * 3, vectors=vectors, labels=names, show_labels=True,
                                    colors=[(200, 200, 200)] * 2 + [(120, 120, 120)], radii=[0.02]), static=True)
    z = np.linspace(-np.pi, np.pi, 61)
    bar = np.c_[np.full(len(z), origin[0]), np.full(len(z), origin[1]), z]
    strips = [bar[i:i + 2] for i in range(len(z) - 1)]
    colors = _psi_colors((z[:-1] + z[1:]) / 2)
    colors[:, 3] = 255
    rec.log("/rs/axes/psi_legend", rr.LineStrips3D(strips, radii=[0.12], colors=colors), static=True)
    tick_colors = _psi_colors(ticks[:, 2])
    tick_colors[:, 3] = 255
    tick_colors[-1] = (200, 200, 200, 255)  # the axis name
    rec.log("/rs/axes/psi_ticks", rr.Points3D(ticks, radii=[0.16], colors=tick_colors, labels=tick_labels,
                                               show_labels=True), static=True)


def _log_series(rr, rec, data, times):
    """Every time series (styled once with static SeriesLines, then one send_columns each)."""
    s = data.series
    ends = rr.TimeColumn(TIMELINE, duration=data.t_ns[[0, -1]].astype("timedelta64[ns]"))
    _series(rr, rec, "/plots/base_attitude/measured", times, s["base_attitude_deg"], "measured", (31, 119, 180), 3.0)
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
            "measured - predicted deg", (31, 119, 180))
    if data.clearance is not None:
        log_clearance(rr, rec, times, data.t_ns, s["clearance_m"], data.clearance, root="/world", radius=0.03)


def clearance_entity(i: int, label: str) -> str:
    """The entity name of pair ``i`` under ``/plots/clearance``: ``pair<i>_`` and its label with
    anything but letters, digits and ``_`` as ``_`` (a label holds ``/``, an entity separator)."""
    return f"pair{i}_" + "".join(c if c.isalnum() or c == "_" else "_" for c in label)


def log_clearance(rr, rec, times, t_ns, distances, info: dict, *, root: str, radius: float):
    """The clearance series, one per pair, and the margin (``/plots/clearance``), and the closest
    pair's closest points at its closest moment (``<root>/clearance/closest``, world frame);
    ``info``: sim.recording.rundata.clearance_info; ``distances`` (m, npairs) at ``times``."""
    d = np.asarray(distances, dtype=float).reshape(len(t_ns), -1)
    for i, label in enumerate(info["labels"]):
        _series(rr, rec, f"/plots/clearance/{clearance_entity(i, label)}", times, d[:, i], f"{label} m",
                _PALETTE[i % len(_PALETTE)])
    ends = rr.TimeColumn(TIMELINE, duration=np.asarray(t_ns)[[0, -1]].astype("timedelta64[ns]"))
    m = float(info["margin_m"])
    _series(rr, rec, "/plots/clearance/margin", ends, [m, m], "margin m", (214, 39, 40), 1.5)
    ft = np.asarray(info["fromto"], dtype=float).reshape(2, 3)
    rec.set_time(TIMELINE, duration=np.timedelta64(int(round(info["t_s"] * 1e9)), "ns"))
    text = f"closest: {info['closest']}, {info['min_m']:.4g} m at t = {info['t_s']:.3f} s"
    rec.log(f"{root}/clearance/closest", rr.LineStrips3D([ft], radii=[radius / 3], colors=[(230, 30, 30)]),
            rr.Points3D(ft, radii=[radius], colors=[(230, 30, 30)], labels=[text, ""], show_labels=True))
    rec.reset_time()


def _fmt(v) -> str:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return str(v)
    return f"{v:.4g}"


def report_markdown(report: dict) -> str:
    """The report panel: the verdict and why on the first lines, the checks as a table, then
    the complete JSON report."""
    verdict = str(report.get("verdict", "no verdict")).upper()
    lines = [f"## {verdict}: {report.get('name', '')}", ""]
    planner = report.get("planner")
    planner = planner.get("name", planner) if isinstance(planner, dict) else planner
    lines.append(f"realizable: **{report.get('realizable')}** ({report.get('reason', '')})"
                 + (f"; planner: {planner}" if planner else ""))
    for f in report.get("failures") or []:
        lines.append(f"- failed: {f}")
    checks = report.get("checks") or []
    if checks:
        lines += ["", "| check | value | limit | ok |", "| --- | --- | --- | --- |"]
        lines += [f"| {c.get('figure', '')} | {_fmt(c.get('value'))} | {c.get('limit', '')} | "
                  f"{'yes' if c.get('ok') else '**no**'} |" for c in checks]
    return "\n".join(lines) + f"\n\n```json\n{report_json(report)}```\n"


geom_archetype = _geom_archetype  # also the spatial recording's (sim.recording.spatial)
