"""Shared test helpers: random planar chains written as MJCF, and MuJoCo-side oracles.

Nothing here imports rsplan's kinematics: the oracles read positions, velocities and
Jacobians from MuJoCo itself, so tests can compare rsplan against an independent computation.

MuJoCo conventions relied on (and checked where it matters):
- quaternions are wxyz;
- a free joint's qvel is (linear velocity of the body origin in the world frame, angular
  velocity in the BODY frame);
- mj_kinematics and mj_comPos must run before mj_jacSite / mj_jacSubtreeCom / mj_angmomMat.
"""
from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
PAPER_MJCF = ROOT / "mjcf" / "ffsm_3dof.xml"
PAPER_TASK = ROOT / "tasks" / "paper_3dof.toml"


def quat_z(angle: float) -> str:
    """wxyz quaternion of a rotation by ``angle`` about z, as an MJCF attribute string."""
    return f"{math.cos(angle / 2):.17g} 0 0 {math.sin(angle / 2):.17g}"


def _v2(v) -> str:
    return f"{v[0]:.17g} {v[1]:.17g} 0"


@dataclass(frozen=True)
class RandomChain:
    """A random planar chain and the facts the test needs to drive MuJoCo.

    Attributes:
      xml: the MJCF text; n: number of hinges; base: "free" or "planar";
      base_yaw_offset: the base body's own rotation about z (only matters for the planar base,
        whose hinge angle is Psi0 minus this offset).
    """

    xml: str
    n: int
    base: str
    base_yaw_offset: float


def random_chain(rng: np.random.Generator, *, n: int | None = None, base: str = "free",
                 along_x: bool = False) -> RandomChain:
    """A random planar chain: random masses and inertias, link vectors anywhere in the plane,
    random body rotations about z, hinge axes +z or -z, offset joint anchors, a rotated site.

    ``along_x=True`` keeps the paper's layout (everything on the body x axes, no rotations).
    """
    n = int(rng.integers(2, 6)) if n is None else n

    def vec(lo, hi):
        r = rng.uniform(lo, hi)
        a = 0.0 if along_x else rng.uniform(-np.pi, np.pi)
        return np.array([r * math.cos(a), r * math.sin(a)])

    def ang():
        return 0.0 if along_x else float(rng.uniform(-np.pi, np.pi))

    def small():
        return np.zeros(2) if along_x else rng.uniform(-0.3, 0.3, 2)

    def inertial(ipos, mass, izz):
        # Ixx + Iyy >= Izz keeps MuJoCo's triangle inequality; z stays a principal axis.
        return (f'<inertial pos="{_v2(ipos)}" quat="{quat_z(ang())}" mass="{mass:.17g}" '
                f'diaginertia="{0.6 * izz:.17g} {0.7 * izz:.17g} {izz:.17g}"/>')

    base_yaw = ang()
    lines = ['<mujoco model="random_chain">',
             '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
             '  <option gravity="0 0 0" timestep="0.001"><flag contact="disable"/></option>',
             '  <worldbody>',
             f'    <body name="base" pos="0.1 -0.2 0" quat="{quat_z(base_yaw)}">']
    if base == "free":
        lines.append('      <freejoint name="base_free"/>')
    elif base == "planar":
        lines += ['      <joint name="base_x" type="slide" axis="1 0 0"/>',
                  '      <joint name="base_y" type="slide" axis="0 1 0"/>',
                  '      <joint name="base_yaw" type="hinge" axis="0 0 1"/>']
    else:
        raise ValueError(base)
    lines.append("      " + inertial(small(), rng.uniform(50, 1000), rng.uniform(10, 1000)))
    depth = 3
    for k in range(1, n + 1):
        pad = "  " * depth
        pos = vec(0.5, 2.0)
        lines.append(f'{pad}<body name="link{k}" pos="{_v2(pos)}" quat="{quat_z(ang())}">')
        sign = 1 if along_x or rng.random() < 0.5 else -1
        lines.append(f'{pad}  <joint name="joint{k}" type="hinge" axis="0 0 {sign}" pos="{_v2(small())}"/>')
        lines.append(f"{pad}  " + inertial(vec(0.3, 1.2), rng.uniform(1, 50), rng.uniform(0.1, 20)))
        depth += 1
    pad = "  " * depth
    lines.append(f'{pad}<site name="end_effector" pos="{_v2(vec(0.3, 1.5))}" quat="{quat_z(ang())}"/>')
    for k in range(n, 0, -1):
        depth -= 1
        lines.append("  " * depth + "</body>")
    lines += ["    </body>", "  </worldbody>", "</mujoco>"]
    return RandomChain(xml="\n".join(lines), n=n, base=base,
                       base_yaw_offset=base_yaw if base == "planar" else 0.0)


