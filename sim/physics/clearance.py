"""The clearance a run keeps: contacts on for the plan's geom pairs, and each pair's distance at
every physics step, measured by MuJoCo's own sensors.

A plan carries ``plan.collision`` (rsplan.model.collision.CollisionSet: the geom pairs it keeps
clear and the margin). When that set is empty, switched off or absent, nothing here runs: the
plant, the run and the report are what they are without it, bit for bit.

**The plant** (:func:`arm_contacts`, on the MjSpec the sim compiles, sim.physics.plant):

- every geom's ``contype``/``conaffinity`` is set to 0, the file's own ``<pair>``s are removed
  and ``mjDSBL_CONTACT`` is cleared; then one explicit pair (``MjSpec.add_pair``, margin and gap
  0) per declared pair. So MuJoCo's collision pipeline tests exactly the declared pairs, and a
  collision is a contact, with its force, in the physics. The geoms' own margins are untouched.
- A pair's geom ids are those of the planning model, compiled from the same kind of spec: each
  is mapped by id to the spec's geom list (the compiled order, checked by name and body) and,
  where the executed model is another file, by the geom's label (rsplan.model.collision.geom_label).
  A geom that the executed model lacks is a SimError naming the pair.
- Per pair, two sensors after the sim's own: a geom distance sensor (``mjSENS_GEOMDIST``, the
  signed distance by ``mj_geomDistance``; negative: penetration depth) with a cutoff larger
  than any distance in the model (:func:`distance_cutoff`), and a contact sensor
  (``mjSENS_CONTACT``, data ``found force``, reduced to the net force) that says whether
  MuJoCo's collision detection found the pair in contact and how hard it pushes.

**The run** (:class:`ClearanceTracker`, fed with the sensor rows of every physics step as the
rollout returns them): each pair's smallest distance and when, the overall smallest with its pair
and time (and the full physics state of that step, from which the closest points are computed at
the end), and the steps in contact (the contact sensor found the pair, or its distance <= 0):
how many, the first, with its pair, and the largest contact force. The result is a
:class:`ClearanceRun`: the report's keys, the run's ``collision`` block, the verdict's checks
and the series the recordings plot.

**Cost**, measured on the paper arm (RK4 at 1 ms, ``mujoco.rollout``, a shared 2-core machine;
box-capsule and capsule-capsule pairs, 9.1 us a step without): the two sensors of a pair about
0.24 us a step; the contacts themselves, which MuJoCo detects at each of RK4's four stages,
about 0.55 us a pair and step, plus about 2 us a step for turning contacts on at all; the
tracker's numpy work, once a chunk, about 0.1 us a pair and step. Three pairs: +4.3 us a step.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.model.collision import geom_label

from sim.errors import SimError

PREFIX = "rsplan_"  # sim.physics.plant's prefix of everything the sim adds to the spec
CONTACT_DATA = 1 | 2  # the contact sensor's data: found, force (mjtConDataField bits)
CONTACT_NETFORCE = 3  # reduce: the net force of all the pair's contacts (mjtConReduce)
CONTACT_WIDTH = 4  # found, then the force (3)


def contacts_off(spec) -> None:
    """No pair declared: contacts off in the executed model (a plan's collision stage found none
    that can touch, or the model declares none), so that MuJoCo spends nothing on collisions:
    the run's contacts are exactly the declared pairs'."""
    import mujoco

    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT


def active(collision) -> bool:
    """Whether ``collision`` (a CollisionSet or None) asks a run to verify anything."""
    return collision is not None and bool(getattr(collision, "enabled", True)) and len(collision.pairs) > 0


@dataclass(frozen=True)
class ClearanceSensors:
    """What a plant with armed contacts holds for the run.

    Attributes:
      labels: each pair's label as the plan names it (``geom1 / geom2``).
      geoms: (npairs, 2) the pairs' geom ids in the executed model.
      margin_m: the clearance every pair must keep, m; cutoff_m: the distance sensors' cutoff, m.
      distance: slice of ``sensordata``: the npairs distances, m.
      contact: slice of ``sensordata``: npairs rows of (found, force x, y, z N).
      ruled_out: the plan's (label, why) of pairs that need no check.
    """

    labels: tuple[str, ...]
    geoms: np.ndarray
    margin_m: float
    cutoff_m: float
    distance: slice
    contact: slice
    ruled_out: tuple = ()

    @property
    def n(self) -> int:
        return len(self.labels)


def distance_cutoff(model) -> float:
    """A distance no two geoms of ``model`` can be apart by, m: twice the reach of the system's
    geoms from its root bodies (the lengths of the body offsets down the tree, the joints'
    anchors, each geom's offset and bounding radius) plus the farthest world-fixed geom from the
    origin, plus 1 m. The system's centre of mass stays at the origin, so the root stays within
    the reach of it."""
    reach = np.zeros(model.nbody)
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        joints = range(int(model.body_jntadr[b]), int(model.body_jntadr[b]) + int(model.body_jntnum[b]))
        anchors = sum(2.0 * float(np.linalg.norm(model.jnt_pos[j])) for j in joints)
        reach[b] = (reach[parent] if parent else 0.0) + float(np.linalg.norm(model.body_pos[b])) + anchors
    system, world = 0.0, 0.0
    for g in range(model.ngeom):
        b = int(model.geom_bodyid[g])
        r = float(np.linalg.norm(model.geom_pos[g])) + float(model.geom_rbound[g])
        if int(model.body_weldid[b]) == 0:
            world = max(world, reach[b] + r)
        else:
            system = max(system, reach[b] + r)
    return 2.0 * system + world + 1.0


def _spec_geom(spec_geoms, probe, label: str, gid: int, path, pair_label: str) -> int:
    """The id, in ``probe`` (the spec compiled as it stands), of the plan's geom ``label`` (id
    ``gid`` in the planning model); SimError when the executed model lacks it."""
    if not (0 <= gid < probe.ngeom and geom_label(probe, gid) == label):
        found = [k for k in range(probe.ngeom) if geom_label(probe, k) == label]
        if len(found) != 1:
            raise SimError(f"{path}: the plan's collision pair {pair_label}: the executed model has "
                           f"{'no' if not found else 'more than one'} geom {label!r}")
        gid = found[0]
    g = spec_geoms[gid]
    body = probe.body(int(probe.geom_bodyid[gid])).name
    if (g.name or "") != (probe.geom(gid).name or "") or g.parent.name != body:
        raise SimError(f"{path}: the plan's collision pair {pair_label}: geom {label!r} cannot be found in the "
                       "model's specification (its geoms are not in the compiled order)")
    return gid


def arm_contacts(spec, collision, path) -> tuple:
    """Turn contacts on in ``spec`` for exactly the pairs of ``collision`` and add the distance
    and contact sensors (the module docstring). Returns what :func:`clearance_sensors` reads
    once the spec is compiled. SimError for a pair the model cannot hold."""
    import mujoco

    probe = spec.compile()  # the geoms' ids and labels, as the planner's model numbers them
    geoms = list(spec.geoms)
    names = {probe.geom(k).name for k in range(probe.ngeom)}
    ids = np.array([[_spec_geom(geoms, probe, p.name1, int(p.geom1), path, p.label),
                     _spec_geom(geoms, probe, p.name2, int(p.geom2), path, p.label)] for p in collision.pairs],
                   dtype=int).reshape(-1, 2)
    for gid in np.unique(ids):
        if not geoms[gid].name:  # a pair and a sensor name their geoms
            name = f"{PREFIX}geom{gid}"
            while name in names:
                name += "_"
            geoms[gid].name = name
            names.add(name)
    for g in geoms:
        g.contype, g.conaffinity = 0, 0
    for old in list(spec.pairs):
        spec.delete(old)
    spec.option.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_CONTACT)
    cutoff = distance_cutoff(probe)
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    for i, (g1, g2) in enumerate(ids):
        spec.add_pair(name=f"{PREFIX}pair{i}", geomname1=geoms[g1].name, geomname2=geoms[g2].name, margin=0.0, gap=0.0)
    for i, (g1, g2) in enumerate(ids):
        s = spec.add_sensor(name=f"{PREFIX}clearance{i}", type=S.mjSENS_GEOMDIST, objtype=O.mjOBJ_GEOM,
                            objname=geoms[g1].name, reftype=O.mjOBJ_GEOM, refname=geoms[g2].name)
        s.cutoff = cutoff
    for i, (g1, g2) in enumerate(ids):
        s = spec.add_sensor(name=f"{PREFIX}contact{i}", type=S.mjSENS_CONTACT, objtype=O.mjOBJ_GEOM,
                            objname=geoms[g1].name, reftype=O.mjOBJ_GEOM, refname=geoms[g2].name)
        s.intprm[:3] = [CONTACT_DATA, CONTACT_NETFORCE, 1]
    return collision, ids, cutoff


def clearance_sensors(model, armed) -> ClearanceSensors:
    """The :class:`ClearanceSensors` of ``model``, compiled from a spec :func:`arm_contacts`
    armed (``armed``: what it returned), with the compiled pairs and sensors checked."""
    collision, ids, cutoff = armed
    n = len(ids)
    # MuJoCo sorts the pairs (by their bodies) and may swap a pair's geoms: read each by its name
    compiled = [model.pair(f"{PREFIX}pair{i}") for i in range(n)]
    if model.npair != n or any(sorted((int(p.geom1[0]), int(p.geom2[0]))) != sorted(int(g) for g in ids[i])
                               for i, p in enumerate(compiled)):
        raise SimError("the executed model's contact pairs are not the plan's")
    dist = [model.sensor(f"{PREFIX}clearance{i}") for i in range(n)]
    cont = [model.sensor(f"{PREFIX}contact{i}") for i in range(n)]
    d0, c0 = int(dist[0].adr[0]), int(cont[0].adr[0])
    if [int(s.adr[0]) for s in dist] != list(range(d0, d0 + n)) or \
            [int(s.adr[0]) for s in cont] != list(range(c0, c0 + CONTACT_WIDTH * n, CONTACT_WIDTH)):
        raise SimError("the clearance sensors are not where they were added")
    return ClearanceSensors(labels=tuple(p.label for p in collision.pairs), geoms=ids, margin_m=float(collision.margin_m),
                            cutoff_m=float(cutoff), distance=slice(d0, d0 + n),
                            contact=slice(c0, c0 + CONTACT_WIDTH * n), ruled_out=tuple(collision.ruled_out))


def _num(x: float) -> str:
    return f"{x:.4g}"


@dataclass(frozen=True)
class ClearanceRun:
    """What a run measured of its pairs (every physics step, and at the kept samples).

    Attributes:
      labels, margin_m, cutoff_m, ruled_out: as :class:`ClearanceSensors`.
      min_m, t_min_s: (npairs,) each pair's smallest distance over every step, m, and its first
        time, s.
      closest: the pair with the smallest distance; fromto: (6,) its closest points at that
        moment, on its first then its second geom, world frame, m (``mj_geomDistance``).
      contact_steps: steps with any pair in contact (the contact sensor found it, or its distance
        <= 0); contact_steps_by_pair: (npairs,); first_contact_t_s, first_contact_pair: the first
        such step and its deepest pair (None: no contact).
      force_n_max, force_pair, force_t_s: the largest net contact force of a pair, N, its pair
        and time (0 and None without contact).
      sample_t, sample_m: (k,) the kept samples' times, s, and (k, npairs) the distances then, m.
    """

    labels: tuple[str, ...]
    margin_m: float
    cutoff_m: float
    min_m: np.ndarray
    t_min_s: np.ndarray
    closest: int
    fromto: np.ndarray
    contact_steps: int
    contact_steps_by_pair: np.ndarray
    first_contact_t_s: float | None
    first_contact_pair: int | None
    force_n_max: float
    force_pair: int | None
    force_t_s: float | None
    sample_t: np.ndarray
    sample_m: np.ndarray
    ruled_out: tuple = ()

    @property
    def min_clearance_m(self) -> float:
        return float(self.min_m[self.closest])

    @property
    def closest_t_s(self) -> float:
        return float(self.t_min_s[self.closest])

    def measured(self) -> dict:
        """The report's ``measured`` keys: ``min_clearance_m`` {value m, pair, t_s},
        ``clearance_m_by_pair`` {label: {value m, t_s}} and ``contacts`` {steps, first_t_s, pair,
        steps_by_pair, force_n_max, force_pair, force_t_s}."""
        lab = self.labels
        return {
            "min_clearance_m": {"value": self.min_clearance_m, "pair": lab[self.closest], "t_s": self.closest_t_s},
            "clearance_m_by_pair": {l_: {"value": float(v), "t_s": float(t)}
                                    for l_, v, t in zip(lab, self.min_m, self.t_min_s)},
            "contacts": {"steps": int(self.contact_steps), "first_t_s": self.first_contact_t_s,
                         "pair": None if self.first_contact_pair is None else lab[self.first_contact_pair],
                         "steps_by_pair": {l_: int(c) for l_, c in zip(lab, self.contact_steps_by_pair) if c},
                         "force_n_max": float(self.force_n_max),
                         "force_pair": None if self.force_pair is None else lab[self.force_pair],
                         "force_t_s": self.force_t_s},
        }

    def block(self) -> dict:
        """The run's ``collision`` block: the pairs checked, the margin and how they were measured."""
        return {"pairs": list(self.labels), "margin_m": float(self.margin_m),
                "ruled_out": [{"pair": p, "why": w} for p, w in self.ruled_out],
                "contacts": "on for these pairs only (one MuJoCo <pair> each, margin 0); every other contact off",
                "distance": "MuJoCo's geom distance sensor (mj_geomDistance) per pair, every physics step",
                "distance_cutoff_m": float(self.cutoff_m)}

    def checks(self) -> list[tuple[str, float, str, bool, str]]:
        """(figure, value, limit, ok, failure line) of the two checks: no contact, and the
        smallest clearance at least the margin."""
        out = []
        steps = int(self.contact_steps)
        line = ""
        if steps:
            pair, t = self.labels[self.first_contact_pair], self.first_contact_t_s
            line = (f"contact of {pair} at t = {t:.3f} s: {steps} physics steps with a pair in contact, "
                    f"contact force up to {_num(self.force_n_max)} N ({self.labels[self.force_pair]})"
                    if self.force_pair is not None else
                    f"contact of {pair} at t = {t:.3f} s: {steps} physics steps with a pair in contact")
        out.append(("contacts", float(steps), "0 physics steps with a pair in contact", not steps, line))
        v, m = self.min_clearance_m, float(self.margin_m)
        ok = v >= m
        line = "" if ok else (f"clearance {_num(v)} m of {self.labels[self.closest]} at t = {self.closest_t_s:.3f} s "
                              f"below the margin {m:g} m")
        out.append(("clearance min", v, f">= {m:g} m (the margin)", ok, line))
        return out

    def failures(self) -> list[str]:
        return [c[4] for c in self.checks() if not c[3]]


