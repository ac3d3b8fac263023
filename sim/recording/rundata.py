"""What a run's recordings hold: one bundle, :class:`RunData`, that both writers draw from.

:func:`prepare` turns the plan and the measured :class:`sim.physics.result.SimResult` into decimated
samples, body transforms relative to their parents, scene geometry read from the compiled
MjModel, PGRS points and the numeric series, so that the MCAP (sim.recording.mcapfile) and the RRD
(sim.recording.rrd) hold the same run. Conventions fixed here, once:

- Quaternions: MuJoCo stores (w, x, y, z); Rerun and Foxglove take (x, y, z, w). Everything in
  :class:`RunData` is already (x, y, z, w), converted by rsplan.core.rotation.to_xyzw.
- Time: simulation time, seconds from the start of the run (MCAP log time in nanoseconds from 0,
  Rerun's ``sim_time`` duration timeline).
- Angles in the recorded series are degrees (as in the JSON report); lengths in metres.
- Decimation: samples are taken every ``stride`` SimResult samples so that the recording rate is
  at most ``rate_hz`` (default :data:`DEFAULT_RATE_HZ` = 25 Hz of simulation time: the paper run
  moves on quintic profiles 20 s long, so 25 Hz draws every curve smoothly while keeping the
  recording cheap; measured cost in docs/recordings.md), plus the first and last samples and the
  samples where a reported extreme occurs (minimum and maximum of the base attitude, peaks of
  momentum, tilt and tracking errors), so that the recorded series' extremes are the report's.
  :func:`sample_indices` is the rule. Where the plan declares geom pairs, the sample of the
  smallest clearance is kept too.
- Clearance (only where the plan declares geom pairs, sim.physics.clearance): the series
  ``clearance_m`` (m, npairs) and :attr:`RunData.clearance` (:func:`clearance_info`: the pairs, the
  margin and the closest moment with its closest points, which the recordings mark in 3-D).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rsplan.core import rotation
from rsplan.planar.kinematics import wrap_angle

DEFAULT_RATE_HZ = 25.0
DEFAULT_MAX_PGRS_POINTS = 50_000
SCHEMA_VERSION = 1

# MuJoCo geom type codes (mjtGeom) that the recorders draw.
_GEOM_KINDS = {2: "sphere", 3: "capsule", 4: "ellipsoid", 5: "cylinder", 6: "box"}


def ordinal(n: int) -> str:
    """1st, 2nd, 3rd, 4th, ... 11th, 12th, 13th, 21st."""
    n = int(n)
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def psi_colors(psi, alpha: int = 90) -> np.ndarray:
    """(n, 4) uint8 RGBA for Psi_e values (rad): a blue -> cyan -> yellow -> red ramp over
    [-pi, pi] (-180 to 180 deg), the PGRS's colour in both recordings and its legend in Rerun."""
    u = np.clip((np.asarray(psi, dtype=float).reshape(-1) + np.pi) / (2 * np.pi), 0.0, 1.0)
    stops = np.array([[40, 60, 200], [40, 200, 220], [240, 220, 40], [220, 50, 40]], dtype=float)
    x = u * (len(stops) - 1)
    i = np.minimum(x.astype(int), len(stops) - 2)
    f = (x - i)[:, None]
    rgb = stops[i] * (1 - f) + stops[i + 1] * f
    return np.c_[np.round(rgb), np.full(len(u), float(alpha))].astype(np.uint8)


@dataclass(frozen=True)
class Geom:
    """One drawable MJCF geom, in its body's frame (from the compiled MjModel)."""

    name: str
    body: int  # index into RunData.bodies
    kind: str  # sphere | capsule | ellipsoid | cylinder | box
    size: np.ndarray  # MuJoCo geom_size: radius / (radius, half-length) / half-sizes
    pos: np.ndarray
    quat: np.ndarray  # xyzw
    rgba: np.ndarray  # 0..1

    @property
    def quat_wxyz(self) -> np.ndarray:
        return rotation.from_xyzw(self.quat)


