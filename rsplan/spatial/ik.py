"""Inverse kinematics of a spatial chain at a held base attitude: the certificate of membership.

With zero momentum and the base held at attitude R_0, the end-effector pose is the Virtual
Manipulator's, xi(theta, R_0) (Eq. 1 in 3-D: rsplan.spatial.chain.frames). A pose belongs to
CRS(R_0) exactly when some theta within the joint ranges reaches it, so a solution theta is the
pose's certificate; not finding one after restarts is a search result, never a proof
(rsplan.core.outcome's "search" kind).

:func:`solve` is damped least squares on J_theta (the end-effector rates at a base that does not
turn, rsplan.spatial.chain.spatial_jacobians), batched over many (base attitude, seed) pairs, the
joints clipped into their ranges after every step; :func:`reach` tries the given seeds and then
deterministic restarts. Positions in m, attitudes as 3x3 matrices in the inertial frame at C_G,
angles in rad.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.spatial.chain import SpatialChain, frames, spatial_jacobians

TOL_M = 1e-7  # a position this close is reached
TOL_RAD = 1e-7  # an attitude this close is reached
ITERATIONS = 60
DAMPING = 1e-3  # of the least-squares step, in the task's units (m, rad)
STEP_MAX = 0.3  # rad: the largest joint step of one iteration
RESTARTS = 8


@dataclass(frozen=True)
class Solutions:
    """theta (m, n) rad and ok (m,) bool: where ok, theta reaches the target within TOL_M and
    TOL_RAD at its base attitude, inside the joint ranges."""

    theta: np.ndarray
    ok: np.ndarray


def _ranges(chain: SpatialChain) -> tuple[np.ndarray, np.ndarray]:
    lo, hi = chain.joint_ranges[:, 0], chain.joint_ranges[:, 1]
    return lo, hi


def _rotvec(R) -> np.ndarray:
    """(..., 3) the rotation vectors (axis times angle) of rotation matrices (..., 3, 3)."""
    from rsplan.core.interrupts import heavy_import

    Rotation = heavy_import("scipy.spatial.transform").Rotation

    R = np.asarray(R, dtype=float)
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(R.shape[:-2] + (3,))


def errors(chain: SpatialChain, theta, quats, position, attitude=None) -> np.ndarray:
    """(m, 3) or (m, 6): the position error (m) and, with ``attitude`` (3, 3) or (m, 3, 3), the
    attitude error (rad, a rotation vector in the inertial frame) of ``theta`` (m, n) at base
    attitudes ``quats`` (m, 4)."""
    f = frames(chain, theta, quats)
    e = np.asarray(position, dtype=float) - f.ee_pos
    if attitude is None:
        return e
    return np.concatenate([e, _rotvec(np.asarray(attitude, dtype=float) @ np.swapaxes(f.ee_rot, -1, -2))], axis=-1)


def solve(chain: SpatialChain, quats, position, attitude=None, seeds=None, *, iterations: int = ITERATIONS) -> Solutions:
    """Damped least squares from ``seeds`` (m, n) at base attitudes ``quats`` (m, 4) towards the
    end-effector ``position`` (3,) or (m, 3) and, when given, ``attitude`` (3, 3) or (m, 3, 3)."""
    quats = np.atleast_2d(np.asarray(quats, dtype=float))
    lo, hi = _ranges(chain)
    theta = np.clip(np.array(seeds, dtype=float).reshape(len(quats), chain.n), lo, hi)
    rows = slice(0, 3) if attitude is None else slice(0, 6)
    done = np.zeros(len(quats), dtype=bool)
    for _ in range(iterations):
        e = errors(chain, theta, quats, position, attitude)
        done = np.linalg.norm(e[:, :3], axis=1) < TOL_M
        if attitude is not None:
            done &= np.linalg.norm(e[:, 3:], axis=1) < TOL_RAD
        if done.all():
            break
        act = ~done
        J = spatial_jacobians(chain, theta[act], quats[act]).J_theta[:, rows]
        JJ = J @ np.swapaxes(J, -1, -2) + (DAMPING ** 2) * np.eye(J.shape[1])
        step = np.einsum("mjk,mj->mk", J, np.linalg.solve(JJ, e[act][..., None])[..., 0])
        big = np.linalg.norm(step, axis=1, keepdims=True)
        step = np.where(big > STEP_MAX, step * (STEP_MAX / np.maximum(big, 1e-300)), step)
        theta[act] = np.clip(theta[act] + step, lo, hi)
    return Solutions(theta=theta, ok=done)


def restart_seeds(chain: SpatialChain, count: int, seed: int = 0) -> np.ndarray:
    """(count, n) deterministic seeds spread over the joint ranges ([-pi, pi] where unlimited)."""
    lo, hi = _ranges(chain)
    lo, hi = np.maximum(lo, -np.pi), np.minimum(hi, np.pi)
    u = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(chain.n,))).random((count, chain.n))
    return lo + u * (hi - lo)


def reach(chain: SpatialChain, quats, position, attitude=None, seeds=None, *, restarts: int = RESTARTS,
          seed: int = 0) -> Solutions:
    """A solution at each base attitude of ``quats`` (m, 4): from ``seeds`` (m, n) first (a
    neighbour's solution, the start's joints), then from ``restarts`` deterministic seeds for the
    attitudes still unsolved."""
    quats = np.atleast_2d(np.asarray(quats, dtype=float))
    m = len(quats)
    start = restart_seeds(chain, 1, seed)[0] if seeds is None else seeds
    out = solve(chain, quats, position, attitude, np.broadcast_to(start, (m, chain.n)))
    theta, ok = out.theta.copy(), out.ok.copy()
    for s in restart_seeds(chain, restarts, seed):
        if ok.all():
            break
        todo = ~ok
        att = None if attitude is None or np.ndim(attitude) == 2 else np.asarray(attitude)[todo]
        pos = position if np.ndim(position) == 1 else np.asarray(position)[todo]
        more = solve(chain, quats[todo], pos, attitude if att is None else att, np.broadcast_to(s, (int(todo.sum()),
                                                                                                   chain.n)))
        theta[todo] = np.where(more.ok[:, None], more.theta, theta[todo])
        ok[todo] = more.ok
    return Solutions(theta=theta, ok=ok)


def reach_over(chain: SpatialChain, quats, position, attitude=None, seed_theta=None, *,
               restarts: int = RESTARTS) -> Solutions:
    """A solution at each of ``quats`` (m, 4), nearby attitudes (a rotation ball) solved by
    continuation: the first attitude (the ball's centre) from ``seed_theta`` (n,) and
    ``restarts`` restarts, every other from the centre's solution, and those still unsolved from
    two restarts each."""
    quats = np.atleast_2d(np.asarray(quats, dtype=float))
    first = reach(chain, quats[:1], position, attitude, None if seed_theta is None else np.asarray(seed_theta)[None],
                  restarts=restarts)
    if len(quats) == 1:
        return first
    seeds = np.broadcast_to(first.theta[0] if first.ok[0] else (seed_theta if seed_theta is not None else
                                                                  restart_seeds(chain, 1)[0]), (len(quats) - 1, chain.n))
    rest = reach(chain, quats[1:], position, attitude, seeds, restarts=2 if first.ok[0] else restarts)
    return Solutions(theta=np.concatenate([first.theta, rest.theta]), ok=np.concatenate([first.ok, rest.ok]))
