"""Zero-momentum kinematics of a spatial free-floating chain: hinges about any axis.

The spatial counterpart of rsplan.planar.chain + rsplan.planar.kinematics, kept apart from the planar
pipeline. Everything is read from the compiled ``MjModel``
(:func:`spatial_chain_from_mjmodel`); nothing is re-typed in Python.

Notation (the paper's Fig. 1 and Appendix, in 3-D). Body 0 is the base, bodies 1..n the links;
``R_k`` is body k's attitude in the inertial frame and every vector below is constant in its
body's frame:

- ``b_0``: base centroid C_0 -> joint 1 anchor J_1, in the base frame;
- ``a_k``: J_k -> link centroid C_k, ``b_k``: C_k -> J_{k+1} (the end-effector site for k = n),
  in body k's frame.

The inertial frame is put at the system centre of mass C_G, fixed when the linear momentum is
zero (Eq. 56-57). With R_k = R_0 Q_1 E(k_1, theta_1) ... Q_k E(k_k, theta_k) (Q_k the body's
fixed rotation in its parent, E(k, t) the rotation by t about the hinge axis k):

- Virtual Manipulator (Eq. 1 in 3-D): p_e = R_0 b^_0 + sum_{k=1}^n R_k l^_k, with
  b^_0 = (m_0/M) b_0 and l^_k = (sum_{q<k} m_q / M) a_k + (sum_{q<=k} m_q / M) b_k; the base
  position r_0 is eliminated by Eq. 58, so p_e depends on (theta, R_0) only.
- Linear momentum zero: every centroid moves as r_i_dot = omega_0 x r_i + (J_Ti - J_Tw / M)
  theta_dot, with J_Ti's column j = k_j x (r_i - p_j) for j <= i (Eq. 44, 50) and
  J_Tw = sum_i m_i J_Ti.
- Angular momentum zero (Eq. 51-53): L = H_w omega_0 + H_theta theta_dot = 0 with
  H_w = sum_i (I_i - m_i [r_i]x^2) (the locked system's inertia about C_G) and
  H_theta = sum_i (I_i J_Ri + m_i [r_i]x J_Ti), so omega_0 = J_b theta_dot, J_b = -H_w^-1 H_theta.
- Generalized Jacobian (Eq. 54): [v_e; omega_e] = J_g theta_dot with
  J_g = J_theta + J_base J_b, J_theta = [J_Te - J_Tw / M; J_R] (the rates at a base that does not
  turn) and J_base = [-[p_e]x; E] (the rates per unit base angular velocity).

Quaternions are wxyz (MuJoCo's order); composition and rotation vectors are rsplan.core.rotation's.
Every kinematic function broadcasts: ``theta`` is (..., n) and ``quat`` (..., 4).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rsplan.core.budget import MAX_JOINTS
from rsplan.core.errors import ModelError

_FREE, _HINGE = 0, 3


@dataclass(frozen=True)
class SpatialChain:
    """A serial chain of hinges (any axes) on a free-floating base, as read from MJCF.

    Arrays are indexed by body: 0 is the base and 1..n the links; joint j (0-based) moves body
    j + 1. Vectors are in the frame named, metres; angles rad.

    Attributes:
      masses: (n+1,) kg.
      inertias: (n+1, 3, 3) inertia tensors about each centroid, in the body's frame, kg m^2.
      centroids: (n+1, 3) each centroid in its body's frame.
      body_pos: (n+1, 3) body k's origin in its parent's frame at theta = 0 (row 0 zero).
      body_rot: (n+1, 3, 3) body k's fixed rotation in its parent's frame (row 0 identity).
      joint_pos: (n, 3) each hinge's anchor in its body's frame.
      joint_axis: (n, 3) each hinge's unit axis in its body's frame.
      joint_ref: (n,) the joint angle at which the hinge is undeflected (MJCF ``ref``).
      site_pos, site_rot: (3,), (3, 3) the end-effector site in body n's frame.
      joint_ranges: (n, 2) [lo, hi] rad, (-inf, inf) for an unlimited hinge.
      body_names, joint_names, site_name: the MJCF names.
    """

    masses: np.ndarray
    inertias: np.ndarray
    centroids: np.ndarray
    body_pos: np.ndarray
    body_rot: np.ndarray
    joint_pos: np.ndarray
    joint_axis: np.ndarray
    joint_ref: np.ndarray
    site_pos: np.ndarray
    site_rot: np.ndarray
    joint_ranges: np.ndarray
    body_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    site_name: str = "end_effector"

    @property
    def n(self) -> int:
        """Number of hinge joints."""
        return len(self.joint_axis)

    @property
    def total_mass(self) -> float:
        return float(self.masses.sum())

    @property
    def a(self) -> np.ndarray:
        """(n+1, 3) a_k = J_k -> C_k in body k's frame (row 0 zero)."""
        out = np.zeros_like(self.centroids)
        out[1:] = self.centroids[1:] - self.joint_pos
        return out

    @property
    def b(self) -> np.ndarray:
        """(n+1, 3) b_k = C_k -> J_{k+1} (the site for k = n) in body k's frame."""
        nxt = self.body_pos[1:] + np.einsum("kij,kj->ki", self.body_rot[1:], self.joint_pos)
        return np.concatenate([nxt, self.site_pos[None]], axis=0) - self.centroids


