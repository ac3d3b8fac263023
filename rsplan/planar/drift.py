"""Eq. 41 (find a5 so that Psi0 stays in range) and why the timing law cannot steer the base.

With zero momentum the system is driftless: along a fixed task-space path xi(s),
d Psi0 / ds = J_bm(theta) J_g(theta)^-1 xi'(s) (Eq. 53-55), which does not depend on how fast
s is travelled. a5 only changes the timing s(t), so Psi0 at a given point of the path is the
same for every a5. :func:`a5_sweep` measures that in prediction; :func:`eq41_search` is the
search the paper proposes, done honestly: it tries the admissible a5 (those that keep
v(t) >= 0, Eq. 37) and reports whether any keeps Psi0 in the range, and how little a5 changes.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from rsplan.planar.kinematics import Kinematics
from rsplan.timing.quintic import a5_nonnegative_range
from rsplan.planar.trajectory import integrate, segment_distance, timed_segments


@dataclass(frozen=True)
class A5Sweep:
    """Psi0 along one path for several timing laws.

    Attributes:
      fractions: (k,) a5 as a fraction of each segment's admissible extreme (-1..1).
      a5: (k, segments) the a5 used on each segment.
      s: (q,) path parameter: segment index + fraction of that segment covered.
      psi0: (k, q) predicted Psi0 at s, rad.
      spread: max over s of (max - min over the sweep) of Psi0, rad.
      peak: (k,) largest |Psi0 - Psi0_start| of each timing law, rad.
      inside: (k,) whether each timing law keeps Psi0 inside the bounds given.
    """

    fractions: np.ndarray
    a5: np.ndarray
    s: np.ndarray
    psi0: np.ndarray
    spread: float
    peak: np.ndarray
    inside: np.ndarray


def a5_sweep(kin: Kinematics, waypoints, theta0, psi0_start: float, *, duration_s: float,
             interval_s: float, fractions=(-1.0, -0.5, 0.0, 0.5, 1.0), bounds=None,
             points_per_segment: int = 201) -> A5Sweep:
    """Integrate the same path under several a5 and compare Psi0 at equal path parameter s."""
    waypoints = np.asarray(waypoints, dtype=float)
    nseg = len(waypoints) - 1
    extremes = [a5_nonnegative_range(segment_distance(a, b), duration_s, interval_s)
                for a, b in zip(waypoints[:-1], waypoints[1:])]
    fractions = np.asarray(fractions, dtype=float)
    a5 = np.array([[(-f * lo if f < 0 else f * hi) for lo, hi in extremes] for f in fractions])
    s = np.concatenate([i + np.linspace(0.0, 1.0, points_per_segment)[(1 if i else 0):]
                        for i in range(nseg)])
    psis = []
    for row in a5:
        segs = timed_segments(waypoints, duration_s, interval_s, row)
        traj = integrate(kin, segs, theta0, psi0_start, interval_s)
        # Invert each law's progress sigma(t) = s exactly (Newton from a fine-grid guess) and
        # evaluate the dense solution there, so that interpolation adds no error.
        vals = np.empty(len(s))
        for i, seg in enumerate(segs):
            sel = np.floor(np.minimum(s, nseg - 1e-12)).astype(int) == i
            target = s[sel] - i
            tt = np.linspace(0.0, duration_s, 4001)
            t = np.interp(target, seg.profile.progress(tt), tt)
            for _ in range(30):
                rate = seg.profile.progress_rate(t)
                step = np.where(rate > 1e-12, (seg.profile.progress(t) - target) / np.maximum(rate, 1e-12), 0.0)
                t = np.clip(t - step, 0.0, duration_s)
            vals[sel] = traj.solutions[i](seg.t0 + t)[-1]
        psis.append(vals)
    psis = np.array(psis)
    peak = np.max(np.abs(psis - psi0_start), axis=1)
    if bounds is None:
        inside = np.ones(len(fractions), dtype=bool)
    else:
        inside = np.all((psis >= bounds[0]) & (psis <= bounds[1]), axis=1)
    return A5Sweep(fractions=fractions, a5=a5, s=s, psi0=psis,
                   spread=float(np.max(psis.max(axis=0) - psis.min(axis=0))), peak=peak, inside=inside)


@dataclass(frozen=True)
class Eq41Search:
    """The outcome of Eq. 41's search (the report's ``eq41`` block).

    Attributes:
      a5_tried: how many a5 per segment were tried (evenly over each admissible range).
      a5_range_per_segment: the admissible a5 of each segment, [lo, hi].
      found: whether some a5 keeps Psi0 inside the bounds; a5: the first that does, per segment.
      psi0_spread_at_equal_arc_deg: how much a5 moves Psi0 at a given point of the path, deg.
      peak_deg: the peak |Psi0 - Psi0_start| of each a5 tried, deg.
      conclusion: the outcome, in words.
    """

    a5_tried: int
    a5_range_per_segment: list
    found: bool
    a5: list | None
    psi0_spread_at_equal_arc_deg: float
    peak_deg: list
    conclusion: str

    def report(self) -> dict:
        return asdict(self)


def eq41_search(kin: Kinematics, waypoints, theta0, psi0_start: float, bounds, *, duration_s: float,
                interval_s: float, samples: int = 9) -> Eq41Search:
    """Eq. 41: look for an admissible a5 that keeps Psi0 in ``bounds``; report the outcome."""
    sw = a5_sweep(kin, waypoints, theta0, psi0_start, duration_s=duration_s, interval_s=interval_s,
                  fractions=np.linspace(-1.0, 1.0, samples), bounds=bounds)
    ok = np.flatnonzero(sw.inside)
    return Eq41Search(
        a5_tried=int(samples),
        a5_range_per_segment=[[float(sw.a5[0, i]), float(sw.a5[-1, i])] for i in range(sw.a5.shape[1])],
        found=bool(len(ok)),
        a5=[float(x) for x in sw.a5[ok[0]]] if len(ok) else None,
        psi0_spread_at_equal_arc_deg=float(np.degrees(sw.spread)),
        peak_deg=[float(np.degrees(x)) for x in sw.peak],
        conclusion=("a5 changes the base attitude at a given point of the path by at most "
                    f"{np.degrees(sw.spread):.2e} deg: the timing law cannot steer the base; "
                    "change the path instead"),
    )
