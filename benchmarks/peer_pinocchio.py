"""Peer check: rsplan's spatial kinematics at zero momentum against Pinocchio.

    python benchmarks/peer_pinocchio.py [--configs 200]     # in an environment with `pip install pin`

Pinocchio is not a dependency of rsplan (its wheels and their libraries are about 95 MB, and it
pins its own numpy): run this where it is installed, e.g. a separate venv with `pin`, `mujoco`
and `scipy`; rsplan is imported from this checkout. Pinocchio reads the same MJCF files
(``pinocchio.buildModelFromMJCF``: the free joint becomes its free-flyer root) and nothing of
rsplan's is used on its side:

- the centroidal momentum map A_g (6 x nv, ``computeCentroidalMap``) at the configuration gives
  the base twist of zero momentum, v_b = -A_b^-1 A_theta theta_dot (the free-flyer's twist is in
  the base frame); the base's angular rate map is J_b = R_0 [v_b]_angular, and
- the end-effector frame's Jacobian (``computeFrameJacobian``, LOCAL_WORLD_ALIGNED) with that
  base twist gives J_g = J_e,base v_b + J_e,theta, rows [v_e; omega_e] as rsplan's;

at random joint angles and random base attitudes of both spatial models. Then the base attitude
along a joint path, rsplan's ``base_attitude_along`` (RK4 in the path parameter, 400 steps)
against the same path integrated with Pinocchio's J_b (RK4, 400 steps): the angle between the two
final attitudes. Prints a table and writes benchmarks/peer_pinocchio.json.
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.core import rotation
from rsplan.spatial import chain as sp
from rsplan.spatial.motion import base_attitude_along

MODELS = ("spatial_6dof.xml", "spatial_7dof.xml")


class PinocchioChain:
    """Pinocchio's side: the model and the maps at zero momentum."""

    def __init__(self, path: Path, chain: sp.SpatialChain):
        import pinocchio as pin

        self.pin = pin
        self.model = pin.buildModelFromMJCF(str(path))
        self.data = self.model.createData()
        names = [self.model.names[i] for i in range(self.model.njoints)]
        self.idx_q = [self.model.joints[names.index(j)].idx_q for j in chain.joint_names]
        self.idx_v = [self.model.joints[names.index(j)].idx_v for j in chain.joint_names]
        self.frame = self.model.getFrameId(chain.site_name)
        assert self.model.nv == 6 + chain.n, "the free-flyer root and one hinge per joint"

    def maps(self, theta, quat) -> tuple[np.ndarray, np.ndarray]:
        """(J_g (6, n), J_b (3, n)) at joints ``theta`` and base attitude ``quat`` (wxyz)."""
        pin = self.pin
        q = pin.neutral(self.model)
        q[3:7] = [quat[1], quat[2], quat[3], quat[0]]  # Pinocchio's quaternion is xyzw
        q[self.idx_q] = theta
        Ag = pin.computeCentroidalMap(self.model, self.data, q)
        Vb = -np.linalg.solve(Ag[:, :6], Ag[:, self.idx_v])  # base twist (base frame) per joint rate
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        Je = pin.getFrameJacobian(self.model, self.data, self.frame, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jg = Je[:, :6] @ Vb + Je[:, self.idx_v]
        R0 = self.data.oMi[1].rotation
        return Jg, R0 @ Vb[3:6]


def _attitude_pin(pc: PinocchioChain, a, b, quat0, steps: int) -> np.ndarray:
    """The base attitude after the straight joint path a -> b, RK4 in the path parameter with
    Pinocchio's J_b."""
    d = np.asarray(b) - np.asarray(a)

    def rate(s, q):
        omega = pc.maps(a + s * d, q)[1] @ d
        return 0.5 * rotation.mul(np.concatenate([[0.0], omega]), q)

    q, h = np.asarray(quat0, float), 1.0 / steps
    for k in range(steps):
        s = k * h
        k1 = rate(s, q)
        k2 = rate(s + h / 2, q + h / 2 * k1)
        k3 = rate(s + h / 2, q + h / 2 * k2)
        k4 = rate(s + h, q + h * k3)
        q = q + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        q = q / np.linalg.norm(q)
    return q


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def check(name: str, configs: int, paths: int, seed: int = 0) -> dict:
    path = ROOT / "mjcf" / name
    chain = sp.load_spatial_chain(path)
    pc = PinocchioChain(path, chain)
    rng = np.random.default_rng(seed)
    jg, jb = [], []
    for _ in range(configs):
        theta = rng.uniform(-np.pi, np.pi, chain.n)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        ours = sp.spatial_jacobians(chain, theta, quat)
        Jg, Jb = pc.maps(theta, quat)
        jg.append(_rel(ours.Jg, Jg))
        jb.append(_rel(ours.Jb, Jb))
    turns = []
    for _ in range(paths):
        a = rng.uniform(-1.0, 1.0, chain.n)
        b = a + rng.uniform(-0.8, 0.8, chain.n)
        quat0 = rotation.exp(rng.normal(size=3) * 0.3)
        ours = base_attitude_along(chain, np.stack([a, b]), quat0, substeps=400)[-1]
        theirs = _attitude_pin(pc, a, b, quat0, 400)
        turn = float(np.degrees(np.linalg.norm(rotation.log(rotation.mul(ours, rotation.conj(quat0))))))
        diff = float(np.degrees(np.linalg.norm(rotation.log(rotation.mul(ours, rotation.conj(theirs))))))
        turns.append((turn, diff))
    return {"model": name, "joints": chain.n, "configs": configs, "Jg_rel_max": max(jg), "Jb_rel_max": max(jb),
            "paths": paths, "base_turn_deg_range": [min(t for t, _ in turns), max(t for t, _ in turns)],
            "attitude_diff_deg_max": max(d for _, d in turns)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=200)
    ap.add_argument("--paths", type=int, default=5)
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "peer_pinocchio.json"))
    args = ap.parse_args(argv)
    try:
        import pinocchio
    except ImportError:
        print("peer_pinocchio: needs Pinocchio (pip install pin), in an environment of its own", file=sys.stderr)
        return 2
    rows = [check(m, args.configs, args.paths) for m in MODELS]
    print(f"{'model':18s} {'joints':>6s} {'configs':>7s} {'J_g rel':>9s} {'J_b rel':>9s} {'paths':>5s} "
          f"{'base turn deg':>15s} {'attitude diff deg':>17s}")
    for r in rows:
        lo, hi = r["base_turn_deg_range"]
        print(f"{r['model']:18s} {r['joints']:6d} {r['configs']:7d} {r['Jg_rel_max']:9.1e} {r['Jb_rel_max']:9.1e} "
              f"{r['paths']:5d} {lo:7.2f}-{hi:<7.2f} {r['attitude_diff_deg_max']:17.1e}")
    out = {"pinocchio": pinocchio.__version__, "numpy": np.__version__, "platform": platform.platform(),
           "rows": rows}
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
