"""The planar free-floating chain read from MJCF, and its Virtual Manipulator (Eq. 1).

Everything here comes from the compiled ``MjModel``: masses, centroids, joint positions, joint
axes and the end-effector site. Nothing is re-typed in Python.

Conventions (all 2-D, in the plane normal to the joint axes, SI units and radians):

- Body ``k`` (0 = base, 1..n = links) has a frame whose angle in the inertial frame is
  ``phi_k = Psi0 + beta_k + sum_{j<=k} s_j theta_j`` where ``beta_k`` is the sum of the bodies'
  fixed frame rotations about z and ``s_j = +-1`` is the sign of joint ``j``'s axis along z.
- ``a_k`` is the vector from joint ``k`` to centroid ``k`` and ``b_k`` the vector from centroid ``k``
  to joint ``k+1`` (or to the end-effector site for ``k = n``), both in body ``k``'s frame;
  ``b_0`` runs from the base centroid to joint 1 in the base frame (the paper's Fig. 1 notation).
- The end-effector attitude is ``Psi_e = phi_n + delta`` where ``delta`` is the site's own
  rotation about z (zero for the paper model, so ``Psi_e = Psi0 + theta_1 + ... + theta_n``).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rsplan.core import rotation
from rsplan.core.budget import MAX_JOINTS
from rsplan.core.errors import ModelError

_PLANAR_TOL = 1e-9

# MuJoCo joint type codes, spelled out so the error messages can name them.
_JOINT_NAMES = {0: "free", 1: "ball", 2: "slide", 3: "hinge"}


@dataclass(frozen=True)
class Chain:
    """A planar serial chain on a free-floating base, as read from MJCF.

    Arrays are indexed by body: 0 is the base and 1..n are the links.

    Attributes:
      masses: (n+1,) body masses, kg.
      inertias: (n+1,) moments of inertia about each centroid, about z, kg m^2.
      a: (n+1, 2) joint k -> centroid k in body k's frame, m (row 0 is zero).
      b: (n+1, 2) centroid k -> joint k+1 (end-effector for k = n) in body k's frame, m.
      beta: (n+1,) fixed frame angle of body k relative to the base frame at theta = 0, rad.
      signs: (n,) +1 or -1, the sign of each hinge axis along the base z axis.
      ee_offset: the end-effector site's rotation about z in body n's frame, rad.
      body_names: names of the n+1 bodies; joint_names: names of the n hinges.
      base_kind: "free" (free joint) or "planar" (slide x, slide y, hinge z).
      joint_ranges: (n, 2) [lo, hi] of each hinge in rad, from the MJCF ``range`` of a limited
        joint; (-inf, inf) for a joint without limits. None means no joint is limited.
      site_name: the end-effector site (``end_effector`` unless the task's [robot] says; the
        base is ``body_names[0]``).
    """

    masses: np.ndarray
    inertias: np.ndarray
    a: np.ndarray
    b: np.ndarray
    beta: np.ndarray
    signs: np.ndarray
    ee_offset: float
    body_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    base_kind: str
    base_frame_offset: float = 0.0
    joint_ranges: np.ndarray | None = None
    site_name: str = "end_effector"

    @property
    def n(self) -> int:
        """Number of hinge joints."""
        return len(self.signs)

    @property
    def total_mass(self) -> float:
        return float(self.masses.sum())

    @property
    def link_vectors(self) -> np.ndarray:
        """(n+1, 2) the real link vectors: row 0 is b_0, row k is l_k = a_k + b_k (body frames)."""
        out = self.a + self.b
        out[0] = self.b[0]
        return out


@dataclass(frozen=True)
class VirtualManipulator:
    """The Virtual Manipulator of Eq. 1: each link vector scaled by mass ratios.

    ``vectors[0]`` is b^_0 = (m0/M) b_0 in the base frame and ``vectors[k]`` is
    l^_k = a^_k + b^_k with a^_k = (sum_{q<k} m_q / M) a_k and b^_k = (sum_{q<=k} m_q / M) b_k,
    in body k's frame. With zero momentum and the inertial frame at the system centre of mass,
    p_e = sum_k R(phi_k) vectors[k] (Eq. 1, Eq. 27).
    """

    vectors: np.ndarray  # (n+1, 2)
    a_hat: np.ndarray  # (n+1, 2), row 0 zero
    b_hat: np.ndarray  # (n+1, 2)

    @property
    def lengths(self) -> np.ndarray:
        """(n+1,) |b^_0|, |l^_1|, ..., |l^_n|, m."""
        return np.hypot(self.vectors[:, 0], self.vectors[:, 1])

    @property
    def n(self) -> int:
        return len(self.vectors) - 1


def virtual_manipulator(chain: Chain) -> VirtualManipulator:
    """Build the Virtual Manipulator (Eq. 1) of ``chain``.

    The paper prints the coefficient of a_n as sum_{i=1}^{n-1} m_i / M; the derivation
    (Eq. 58-59) gives sum_{i=0}^{n-1} m_i / M, which is what is used here.
    """
    m = chain.masses
    M = m.sum()
    cum = np.cumsum(m) / M  # cum[k] = sum_{q<=k} m_q / M
    before = np.concatenate([[0.0], cum[:-1]])  # sum_{q<k} m_q / M
    a_hat = chain.a * before[:, None]
    a_hat[0] = 0.0
    b_hat = chain.b * cum[:, None]
    return VirtualManipulator(vectors=a_hat + b_hat, a_hat=a_hat, b_hat=b_hat)


def _yaw_of_quat(q: np.ndarray, what: str) -> float:
    """Rotation about z of a wxyz quaternion; refuse anything that tilts the z axis."""
    q = np.asarray(q, dtype=float)
    if not np.all(np.isfinite(q)):
        raise ModelError(f"{what} has a non-finite orientation (quaternion {q.tolist()})")
    if abs(q[1]) > _PLANAR_TOL or abs(q[2]) > _PLANAR_TOL:
        raise ModelError(f"{what} is rotated out of the plane (quaternion {q.tolist()}); "
                         "only rotations about z are supported")
    return float(rotation.yaw_of(q))


def _rot(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def _planar(vec: np.ndarray, what: str) -> np.ndarray:
    if not np.all(np.isfinite(vec)):
        raise ModelError(f"{what} is not a finite vector ({np.asarray(vec).tolist()})")
    if abs(float(vec[2])) > _PLANAR_TOL:
        raise ModelError(f"{what} is off the plane (z = {float(vec[2]):.6g} m); "
                         "the chain must lie in one plane normal to the joint axes")
    return np.array(vec[:2], dtype=float)


def _name(model, objtype, idx: int) -> str:
    import mujoco

    return mujoco.mj_id2name(model, objtype, idx) or f"#{idx}"


def _base(model, base_name: str, site_name: str) -> tuple[int, int, str, float]:
    """(base body, end-effector site, base kind, base frame yaw) of the model, or ModelError."""
    import mujoco

    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base_name)
    if base < 0:
        raise ModelError(f"model has no body named {base_name!r}")
    if model.body_parentid[base] != 0:
        raise ModelError(f"body {base_name!r} must be a child of the world body")
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site_name)
    if site < 0:
        raise ModelError(f"model has no site named {site_name!r}")
    bj = list(range(model.body_jntadr[base], model.body_jntadr[base] + model.body_jntnum[base]))
    types = [int(model.jnt_type[j]) for j in bj]
    offset = _yaw_of_quat(model.body_quat[base], f"body {base_name!r}")
    if types == [0]:
        return base, site, "free", 0.0  # a free joint's quaternion is the body's attitude itself
    if types == [2, 2, 3]:
        axes = [model.jnt_axis[j] for j in bj]
        ok = (np.allclose(axes[0], [1, 0, 0]) and np.allclose(axes[1], [0, 1, 0])
              and np.allclose(np.abs(axes[2]), [0, 0, 1]))
        if not ok or model.jnt_axis[bj[2]][2] < 0:
            raise ModelError("planar base joints must be slide x, slide y and hinge +z, in that order")
        return base, site, "planar", offset
    desc = ", ".join(_JOINT_NAMES.get(t, str(t)) for t in types) or "none"
    raise ModelError(f"body {base_name!r} has joints [{desc}]; expected one free joint, or slide x, slide y and hinge z")


def _serial_bodies(model, base: int, site: int, site_name: str) -> list[int]:
    """The bodies of the chain, base first; refuse branches, other roots, a misplaced site."""
    import mujoco

    OBJ_BODY = mujoco.mjtObj.mjOBJ_BODY
    children = {}
    for b in range(1, model.nbody):
        children.setdefault(int(model.body_parentid[b]), []).append(b)
    other_roots = [b for b in children.get(0, []) if b != base]
    if other_roots:
        raise ModelError(f"body '{_name(model, OBJ_BODY, other_roots[0])}' is not part of the base's "
                         "chain; the model must be one free-floating chain")
    bodies = [base]
    while children.get(bodies[-1]):
        kids = children[bodies[-1]]
        if len(kids) > 1:
            names = ", ".join(_name(model, OBJ_BODY, k) for k in kids)
            raise ModelError(f"body '{_name(model, OBJ_BODY, bodies[-1])}' branches into [{names}]; "
                             "only serial chains are supported (hold a branch's joints in [robot] locked_joints to "
                             "carry it as a payload)")
        bodies.append(kids[0])
    n = len(bodies) - 1
    if n < 2:
        raise ModelError(f"the chain has {n} link(s); at least 2 hinge joints are needed")
    if n > MAX_JOINTS:
        raise ModelError(f"the chain has {n} links; at most {MAX_JOINTS} are supported (the membership with joint "
                         "limits and the Step 3 cross-check sample the joints)")
    if int(model.site_bodyid[site]) != bodies[-1]:
        raise ModelError(f"site {site_name!r} is on body '{_name(model, OBJ_BODY, model.site_bodyid[site])}'"
                         f"; it must be on the last body of the chain, '{_name(model, OBJ_BODY, bodies[-1])}'")
    return bodies


def _hinges(model, bodies: list[int]):
    """(joint names, axis signs, joint positions in their bodies, ranges) of the links' hinges."""
    import mujoco

    OBJ_BODY, OBJ_JOINT = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT
    joint_names, signs, jpos, ranges = [], [], [], []
    for k, body in enumerate(bodies[1:], start=1):
        bname = _name(model, OBJ_BODY, body)
        if model.body_jntnum[body] != 1:
            raise ModelError(f"body '{bname}' has {model.body_jntnum[body]} joints; "
                             "each link needs exactly one hinge joint")
        j = int(model.body_jntadr[body])
        jname = _name(model, OBJ_JOINT, j)
        if model.jnt_type[j] != 3:
            raise ModelError(f"joint {k} ('{jname}') is a {_JOINT_NAMES.get(int(model.jnt_type[j]), '?')} "
                             "joint; only hinge joints are supported")
        axis = np.asarray(model.jnt_axis[j], dtype=float)
        if abs(axis[0]) > 1e-9 or abs(axis[1]) > 1e-9:
            raise ModelError(f"joint {k} ('{jname}') has axis {axis.tolist()}; all hinge axes must be "
                             "parallel to the base z axis for a planar task (a spatial task gives [goal] "
                             "position_m and [limits] base_rotation_deg instead)")
        joint_names.append(jname)
        signs.append(1.0 if axis[2] > 0 else -1.0)
        if model.jnt_limited[j]:
            lo, hi = (float(x) for x in model.jnt_range[j])
            if not lo < hi:
                raise ModelError(f"joint {k} ('{jname}') has an empty range [{lo}, {hi}] rad")
            ranges.append((lo, hi))
        else:
            ranges.append((-np.inf, np.inf))
        jpos.append(_planar(model.jnt_pos[j], f"joint {k} ('{jname}') position"))
    return joint_names, signs, jpos, ranges