def compile_xml(xml: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(xml)


class MjOracle:
    """One MjModel/MjData pair of a planar chain, driven by (theta, Psi0).

    ``set_state`` runs mj_kinematics and mj_comPos, which every query below needs first.
    """

    def __init__(self, model: mujoco.MjModel, base: str = "free", base_yaw_offset: float = 0.0):
        self.m = model
        self.d = mujoco.MjData(model)
        self.base_kind = base
        self.offset = base_yaw_offset
        self.base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
        self.site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
        self.nb = 6 if base == "free" else 3  # base dofs
        self.n = model.nv - self.nb

    @classmethod
    def of(cls, rc: RandomChain) -> "MjOracle":
        return cls(compile_xml(rc.xml), rc.base, rc.base_yaw_offset)

    def set_state(self, theta, psi0: float, base_xy=(0.3, -0.7)):
        q = self.d.qpos
        if self.base_kind == "free":
            q[0:3] = [base_xy[0], base_xy[1], 0.0]
            q[3:7] = [math.cos(psi0 / 2), 0.0, 0.0, math.sin(psi0 / 2)]
            q[7:] = theta
        else:
            q[0:2] = base_xy
            q[2] = psi0 - self.offset
            q[3:] = theta
        self.d.qvel[:] = 0.0
        mujoco.mj_kinematics(self.m, self.d)
        mujoco.mj_comPos(self.m, self.d)

    @property
    def com(self) -> np.ndarray:
        return self.d.subtree_com[self.base].copy()

    def pose(self) -> np.ndarray:
        """End-effector (x, y) relative to the system CoM, and the site's yaw."""
        p = self.d.site_xpos[self.site] - self.com
        R = self.d.site_xmat[self.site].reshape(3, 3)
        return np.array([p[0], p[1], math.atan2(R[1, 0], R[0, 0])])

    def centroids(self) -> np.ndarray:
        """(n+1, 2) body centroids (base first) relative to the system CoM."""
        ids = [self.base + k for k in range(self.n + 1)]
        return (self.d.xipos[ids] - self.com)[:, :2]

    def momentum_matrix(self) -> np.ndarray:
        """(6, nv): rows P (linear momentum) and L (angular momentum about the system CoM)."""
        nv = self.m.nv
        jc = np.zeros((3, nv))
        mujoco.mj_jacSubtreeCom(self.m, self.d, jc, self.base)
        L = np.zeros((3, nv))
        mujoco.mj_angmomMat(self.m, self.d, L, self.base)
        M = float(self.m.body_subtreemass[self.base])
        return np.vstack([M * jc, L])

    def zero_momentum(self, theta_dot) -> np.ndarray:
        """qvel with the given joint rates and base rates that zero P and L (Eq. 52-53)."""
        H = self.momentum_matrix()
        if self.base_kind == "planar":
            H = H[[0, 1, 5]]
        Hb, Hm = H[:, :self.nb], H[:, self.nb:]
        qvel = np.zeros(self.m.nv)
        qvel[:self.nb] = -np.linalg.solve(Hb, Hm @ np.asarray(theta_dot, float))
        qvel[self.nb:] = theta_dot
        return qvel

    def base_yaw_rate(self, qvel) -> float:
        return float(qvel[5] if self.base_kind == "free" else qvel[2])

    def site_velocity(self, qvel) -> np.ndarray:
        """(vx, vy, omega_z) of the end-effector site for ``qvel``."""
        jp = np.zeros((3, self.m.nv))
        jr = np.zeros((3, self.m.nv))
        mujoco.mj_jacSite(self.m, self.d, jp, jr, self.site)
        return np.array([jp[0] @ qvel, jp[1] @ qvel, jr[2] @ qvel])

    def base_centroid_velocity(self, qvel) -> np.ndarray:
        jp = np.zeros((3, self.m.nv))
        mujoco.mj_jacBodyCom(self.m, self.d, jp, None, self.base)
        return (jp @ qvel)[:2]

    def generalized_jacobian(self):
        """(Jg (3, n), Jbm_psi (n,), Jbm_v (2, n)) assembled column by column from MuJoCo."""
        cols, psi, v0 = [], [], []
        for j in range(self.n):
            e = np.zeros(self.n)
            e[j] = 1.0
            qvel = self.zero_momentum(e)
            cols.append(self.site_velocity(qvel))
            psi.append(self.base_yaw_rate(qvel))
            v0.append(self.base_centroid_velocity(qvel))
        return np.array(cols).T, np.array(psi), np.array(v0).T


def wrap(a):
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


@functools.lru_cache(maxsize=None)
def paper_kin():
    from rsplan.planar.kinds import make_kinematics
    from rsplan.planar.chain import load_chain

    return make_kinematics(load_chain(PAPER_MJCF))


@functools.lru_cache(maxsize=None)
def paper_plan():
    """The embedded paper example, planned once per test session (spaces included)."""
    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    return plan(paper_task())