@dataclass(frozen=True)
class RunData:
    """Everything both recorders write, already decimated and converted.

    Arrays over samples have length m = len(t). ``series`` maps a name to an (m,) or (m, n) array;
    the names, units and meaning are in :data:`SERIES_DOC`.
    """

    name: str
    task_text: str
    report: dict
    t: np.ndarray  # (m,) s
    indices: np.ndarray  # (m,) indices into the SimResult samples
    stride: int
    rate_hz: float  # the nominal recording rate that the stride gives
    source_rate_hz: float  # the SimResult's sample rate
    bodies: tuple[str, ...]  # base first; frame names in both files
    parents: tuple[int, ...]  # index of each body's parent in ``bodies``, -1 for the world
    rel_pos: np.ndarray  # (m, nb, 3) body origin in its parent's frame, m
    rel_quat: np.ndarray  # (m, nb, 4) xyzw, body orientation in its parent's frame
    geoms: tuple[Geom, ...]
    skipped_geoms: tuple[str, ...]  # geoms of a type not drawn (mesh, plane, hfield, ...)
    ee_name: str
    ee_body: int
    ee_pos: np.ndarray  # (3,) site in its body's frame
    ee_quat: np.ndarray  # (4,) xyzw
    ee_rs: np.ndarray  # (m, 3) measured (x, y, Psi_e) relative to the CoM; Psi_e in rad
    waypoints: np.ndarray  # (w, 3) planned path corners (x, y, Psi_e rad), straight between
    pgrs_points: np.ndarray  # (p, 3) float32 PGRS cell centres (x, y, Psi_e rad)
    pgrs_total: int
    pgrs_every: int  # every pgrs_every-th cell along each axis is kept (1 = all)
    pgrs_cell: np.ndarray  # (3,) cell size (m, m, rad)
    joint_names: tuple[str, ...]
    limits_deg: tuple[float, float]
    practical_deg: tuple[float, float] | None
    series: dict = field(default_factory=dict)
    clearance: dict | None = None  # clearance_info of the run's geom pairs; None: the plan declares none

    @property
    def t_ns(self) -> np.ndarray:
        return np.round(self.t * 1e9).astype(np.int64)

    def metadata(self) -> dict[str, str]:
        """The recording's own description, as string pairs (MCAP metadata; Rerun properties)."""
        return {
            "schema_version": str(SCHEMA_VERSION),
            "name": self.name,
            "time": "simulation time, s from the start of the run (MCAP log_time in ns)",
            "samples": str(len(self.t)),
            "rate_hz": f"{self.rate_hz:g}",
            "source_rate_hz": f"{self.source_rate_hz:g}",
            "stride": str(self.stride),
            "decimation": (f"every {ordinal(self.stride)} SimResult sample ({self.rate_hz:g} Hz of simulation "
                           "time), plus the first and last samples and those where a reported extreme "
                           "occurs (base attitude min/max, peaks of momentum, tilt and tracking errors)"),
            "quaternions": "x, y, z, w",
            "angles": "degrees in the numeric series; Psi_e in rad along z of the rs frame",
            "pgrs": (f"{len(self.pgrs_points)} of {self.pgrs_total} cells"
                     + ("" if self.pgrs_every == 1 else
                        f", subsampled: every {ordinal(self.pgrs_every)} cell along x, y and Psi_e")),
            "skipped_geoms": ", ".join(self.skipped_geoms) or "none",
        }


SERIES_DOC = {
    "base_attitude_deg": "measured base attitude about z (unwrapped), deg",
    "predicted_deg": "planner's predicted base attitude, deg",
    "diff_from_predicted_deg": "measured minus predicted base attitude, deg",
    "tilt_deg": "angle between the base z axis and the world z axis, deg",
    "linear_momentum": "(m, 3) system linear momentum, kg m/s",
    "angular_momentum": "(m, 3) system angular momentum about the CoM, kg m^2/s",
    "linear_momentum_norm": "|linear momentum|, kg m/s",
    "angular_momentum_norm": "|angular momentum|, kg m^2/s",
    "com_drift_m": "distance of the system CoM from its start, m",
    "theta_deg": "(m, n) measured joint angles, deg",
    "theta_dot_deg_s": "(m, n) measured joint rates, deg/s",
    "theta_ref_deg": "(m, n) planned joint angles, deg",
    "theta_dot_ref_deg_s": "(m, n) planned joint rates, deg/s",
    "torque_nm": "(m, n) joint torques, N m",
    "joint_error_deg": "(m, n) measured minus planned joint angles, deg",
    "ee_position_error_m": "|measured - planned| end-effector position in the CoM frame, m",
    "ee_attitude_error_deg": "measured minus planned end-effector attitude, wrapped, deg",
    "clearance_m": "(m, npairs) each declared geom pair's signed distance (MuJoCo's geom distance sensor), m",
}


def clearance_info(run) -> dict:
    """What the recordings show of a sim.physics.clearance.ClearanceRun besides its series: the
    pairs' ``labels``, ``margin_m``, and the closest moment: ``closest`` (the pair's label),
    ``min_m``, ``t_s`` and ``fromto`` (6,) its closest points, world frame, m."""
    return {"labels": tuple(run.labels), "margin_m": float(run.margin_m), "closest": run.labels[run.closest],
            "min_m": float(run.min_clearance_m), "t_s": float(run.closest_t_s),
            "fromto": np.asarray(run.fromto, dtype=float).copy()}


def _source_dt(t: np.ndarray) -> float:
    d = np.diff(t)
    d = d[d > 0]
    return float(np.median(d)) if len(d) else 0.0