class ClearanceTracker:
    """Per-step extremes of the pairs' sensors (the module docstring), chunk by chunk."""

    def __init__(self, sensors: ClearanceSensors, dt: float):
        n = sensors.n
        self.s, self.dt = sensors, float(dt)
        self.min_m, self.t_min = np.full(n, np.inf), np.zeros(n)
        self.best, self.best_pair, self.best_state = np.inf, 0, None
        self.contact_steps, self.by_pair = 0, np.zeros(n, dtype=int)
        self.first: tuple[float, int] | None = None
        self.force: tuple[float, int | None, float | None] = (0.0, None, None)

    def add(self, sens: np.ndarray, pre: np.ndarray, ks: np.ndarray):
        """Sensor rows ``sens`` (k, nsensordata) of the full physics states ``pre`` (k, nstate),
        before steps ``ks`` (k,)."""
        n = self.s.n
        d = sens[:, self.s.distance]
        i = np.argmin(d, axis=0)
        v = d[i, np.arange(n)]
        better = v < self.min_m
        self.min_m = np.where(better, v, self.min_m)
        self.t_min = np.where(better, ks[i] * self.dt, self.t_min)
        j = int(np.argmin(v))
        if v[j] < self.best:
            self.best, self.best_pair, self.best_state = float(v[j]), j, np.array(pre[i[j]])
        c = sens[:, self.s.contact].reshape(len(d), n, CONTACT_WIDTH)
        touching = (c[..., 0] > 0) | (d <= 0)
        steps = touching.any(axis=1)
        self.contact_steps += int(steps.sum())
        self.by_pair += touching.sum(axis=0)
        if self.first is None and steps.any():
            r = int(np.argmax(steps))
            self.first = (float(ks[r] * self.dt), int(np.argmin(np.where(touching[r], d[r], np.inf))))
        f = np.linalg.norm(c[..., 1:], axis=2)
        r, q = np.unravel_index(int(np.argmax(f)), f.shape)
        if f[r, q] > self.force[0]:
            self.force = (float(f[r, q]), int(q), float(ks[r] * self.dt))

    def result(self, model, sample_t, sample_sens) -> ClearanceRun:
        """The :class:`ClearanceRun`; ``sample_t`` (k,) and ``sample_sens`` (k, nsensordata): the
        kept samples. The closest points are computed on the state of the closest step."""
        import mujoco

        closest = self.best_pair  # the first pair to reach the smallest distance
        fromto = np.zeros(6)
        if self.best_state is not None:
            d = mujoco.MjData(model)
            mujoco.mj_setState(model, d, self.best_state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
            mujoco.mj_kinematics(model, d)
            g1, g2 = (int(x) for x in self.s.geoms[closest])
            mujoco.mj_geomDistance(model, d, g1, g2, self.s.cutoff_m, fromto)
        first_t, first_pair = self.first if self.first is not None else (None, None)
        return ClearanceRun(labels=self.s.labels, margin_m=self.s.margin_m, cutoff_m=self.s.cutoff_m,
                            min_m=self.min_m.copy(), t_min_s=self.t_min.copy(), closest=closest, fromto=fromto,
                            contact_steps=int(self.contact_steps), contact_steps_by_pair=self.by_pair.copy(),
                            first_contact_t_s=first_t, first_contact_pair=first_pair, force_n_max=self.force[0],
                            force_pair=self.force[1], force_t_s=self.force[2],
                            sample_t=np.asarray(sample_t, dtype=float).copy(),
                            sample_m=np.asarray(sample_sens, dtype=float)[:, self.s.distance].copy(),
                            ruled_out=self.s.ruled_out)
