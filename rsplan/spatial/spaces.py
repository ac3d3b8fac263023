"""Representation spaces of a spatial chain on a 3-D grid of end-effector positions:
CRS(R_0), MRS, GRS and PGRS (Eq. 13, 16, 18, 21), the end-effector attitude given by
the task's rule (a fixed attitude in the inertial frame, or ``"free"``: any attitude).

- CRS(R_0): the cells whose centre is reachable with the base held at attitude R_0.
- MRS = union and GRS = intersection of CRS over attitudes sampled on all of SO(3) (Eq. 16, 18).
- PGRS (Eq. 20-21): the intersection of CRS over the practical set, a ball of rotations within
  angle a of the start attitude (:func:`rotation_ball`), keeping only the sampled attitudes at
  which the start and the goal positions are themselves reachable (their own admissible sets,
  as Eq. 20 intersects intervals in the plane).

Membership (one object per model and rule, chosen once by the chain's kind,
rsplan.spatial.kinds.SpatialKind.reach, asked the same questions by every stage):

- :class:`ShellReach`, exact at each cell centre: a spherical-wrist 6R arm with a fixed attitude
  (rsplan.spatial.reach: the wrist point of the pose tested against the shell of revolution of
  the first three VM joints). Exact up to the VM wrist links' ``offset_m`` (0.35 mm on the 6-DOF
  model); :meth:`ShellReach.band` counts the cells that close to the boundary.
- :class:`SampledReach`, certified: configurations sampled deterministically (scrambled
  Halton points over the arm joints; the last three joints solved in closed form for the fixed
  attitude, rsplan.spatial.reach.solve_wrist, so every sample has the attitude exactly), each
  binned into its cell by Eq. 26. A configuration in a cell is that cell's certificate; cells no
  sample reaches are missed, and :func:`miss_rate` measures how many against denser sampling.

Rotations are wxyz quaternions (rsplan.core.rotation); base attitudes compose as q = exp(r u) q_start.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core import rotation
from rsplan.spatial import reach_kernel
from rsplan.spatial.chain import SpatialChain, quat_to_mat, spatial_vm
from rsplan.spatial.reach import (WristShell, chain_rotations, in_shell, in_shell_local, rodrigues, shell_affine,
    solve_wrist, wrist_centre, wrist_of)


@dataclass(frozen=True)
class Grid3:
    """An axis-aligned box of end-effector positions (inertial frame at C_G), split into cells.

    Attributes: centre (3,) m; size (3,) side lengths, m; cells (3,) counts per axis.
    """

    centre: tuple[float, float, float]
    size: tuple[float, float, float]
    cells: tuple[int, int, int]

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(c) for c in self.cells)

    @property
    def cell_size(self) -> np.ndarray:
        return np.asarray(self.size, dtype=float) / np.asarray(self.cells, dtype=float)

    @property
    def total(self) -> int:
        return int(np.prod(self.cells))

    def axis_centres(self, axis: int) -> np.ndarray:
        """Cell centres along one axis: c + (-a + (2 s - 1) a_g) / 2, s = 1..cells (Eq. 26)."""
        return self.centre[axis] - self.size[axis] / 2.0 + (np.arange(self.shape[axis]) + 0.5) * self.cell_size[axis]

    def centres(self) -> np.ndarray:
        """(total, 3) every cell centre, in C order of the (nx, ny, nz) grid."""
        X, Y, Z = np.meshgrid(*(self.axis_centres(i) for i in range(3)), indexing="ij")
        return np.stack([X.ravel(), Y.ravel(), Z.ravel()], axis=-1)

    def bin(self, points) -> np.ndarray:
        """(total,) bool: the cells holding any of ``points`` (..., 3) (Eq. 26; outside: dropped)."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        lo = np.asarray(self.centre) - np.asarray(self.size) / 2.0
        idx = np.floor((pts - lo) / self.cell_size).astype(np.int64)
        shape = np.asarray(self.shape)
        ok = np.all((idx >= 0) & (idx < shape), axis=1)
        out = np.zeros(self.total, dtype=bool)
        out[np.ravel_multi_index(idx[ok].T, self.shape)] = True
        return out