def sample_indices(result, rate_hz: float = DEFAULT_RATE_HZ) -> tuple[np.ndarray, int]:
    """The SimResult samples that are recorded, and the stride (see the module doc)."""
    t = np.asarray(result.t, dtype=float)
    k = len(t)
    if k == 0:
        return np.zeros(0, dtype=int), 1
    dt = _source_dt(t)
    stride = max(1, int(np.floor((1.0 / rate_hz) / dt + 1e-9))) if dt > 0 and rate_hz > 0 else 1
    keep = set(range(0, k, stride))
    keep.add(k - 1)
    psi = np.asarray(result.base_attitude)
    keep.update((int(np.argmin(psi)), int(np.argmax(psi))))
    for arr in _peak_series(result):
        keep.add(int(np.argmax(arr)))
    cl = getattr(result, "clearance", None)
    if cl is not None and np.shape(cl.sample_m) == (k, len(cl.labels)) and len(cl.labels):
        keep.add(int(np.argmin(np.min(cl.sample_m, axis=1))))
    return np.array(sorted(keep), dtype=int), stride


def _ee_errors(result):
    ee = np.asarray(result.ee_pose, dtype=float)
    ref = np.asarray(result.ee_ref, dtype=float)
    pos = np.hypot(ee[:, 0] - ref[:, 0], ee[:, 1] - ref[:, 1])
    att = wrap_angle(ee[:, 2] - ref[:, 2])
    return pos, att


def _peak_series(result):
    pos, att = _ee_errors(result)
    com = np.asarray(result.com, dtype=float)
    return [np.linalg.norm(result.linear_momentum, axis=1), np.linalg.norm(result.angular_momentum, axis=1),
            np.asarray(result.base_tilt), np.abs(np.asarray(result.base_attitude) - result.psi0_pred),
            np.abs(np.asarray(result.theta) - result.theta_ref).max(axis=1) if np.size(result.theta) else
            np.zeros(len(result.t)), pos, np.abs(att), np.linalg.norm(com - com[:1], axis=1)]


def _pgrs_points(plan, max_points: int):
    sp = plan.spaces
    grid = plan.task.grid
    cell = np.asarray(grid.cell_size, dtype=float)
    if sp is None:
        return np.zeros((0, 3), np.float32), 0, 1, cell
    mask = np.asarray(sp.pgrs, dtype=bool)
    total = int(mask.sum())
    every = 1
    if max_points > 0 and total > max_points:
        every = int(np.ceil((total / max_points) ** (1.0 / 3.0)))
        while True:
            sub = mask[::every, ::every, ::every]
            if sub.sum() <= max_points:
                break
            every += 1
    idx = np.argwhere(mask[::every, ::every, ::every]) * every
    centres = -np.asarray(grid.size, dtype=float) / 2.0 + (idx + 0.5) * cell
    return centres.astype(np.float32), total, every, cell


def _scene_from_model(model, body_names, site_name: str = "end_effector"):
    """Bodies, their parents, drawable geoms and the end-effector site, from the MjModel."""
    import mujoco

    ids = []
    for name in body_names:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise ValueError(f"body {name!r} of the SimResult is not in the model")
        ids.append(bid)
    pos_of = {bid: i for i, bid in enumerate(ids)}
    parents = tuple(pos_of.get(int(model.body_parentid[b]), -1) for b in ids)
    geoms, skipped = [], []
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        if b not in pos_of:
            continue
        name = model.geom(g).name or f"geom{g}"
        kind = _GEOM_KINDS.get(int(model.geom_type[g]))
        rgba = np.array(model.geom_rgba[g], dtype=float)
        if kind is None:
            skipped.append(name)
            continue
        if rgba[3] <= 0:
            continue
        geoms.append(Geom(name=name, body=pos_of[b], kind=kind, size=np.array(model.geom_size[g], dtype=float),
                          pos=np.array(model.geom_pos[g], dtype=float),
                          quat=rotation.to_xyzw(model.geom_quat[g]), rgba=rgba))
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site_name)
    if sid >= 0 and int(model.site_bodyid[sid]) in pos_of:
        ee = ("end_effector", pos_of[int(model.site_bodyid[sid])], np.array(model.site_pos[sid], float),
              rotation.to_xyzw(model.site_quat[sid]))
    else:
        ee = ("end_effector", len(ids) - 1, np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0]))
    return parents, tuple(geoms), tuple(skipped), ee


def _joint_names(plan, n: int) -> tuple[str, ...]:
    try:
        names = tuple(plan.kin.chain.joint_names)
        if len(names) == n:
            return names
    except AttributeError:
        pass
    return tuple(f"joint{i + 1}" for i in range(n))


