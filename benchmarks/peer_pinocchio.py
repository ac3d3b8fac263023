"""Peer check: rsplan's spatial kinematics at zero momentum against Pinocchio.

    python benchmarks/peer_pinocchio.py [--configs 200]     # in an environment with `pip install pin`

Pinocchio is not a dependency of rsplan (its wheels and their libraries are about 95 MB, and it
pins its own numpy): run this where it is installed, e.g. a separate venv with `pin` and rsplan's
own dependencies (rsplan is imported from this checkout):

    python -m venv /tmp/pinvenv
    /tmp/pinvenv/bin/pip install pin "mujoco>=4.0.1,<4.1" "numpy>=2,<3" "scipy>=1.13,<2" \\
        "numba>=0.60,<1" "toppra>=0.6.3,<0.7"
    /tmp/pinvenv/bin/python benchmarks/peer_pinocchio.py

Pinocchio reads the MJCF files with its own parser (``pinocchio.buildModelFromMJCF``: the free
joint becomes its free-flyer root) and nothing of rsplan's is used on its side:

- the centroidal momentum map A_g (6 x nv, ``computeCentroidalMap``) at the configuration gives
  the base twist of zero momentum, v_b = -A_b^-1 A_theta theta_dot (the free-flyer's twist is in
  the base frame); the base's angular rate map is J_b = R_0 [v_b]_angular, and
- the end-effector frame's Jacobian (``computeFrameJacobian``, LOCAL_WORLD_ALIGNED) with that
  base twist gives J_g = J_e,base v_b + J_e,theta, rows [v_e; omega_e] as rsplan's;

at random joint angles and random base attitudes of each model. Then the base attitude along a
joint path, rsplan's ``base_attitude_along`` (RK4 in the path parameter, 400 steps) against the
same path integrated with Pinocchio's J_b (RK4, 400 steps): the angle between the two final
attitudes. Prints a table (the largest difference relative to the largest entry, and the largest
absolute difference, per model) and writes benchmarks/peer_pinocchio.json.

The models: the two spatial models of mjcf/ (joint angles in [-pi, pi]), and the three published
arms on their buses, mjcf/arms/{ur5e,panda,iiwa14}_bus{60,500}.xml (joint angles within the arms'
ranges). rsplan's side of an arm is its task file's (tasks/arms/<model>_reach30_free_5deg.toml):
``load_task_model`` with the task's ``[robot]`` (the arm's fixed base link fused into the bus,
the Panda's fingers locked at 0.04 m and its hand fused into link7, the end-effector site added).
Pinocchio's side takes only the task's ``[robot]`` settings and does the rest itself:

- Pinocchio 4.1's MJCF parser skips ``<attach>`` and the children of a ``<frame>``: it reads the
  wrappers as the bus alone. MuJoCo's own flattening (``MjSpec.to_xml``, ``mj_saveLastXML``, of
  the wrapper or of rsplan's converted model) keeps the ``<frame>`` and writes masses and
  inertias with 6 significant digits (about 1e-6 relative by itself; rsplan's converted model
  would also hand Pinocchio rsplan's fusing and locking), so ``flatten_attach`` below writes the
  wrapper with the arm file's bodies, numbers as published, put in place of the ``<attach>``: the
  names prefixed as ``<attach>`` does, the arm's defaults as a class of their own, and the
  (translation-only) ``<frame>`` folded into the attached body's position, to a temporary
  directory; nothing of rsplan's touches it;
- the arm's fixed base link, the Panda's link8 and hand are Pinocchio's own fixed bodies (their
  inertia added to the parent joint by its parser), the Panda's finger slides are locked with
  ``buildReducedModel`` at 0.04 m, and the end-effector frame is a frame on the task's body at
  the task's offset (``addFrame``), or the site (iiwa14: Pinocchio reads sites as frames).
"""
from __future__ import annotations

import argparse
import json
import platform
import sys
import tempfile
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from rsplan.core import rotation
from rsplan.spatial import chain as sp
from rsplan.spatial.motion import base_attitude_along

MODELS = ("spatial_6dof.xml", "spatial_7dof.xml")
ARMS = tuple(f"arms/{arm}_bus{bus}.xml" for arm in ("ur5e", "panda", "iiwa14") for bus in (60, 500))
ARM_TASK = "tasks/arms/{stem}_reach30_free_5deg.toml"  # the task file whose [robot] reads the model
PEER_EE = "peer_end_effector"  # the end-effector frame added on Pinocchio's side


def _vec(text: str | None, n: int = 3) -> np.ndarray:
    return np.zeros(n) if text is None else np.array([float(x) for x in text.split()])