def _inertials(model, bodies: list[int]):
    """(masses, inertias about z, centroids in the body frames, body yaws) of the chain's bodies."""
    import mujoco

    OBJ_BODY = mujoco.mjtObj.mjOBJ_BODY
    masses = np.array([float(model.body_mass[b]) for b in bodies])
    if not np.all(np.isfinite(masses)) or not np.all(np.isfinite(model.body_inertia[bodies])):
        bad = bodies[int(np.argmax(~np.isfinite(masses) | ~np.all(np.isfinite(model.body_inertia[bodies]), axis=1)))]
        raise ModelError(f"body '{_name(model, OBJ_BODY, bad)}' has a non-finite mass or inertia")
    if np.any(masses <= 0):
        bad = bodies[int(np.argmax(masses <= 0))]
        raise ModelError(f"body '{_name(model, OBJ_BODY, bad)}' has mass {model.body_mass[bad]}; "
                         "every body needs a positive mass")
    inertias, centroids, alphas = [], [], []
    for k, body in enumerate(bodies):
        bname = _name(model, OBJ_BODY, body)
        # Inertia tensor in the body frame: R diag(I) R^T with R from body_iquat.
        R = np.zeros(9)
        mujoco.mju_quat2Mat(R, model.body_iquat[body])
        R = R.reshape(3, 3)
        I = R @ np.diag(model.body_inertia[body]) @ R.T
        if abs(I[0, 2]) > 1e-9 * max(1.0, I[2, 2]) or abs(I[1, 2]) > 1e-9 * max(1.0, I[2, 2]):
            raise ModelError(f"body '{bname}' has principal axes tilted out of the plane; "
                             "z must be a principal axis of every body")
        inertias.append(float(I[2, 2]))
        centroids.append(_planar(model.body_ipos[body], f"body '{bname}' centroid"))
        alphas.append(0.0 if k == 0 else _yaw_of_quat(model.body_quat[body], f"body '{bname}'"))
        if k > 0:
            _planar(model.body_pos[body], f"body '{bname}' position")
    return masses, np.array(inertias), centroids, alphas


