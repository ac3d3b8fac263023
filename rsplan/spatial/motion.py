"""The base attitude along a joint path of a spatial chain, at zero momentum.

The base angular velocity is not integrable (the nonholonomic coupling of Eq. 53), so the base
attitude at the end of a joint path depends on the whole path, not on its end points: it is the
solution of dq/ds = 1/2 [0, omega(s)] q (wxyz, omega in the inertial frame) with
omega(s) = J_b(theta(s), q(s)) dtheta/ds (rsplan.spatial.chain.spatial_jacobians). Time does not enter:
the attitude reached is the same for any timing of the same geometric path.
"""
from __future__ import annotations

import numpy as np

from rsplan.core import rotation
from rsplan.spatial.chain import SpatialChain, spatial_jacobians


def _attitude_rate(chain: SpatialChain, theta, dtheta, q) -> np.ndarray:
    omega = spatial_jacobians(chain, theta, q).Jb @ dtheta
    return 0.5 * rotation.mul(np.concatenate([[0.0], omega]), q)


def base_attitude_along(chain: SpatialChain, waypoints, quat0, *, substeps: int = 20) -> np.ndarray:
    """Base attitudes (m, 4) wxyz at the waypoints of the joint path through ``waypoints``
    (m, n), straight in joint space between them, from ``quat0`` at the first one.

    Each segment is integrated by the classical Runge-Kutta rule in ``substeps`` equal steps of
    the path parameter (error fourth order in the step; the quaternion is renormalized after
    every step).
    """
    waypoints = np.asarray(waypoints, dtype=float)
    if waypoints.ndim != 2 or waypoints.shape[1] != chain.n or len(waypoints) < 1:
        raise ValueError(f"waypoints has shape {waypoints.shape}; expected (m, {chain.n}) with m >= 1")
    if substeps < 1:
        raise ValueError(f"substeps must be at least 1, not {substeps}")
    q = np.asarray(quat0, dtype=float)
    if q.shape != (4,) or abs(np.linalg.norm(q) - 1.0) > 1e-9:
        raise ValueError(f"quat0 must be a unit wxyz quaternion, not {q.tolist()}")
    out = [q]
    h = 1.0 / substeps
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        d = b - a
        for i in range(substeps):
            s = i * h
            k1 = _attitude_rate(chain, a + s * d, d, q)
            k2 = _attitude_rate(chain, a + (s + h / 2) * d, d, q + h / 2 * k1)
            k3 = _attitude_rate(chain, a + (s + h / 2) * d, d, q + h / 2 * k2)
            k4 = _attitude_rate(chain, a + (s + h) * d, d, q + h * k3)
            q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            q = q / np.linalg.norm(q)
        out.append(q)
    return np.stack(out)


def rotation_angle_deg(q, q_ref) -> np.ndarray:
    """The angle of the rotation from ``q_ref`` to ``q`` (both (..., 4) wxyz), deg in [0, 180]:
    the spatial counterpart of the planar base deflection."""
    return np.degrees(np.linalg.norm(rotation.log(rotation.mul(q, rotation.conj(q_ref))), axis=-1))