@dataclass(frozen=True)
class SpatialVM:
    """The spatial Virtual Manipulator (Eq. 1): link vectors scaled by mass ratios.

    ``vectors[0]`` is b^_0 = (m_0/M) b_0 in the base frame and ``vectors[k]`` is
    l^_k = a^_k + b^_k with a^_k = (sum_{q<k} m_q / M) a_k and b^_k = (sum_{q<=k} m_q / M) b_k in
    body k's frame (sum from q = 0: the derivation of Eq. 58-59, as in rsplan.planar.chain). At zero
    momentum, in the inertial frame at C_G: p_e = sum_k R_k vectors[k].
    """

    vectors: np.ndarray  # (n+1, 3)
    a_hat: np.ndarray  # (n+1, 3), row 0 zero
    b_hat: np.ndarray  # (n+1, 3)

    @property
    def lengths(self) -> np.ndarray:
        """(n+1,) |b^_0|, |l^_1|, ..., |l^_n|, m."""
        return np.linalg.norm(self.vectors, axis=-1)


def spatial_vm(chain: SpatialChain) -> SpatialVM:
    """The spatial Virtual Manipulator of ``chain`` (Eq. 1)."""
    cum = np.cumsum(chain.masses) / chain.total_mass  # sum_{q<=k} m_q / M
    before = np.concatenate([[0.0], cum[:-1]])
    a_hat = chain.a * before[:, None]
    b_hat = chain.b * cum[:, None]
    return SpatialVM(vectors=a_hat + b_hat, a_hat=a_hat, b_hat=b_hat)


# ---- rotations (matrices here; quaternion algebra is rsplan.core.rotation's) ----------------------