def workspace_grid(chain: SpatialChain, quat=rotation.IDENTITY, cells: int = 48, pad_m: float = 0.05) -> Grid3:
    """A cube of ``cells``^3 around the VM's reach at base attitude ``quat``: centred on the
    first VM joint R_0 l^_0, half side sum_k |l^_k| (k >= 1) + ``pad_m``."""
    vm = spatial_vm(chain)
    c = quat_to_mat(quat) @ vm.vectors[0]
    half = float(vm.lengths[1:].sum()) + pad_m
    return Grid3(centre=tuple(float(x) for x in c), size=(2 * half,) * 3, cells=(cells,) * 3)


# ---- the rotation ball -----------------------------------------------------------------------

def fibonacci_axes(count: int) -> np.ndarray:
    """(count, 3) unit vectors on the Fibonacci (golden-angle) spiral."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=-1)


def axis_covering_angle(axes) -> float:
    """The covering radius of unit vectors ``axes`` on the sphere, rad: every unit vector is
    within it of one of them (the largest distance from a spherical Voronoi vertex to its
    generator, exact)."""
    from rsplan.core.interrupts import heavy_import

    SphericalVoronoi = heavy_import("scipy.spatial").SphericalVoronoi

    sv = SphericalVoronoi(np.asarray(axes, dtype=float))
    worst = 0.0
    for gen, region in zip(sv.points, sv.regions):
        worst = max(worst, float(np.max(np.arccos(np.clip(sv.vertices[region] @ gen, -1.0, 1.0)))))
    return worst


def rotation_distance(q, p) -> np.ndarray:
    """(...) the angle of the rotation between wxyz quaternions q and p, rad in [0, pi]."""
    d = np.abs(np.sum(np.asarray(q, dtype=float) * np.asarray(p, dtype=float), axis=-1))
    return 2.0 * np.arccos(np.clip(d, 0.0, 1.0))


@dataclass(frozen=True)
class RotationBall:
    """The attitudes within ``angle_rad`` of ``centre`` and their samples.

    Samples: q = exp(r_i u) q_centre on shells r_i = angle i / levels (i = 1..levels), shell i
    with N_i = max(4, ceil(N (i / levels)^2)) Fibonacci axes u (N = ``axes``, the outer shell's,
    so that the spacing r_i alpha_i is about the same on every shell), plus the centre itself.

    Covering radius (``margin_rad``): a rotation exp(t u) q_centre of the ball (0 <= t <= angle)
    is within |t - r_i| <= angle / (2 levels) of exp(r_i u) q_centre on the nearest shell, and that
    within 4 arcsin(sin(r_i / 2) sin(alpha_i / 2)) of a sample of the shell (alpha_i: the covering
    angle of its axes, :func:`axis_covering_angle`, exact; the angle between exp(r u) and exp(r u')
    is 4 arcsin(sin(r/2) sin(angle(u, u')/2))). The inner shell's half gap is covered by the
    centre sample (|t| <= angle / (2 levels)). So

        margin = angle / (2 levels) + max_i 4 arcsin(sin(r_i / 2) sin(alpha_i / 2)).

    What it means: an intersection over the samples (PGRS) is a superset of the intersection over
    the whole ball; a cell it keeps is in CRS(R) for every R of the ball unless its membership
    changes under a base rotation of ``margin_rad``. With the attitude "free", CRS(R) =
    R CRS(identity), so those are the cells within |p - VJ_1| margin of PGRS's boundary.
    """

    centre: np.ndarray
    angle_rad: float
    levels: int
    shell_axes: tuple[int, ...]
    quats: np.ndarray  # (1 + sum N_i, 4), the centre first
    axis_cover_rad: tuple[float, ...]
    margin_rad: float


def rotation_ball(centre, angle_rad: float, *, axes: int = 192, levels: int = 6) -> RotationBall:
    """The samples of the ball of rotations within ``angle_rad`` (0 < angle <= pi) of ``centre``."""
    centre = np.asarray(centre, dtype=float)
    if centre.shape != (4,) or abs(np.linalg.norm(centre) - 1.0) > 1e-9:
        raise ValueError(f"centre must be a unit wxyz quaternion, not {centre.tolist()}")
    if not 0.0 < angle_rad <= np.pi:
        raise ValueError(f"angle_rad must be in (0, pi], not {angle_rad}")
    if axes < 4 or levels < 1:
        raise ValueError(f"need axes >= 4 and levels >= 1, not {axes}, {levels}")
    counts, covers, rotvecs, worst = [], [], [], 0.0
    for i in range(1, levels + 1):
        r = angle_rad * i / levels
        n_i = max(4, int(np.ceil(axes * (i / levels) ** 2)))
        u = fibonacci_axes(n_i)
        alpha = axis_covering_angle(u)
        counts.append(n_i)
        covers.append(alpha)
        rotvecs.append(r * u)
        worst = max(worst, 4.0 * np.arcsin(np.sin(r / 2) * np.sin(alpha / 2)))
    quats = np.concatenate([centre[None], rotation.mul(rotation.exp(np.concatenate(rotvecs)), centre)])
    return RotationBall(centre=centre, angle_rad=float(angle_rad), levels=levels, shell_axes=tuple(counts),
                        quats=quats, axis_cover_rad=tuple(covers),
                        margin_rad=float(angle_rad / (2 * levels) + worst))


def orientation_matrix(orientation) -> np.ndarray | None:
    """The end-effector attitude of a rule: None for ``"free"``, else (3, 3) from a unit wxyz
    quaternion (4,) or a rotation matrix (3, 3); ValueError otherwise."""
    if isinstance(orientation, str):
        if orientation != "free":
            raise ValueError(f"orientation must be 'free', a wxyz quaternion or a 3x3 matrix, not {orientation!r}")
        return None
    o = np.asarray(orientation, dtype=float)
    if o.shape == (4,) and abs(np.linalg.norm(o) - 1.0) <= 1e-9:
        return quat_to_mat(o)
    if o.shape == (3, 3) and np.allclose(o @ o.T, np.eye(3), atol=1e-9) and np.linalg.det(o) > 0:
        return o
    raise ValueError(f"orientation of shape {o.shape} is not a unit wxyz quaternion or a rotation matrix")


# ---- membership: exact (shell) and certified (sampled) ---------------------------------------

@dataclass(frozen=True)
class ShellReach:
    """Exact CRS membership of a spherical-wrist 6R arm with a fixed end-effector attitude
    (rsplan.spatial.reach): cell centre p is in CRS(R_0) iff the wrist point W_0 = p - R_6 l^_6
    passes the shell test at R_0."""

    chain: SpatialChain
    shell: WristShell
    R_ee: np.ndarray  # (3, 3) the end-effector attitude of the rule
    method: str = "exact"

    @property
    def R_last(self) -> np.ndarray:
        return self.R_ee @ self.chain.site_rot.T

    def wrist_points(self, points) -> np.ndarray:
        return wrist_centre(self.shell, points, self.R_last)

    def member_points(self, points, quat) -> np.ndarray:
        """(m,) bool: the positions ``points`` (m, 3) reachable at base attitude ``quat``."""
        return in_shell(self.chain, self.shell, self.wrist_points(points), quat_to_mat(quat))

    def crs(self, grid: Grid3, quat) -> np.ndarray:
        """(total,) bool CRS(R_0) (Eq. 13), exact at each cell centre."""
        return self.member_points(grid.centres(), quat)

    def _test(self, W, q) -> np.ndarray:
        G, t = shell_affine(self.chain, self.shell, quat_to_mat(q))
        return in_shell_local(self.shell, W @ G.T + t)

    def union_intersection(self, grid: Grid3, quats) -> tuple[np.ndarray, np.ndarray]:
        """(union, intersection) of CRS over ``quats`` (k, 4). Each cell is tested only while its
        answer can change: the intersection drops a cell at its first miss, the union stops at
        its first hit (the result equals the plain loop)."""
        W = self.wrist_points(grid.centres())
        union = np.zeros(grid.total, dtype=bool)
        inter = self.intersection(grid, quats)
        u_idx, u_W = np.arange(grid.total), W
        for q in quats:
            if not len(u_idx):
                break
            hit = self._test(u_W, q)
            if hit.any():
                union[u_idx[hit]] = True
                u_idx, u_W = u_idx[~hit], u_W[~hit]
        return union, inter

    def intersection(self, grid: Grid3, quats) -> np.ndarray:
        """(total,) bool: the intersection of CRS over ``quats`` (k, 4), a cell dropped at its
        first miss."""
        W = self.wrist_points(grid.centres())
        idx = np.arange(grid.total)
        for q in quats:
            if not len(idx):
                break
            keep = self._test(W, q)
            if not keep.all():
                idx, W = idx[keep], W[keep]
        out = np.zeros(grid.total, dtype=bool)
        out[idx] = len(quats) > 0
        return out

    def band(self, grid: Grid3, quat) -> np.ndarray:
        """(total,) bool: the cells whose answer changes when W_0 moves by ``offset_m`` along one
        of 26 directions (the axes, the face and the body diagonals): those whose membership is
        only as good as the VM wrist links' offset (module docstring of rsplan.spatial.reach)."""
        W = self.wrist_points(grid.centres())
        R0 = quat_to_mat(quat)
        base = in_shell(self.chain, self.shell, W, R0)
        d = np.array([(i, j, k) for i in (-1, 0, 1) for j in (-1, 0, 1) for k in (-1, 0, 1) if (i, j, k) != (0, 0, 0)], float)
        d = d / np.linalg.norm(d, axis=1, keepdims=True) * self.shell.offset_m
        out = np.zeros(grid.total, dtype=bool)
        for step in d:
            out |= in_shell(self.chain, self.shell, W + step, R0) != base
        return out


PRIMES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37)


def halton(count: int, dim: int, seed: int = 0) -> np.ndarray:
    """(count, dim) Halton points in [0, 1) (radical inverses in the first primes), shifted
    modulo 1 by a random vector drawn from ``seed`` (deterministic; seeds give independent sets)."""
    if not 1 <= dim <= len(PRIMES):
        raise ValueError(f"dim must be 1..{len(PRIMES)}, not {dim}")
    i = np.arange(1, count + 1)
    out = np.zeros((count, dim))
    for d, base in enumerate(PRIMES[:dim]):
        k, f = i.copy(), 1.0 / base
        while k.any():
            out[:, d] += f * (k % base)
            k //= base
            f /= base
    return (out + np.random.default_rng(seed).random(dim)) % 1.0


@dataclass(frozen=True)
class SampledReach:
    """Certified CRS membership: sampled configurations binned into cells (Eq. 26).

    With a fixed attitude, the first n - 3 joints are sampled (``theta_arm``) and the last three
    solved for the attitude at each base attitude (two wrist branches), so every sample has the
    rule's attitude exactly; with ``"free"``, all n joints are sampled. ``P_arm`` (N, 3) and
    ``R_arm`` (N, 3, 3) are l^_0 + sum_{k <= n_arm} R'_k l^_k and R'_{n_arm} in the base frame.
    """

    chain: SpatialChain
    R_ee: np.ndarray | None
    theta_arm: np.ndarray
    P_arm: np.ndarray
    R_arm: np.ndarray
    method: str = "certified"

    @property
    def samples(self) -> int:
        return len(self.theta_arm)

    def configurations(self, quat) -> tuple[np.ndarray, np.ndarray]:
        """((M, n) joint angles, (M, 3) end-effector positions) of every sample at base attitude
        ``quat``: each row reproduces its position with the rule's attitude."""
        R0 = quat_to_mat(quat)
        if self.R_ee is None:
            return self.theta_arm, self.P_arm @ R0.T
        chain, L = self.chain, spatial_vm(self.chain).vectors
        w = wrist_of(chain)
        # Q_a E_a = E(u_1, t_1) Q_a, ...: the wrist links in the frame before the wrist are
        # E_1 (c_a + E_2 (c_b + E_3 c_c)) with c_k = Q_a..Q_k l^_k constant (rotations of vectors).
        Q, cs = np.eye(3), []
        for j in range(w.first, chain.n):
            Q = Q @ chain.body_rot[j + 1]
            cs.append(Q @ L[j + 1])
        M = R0.T @ (self.R_ee @ chain.site_rot.T)
        if reach_kernel.available():  # the same computation, compiled (rsplan.spatial.reach_kernel)
            t, pos, ok = reach_kernel.wrist_configurations(
                np.ascontiguousarray(self.P_arm, dtype=float), np.ascontiguousarray(self.R_arm, dtype=float),
                np.ascontiguousarray(M), np.ascontiguousarray(R0, dtype=float), np.ascontiguousarray(w.u),
                np.ascontiguousarray(w.Qw), np.ascontiguousarray(w.w_ref), np.ascontiguousarray(np.array(cs)))
            return (np.concatenate([np.concatenate([self.theta_arm, t[b] + w.refs], axis=1)[ok] for b in (0, 1)]),
                    np.concatenate([pos[0][ok], pos[1][ok]]))
        sols, ok = solve_wrist(w, np.swapaxes(self.R_arm, -1, -2) @ M)
        thetas, pos = [], []
        for b in range(len(sols)):
            t = sols[b] - w.refs
            acc = np.broadcast_to(cs[-1], (len(t), 3))
            for i in range(len(cs) - 1, -1, -1):
                acc = rodrigues(w.u[i], t[:, i], acc if i == len(cs) - 1 else cs[i] + acc)
            pos.append(((self.P_arm + np.einsum("nij,nj->ni", self.R_arm, acc)) @ R0.T)[ok[b]])
            thetas.append(np.concatenate([self.theta_arm, sols[b]], axis=1)[ok[b]])
        return np.concatenate(thetas), np.concatenate(pos)

    def crs(self, grid: Grid3, quat) -> np.ndarray:
        """(total,) bool CRS(R_0): the cells holding a sample (each one certified)."""
        return grid.bin(self.configurations(quat)[1])

    def member_points(self, points, quat, grid: Grid3) -> np.ndarray:
        """(m,) bool: the cells of ``grid`` holding ``points`` (m, 3) are in CRS(R_0)."""
        cells = self.crs(grid, quat)
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        return np.array([bool((grid.bin(p[None]) & cells).any()) for p in pts])

    def union_intersection(self, grid: Grid3, quats) -> tuple[np.ndarray, np.ndarray]:
        union = np.zeros(grid.total, dtype=bool)
        inter = np.ones(grid.total, dtype=bool) if len(quats) else np.zeros(grid.total, dtype=bool)
        for q in quats:
            c = self.crs(grid, q)
            union |= c
            inter &= c
        return union, inter

    def intersection(self, grid: Grid3, quats) -> np.ndarray:
        return self.union_intersection(grid, quats)[1]

    def practical_intersection(self, grid: Grid3, quats, points) -> tuple[np.ndarray, np.ndarray, int]:
        """(PGRS (total,), kept quats, dropped): Eq. 20's filter and Eq. 21's intersection in one
        pass (one CRS per attitude; the cells of ``points`` (m, 3) decide whether it is kept)."""
        pts = np.zeros((0, 3)) if points is None else np.asarray(points, dtype=float).reshape(-1, 3)
        need = [grid.bin(p[None]) for p in pts]
        inter = np.ones(grid.total, dtype=bool)
        keep = np.zeros(len(quats), dtype=bool)
        for i, q in enumerate(quats):
            c = self.crs(grid, q)
            if all((c & m).any() for m in need):
                keep[i] = True
                inter &= c
        return (inter if keep.any() else np.zeros(grid.total, dtype=bool)), np.asarray(quats)[keep], int((~keep).sum())


def sampled_reach(chain: SpatialChain, orientation, samples: int, *, seed: int = 0) -> SampledReach:
    """The certified membership of ``chain`` under an attitude rule (``"free"``, a wxyz
    quaternion or a 3x3 matrix), from ``samples`` Halton configurations over [-pi, pi)."""
    R_ee = orientation_matrix(orientation)
    n_arm = chain.n if R_ee is None else wrist_of(chain).first
    theta = -np.pi + 2.0 * np.pi * halton(int(samples), n_arm, seed)
    Rs = chain_rotations(chain, theta, np.eye(3), upto=n_arm)
    L = spatial_vm(chain).vectors
    P = L[0] + sum(Rs[k] @ L[k] for k in range(1, n_arm + 1))
    return SampledReach(chain=chain, R_ee=R_ee, theta_arm=theta, P_arm=P, R_arm=Rs[-1])


# ---- the spaces --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Spaces3:
    """CRS(start), MRS, GRS and PGRS on a :class:`Grid3` (Eq. 13, 16, 18, 21), each (nx, ny, nz).

    Attributes:
      method: "exact" or "certified" (the membership kind).
      full_quats: (k, 4) the SO(3) samples of MRS and GRS (with the practical ones among them,
        so that GRS <= PGRS <= CRS(start) <= MRS holds on the grid, Eq. 24).
      practical_quats: (m, 4) the ball samples kept for PGRS; dropped: how many Eq. 20 removed
        (start or goal not reachable there).
    """

    crs: np.ndarray
    mrs: np.ndarray
    grs: np.ndarray
    pgrs: np.ndarray
    method: str
    full_quats: np.ndarray
    practical_quats: np.ndarray
    dropped: int


def _admissible(reach, grid: Grid3, quats, points) -> np.ndarray:
    """(k,) bool: every one of ``points`` reachable at each attitude (Eq. 20's own sets)."""
    if points is None or len(points) == 0:
        return np.ones(len(quats), dtype=bool)
    if isinstance(reach, ShellReach):
        return np.array([bool(reach.member_points(points, q).all()) for q in quats])
    return np.array([bool(reach.member_points(points, q, grid).all()) for q in quats])


def practical_set(reach, grid: Grid3, ball: RotationBall, points=None) -> tuple[np.ndarray, int]:
    """The ball samples at which the start and goal ``points`` (m, 3) are reachable (Eq. 20):
    (kept quats, number dropped)."""
    keep = _admissible(reach, grid, ball.quats, None if points is None else np.asarray(points, float).reshape(-1, 3))
    return ball.quats[keep], int((~keep).sum())


def pgrs_of(reach, grid: Grid3, ball: RotationBall, points=None) -> tuple[np.ndarray, np.ndarray, int]:
    """(PGRS (total,) bool, the kept ball samples, how many Eq. 20 dropped) (Eq. 20-21)."""
    if isinstance(reach, SampledReach):
        return reach.practical_intersection(grid, ball.quats, points)
    prac, dropped = practical_set(reach, grid, ball, points)
    pgrs = reach.intersection(grid, prac) if len(prac) else np.zeros(grid.total, dtype=bool)
    return pgrs, prac, dropped


def so3_samples(*, axes: int = 32, levels: int = 6) -> RotationBall:
    """Samples of all of SO(3): the ball of angle pi around the identity."""
    return rotation_ball(rotation.IDENTITY, np.pi, axes=axes, levels=levels)


def spatial_spaces(reach, grid: Grid3, ball: RotationBall, *, full: RotationBall | None = None,
                   points=None, with_full: bool = True) -> Spaces3:
    """CRS at the ball's centre, MRS and GRS over ``full`` (default :func:`so3_samples`), PGRS
    over the practical set of ``ball`` (``points``: the start and goal positions, Eq. 20-21)."""
    pgrs, prac, dropped = pgrs_of(reach, grid, ball, points)
    crs = reach.crs(grid, ball.centre)
    if with_full:
        fq = np.concatenate([(full or so3_samples()).quats, prac])
        mrs, grs = reach.union_intersection(grid, fq)
    else:
        fq = np.zeros((0, 4))
        mrs = grs = np.zeros(grid.total, dtype=bool)
    shape = grid.shape
    return Spaces3(crs=crs.reshape(shape), mrs=mrs.reshape(shape), grs=grs.reshape(shape), pgrs=pgrs.reshape(shape),
                   method=reach.method, full_quats=fq, practical_quats=prac, dropped=dropped)


@dataclass(frozen=True)
class MissRate:
    """Cells of CRS(R_0) that ``samples`` configurations miss and ``dense`` ones find.

    ``rate`` = missed / dense_cells: the share of the denser set's cells the sparser one lacks
    (the denser set is itself a lower bound: every cell of either is certified)."""

    samples: int
    dense: int
    cells: int
    dense_cells: int
    missed: int
    rate: float


def miss_rate(chain: SpatialChain, grid: Grid3, quat, orientation, samples: int, dense: int) -> MissRate:
    """CRS(R_0) from ``samples`` and from ``dense`` Halton configurations (independent seeds)."""
    a = sampled_reach(chain, orientation, samples, seed=0).crs(grid, quat)
    b = sampled_reach(chain, orientation, dense, seed=1).crs(grid, quat)
    missed = int((b & ~a).sum())
    nb = int(b.sum())
    return MissRate(samples=int(samples), dense=int(dense), cells=int(a.sum()), dense_cells=nb, missed=missed,
                    rate=missed / nb if nb else 0.0)
