"""Closed-form reach of a spatial chain with a given end-effector attitude.

Two pieces, both on the spatial Virtual Manipulator (rsplan.spatial.chain, Eq. 1 in 3-D:
p_e = R_0 l^_0 + sum_k R_k l^_k, with R_k = R_0 Q_1 E_1 ... Q_k E_k):

- :func:`solve_wrist`: the last three hinges (any three consecutive axes, the first two and the
  last two not parallel) turned so that the last body has a given attitude. The attitude of a
  chain depends on its rotations only, not on its link vectors, so this is exact for a
  spherical wrist and for an offset one (the 7-DOF's) alike.
- :class:`WristShell`: the exact position test of a 6R arm with a spherical wrist (the 6-DOF
  model). With the end-effector attitude fixed, R_6 is fixed, and the VM wrist point
  W = sum_{k<=3} R_k l^_k must be reached by the first three joints. Derivation (body-1 frame
  before its hinge turns, origin at the VM's first joint VJ_1 = R_0 l^_0):

  * joints 2 and 3 are parallel (Q_3 k_3 = s k_2): their links sum to
    Q_2 E_2(l^_2 + Q_3 E_3 l^_3) = Q_2 (c k_2 + X_perp), c = k_2.l^_2 + s k_3.l^_3 constant and
    |X_perp| in [r_in, r_out] = [|rho_2 - rho_3|, rho_2 + rho_3] (rho_k the parts of l^_k normal to
    the axis): a flat annulus S_1 with centre o_1 = l^_1 + c Q_2 k_2 and normal n_1 = Q_2 k_2, the
    planar annulus of rsplan.planar.attitude lifted into 3-D;
  * joint 1 turns S_1 about k_1. W' = (R_0 Q_1)^T (W - VJ_1) is reachable iff the circle of W'
    about k_1 (height h = W'.k_1, radius rho) meets S_1. In a basis (e_1, e_2, k_1), the circle
    meets the plane of S_1 where rho nu cos(phi - alpha) = B, B = n_1.o_1 - h n_z
    (nu = |n_1 x k_1| > 0, alpha the azimuth of n_1): two points phi = alpha +- arccos(B / (rho nu))
    when D = rho^2 nu^2 - B^2 >= 0, at squared distances from o_1

        r_+-^2 = h^2 + rho^2 + |o_1|^2 - 2 h o_z - 2 (rho_o / nu) (cos(alpha - beta) B -+ sin(alpha - beta) sqrt(D))

    (rho_o, beta: the distance of o_1 from the axis and its azimuth). W is reachable iff
    D >= 0 and r_in^2 <= r_+^2 <= r_out^2 or r_in^2 <= r_-^2 <= r_out^2: a shell of revolution,
    the spatial counterpart of the annulus test. It is constructive: phi gives theta_1, the
    planar two-link solution theta_2, theta_3 (:func:`arm_solutions`).

  The test point. A cell's pose gives W_0 = p_e - R_6 l^_6 exactly; the VM wrist point is
  W = W_0 - R_5 l^_5 - R_4 l^_4, and the VM wrist links are not zero even for a spherical wrist:
  l^_4 = -(m_4/M) a_4 and l^_5 = -(m_5/M) a_5 (the wrist bodies' centroids off the wrist centre
  move the system centre of mass when the wrist turns). So W lies within
  ``offset_m`` = |l^_4| + |l^_5| of W_0 (0.35 mm on mjcf/spatial_6dof.xml). The test is applied
  to W_0: exact when the wrist centroids lie on the wrist centre, and otherwise exact for every
  cell whose W_0 is farther than ``offset_m`` from the shell's boundary; :func:`certify` gives
  each member cell a configuration that reproduces its pose (the certificate), and the cells
  within ``offset_m`` of the boundary are counted by rsplan.spatial.spaces.

Joint stops are not applied, as in the planar CRS (Eq. 30): they are a constraint (Eq. 3).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.errors import ModelError
from rsplan.spatial.chain import SpatialChain, SpatialVM, axis_angle_mat, frames, quat_to_mat, spatial_vm

PARALLEL_TOL = 1e-9


def _unit(v) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def rodrigues(u, t, v) -> np.ndarray:
    """(..., 3) the vectors ``v`` (..., 3) turned by ``t`` (...) rad about the unit axis ``u`` (3,)."""
    u = np.asarray(u, dtype=float)
    c, s = np.cos(t)[..., None], np.sin(t)[..., None]
    return v * c + np.cross(u, v) * s + u * (np.sum(v * u, axis=-1, keepdims=True) * (1.0 - c))


def angle_about(u, a, b) -> np.ndarray:
    """(...) the angle t with E(u, t) a and b pointing the same way in the plane normal to the
    unit axis ``u`` (rad in (-pi, pi]); ``a``, ``b``: (..., 3)."""
    u, a, b = (np.asarray(x, dtype=float) for x in (u, a, b))
    ap = a - np.sum(a * u, axis=-1, keepdims=True) * u
    bp = b - np.sum(b * u, axis=-1, keepdims=True) * u
    return np.arctan2(np.sum(u * np.cross(ap, bp), axis=-1), np.sum(ap * bp, axis=-1))


@dataclass(frozen=True)
class Wrist:
    """The last three hinges as a rotation E(u_1, t_1) E(u_2, t_2) E(u_3, t_3) Q_w in the frame of
    the body before them (t_k = theta - ref). ``first`` is the 0-based index of its first joint."""

    first: int
    u: np.ndarray  # (3, 3) rows u_1, u_2, u_3
    Qw: np.ndarray  # (3, 3)
    refs: np.ndarray  # (3,)
    w_ref: np.ndarray  # (3,) a unit vector normal to u_3


def wrist_of(chain: SpatialChain) -> Wrist:
    """The last three joints of ``chain`` as a wrist, or ModelError when two consecutive axes
    are parallel (the attitude is then not reachable in closed form)."""
    first = chain.n - 3
    if first < 0:
        raise ModelError(f"a wrist needs three joints; the chain has {chain.n}")
    Q = np.eye(3)
    u = []
    for j in range(first, chain.n):
        Q = Q @ chain.body_rot[j + 1]
        u.append(Q @ chain.joint_axis[j])
    u = np.array(u)
    for i in (0, 1):
        if np.linalg.norm(np.cross(u[i], u[i + 1])) < 1e-6:
            raise ModelError(f"wrist joints {first + i + 1} and {first + i + 2} are parallel")
    w = np.cross(u[2], [1.0, 0.0, 0.0])
    if np.linalg.norm(w) < 0.5:
        w = np.cross(u[2], [0.0, 1.0, 0.0])
    return Wrist(first=first, u=u, Qw=Q, refs=chain.joint_ref[first:].copy(), w_ref=_unit(w))


def solve_wrist(w: Wrist, R_rel) -> tuple[np.ndarray, np.ndarray]:
    """Wrist joint angles for the attitude ``R_rel`` (..., 3, 3) of the last body in the frame of
    the body before the wrist: ((2, ..., 3) the two solutions, (2, ...) whether each exists).

    R_rel Q_w^T = E(u_1, t_1) E(u_2, t_2) E(u_3, t_3) (Paden-Kahan subproblem 2): with
    v = R_rel Q_w^T u_3, z = E(u_2, t_2) u_3 = E(u_1, -t_1) v has z.u_1 = v.u_1 and
    z.u_2 = u_3.u_2, so z = alpha u_1 + beta u_2 +- gamma u_1 x u_2; t_2, t_1 and then t_3 follow.
    """
    R_rel = np.asarray(R_rel, dtype=float)
    u1, u2, u3 = w.u
    Tp = R_rel @ w.Qw.T
    v = Tp @ u3
    c12 = float(u1 @ u2)
    r1, r2 = v @ u1, float(u3 @ u2)
    det = 1.0 - c12 * c12
    alpha = (r1 - c12 * r2) / det
    beta = (r2 - c12 * r1) / det
    cx = np.cross(u1, u2)
    base = alpha[..., None] * u1 + beta[..., None] * u2
    g2 = (1.0 - np.sum(base * base, axis=-1)) / float(cx @ cx)
    ok = g2 >= -1e-12
    gamma = np.sqrt(np.maximum(g2, 0.0))
    sols = []
    for sign in (1.0, -1.0):
        z = base + (sign * gamma)[..., None] * cx
        t2 = angle_about(u2, np.broadcast_to(u3, z.shape), z)
        t1 = angle_about(u1, z, v)
        Mw = rodrigues(u2, -t2, rodrigues(u1, -t1, Tp @ w.w_ref))
        t3 = angle_about(u3, np.broadcast_to(w.w_ref, v.shape), Mw)
        sols.append(np.stack([t1, t2, t3], axis=-1) + w.refs)
    return np.stack(sols), np.stack([ok, ok])


def chain_rotations(chain: SpatialChain, theta, R0, *, upto: int | None = None) -> list[np.ndarray]:
    """[R_0, R_1, ..., R_upto] (each (..., 3, 3)) at joint angles ``theta`` (..., >= upto)."""
    theta = np.asarray(theta, dtype=float)
    upto = chain.n if upto is None else upto
    out = [np.asarray(R0, dtype=float)]
    for k in range(1, upto + 1):
        E = axis_angle_mat(chain.joint_axis[k - 1], theta[..., k - 1] - chain.joint_ref[k - 1])
        out.append(out[-1] @ chain.body_rot[k] @ E)
    return out


@dataclass(frozen=True)
class WristShell:
    """The shell of revolution reached by the VM wrist point (module docstring), with the
    constants of its test. Vectors are in the body-1 frame before its hinge turns, unless said."""

    vm: SpatialVM
    wrist: Wrist
    k1: np.ndarray
    e1: np.ndarray
    e2: np.ndarray
    o1: np.ndarray
    n1: np.ndarray
    r_in: float
    r_out: float
    nu: float
    alpha: float
    beta: float
    rho_o: float
    offset_m: float  # |l^_4| + |l^_5|: how far the VM wrist point can be from W_0
    k2: np.ndarray  # in the frame of body 2 before its hinge turns
    s: float  # Q_3 k_3 = s k_2
    w2: np.ndarray  # l^_2 normal to k_2
    w3: np.ndarray  # (Q_3 l^_3) normal to k_2
    c: float


ARM = (0, 1, 2)  # the joints that place the wrist centre


def shell_of(chain: SpatialChain) -> WristShell:
    """The wrist shell of a 6R chain whose last three hinges meet in one point, whose joints 2
    and 3 are parallel and whose joint 1 is not parallel to them; ModelError otherwise."""
    if chain.n != 6:
        raise ModelError(f"the closed form is for six joints (three arm, three wrist); the chain has {chain.n}")
    real = chain.a + chain.b  # real link vectors J_k -> J_k+1
    if np.linalg.norm(real[4]) > 1e-9 or np.linalg.norm(real[5]) > 1e-9:
        raise ModelError("the wrist is not spherical: the last three hinges do not meet in one point")
    vm = spatial_vm(chain)
    L = vm.vectors
    k1, k2, k3 = chain.joint_axis[0], chain.joint_axis[1], chain.joint_axis[2]
    q3k3 = chain.body_rot[3] @ k3
    if np.linalg.norm(np.cross(q3k3, k2)) > PARALLEL_TOL:
        raise ModelError("joints 2 and 3 are not parallel: no shell test")
    s = float(np.sign(q3k3 @ k2))
    n1 = chain.body_rot[2] @ k2
    nu = float(np.linalg.norm(np.cross(n1, k1)))
    if nu < 1e-6:
        raise ModelError("joint 1 is parallel to joints 2 and 3: no shell test")
    c = float(k2 @ L[2] + k2 @ (chain.body_rot[3] @ L[3]))
    w2 = L[2] - (k2 @ L[2]) * k2
    q3l3 = chain.body_rot[3] @ L[3]
    w3 = q3l3 - (k2 @ q3l3) * k2
    rho2, rho3 = float(np.linalg.norm(w2)), float(np.linalg.norm(w3))
    o1 = L[1] + c * n1
    e1 = _unit(np.cross(k1, [1.0, 0.0, 0.0]) if abs(k1[0]) < 0.9 else np.cross(k1, [0.0, 1.0, 0.0]))
    e2 = np.cross(k1, e1)
    return WristShell(vm=vm, wrist=wrist_of(chain), k1=k1, e1=e1, e2=e2, o1=o1, n1=n1,
                      r_in=abs(rho2 - rho3), r_out=rho2 + rho3, nu=nu,
                      alpha=float(np.arctan2(n1 @ e2, n1 @ e1)), beta=float(np.arctan2(o1 @ e2, o1 @ e1)),
                      rho_o=float(np.hypot(o1 @ e1, o1 @ e2)), offset_m=float(np.linalg.norm(L[4]) + np.linalg.norm(L[5])),
                      k2=k2, s=s, w2=w2, w3=w3, c=c)


def wrist_centre(shell: WristShell, p, R_last) -> np.ndarray:
    """(..., 3) W_0 = p - R_6 l^_6: the wrist point of a pose, to within ``offset_m``."""
    return np.asarray(p, dtype=float) - np.asarray(R_last, dtype=float) @ shell.vm.vectors[-1]


def _local(chain: SpatialChain, shell: WristShell, W, R0):
    """(W', h, x, y) of the module docstring: W in the body-1 frame before its hinge turns."""
    R0 = np.asarray(R0, dtype=float)
    F = R0 @ chain.body_rot[1]
    d = np.asarray(W, dtype=float) - R0 @ shell.vm.vectors[0]
    Wl = np.einsum("...ji,...j->...i", F, d)
    return Wl, Wl @ shell.k1, Wl @ shell.e1, Wl @ shell.e2


def shell_affine(chain: SpatialChain, shell: WristShell, R0) -> tuple[np.ndarray, np.ndarray]:
    """(G (3, 3), t (3,)) with [h, x, y] = G W + t: the coordinates of a wrist point W about
    joint 1 at base attitude ``R0`` (3, 3) (the rows of G are k_1, e_1, e_2 of the body-1 frame
    turned by R_0 Q_1). Affine in W, so a grid of cells costs one matrix product per attitude."""
    R0 = np.asarray(R0, dtype=float)
    G = np.stack([shell.k1, shell.e1, shell.e2]) @ (R0 @ chain.body_rot[1]).T
    return G, -G @ (R0 @ shell.vm.vectors[0])


def shell_radii_local(shell: WristShell, hxy):
    """(D, r_+^2, r_-^2) of the module docstring from [h, x, y] (..., 3)."""
    h, x, y = hxy[..., 0], hxy[..., 1], hxy[..., 2]
    rho2 = x * x + y * y
    n, o = shell.n1, shell.o1
    B = float(n @ o) - h * float(n @ shell.k1)
    D = rho2 * shell.nu ** 2 - B * B
    sq = np.sqrt(np.maximum(D, 0.0))
    common = h * h + rho2 + (float(o @ o) - 2.0 * float(o @ shell.k1) * h)
    f = 2.0 * shell.rho_o / shell.nu
    ca, sa = np.cos(shell.alpha - shell.beta), np.sin(shell.alpha - shell.beta)
    mid = common - (f * ca) * B
    return D, mid + (f * sa) * sq, mid - (f * sa) * sq


def in_shell_local(shell: WristShell, hxy) -> np.ndarray:
    """(...) bool: the shell test on [h, x, y] (..., 3)."""
    D, rp, rm = shell_radii_local(shell, hxy)
    lo, hi = shell.r_in ** 2, shell.r_out ** 2
    return (D >= 0.0) & (((rp >= lo) & (rp <= hi)) | ((rm >= lo) & (rm <= hi)))


def shell_radii(chain: SpatialChain, shell: WristShell, W, R0):
    """(D, r_+^2, r_-^2) of the module docstring for wrist points ``W`` (..., 3) at base
    attitudes ``R0`` (..., 3, 3) (broadcast)."""
    _, h, x, y = _local(chain, shell, W, R0)
    return shell_radii_local(shell, np.stack([h, x, y], axis=-1))


def in_shell(chain: SpatialChain, shell: WristShell, W, R0) -> np.ndarray:
    """(...) bool: the VM's first three joints reach the wrist point ``W`` at base attitude
    ``R0`` (the shell test of the module docstring, exact)."""
    _, h, x, y = _local(chain, shell, W, R0)
    return in_shell_local(shell, np.stack([h, x, y], axis=-1))


def arm_solutions(chain: SpatialChain, shell: WristShell, W, R0) -> tuple[np.ndarray, np.ndarray]:
    """The joint angles theta_1..3 that put the VM wrist point at ``W`` (..., 3), base attitude
    ``R0``: ((4, ..., 3) two shoulder x two elbow branches, (4, ...) which exist)."""
    Wl, h, x, y = _local(chain, shell, W, R0)
    rho = np.hypot(x, y)
    n = shell.n1
    B = float(n @ shell.o1) - h * float(n @ shell.k1)
    with np.errstate(invalid="ignore", divide="ignore"):
        cosg = np.clip(B / (rho * shell.nu), -1.0, 1.0)
    D = rho * rho * shell.nu ** 2 - B * B
    psi = np.arctan2(y, x)
    out, oks = [], []
    for sg in (1.0, -1.0):
        phi = shell.alpha + sg * np.arccos(cosg)
        t1 = psi - phi
        yl = np.einsum("...ij,...j->...i", axis_angle_mat(shell.k1, -t1), Wl)  # the point of S_1
        X = np.einsum("ji,...j->...i", chain.body_rot[2], yl - shell.vm.vectors[1])
        Xp = X - (X @ shell.k2)[..., None] * shell.k2
        r2 = np.sum(Xp * Xp, axis=-1)
        p2, p3 = float(shell.w2 @ shell.w2), float(shell.w3 @ shell.w3)
        with np.errstate(invalid="ignore", divide="ignore"):
            cose = (r2 - p2 - p3) / (2.0 * np.sqrt(p2 * p3))
        ang0 = float(angle_about(shell.k2, shell.w2, shell.w3))
        for se in (1.0, -1.0):
            st3 = se * np.arccos(np.clip(cose, -1.0, 1.0)) - ang0
            V = shell.w2 + np.einsum("...ij,j->...i", axis_angle_mat(shell.k2, st3), shell.w3)
            t2 = angle_about(shell.k2, V, Xp)
            th = np.stack([t1, t2, shell.s * st3], axis=-1) + chain.joint_ref[list(ARM)]
            out.append(th)
            oks.append((D >= 0.0) & (np.abs(cose) <= 1.0 + 1e-12))
    return np.stack(out), np.stack(oks)


def certify(chain: SpatialChain, shell: WristShell, p, R_ee, quat, *, iterations: int = 4,
            tol: float = 1e-9) -> tuple[np.ndarray, np.ndarray]:
    """Configurations that reproduce the poses (``p`` (m, 3), end-effector attitude ``R_ee``
    (3, 3)) at base attitude ``quat`` (4,): ((m, 6) theta, (m,) position error m, NaN where no
    branch certified). Closed form for the arm and the wrist, with the wrist point corrected for
    the VM wrist links (W = W_0 - R_4 l^_4 - R_5 l^_5, a few fixed-point steps: the correction is
    ``offset_m`` small), then checked by rsplan.spatial.chain.frames: the certificate."""
    p = np.asarray(p, dtype=float).reshape(-1, 3)
    R0 = quat_to_mat(quat)
    R_last = np.asarray(R_ee, dtype=float) @ chain.site_rot.T
    W0 = wrist_centre(shell, p, R_last)
    L = shell.vm.vectors
    best_err = np.full(len(p), np.inf)
    best = np.full((len(p), chain.n), np.nan)
    for ba in range(4):
        for bw in range(2):
            W = W0
            for _ in range(iterations):
                arm, _ = arm_solutions(chain, shell, W, R0)
                R3 = chain_rotations(chain, arm[ba], R0, upto=len(ARM))[-1]
                wr, _ = solve_wrist(shell.wrist, np.swapaxes(R3, -1, -2) @ R_last)
                theta = np.concatenate([arm[ba], wr[bw]], axis=-1)
                Rs = chain_rotations(chain, theta, R0)
                W = W0 - Rs[4] @ L[4] - Rs[5] @ L[5]
            f = frames(chain, theta, quat)
            err = np.linalg.norm(f.ee_pos - p, axis=-1) + np.linalg.norm(f.ee_rot - R_ee, axis=(-2, -1))
            err = np.where(np.isfinite(err), err, np.inf)
            better = err < best_err
            best_err = np.where(better, err, best_err)
            best[better] = theta[better]
    ok = best_err <= tol
    return np.where(ok[:, None], best, np.nan), np.where(ok, best_err, np.nan)