def quat_to_mat(q) -> np.ndarray:
    """(..., 3, 3) rotation matrices of (..., 4) wxyz quaternions (normalized first)."""
    q = np.asarray(q, dtype=float)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    w, x, y, z = np.moveaxis(q, -1, 0)
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def axis_angle_mat(axis, angle) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (...) rad about the unit ``axis`` (3,) (Rodrigues)."""
    k = np.asarray(axis, dtype=float)
    angle = np.asarray(angle, dtype=complex if np.iscomplexobj(angle) else float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    s, c = np.sin(angle)[..., None, None], np.cos(angle)[..., None, None]
    return np.eye(3) + s * K + (1.0 - c) * (K @ K)


def skew(v) -> np.ndarray:
    """(..., 3, 3) the cross-product matrix [v]x of (..., 3) vectors: [v]x u = v x u."""
    v = np.asarray(v, dtype=complex if np.iscomplexobj(v) else float)
    z = np.zeros(v.shape[:-1], dtype=v.dtype)
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack([np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2)


# ---- the chain read from a compiled MjModel --------------------------------------------------

def _name(model, objtype, idx: int) -> str:
    import mujoco

    return mujoco.mj_id2name(model, objtype, int(idx)) or f"#{int(idx)}"


def _chain_bodies(model, base: str, site: str) -> tuple[list[int], int]:
    """(the bodies from the base to the site's body, the site id), or ModelError: one free joint
    on a base that is a child of the world, one serial chain from it to the site's body; a body
    beyond the chain (a gripper's finger) must have no joint left (rsplan.model.robot locks and
    fuses it: ``[robot] locked_joints``)."""
    import mujoco

    OBJ_BODY = mujoco.mjtObj.mjOBJ_BODY
    b0 = mujoco.mj_name2id(model, OBJ_BODY, base)
    if b0 < 0:
        raise ModelError(f"model has no body named {base!r}")
    if model.body_parentid[b0] != 0:
        raise ModelError(f"body {base!r} must be a child of the world body")
    s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if s < 0:
        raise ModelError(f"model has no site named {site!r}")
    adr, num = int(model.body_jntadr[b0]), int(model.body_jntnum[b0])
    if num != 1 or model.jnt_type[adr] != _FREE:
        raise ModelError(f"body {base!r} must have exactly one free joint (a free-floating base)")
    children: dict[int, list[int]] = {}
    for b in range(1, model.nbody):
        children.setdefault(int(model.body_parentid[b]), []).append(b)
    if len(children.get(0, [])) != 1:
        raise ModelError("the model must be one free-floating chain: the world has other bodies than the base")
    path = [int(model.site_bodyid[s])]
    while path[-1] not in (b0, 0):
        path.append(int(model.body_parentid[path[-1]]))
    if path[-1] != b0:
        raise ModelError(f"site {site!r} is on body '{_name(model, OBJ_BODY, path[0])}', which is not in the chain "
                         f"of the base {base!r}")
    bodies = path[::-1]
    on = set(bodies)
    for b in bodies:
        for kid in children.get(b, []):
            if kid in on:
                continue
            branch, joints = [kid], []
            while branch:
                x = branch.pop()
                joints += [_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
                           for j in range(model.body_jntadr[x], model.body_jntadr[x] + model.body_jntnum[x])]
                branch += children.get(x, [])
            if joints and b == bodies[-1]:
                raise ModelError(f"site {site!r} must be on the last body of the chain: its body "
                                 f"'{_name(model, OBJ_BODY, b)}' carries '{_name(model, OBJ_BODY, kid)}' with joints "
                                 f"[{', '.join(joints)}] (hold them in [robot] locked_joints to make it a payload)")
            if joints:
                raise ModelError(f"body '{_name(model, OBJ_BODY, b)}' branches: '{_name(model, OBJ_BODY, kid)}' is "
                                 f"beyond the chain to the end-effector site {site!r} and has joints "
                                 f"[{', '.join(joints)}]; hold them in [robot] locked_joints (a rigid payload) or "
                                 "put the end-effector on that branch")
    n = len(bodies) - 1
    if not 1 <= n <= MAX_JOINTS:
        raise ModelError(f"the chain has {n} links; 1 to {MAX_JOINTS} hinge joints are supported")
    return bodies, s


def _link_hinges(model, bodies: list[int]):
    """(names, anchors, unit axes, refs, ranges) of the one hinge on each link, or ModelError."""
    import mujoco

    names, pos, axes, refs, ranges = [], [], [], [], []
    for body in bodies[1:]:
        bname = _name(model, mujoco.mjtObj.mjOBJ_BODY, body)
        j = int(model.body_jntadr[body])
        if model.body_jntnum[body] != 1 or model.jnt_type[j] != _HINGE:
            joints = [(_name(model, mujoco.mjtObj.mjOBJ_JOINT, k), mujoco.mjtJoint(int(model.jnt_type[k])).name[6:].lower())
                      for k in range(j, j + int(model.body_jntnum[body]))] if model.body_jntnum[body] > 0 else []
            has = ", ".join(f"{kind} '{name}'" for name, kind in joints) or "no joint"
            raise ModelError(f"body '{bname}' must have exactly one hinge joint; it has {has}"
                             + (" (lock it in [robot] locked_joints to make the body a payload)" if joints else ""))
        axis = np.asarray(model.jnt_axis[j], dtype=float)
        if not np.isfinite(axis).all() or np.linalg.norm(axis) < 1e-12:
            raise ModelError(f"the hinge of body '{bname}' has no usable axis ({axis.tolist()})")
        names.append(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j))
        pos.append(np.array(model.jnt_pos[j], dtype=float))
        axes.append(axis / np.linalg.norm(axis))
        refs.append(float(model.qpos0[model.jnt_qposadr[j]]))
        ranges.append(tuple(model.jnt_range[j]) if model.jnt_limited[j] else (-np.inf, np.inf))
    return names, np.array(pos), np.array(axes), np.array(refs), np.array(ranges, dtype=float)


def spatial_chain_from_mjmodel(model, base: str = "base", site: str = "end_effector") -> SpatialChain:
    """Read the spatial chain from a compiled MjModel.

    Expected shape: a body ``base`` (child of the world) with a free joint, carrying one serial
    chain of bodies with one hinge each (any axis, any body frames), the last body holding the
    site ``site``. Masses, inertia tensors (``body_inertia`` turned by ``body_iquat``), centroids
    (``body_ipos``), body placements, hinge anchors, axes and ``ref`` are the compiled model's.
    """
    import mujoco

    bodies, s = _chain_bodies(model, base, site)
    n = len(bodies) - 1
    names, jpos, axes, refs, ranges = _link_hinges(model, bodies)
    if model.nv != 6 + n:
        raise ModelError(f"the model has {model.nv} degrees of freedom; the chain has {6 + n}")
    masses = np.array([float(model.body_mass[b]) for b in bodies])
    if not np.all(np.isfinite(masses)) or np.any(masses <= 0):
        raise ModelError("every body of the chain needs a finite positive mass")
    Ri = quat_to_mat(model.body_iquat[bodies])
    inertias = Ri @ (np.asarray(model.body_inertia[bodies])[:, :, None] * np.swapaxes(Ri, -1, -2))
    body_rot = quat_to_mat(model.body_quat[bodies])
    body_rot[0] = np.eye(3)  # a free joint's qpos places the base; its body_quat is only qpos0
    body_pos = np.array(model.body_pos[bodies], dtype=float)
    body_pos[0] = 0.0
    return SpatialChain(
        masses=masses, inertias=inertias, centroids=np.array(model.body_ipos[bodies], dtype=float),
        body_pos=body_pos, body_rot=body_rot, joint_pos=jpos, joint_axis=axes, joint_ref=refs,
        site_pos=np.array(model.site_pos[s], dtype=float), site_rot=quat_to_mat(model.site_quat[s]),
        joint_ranges=ranges, body_names=tuple(_name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in bodies),
        joint_names=tuple(names), site_name=site)


def load_spatial_chain(path, base: str = "base", site: str = "end_effector") -> SpatialChain:
    """Compile the MJCF file ``path`` (rsplan.model.robot.load_mjmodel) and read its spatial chain."""
    from rsplan.model.robot import load_mjmodel

    return spatial_chain_from_mjmodel(load_mjmodel(path), base, site)


# ---- kinematics at zero momentum --------------------------------------------------------------

@dataclass(frozen=True)
class SpatialFrames:
    """Where the chain's parts are at (theta, base attitude), in the inertial frame at C_G.

    Attributes:
      rot: (..., n+1, 3, 3) body attitudes R_k.
      centroids: (..., n+1, 3) r_k, the centroids relative to the system centre of mass.
      anchors: (..., n, 3) p_j, the hinge anchors; axes: (..., n, 3) k_j, the unit hinge axes.
      ee_pos: (..., 3) p_e, the end-effector site; ee_rot: (..., 3, 3) its attitude.
    """

    rot: np.ndarray
    centroids: np.ndarray
    anchors: np.ndarray
    axes: np.ndarray
    ee_pos: np.ndarray
    ee_rot: np.ndarray


def _check_config(chain: SpatialChain, theta, quat) -> tuple[np.ndarray, np.ndarray]:
    # complex joint angles pass through: the kinematics are analytic in theta, so the complex-step
    # derivative Im f(theta + i h e_j) / h is exact to rounding (rsplan.hold.spatial_paths)
    theta = np.asarray(theta, dtype=complex if np.iscomplexobj(theta) else float)
    quat = np.asarray(quat, dtype=float)
    if theta.shape[-1:] != (chain.n,):
        raise ValueError(f"theta has shape {theta.shape}; expected (..., {chain.n})")
    if quat.shape[-1:] != (4,):
        raise ValueError(f"quat has shape {quat.shape}; expected (..., 4) wxyz")
    return theta, quat


def frames(chain: SpatialChain, theta, quat) -> SpatialFrames:
    """Body attitudes, centroids, hinge anchors and axes, and the end-effector pose, at joint
    angles ``theta`` (..., n) and base attitude ``quat`` (..., 4), relative to C_G (Eq. 42-43
    with Eq. 57). The hinge turns its body about the anchor, as MuJoCo's mj_kinematics does."""
    theta, quat = _check_config(chain, theta, quat)
    shape = np.broadcast_shapes(theta.shape[:-1], quat.shape[:-1])
    R = np.broadcast_to(quat_to_mat(quat), shape + (3, 3))
    origin = np.broadcast_to(-R @ chain.centroids[0], shape + (3,))  # base centroid at 0 for now
    rots, cents, anchors, axes = [R], [np.zeros(shape + (3,))], [], []
    for k in range(1, chain.n + 1):
        R_pre = R @ chain.body_rot[k]
        anchor = origin + R @ chain.body_pos[k] + R_pre @ chain.joint_pos[k - 1]
        axes.append(np.broadcast_to(R_pre @ chain.joint_axis[k - 1], shape + (3,)))
        R = R_pre @ axis_angle_mat(chain.joint_axis[k - 1], theta[..., k - 1] - chain.joint_ref[k - 1])
        origin = anchor - R @ chain.joint_pos[k - 1]
        rots.append(R)
        cents.append(origin + R @ chain.centroids[k])
        anchors.append(anchor)
    cents = np.stack(cents, axis=-2)
    com = np.einsum("k,...kd->...d", chain.masses, cents) / chain.total_mass
    ee = origin + R @ chain.site_pos - com
    return SpatialFrames(rot=np.stack(rots, axis=-3), centroids=cents - com[..., None, :],
                         anchors=np.stack(anchors, axis=-2) - com[..., None, :], axes=np.stack(axes, axis=-2),
                         ee_pos=ee, ee_rot=R @ chain.site_rot)


def vm_position(chain: SpatialChain, theta, quat, vm: SpatialVM | None = None) -> np.ndarray:
    """(..., 3) the end-effector position from the Virtual Manipulator, p_e = sum_k R_k l^_k
    (Eq. 1 in 3-D), in the inertial frame at C_G. Equal to ``frames(...).ee_pos``."""
    vm = spatial_vm(chain) if vm is None else vm
    R = frames(chain, theta, quat).rot
    return np.einsum("...kij,kj->...i", R, vm.vectors)


@dataclass(frozen=True)
class SpatialJacobians:
    """Batched Jacobians at (theta, base attitude), zero linear and angular momentum.

    Attributes:
      Jg: (..., 6, n) generalized Jacobian, [v_e; omega_e] = Jg theta_dot (Eq. 54), inertial frame.
      Jb: (..., 3, n) base angular rate map, omega_0 = Jb theta_dot (the rotational rows of Eq. 53).
      Jb_v: (..., 3, n) base centroid velocity, v_0 = Jb_v theta_dot (the linear rows of Eq. 53).
      J_theta: (..., 6, n) the end-effector rates at a base that does not turn (C_G still fixed).
      J_base: (..., 6, 3) the end-effector rates per unit base angular velocity.
      H_w: (..., 3, 3) the locked system's inertia about C_G; H_theta: (..., 3, n) (Eq. 51-52).
    """

    Jg: np.ndarray
    Jb: np.ndarray
    Jb_v: np.ndarray
    J_theta: np.ndarray
    J_base: np.ndarray
    H_w: np.ndarray
    H_theta: np.ndarray


def spatial_jacobians(chain: SpatialChain, theta, quat) -> SpatialJacobians:
    """The generalized Jacobian J_g (6 x n) and base rate map J_b (3 x n) at zero momentum
    (Eq. 49-54 with the inertial frame at C_G, see the module docstring), batched."""
    f = frames(chain, theta, quat)
    n, m, M = chain.n, chain.masses, chain.total_mass
    r, z = f.centroids, f.axes
    moves = np.arange(n + 1)[:, None] > np.arange(n)[None, :]  # (n+1, n): joint j moves body i
    JT = np.cross(z[..., None, :, :], r[..., :, None, :] - f.anchors[..., None, :, :]) * moves[:, :, None]
    JTw = np.einsum("i,...ijd->...jd", m, JT)  # (..., n, 3)
    Iw = f.rot @ chain.inertias @ np.swapaxes(f.rot, -1, -2)  # (..., n+1, 3, 3)
    rr = np.einsum("...i,...id,...ie->...de", m, r, r)
    H_w = Iw.sum(axis=-3) + np.einsum("...i,...id,...id->...", m, r, r)[..., None, None] * np.eye(3) - rr
    # H_theta column j: sum_{i moved by j} I_i k_j + sum_i m_i r_i x J_Ti[:, j].
    Isum = np.cumsum(Iw[..., ::-1, :, :], axis=-3)[..., ::-1, :, :][..., 1:, :, :]  # sum_{i >= j+1} I_i
    H_theta = np.einsum("...jde,...je->...dj", Isum, z)
    H_theta = H_theta + np.einsum("i,...ijd->...dj", m, np.cross(r[..., :, None, :], JT))
    Jb = -np.linalg.solve(H_w, H_theta)
    pe = f.ee_pos
    J_theta = np.concatenate([np.swapaxes(np.cross(z, pe[..., None, :] - f.anchors) - JTw / M, -1, -2),
                              np.swapaxes(z, -1, -2)], axis=-2)
    E = np.broadcast_to(np.eye(3), pe.shape[:-1] + (3, 3))
    J_base = np.concatenate([-skew(pe), E], axis=-2)
    Jg = J_theta + J_base @ Jb
    Jb_v = -skew(r[..., 0, :]) @ Jb - np.swapaxes(JTw, -1, -2) / M
    return SpatialJacobians(Jg=Jg, Jb=Jb, Jb_v=Jb_v, J_theta=J_theta, J_base=J_base, H_w=H_w, H_theta=H_theta)
