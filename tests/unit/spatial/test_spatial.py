"""rsplan.spatial.chain against MuJoCo: the spatial chain, its Virtual Manipulator, and the
zero-momentum Jacobians J_g (6 x n) and J_b (3 x n), on the two spatial models and on random
spatial chains (random hinge axes, rotated body frames, off-axis centroids and tilted principal
axes), at random joint angles and base attitudes.

MuJoCo's side is assembled from its own quantities only: at zero momentum the free joint's
velocity is qvel_b = -M_bb^-1 M_bm theta_dot (the base rows of the mass matrix, mj_fullM: the
generalized momenta of the free joint are the linear momentum and the angular momentum about
the base origin), so J_g = J_site_m + J_site_b (-M_bb^-1 M_bm) with mj_jacSite, and the base's
world angular velocity is R_0 times the free joint's (body-frame) angular part.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.core import rotation
from rsplan.spatial import chain as sp
from rsplan.core.errors import ModelError

ROOT = Path(__file__).resolve().parents[3]
MODELS = {"spatial_6dof": 6, "spatial_7dof": 7}
REL_TOL = 1e-9


def _load(name):
    model = mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / f"{name}.xml"))
    return model, mujoco.MjData(model), sp.spatial_chain_from_mjmodel(model)


def _rel(a, b) -> float:
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


def _random_config(rng, n, count):
    theta = rng.uniform(-np.pi, np.pi, (count, n))
    quat = rng.normal(size=(count, 4))
    return theta, quat / np.linalg.norm(quat, axis=-1, keepdims=True)


def _set(model, data, theta, quat, pos=(0.3, -0.2, 0.1)):
    data.qpos[:3] = pos
    data.qpos[3:7] = quat
    data.qpos[7:] = theta
    data.qvel[:] = 0.0
    mujoco.mj_forward(model, data)


def _mujoco_jacobians(model, data):
    """(J_g, J_b, base centroid velocity map) at data's configuration, from mj_fullM, mj_jacSite
    and mj_jac only."""
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    X = -np.linalg.solve(M[:6, :6], M[:6, 6:])  # free-joint qvel per joint rate at zero momentum
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, 0)
    J_site = np.vstack([jacp, jacr])
    R0 = data.xmat[1].reshape(3, 3)
    jac_c0 = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jac_c0, None, data.xipos[1], 1)
    return J_site[:, 6:] + J_site[:, :6] @ X, R0 @ X[3:], jac_c0[:, 6:] + jac_c0[:, :6] @ X


def _compare_with_mujoco(model, data, chain, theta, quat) -> dict[str, float]:
    """Worst relative errors of frames, VM, J_g, J_b and J_b_v over the configurations."""
    J = sp.spatial_jacobians(chain, theta, quat)  # one batched call
    f = sp.frames(chain, theta, quat)
    vm = sp.vm_position(chain, theta, quat)
    worst = dict.fromkeys(("ee", "vm", "rot", "Jg", "Jb", "Jb_v"), 0.0)
    for i in range(len(theta)):
        _set(model, data, theta[i], quat[i])
        ee_mj = data.site_xpos[0] - data.subtree_com[1]
        Jg, Jb, Jbv = _mujoco_jacobians(model, data)
        for key, a, b in (("ee", f.ee_pos[i], ee_mj), ("vm", vm[i], ee_mj),
                          ("rot", f.ee_rot[i], data.site_xmat[0].reshape(3, 3)),
                          ("Jg", J.Jg[i], Jg), ("Jb", J.Jb[i], Jb), ("Jb_v", J.Jb_v[i], Jbv)):
            worst[key] = max(worst[key], _rel(a, b))
    return worst


# ---- the two models ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", sorted(MODELS))
def test_model_loads_with_its_documented_shape(name):
    model, data, chain = _load(name)
    assert chain.n == MODELS[name]
    assert np.allclose(model.opt.gravity, 0.0)
    assert not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT  # the geoms are its collision geometry
    assert np.all(model.geom_contype == 1) and np.all(model.geom_conaffinity == 1)
    assert chain.body_names[0] == "base" and chain.site_name == "end_effector"
    assert np.all(chain.masses > 0) and np.isfinite(chain.joint_ranges).all()
    assert chain.masses[0] > 5 * chain.masses[1:].sum()  # a base heavier than the arm
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    assert np.abs(data.subtree_com[1]).max() < 1e-12  # the keyframe puts C_G at the origin
    # Spatial: hinge axes in at least two directions of the world, not all about z.
    axes = sp.frames(chain, data.qpos[7:], data.qpos[3:7]).axes
    assert np.abs(axes[:, 2]).min() < 0.9
    assert np.linalg.matrix_rank(axes, tol=1e-6) == 3
    # Off-axis centroids on some links: not on the line from the hinge anchor to the next joint.
    off = np.linalg.norm(np.cross(chain.a[1:], chain.b[1:]), axis=-1)
    assert (off > 1e-4).sum() >= 2
    # The start configuration is no dynamic singularity.
    Jg = sp.spatial_jacobians(chain, data.qpos[7:], data.qpos[3:7]).Jg
    assert np.linalg.svd(Jg, compute_uv=False)[5] > 1e-2


@pytest.mark.parametrize("name", sorted(MODELS))
def test_jacobians_match_mujoco_on_the_models(name):
    model, data, chain = _load(name)
    theta, quat = _random_config(np.random.default_rng(14), chain.n, 20)
    worst = _compare_with_mujoco(model, data, chain, theta, quat)
    assert max(worst.values()) < REL_TOL, worst


def _zero_momentum_qvel(model, data, chain, theta_dot):
    """The free joint's qvel for joint rates theta_dot, from rsplan.spatial.chain's J_b and J_b_v."""
    quat = data.qpos[3:7].copy()
    J = sp.spatial_jacobians(chain, data.qpos[7:], quat)
    omega, v_c0 = J.Jb @ theta_dot, J.Jb_v @ theta_dot
    R0 = sp.quat_to_mat(quat)
    v_origin = v_c0 - np.cross(omega, R0 @ chain.centroids[0])
    return np.concatenate([v_origin, R0.T @ omega, theta_dot])


def _momentum(model, data) -> tuple[np.ndarray, np.ndarray]:
    """(linear, angular about C_G) momentum of the whole system, world frame, SI."""
    mujoco.mj_forward(model, data)
    mujoco.mj_subtreeVel(model, data)
    return data.subtree_linvel[1] * model.body_subtreemass[1], data.subtree_angmom[1].copy()


@pytest.mark.parametrize("name", sorted(MODELS))
def test_momentum_stays_zero_in_a_mujoco_run_with_joint_motion(name):
    model, data, chain = _load(name)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    theta_dot = np.linspace(0.3, -0.2, chain.n)
    data.qvel[:] = _zero_momentum_qvel(model, data, chain, theta_dot)
    P0, L0 = _momentum(model, data)
    assert np.abs(P0).max() < 1e-9 and np.abs(L0).max() < 1e-9  # J_b, J_b_v give zero momentum
    peak = 0.0
    start = data.qpos.copy()
    for step in range(500):  # 0.5 s with the motors on (5 % of their torque: no joint stop is hit)
        data.ctrl[:] = 0.05 * np.sin(2 * np.pi * (step * model.opt.timestep) + np.arange(model.nu))
        mujoco.mj_step(model, data)
        assert data.nefc == 0
        P, L = _momentum(model, data)
        peak = max(peak, np.abs(P).max(), np.abs(L).max())
    assert not data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number
    assert np.abs(data.qpos[7:] - start[7:]).max() > 0.05  # the joints did move
    assert rotation.log(rotation.mul(data.qpos[3:7], rotation.conj(start[3:7]))).any()
    assert peak < 1e-9, peak


def _hold_rates_step(model, data):
    """One mj_step with the joint torques that keep theta_dot constant while the base floats:
    base rows M_bb qacc_b + c_b = 0 and qacc_m = 0 give tau_m = M_mb qacc_b + c_m."""
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    c = data.qfrc_bias
    acc_b = -np.linalg.solve(M[:6, :6], c[:6])
    data.qfrc_applied[6:] = M[6:, :6] @ acc_b + c[6:]
    mujoco.mj_step(model, data)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_jacobians_predict_an_integrated_motion(name):
    """Finite differences of MuJoCo's own motion (RK4, 0.1 ms steps, 20 ms at constant joint
    rates): the end-effector displacement, the end-effector and base rotations agree with
    J_g theta_dot T and J_b theta_dot T at the mid-point of the motion (error third order)."""
    model, data, chain = _load(name)
    model.opt.timestep = 1e-4
    # The free-floating motion alone: a random configuration may put the arm into its bus, whose
    # contact forces are not the Jacobians' business.
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    rng = np.random.default_rng(7)
    theta, quat = _random_config(rng, chain.n, 1)
    _set(model, data, 0.8 * theta[0], quat[0])  # inside the joint stops (+-170 deg)
    theta_dot = rng.uniform(-0.5, 0.5, chain.n)
    data.qvel[:] = _zero_momentum_qvel(model, data, chain, theta_dot)
    steps = 200
    T = steps * model.opt.timestep
    p0, Re0, q0 = data.site_xpos[0].copy(), data.site_xmat[0].reshape(3, 3).copy(), data.qpos[3:7].copy()
    for step in range(steps):
        if step == steps // 2:
            mid = sp.spatial_jacobians(chain, data.qpos[7:].copy(), data.qpos[3:7].copy())
        _hold_rates_step(model, data)
        assert data.nefc == 0
    mujoco.mj_forward(model, data)
    assert np.abs(data.qvel[6:] - theta_dot).max() < 1e-5 * np.abs(theta_dot).max()
    v_e, w_e = np.split(mid.Jg @ theta_dot * T, 2)
    dp = data.site_xpos[0] - p0
    dRe = rotation.log(_quat_of(data.site_xmat[0].reshape(3, 3) @ Re0.T))
    dR0 = rotation.log(rotation.mul(data.qpos[3:7], rotation.conj(q0)))
    assert np.linalg.norm(dR0) > 1e-4  # the base did turn
    assert _rel(dp, v_e) < 1e-4 and _rel(dRe, w_e) < 1e-4
    assert _rel(dR0, mid.Jb @ theta_dot * T) < 1e-4


def _quat_of(R) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def test_batched_calls_equal_single_ones():
    _, _, chain = _load("spatial_7dof")
    theta, quat = _random_config(np.random.default_rng(3), chain.n, 12)
    theta, quat = theta.reshape(3, 4, -1), quat.reshape(3, 4, 4)
    J = sp.spatial_jacobians(chain, theta, quat)
    assert J.Jg.shape == (3, 4, 6, 7) and J.Jb.shape == (3, 4, 3, 7)
    one = sp.spatial_jacobians(chain, theta[2, 1], quat[2, 1])
    assert np.allclose(J.Jg[2, 1], one.Jg, rtol=0, atol=1e-13)
    assert np.allclose(J.Jb[2, 1], one.Jb, rtol=0, atol=1e-13)
    # One base attitude for many joint configurations broadcasts.
    shared = sp.spatial_jacobians(chain, theta[0], quat[0, 0])
    assert np.allclose(shared.Jg[3], sp.spatial_jacobians(chain, theta[0, 3], quat[0, 0]).Jg, atol=1e-13)


def test_vm_is_mass_ratio_scaled_link_vectors():
    _, _, chain = _load("spatial_6dof")
    vm = sp.spatial_vm(chain)
    M = chain.total_mass
    assert np.allclose(vm.vectors[0], chain.masses[0] / M * chain.b[0])
    k = 3
    before, upto = chain.masses[:k].sum() / M, chain.masses[:k + 1].sum() / M
    assert np.allclose(vm.vectors[k], before * chain.a[k] + upto * chain.b[k])
    # Mass ratios are at most 1: no VM link is longer than |a_k| + |b_k|; the wrist bodies of
    # zero length (their hinges meet in the wrist centre) keep a VM link from their centroids.
    norm = np.linalg.norm
    assert np.all(vm.lengths <= norm(chain.a, axis=-1) + norm(chain.b, axis=-1) + 1e-12)
    assert norm(chain.a[4] + chain.b[4]) < 1e-12 < vm.lengths[4]


def test_bad_configuration_shapes_are_refused():
    _, _, chain = _load("spatial_6dof")
    with pytest.raises(ValueError, match="theta"):
        sp.spatial_jacobians(chain, np.zeros(5), [1, 0, 0, 0])
    with pytest.raises(ValueError, match="quat"):
        sp.frames(chain, np.zeros(6), [1, 0, 0])


# ---- random spatial chains --------------------------------------------------------------------

def _v(rng, scale) -> str:
    return " ".join(f"{x:.9f}" for x in rng.normal(scale=scale, size=3))


def _q(rng) -> str:
    q = rng.normal(size=4)
    return " ".join(f"{x:.9f}" for x in q / np.linalg.norm(q))


def _inertial(rng, mass) -> str:
    s = rng.uniform(0.05, 1.0, 3) * mass * 0.05  # second moments: the principal moments obey
    diag = " ".join(f"{x:.9f}" for x in (s[1] + s[2], s[0] + s[2], s[0] + s[1]))  # the triangle rule
    return f'<inertial pos="{_v(rng, 0.15)}" quat="{_q(rng)}" mass="{mass:.6f}" diaginertia="{diag}"/>'


def random_chain_xml(seed: int, n: int) -> str:
    """MJCF of a random spatial chain: hinge axes in any direction, rotated body frames, hinge
    anchors off the body origins, off-axis centroids, tilted principal axes, nonzero ``ref``."""
    rng = np.random.default_rng(seed)
    body = f'<body name="base" quat="{_q(rng)}"><freejoint/>{_inertial(rng, rng.uniform(5, 500))}'
    for k in range(1, n + 1):
        body += (f'<body name="l{k}" pos="{_v(rng, 0.5)}" quat="{_q(rng)}">'
                 f'<joint name="j{k}" type="hinge" axis="{_v(rng, 1.0)}" pos="{_v(rng, 0.1)}" '
                 f'ref="{rng.uniform(-1, 1):.6f}"/>{_inertial(rng, rng.uniform(0.5, 20))}')
    body += f'<site name="end_effector" pos="{_v(rng, 0.3)}" quat="{_q(rng)}"/>' + "</body>" * (n + 1)
    return ('<mujoco><compiler angle="radian" inertiafromgeom="false"/>'
            '<option gravity="0 0 0"><flag contact="disable"/></option>'
            f"<worldbody>{body}</worldbody></mujoco>")


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 7))
def test_random_spatial_chains_match_mujoco(seed, n):
    model = mujoco.MjModel.from_xml_string(random_chain_xml(seed, n))
    data = mujoco.MjData(model)
    chain = sp.spatial_chain_from_mjmodel(model)
    assert chain.n == n and np.all(np.abs(chain.joint_ref) > 0)
    theta, quat = _random_config(np.random.default_rng(seed + 1), n, 3)
    worst = _compare_with_mujoco(model, data, chain, theta, quat)
    assert max(worst.values()) < REL_TOL, worst


# ---- what the loader refuses ------------------------------------------------------------------

def _xml(inner: str) -> str:
    return ('<mujoco><option gravity="0 0 0"/><worldbody>'
            f'<body name="base"><freejoint/><inertial pos="0 0 0" mass="10" diaginertia="1 1 1"/>{inner}</body>'
            "</worldbody></mujoco>")


LINK = '<inertial pos="0.1 0 0" mass="1" diaginertia="0.1 0.1 0.1"/>'


@pytest.mark.parametrize("xml, message", [
    (_xml(f'<body pos="1 0 0"><joint type="ball"/>{LINK}<site name="end_effector"/></body>'), "one hinge"),
    (_xml(f'<body pos="1 0 0"><joint type="hinge"/>{LINK}<body><joint type="hinge"/>{LINK}</body>'
          f'<body><joint type="hinge"/>{LINK}<site name="end_effector"/></body></body>'), "branches"),
    (_xml(f'<body pos="1 0 0"><joint type="hinge"/>{LINK}</body>'), "no site"),
    (_xml(f'<site name="end_effector"/><body pos="1 0 0"><joint type="hinge"/>{LINK}</body>'), "last body"),
    (_xml(f'<body pos="1 0 0"><joint type="hinge"/>{LINK}<site name="end_effector"/></body>')
     .replace("<freejoint/>", ""), "free joint"),
])
def test_loader_refuses_what_is_not_a_free_floating_hinge_chain(xml, message):
    model = mujoco.MjModel.from_xml_string(xml)
    with pytest.raises(ModelError, match=message):
        sp.spatial_chain_from_mjmodel(model)


def test_the_planar_loader_still_refuses_the_spatial_models():
    from rsplan.planar.chain import chain_from_mjmodel

    model, _, _ = _load("spatial_6dof")
    with pytest.raises(ModelError):
        chain_from_mjmodel(model)


# ---- the base attitude along a joint path -----------------------------------------------------

@pytest.mark.parametrize("name", sorted(MODELS))
def test_base_attitude_along_a_path_matches_mujoco(name):
    """MuJoCo runs 0.3 s at constant joint rates with the base free; the predicted base attitude
    at the end of the same straight joint path agrees to 1e-7 rad, and a path with a detour to
    the same end point turns the base differently (the coupling is not integrable)."""
    from rsplan.spatial.motion import base_attitude_along, rotation_angle_deg

    model, data, chain = _load(name)
    model.opt.timestep = 1e-4
    mujoco.mj_resetDataKeyframe(model, data, 0)
    theta_dot = np.linspace(0.6, -0.4, chain.n)
    data.qvel[:] = _zero_momentum_qvel(model, data, chain, theta_dot)
    theta0, q0 = data.qpos[7:].copy(), data.qpos[3:7].copy()
    for _ in range(3000):
        _hold_rates_step(model, data)
    mujoco.mj_forward(model, data)
    measured = data.qpos[3:7].copy()
    predicted = base_attitude_along(chain, [theta0, data.qpos[7:].copy()], q0, substeps=30)[-1]
    turned = rotation_angle_deg(measured, q0)
    assert turned > 0.05  # the base did turn
    assert np.radians(rotation_angle_deg(predicted, measured)) < 1e-7
    detour = np.array([theta0, theta0 + np.roll(data.qpos[7:] - theta0, 1), data.qpos[7:]])
    other = base_attitude_along(chain, detour, q0, substeps=30)[-1]
    assert rotation_angle_deg(other, predicted) > 1e-3


def test_base_attitude_along_refuses_bad_input():
    from rsplan.spatial.motion import base_attitude_along

    _, _, chain = _load("spatial_6dof")
    with pytest.raises(ValueError, match="waypoints"):
        base_attitude_along(chain, np.zeros((2, 5)), [1, 0, 0, 0])
    with pytest.raises(ValueError, match="unit"):
        base_attitude_along(chain, np.zeros((2, 6)), [1, 1, 0, 0])
