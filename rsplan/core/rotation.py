"""Unit quaternions, the one place where rotations are composed, applied and read as angles.

Storage order is MuJoCo's, (w, x, y, z), everywhere in rsplan and sim; Rerun and Foxglove take
(x, y, z, w), and :func:`to_xyzw` / :func:`from_xyzw` are the only conversions. Every function broadcasts over leading
dimensions: ``q`` is (..., 4), ``v`` is (..., 3).

The planar chains of the paper only rotate about z (:func:`from_yaw`, :func:`yaw_of`); the
executed model can tilt (:func:`tilt_of` measures by how much), and recordings compose body
frames (:func:`mul`, :func:`conj`, :func:`rotate`). :func:`exp` and :func:`log` (rotation vector
<-> quaternion) close the set, so that the axioms are testable (tests/unit/core/test_rotation.py).
"""
from __future__ import annotations

import numpy as np

IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def mul(a, b) -> np.ndarray:
    """Hamilton product a b of (..., 4) wxyz quaternions: rotate by b, then by a."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def conj(q) -> np.ndarray:
    """The conjugate, the inverse of a unit quaternion."""
    return np.asarray(q, dtype=float) * np.array([1.0, -1.0, -1.0, -1.0])


def rotate(q, v) -> np.ndarray:
    """Vectors v (..., 3) rotated by unit quaternions q (..., 4)."""
    v = np.asarray(v, dtype=float)
    qv = np.concatenate([np.zeros(v.shape[:-1] + (1,)), v], axis=-1)
    return mul(mul(q, qv), conj(q))[..., 1:]


def from_yaw(yaw) -> np.ndarray:
    """(..., 4) rotations by ``yaw`` (...) rad about z."""
    yaw = np.asarray(yaw, dtype=float)
    z = np.zeros_like(yaw)
    return np.stack([np.cos(yaw / 2), z, z, np.sin(yaw / 2)], axis=-1)


def yaw_of(q) -> np.ndarray:
    """Rotation about the world z axis of (..., 4) quaternions, rad in (-pi, pi] (the heading of
    the frame's x axis projected on the plane)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def tilt_of(q) -> np.ndarray:
    """Angle between the frame's z axis and the world z axis, rad (atan2 form: exact near 0)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    zx = 2.0 * (x * z + w * y)
    zy = 2.0 * (y * z - w * x)
    zz = 1.0 - 2.0 * (x * x + y * y)
    return np.arctan2(np.hypot(zx, zy), zz)


def exp(rotvec) -> np.ndarray:
    """The unit quaternion of a rotation vector (..., 3): axis times angle, rad."""
    rotvec = np.asarray(rotvec, dtype=float)
    angle = np.linalg.norm(rotvec, axis=-1)
    half = angle / 2
    # sin(half) / angle, with its limit 1/2 at zero (the series to fourth order is exact there).
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(angle > 1e-8, np.sin(half) / np.where(angle > 0, angle, 1.0), 0.5 - angle ** 2 / 48)
    return np.concatenate([np.cos(half)[..., None], rotvec * k[..., None]], axis=-1)


def log(q) -> np.ndarray:
    """The rotation vector (..., 3) of unit quaternions, angle in [0, pi]."""
    q = np.asarray(q, dtype=float)
    q = np.where(q[..., :1] < 0, -q, q)  # q and -q are one rotation; take w >= 0
    s = np.linalg.norm(q[..., 1:], axis=-1)
    angle = 2.0 * np.arctan2(s, q[..., 0])
    with np.errstate(invalid="ignore", divide="ignore"):
        k = np.where(s > 1e-12, angle / np.where(s > 0, s, 1.0), 2.0 / q[..., 0])
    return q[..., 1:] * k[..., None]


def to_xyzw(q) -> np.ndarray:
    """(w, x, y, z) -> (x, y, z, w), the order Rerun and Foxglove use."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 1:4], q[..., :1]], axis=-1)


def from_xyzw(q) -> np.ndarray:
    """(x, y, z, w) -> (w, x, y, z)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., 3:4], q[..., :3]], axis=-1)


def rpy_deg(q) -> np.ndarray:
    """(..., 3) roll, pitch, yaw of wxyz quaternions, deg: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.degrees(np.stack([roll, pitch, yaw], axis=-1))


def from_rpy_deg(rpy) -> np.ndarray:
    """wxyz of R = Rz(yaw) Ry(pitch) Rx(roll) from [roll, pitch, yaw] deg (the inverse of :func:`rpy_deg`)."""
    r, p, y = np.radians(np.asarray(rpy, dtype=float))
    return mul(exp([0.0, 0.0, y]), mul(exp([0.0, p, 0.0]), exp([r, 0.0, 0.0])))
