"""n-link chains: the 4- and 6-DOF models, closed-form membership for n = 2..8
against dense joint-space sampling and numerical inverse kinematics, and plans of the new
models executed in MuJoCo.

Oracles: MuJoCo (keyframes, centre of mass, the executed runs), the forward map (itself tested
against MuJoCo in test_kinematics.py) sampled densely over joint space, and a numerical IK
(scipy least squares) that knows nothing of the annulus.
"""
from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from scipy.optimize import least_squares

from rs_helpers import ROOT, compile_xml, random_chain, wrap
from rsplan.planar.attitude import annulus, in_crs, pgrs_margin, wrist
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward
from rsplan.planar.chain import chain_from_mjmodel, load_chain

MJCF = ROOT / "mjcf"
NS = range(2, 9)


def _kin(n, seed, **kw):
    rng = np.random.default_rng(7000 + 17 * n + seed)
    rc = random_chain(rng, n=n, **kw)
    return rng, make_kinematics(chain_from_mjmodel(compile_xml(rc.xml)))


def _distance(kin, poses, psi0):
    """|W - B(Psi0)| from the VM vectors directly (not from rsplan.planar.attitude's constants)."""
    vm = kin.vm
    poses = np.asarray(poses, float)
    phi_n = poses[..., 2] - kin.chain.ee_offset
    c, s = np.cos(phi_n), np.sin(phi_n)
    last = vm.vectors[-1]
    W = np.stack([poses[..., 0] - (c * last[0] - s * last[1]), poses[..., 1] - (s * last[0] + c * last[1])], -1)
    c0, s0 = np.cos(psi0), np.sin(psi0)
    b = vm.vectors[0]
    B = np.stack([c0 * b[0] - s0 * b[1], s0 * b[0] + c0 * b[1]], -1)
    return np.linalg.norm(W - B, axis=-1)


# --- the new models --------------------------------------------------------------------------

MODELS = {
    "ffsm_4dof.xml": dict(n=4, masses=[800, 14, 14, 8, 5], vm=[1.2366, 1.9191, 1.9524, 1.1872, 0.5982],
                          start=[30, 60, -60, -30]),
    "ffsm_6dof.xml": dict(n=6, masses=[1500, 12, 12, 9, 9, 6, 3],
                          vm=[1.4507, 1.4565, 1.4681, 1.1826, 1.1896, 0.7969, 0.3996],
                          start=[20, 40, 30, -40, -40, -30]),
}


@pytest.mark.parametrize("name", sorted(MODELS))
def test_new_models_as_documented(name):
    want = MODELS[name]
    chain = load_chain(MJCF / name)
    kin = make_kinematics(chain)
    assert chain.n == want["n"] and chain.base_kind == "free"
    np.testing.assert_allclose(chain.masses, want["masses"], atol=1e-12)
    np.testing.assert_allclose(kin.vm.lengths, want["vm"], atol=5e-5)  # the file's comment
    an = annulus(kin)
    assert an.r_in == 0.0
    # The keyframe holds the documented start angles with the system CoM at the origin.
    m = mujoco.MjModel.from_xml_path(str(MJCF / name))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    np.testing.assert_allclose(d.qpos[7:], np.radians(want["start"]), atol=1e-15)
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    assert np.linalg.norm(d.subtree_com[1]) < 1e-12
    # The planner's start pose is the end-effector site relative to the CoM there.
    site = d.site_xpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")]
    np.testing.assert_allclose(forward(kin, np.radians(want["start"]), 0.0)[:2], site[:2], atol=1e-12)


# --- closed-form membership for n = 2..8 -----------------------------------------------------