def chain_from_mjmodel(model, base: str = "base", site: str = "end_effector") -> Chain:
    """Read the planar chain from a compiled MjModel.

    Expected shape: a body named ``base`` (child of the world) with a free joint, or with a slide
    x, slide y and hinge z joint, carrying a serial chain of bodies with one hinge each, all
    hinge axes parallel to z, the last body holding the end-effector site ``site``.
    """
    import mujoco

    site_name = site
    base, site, base_kind, base_offset = _base(model, base, site_name)
    bodies = _serial_bodies(model, base, site, site_name)
    n = len(bodies) - 1
    joint_names, signs, jpos, ranges = _hinges(model, bodies)
    masses, inertias, centroids, alphas = _inertials(model, bodies)
    a = np.zeros((n + 1, 2))
    b = np.zeros((n + 1, 2))
    for k in range(n + 1):
        if k >= 1:
            a[k] = centroids[k] - jpos[k - 1]
        if k < n:
            child = bodies[k + 1]
            joint_in_parent = _planar(model.body_pos[child], "body position") + _rot(alphas[k + 1]) @ jpos[k]
            b[k] = joint_in_parent - centroids[k]
        else:
            b[k] = _planar(model.site_pos[site], f"site {site_name!r} position") - centroids[k]
    ranges = np.array(ranges)
    return Chain(
        masses=masses, inertias=inertias, a=a, b=b, beta=np.cumsum(np.array(alphas)), signs=np.array(signs),
        ee_offset=float(_yaw_of_quat(model.site_quat[site], f"site {site_name!r}")),
        body_names=tuple(_name(model, mujoco.mjtObj.mjOBJ_BODY, bb) for bb in bodies),
        joint_names=tuple(joint_names), base_kind=base_kind, base_frame_offset=float(base_offset),
        joint_ranges=ranges if np.isfinite(ranges).any() else None, site_name=site_name,
    )


def load_chain(path: str | Path, robot=None) -> Chain:
    """Read ``path`` (MJCF or URDF, rsplan.model.robot) and its chain (see :func:`chain_from_mjmodel`)."""
    from rsplan.model.robot import load_robot

    r = load_robot(path, robot)
    return chain_from_mjmodel(r.model, r.base, r.site)