def prepare(plan, result, report: dict, *, rate_hz: float = DEFAULT_RATE_HZ,
            max_pgrs_points: int = DEFAULT_MAX_PGRS_POINTS) -> RunData:
    """Build the bundle both recorders write (see the module doc for the conventions)."""
    from rsplan.model.robot import load_robot

    robot = load_robot(result.model_path or plan.task.model_path, plan.task.robot)
    model = robot.model
    idx, stride = sample_indices(result, rate_hz)
    t = np.asarray(result.t, dtype=float)[idx]
    src_dt = _source_dt(np.asarray(result.t, dtype=float))
    source_rate = 1.0 / src_dt if src_dt > 0 else 0.0

    bodies = tuple(result.body_names)
    parents, geoms, skipped, (ee_name, ee_body, ee_pos, ee_quat) = _scene_from_model(model, bodies, robot.site)
    bp = np.asarray(result.body_pos, dtype=float)[idx]
    bq = np.asarray(result.body_quat, dtype=float)[idx]
    bq = bq / np.linalg.norm(bq, axis=-1, keepdims=True)
    rel_pos = np.empty_like(bp)
    rel_q = np.empty_like(bq)
    for i, par in enumerate(parents):
        if par < 0:
            rel_pos[:, i] = bp[:, i]
            rel_q[:, i] = bq[:, i]
        else:
            inv = rotation.conj(bq[:, par])
            rel_pos[:, i] = rotation.rotate(inv, bp[:, i] - bp[:, par])
            rel_q[:, i] = rotation.mul(inv, bq[:, i])

    pts, total, every, cell = _pgrs_points(plan, max_pgrs_points)
    lim = plan.task.limits
    limits_deg = (float(np.degrees(lim[0])), float(np.degrees(lim[1])))
    practical = None if plan.practical is None else (float(np.degrees(plan.practical[0])),
                                                     float(np.degrees(plan.practical[1])))
    theta = np.asarray(result.theta, dtype=float)[idx]
    n = theta.shape[1]
    pos_err, att_err = _ee_errors(result)
    com = np.asarray(result.com, dtype=float)
    psi = np.asarray(result.base_attitude, dtype=float)[idx]
    pred = np.asarray(result.psi0_pred, dtype=float)[idx]
    lin = np.asarray(result.linear_momentum, dtype=float)[idx]
    ang = np.asarray(result.angular_momentum, dtype=float)[idx]
    series = {
        "base_attitude_deg": np.degrees(psi),
        "predicted_deg": np.degrees(pred),
        "diff_from_predicted_deg": np.degrees(psi - pred),
        "tilt_deg": np.degrees(np.asarray(result.base_tilt, dtype=float)[idx]),
        "linear_momentum": lin,
        "angular_momentum": ang,
        "linear_momentum_norm": np.linalg.norm(lin, axis=1),
        "angular_momentum_norm": np.linalg.norm(ang, axis=1),
        "com_drift_m": np.linalg.norm(com - com[:1], axis=1)[idx],
        "theta_deg": np.degrees(theta),
        "theta_dot_deg_s": np.degrees(np.asarray(result.theta_dot, dtype=float)[idx]),
        "theta_ref_deg": np.degrees(np.asarray(result.theta_ref, dtype=float)[idx]),
        "theta_dot_ref_deg_s": np.degrees(np.asarray(result.theta_dot_ref, dtype=float)[idx]),
        "torque_nm": np.asarray(result.torque, dtype=float)[idx],
        "joint_error_deg": np.degrees(theta - np.asarray(result.theta_ref, dtype=float)[idx]),
        "ee_position_error_m": pos_err[idx],
        "ee_attitude_error_deg": np.degrees(att_err[idx]),
    }
    cl = getattr(result, "clearance", None)
    if cl is not None:
        series["clearance_m"] = np.asarray(cl.sample_m, dtype=float)[idx]
    waypoints = np.zeros((0, 3)) if plan.waypoints is None else np.asarray(plan.waypoints, dtype=float)
    return RunData(
        name=plan.task.name, task_text=plan.task.text, report=report, t=t, indices=idx, stride=stride,
        rate_hz=(source_rate / stride if source_rate else 0.0), source_rate_hz=source_rate,
        bodies=bodies, parents=parents, rel_pos=rel_pos, rel_quat=rotation.to_xyzw(rel_q), geoms=geoms,
        skipped_geoms=skipped, ee_name=ee_name, ee_body=ee_body, ee_pos=ee_pos, ee_quat=ee_quat,
        ee_rs=np.asarray(result.ee_pose, dtype=float)[idx], waypoints=waypoints, pgrs_points=pts,
        pgrs_total=total, pgrs_every=every, pgrs_cell=cell, joint_names=_joint_names(plan, n),
        limits_deg=limits_deg, practical_deg=practical, series=series,
        clearance=None if cl is None else clearance_info(cl))


scene_from_model = _scene_from_model  # also the spatial recording's (sim.recording.spatial)