def flatten_attach(path: Path) -> str:
    """The MJCF text of ``path`` with each ``<asset><model>`` + ``<attach>`` replaced by the attached
    body subtree of the model's file (numbers as written there, names prefixed, the file's
    defaults as the class ``<prefix>main``) and each ``<frame pos>`` folded into its children's
    positions: the wrappers of mjcf/arms in a form Pinocchio's parser reads. Refuses what it does
    not handle (a rotated frame, a compiler setting that differs)."""
    root = ET.parse(path).getroot()
    compiler = root.find("compiler")
    models = {}
    for asset in root.findall("asset"):
        for m in asset.findall("model"):
            models[m.get("name")] = path.parent / m.get("file")
            asset.remove(m)
        if len(asset) == 0:
            root.remove(asset)
    defaults = root.find("default")
    parents = {c: p for p in root.iter() for c in p}
    for att in list(root.iter("attach")):
        arm = ET.parse(models[att.get("model")]).getroot()
        prefix = att.get("prefix", "")
        arm_compiler = arm.find("compiler")
        for key, value in (arm_compiler.attrib if arm_compiler is not None else {}).items():
            if key == "autolimits" and compiler is not None:
                compiler.set(key, value)
            elif compiler is None or compiler.get(key) != value:
                raise ValueError(f"{path}: the attached file's compiler {key}={value!r} differs from the wrapper's")
        body = next(b for b in arm.iter("body") if b.get("name") == att.get("body"))
        for el in body.iter():
            if el.get("name") is not None:
                el.set("name", prefix + el.get("name"))
        arm_default = arm.find("default")
        if arm_default is not None:
            if defaults is None:
                defaults = ET.Element("default")
                root.insert(list(root).index(compiler) + 1 if compiler is not None else 0, defaults)
            arm_default.set("class", prefix + "main")
            defaults.append(arm_default)
            if body.get("childclass") is None:
                body.set("childclass", prefix + "main")
        parent = parents[att]
        i = list(parent).index(att)
        parent.remove(att)
        parent.insert(i, body)
        parents[body] = parent
    for frame in list(root.iter("frame")):
        if set(frame.attrib) - {"pos"}:
            raise ValueError(f"{path}: a <frame> with {sorted(frame.attrib)}: only a translation is folded")
        parent = next(p for p in root.iter() if frame in list(p))
        i = list(parent).index(frame)
        parent.remove(frame)
        for k, child in enumerate(list(frame)):
            child.set("pos", " ".join(repr(float(x)) for x in _vec(child.get("pos")) + _vec(frame.get("pos"))))
            parent.insert(i + k, child)
    return ET.tostring(root, encoding="unicode")


class PinocchioChain:
    """Pinocchio's side: the model and the maps at zero momentum.

    ``joints``: the chain's hinge names, in order; ``end_effector``: a frame of Pinocchio's model
    (a body or a site), ``offset`` (m, in that frame) where the end-effector is on it; ``locked``:
    (joint, value) pairs held with ``buildReducedModel``."""

    def __init__(self, path: Path, joints, end_effector: str, offset=None, locked=()):
        import pinocchio as pin

        self.pin = pin
        model = pin.buildModelFromMJCF(str(path))
        if locked:
            q_ref = pin.neutral(model)
            for name, value in locked:
                q_ref[model.joints[model.getJointId(name)].idx_q] = value
            model = pin.buildReducedModel(model, [model.getJointId(name) for name, _ in locked], q_ref)
        assert model.joints[1].shortname() == "JointModelFreeFlyer", "the free joint as the root"
        frame = model.getFrameId(end_effector)
        assert frame < len(model.frames), f"no frame {end_effector!r} in Pinocchio's model"
        if offset is not None:
            f = model.frames[frame]
            placement = f.placement * pin.SE3(np.eye(3), np.asarray(offset, float))
            frame = model.addFrame(pin.Frame(PEER_EE, f.parentJoint, frame, placement, pin.FrameType.OP_FRAME))
        self.model, self.frame = model, frame
        self.data = model.createData()
        self.idx_q = [model.joints[model.getJointId(j)].idx_q for j in joints]
        self.idx_v = [model.joints[model.getJointId(j)].idx_v for j in joints]
        assert model.nv == 6 + len(joints), "the free-flyer root and one hinge per joint"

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


def _abs(a, b) -> float:
    return float(np.abs(a - b).max())