@pytest.mark.parametrize("n", NS)
@pytest.mark.parametrize("seed", range(2))
def test_every_sampled_configuration_is_a_member(n, seed):
    """Dense joint-space sampling: every reachable pose lies in the annulus of the inner chain
    (soundness), and the sampled distances fill it (the closed-form radii are not loose)."""
    rng, kin = _kin(n, seed)
    an = annulus(kin)
    k = 60000
    th = rng.uniform(-np.pi, np.pi, (k, n))
    ps = rng.uniform(-np.pi, np.pi, k)
    P = forward(kin, th, ps)
    d = _distance(kin, P, ps)
    assert d.min() >= an.r_in - 1e-9 and d.max() <= an.r_out + 1e-9
    if n > 2:  # n = 2: the set is the circle d = r_in = r_out, membership a rounding coin toss
        assert in_crs(an, P, ps).all()
    # Coverage: no gap in the sampled distances, and the extremes come close to both radii.
    # (With n - 2 relative angles to line up, random samples approach the stretched and folded
    # configurations more slowly as n grows; the tolerance says how close 60000 of them get:
    # measured 3e-7 r_out for n = 3, 5e-3 for n = 6, 3e-2 for n = 8.)
    L = kin.vm.lengths[1:-1]
    tol = an.r_out * (0.01 if n <= 6 else 0.05)
    ds = np.sort(d)
    if n > 2:  # the tails are sparse; no gap between the 50th smallest and the 50th largest
        assert np.diff(ds[50:-50]).max() < 0.01 * an.r_out
    assert ds[0] - an.r_in < tol and an.r_out - ds[-1] < tol
    assert an.r_out == pytest.approx(L.sum(), rel=1e-14)


def _ik(kin, pose, psi0, rng, tries=12):
    """Numerical IK at fixed Psi0 from random starts: theta with forward = pose, or None."""
    def res(th):
        f = forward(kin, th, psi0, wrap=False)
        return np.array([f[0] - pose[0], f[1] - pose[1], wrap(f[2] - pose[2])])

    for _ in range(tries):
        sol = least_squares(res, rng.uniform(-np.pi, np.pi, kin.n), xtol=1e-15, ftol=1e-15, gtol=1e-15)
        if np.max(np.abs(res(sol.x))) < 1e-9:
            return sol.x
    return None


def _pose_at(kin, rng, dist, psi0):
    """A pose whose wrist is ``dist`` from B(Psi0), in a random direction, with random Psi_e."""
    vm = kin.vm
    b = vm.vectors[0]
    B = np.array([math.cos(psi0) * b[0] - math.sin(psi0) * b[1], math.sin(psi0) * b[0] + math.cos(psi0) * b[1]])
    a = rng.uniform(-np.pi, np.pi)
    W = B + dist * np.array([math.cos(a), math.sin(a)])
    psi_e = rng.uniform(-np.pi, np.pi)
    phi_n = psi_e - kin.chain.ee_offset
    last = vm.vectors[-1]
    p = W + np.array([math.cos(phi_n) * last[0] - math.sin(phi_n) * last[1],
                      math.sin(phi_n) * last[0] + math.cos(phi_n) * last[1]])
    return np.array([p[0], p[1], psi_e])


@pytest.mark.parametrize("n", NS)
def test_every_member_is_reached_by_numerical_ik(n):
    """Completeness: poses inside the annulus (near both radii included) have a configuration;
    poses just outside it are refused by the closed form (and their distance says why)."""
    rng, kin = _kin(n, 0)
    an = annulus(kin)
    if n == 2:
        fracs = [0.0] * 6  # the circle itself
        dists = [an.r_out] * 6
    else:
        w = an.r_out - an.r_in
        fracs = [1e-3, 0.1, 0.5, 0.9, 1 - 1e-3, rng.uniform(0, 1), rng.uniform(0, 1)]
        dists = [an.r_in + f * w for f in fracs]
    for dist in dists:
        psi0 = rng.uniform(-np.pi, np.pi)
        pose = _pose_at(kin, rng, dist, psi0)
        assert _distance(kin, pose, psi0) == pytest.approx(dist, abs=1e-12)
        if n > 2:
            assert bool(in_crs(an, pose, psi0))
        th = _ik(kin, pose, psi0, rng)
        assert th is not None, (n, dist, an.r_in, an.r_out)
    if n > 2:
        for dist in (an.r_out * 1.001, an.r_in * 0.999 if an.r_in > 0 else None):
            if dist is None:
                continue
            psi0 = rng.uniform(-np.pi, np.pi)
            pose = _pose_at(kin, rng, dist, psi0)
            assert not bool(in_crs(an, pose, psi0))