def _sides(name: str, flat_dir: Path) -> tuple[sp.SpatialChain, PinocchioChain, str | None]:
    """(rsplan's chain, Pinocchio's, the task file that read rsplan's) of the model ``name``."""
    path = ROOT / "mjcf" / name
    if name not in ARMS:
        chain = sp.load_spatial_chain(path)
        return chain, PinocchioChain(path, chain.joint_names, chain.site_name), None
    import rsplan
    from rsplan.planners.spatial import load_task_model

    task_file = ARM_TASK.format(stem=path.stem)
    task = rsplan.load_task(ROOT / task_file)
    chain, _ = load_task_model(task)
    spec = task.robot
    flat = flat_dir / path.name
    flat.write_text(flatten_attach(path))
    pc = PinocchioChain(flat, chain.joint_names, spec.end_effector, spec.end_effector_offset_m,
                        spec.locked_joints)
    return chain, pc, task_file


def check(name: str, configs: int, paths: int, flat_dir: Path, seed: int = 0) -> dict:
    chain, pc, task_file = _sides(name, flat_dir)
    # The arms' angles within their ranges (the Panda's joints 4 and 6 are one-sided); the two
    # spatial models' in [-pi, pi], and their paths from [-1, 1], as this check always drew them.
    if task_file is None:
        lo, hi, plo, phi = -np.pi, np.pi, -1.0, 1.0
    else:
        lo, hi = np.maximum(chain.joint_ranges[:, 0], -np.pi), np.minimum(chain.joint_ranges[:, 1], np.pi)
        plo, phi = np.maximum(lo, -1.0), np.minimum(hi, 1.0)
    rng = np.random.default_rng(seed)
    jg, jb, jg_abs, jb_abs = [], [], [], []
    for _ in range(configs):
        theta = rng.uniform(lo, hi, chain.n)
        quat = rng.normal(size=4)
        quat /= np.linalg.norm(quat)
        ours = sp.spatial_jacobians(chain, theta, quat)
        Jg, Jb = pc.maps(theta, quat)
        jg.append(_rel(ours.Jg, Jg))
        jb.append(_rel(ours.Jb, Jb))
        jg_abs.append(_abs(ours.Jg, Jg))
        jb_abs.append(_abs(ours.Jb, Jb))
    turns = []
    for _ in range(paths):
        a = rng.uniform(plo, phi, chain.n)
        b = np.clip(a + rng.uniform(-0.8, 0.8, chain.n), lo, hi)
        quat0 = rotation.exp(rng.normal(size=3) * 0.3)
        ours = base_attitude_along(chain, np.stack([a, b]), quat0, substeps=400)[-1]
        theirs = _attitude_pin(pc, a, b, quat0, 400)
        turn = float(np.degrees(np.linalg.norm(rotation.log(rotation.mul(ours, rotation.conj(quat0))))))
        diff = float(np.degrees(np.linalg.norm(rotation.log(rotation.mul(ours, rotation.conj(theirs))))))
        turns.append((turn, diff))
    row = {"model": name, "joints": chain.n, "configs": configs, "Jg_rel_max": max(jg), "Jb_rel_max": max(jb),
           "paths": paths, "base_turn_deg_range": [min(t for t, _ in turns), max(t for t, _ in turns)],
           "attitude_diff_deg_max": max(d for _, d in turns), "Jg_abs_max": max(jg_abs), "Jb_abs_max": max(jb_abs)}
    if task_file is not None:
        row["task"] = task_file
    return row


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
    with tempfile.TemporaryDirectory(prefix="peer_pinocchio_") as flat_dir:
        rows = [check(m, args.configs, args.paths, Path(flat_dir)) for m in MODELS + ARMS]
    print(f"{'model':22s} {'joints':>6s} {'configs':>7s} {'J_g rel':>9s} {'J_b rel':>9s} {'J_g abs':>9s} "
          f"{'J_b abs':>9s} {'paths':>5s} {'base turn deg':>15s} {'attitude diff deg':>17s}")
    for r in rows:
        lo, hi = r["base_turn_deg_range"]
        print(f"{r['model']:22s} {r['joints']:6d} {r['configs']:7d} {r['Jg_rel_max']:9.1e} {r['Jb_rel_max']:9.1e} "
              f"{r['Jg_abs_max']:9.1e} {r['Jb_abs_max']:9.1e} "
              f"{r['paths']:5d} {lo:7.2f}-{hi:<7.2f} {r['attitude_diff_deg_max']:17.1e}")
    out = {"pinocchio": pinocchio.__version__, "numpy": np.__version__, "platform": platform.platform(),
           "rows": rows}
    Path(args.json).write_text(json.dumps(out, indent=2) + "\n")
    print(f"wrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