@pytest.mark.parametrize("n", NS)
def test_pgrs_margin_against_sampled_attitudes(n):
    """PGRS[lo, hi] membership (Eq. 21) on n-link chains: the margin's sign agrees with the
    closed-form distance checked at 2001 attitudes of the range."""
    rng, kin = _kin(n, 1)
    an = annulus(kin)
    R = an.L0 + an.r_out + an.lipschitz_psi
    poses = np.column_stack([rng.uniform(-R, R, (400, 2)), rng.uniform(-np.pi, np.pi, 400)])
    lo = rng.uniform(-np.pi, 0.5)
    hi = lo + rng.uniform(0.05, 1.5)
    psi = np.linspace(lo, hi, 2001)
    d = _distance(kin, poses[:, None, :], psi[None, :])
    brute = np.min(np.minimum(d - an.r_in, an.r_out - d), axis=1)
    m = pgrs_margin(an, poses, lo, hi)
    # The sampled minimum is at most the exact margin plus the sampling error.
    step = (hi - lo) / 2000 * an.L0
    assert np.all(m <= brute + 1e-9)
    assert np.all(brute - m <= step + 1e-9)
    # The wrist of rsplan.planar.attitude is the one computed here.
    wx, wy = wrist(an, poses)
    c0 = np.cos(lo + an.gamma0)
    np.testing.assert_allclose(np.hypot(wx - an.L0 * c0, wy - an.L0 * np.sin(lo + an.gamma0)),
                               _distance(kin, poses, lo), atol=1e-12)


# --- the new models plan and execute -----------------------------------------------------------

def _task_text(model, start, goal, *, limits=(-10.0, 10.0), duration=4.0, extra=""):
    return (f'name = "nlink"\nmodel = "{(MJCF / model).as_posix()}"\nplanner = "paper"\n'
            f"[start]\njoints_deg = {list(map(float, start))}\nbase_attitude_deg = 0.0\n"
            f"[goal]\npose = [{float(goal[0])!r}, {float(goal[1])!r}, {math.degrees(goal[2])!r}]\n"
            f"[limits]\nbase_attitude_deg = [{limits[0]!r}, {limits[1]!r}]\n"
            f"[timing]\nsegment_duration_s = {duration!r}\ninterval_s = 0.05\nredundancy = \"pinv\"\n" + extra)


@pytest.mark.parametrize("name", sorted(MODELS))
@pytest.mark.parametrize("seed", range(3))
def test_random_short_paths_measured_drift_agrees_with_prediction(name, seed, tmp_path):
    """Random short paths on the redundant models: MuJoCo's base attitude (free base) follows
    the planner's Psi0(t) (Eq. 53 with the J_g pseudo-inverse), and momentum stays zero."""
    from rsplan.planners.planar import plan
    from rsplan.tasks.planar import parse_task
    from sim.physics.execute import simulate
    from sim.physics.measure import measure

    want = MODELS[name]
    kin = make_kinematics(load_chain(MJCF / name))
    start = forward(kin, np.radians(want["start"]), 0.0)
    rng = np.random.default_rng(900 + seed)
    for _ in range(20):
        d = rng.uniform(0.6, 1.5)
        a = rng.uniform(-np.pi, np.pi)
        goal = start + np.array([d * math.cos(a), d * math.sin(a), rng.uniform(-0.5, 0.5)])
        extra = "[sim]\nkp = 25.0\nkd = 10.0\n" if want["n"] == 6 else ""
        task = parse_task(_task_text(name, want["start"], goal, extra=extra), "<test>", tmp_path)
        p = plan(task, with_cross_check=False)
        if p.realizable:
            break
    assert p.realizable, p.reason
    r = simulate(p)
    m = measure(r)
    assert np.abs(r.base_attitude - r.psi0_pred).max() < 1e-5 * math.pi / 180
    assert np.abs(r.base_attitude).max() > 0.05 * math.pi / 180  # the base really turns
    assert m.linear_momentum_max < 1e-6 and m.angular_momentum_max < 1e-6
    assert m.ee_position_error_max < 1e-6
