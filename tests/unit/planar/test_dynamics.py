"""rsplan.planar.dynamics (the free-floating joint-space dynamics derived from the chain alone, Routh's
reduction at zero momentum) against MuJoCo's: the sim's reduced dynamics from MuJoCo's mass
matrix and bias forces (sim.physics.control.reduced_dynamics), on the paper's model, the light-base URDF
and random chains (off-axis centroids, rotated frames, hinge axes -z)."""
from __future__ import annotations

import numpy as np
import pytest

from rs_helpers import ROOT, compile_xml, random_chain
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.dynamics import bias, inverse_dynamics, mass_matrix
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.model.robot import RobotSpec, load_robot
from sim.physics.control import reduced_dynamics
from sim.physics.plant import build_plant

MJCF = ROOT / "mjcf"


def _pair(path, robot=None):
    r = load_robot(path, robot)
    chain = chain_from_mjmodel(r.model, r.base, r.site)
    plant = build_plant(path, chain, integrator="RK4", timestep_s=0.001, robot=robot)
    return make_kinematics(chain), plant


CASES = {
    "ffsm_3dof.xml": (MJCF / "ffsm_3dof.xml", None),
    "light_4dof.urdf": (MJCF / "light_4dof.urdf", RobotSpec(end_effector="link4", end_effector_offset_m=(0.5, 0.0, 0.0))),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_mass_matrix_and_bias_match_mujoco(name):
    kin, plant = _pair(*CASES[name])
    rng = np.random.default_rng(11)
    th = rng.uniform(-np.pi, np.pi, (6, kin.n))
    td = rng.uniform(-1.0, 1.0, (6, kin.n))
    M_mj, c_mj = reduced_dynamics(plant, th, td)
    M = mass_matrix(kin, th)
    c = bias(kin, th, td)
    assert np.allclose(M, np.swapaxes(M, -1, -2), atol=1e-14)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    assert np.max(np.abs(M - M_mj)) <= 1e-12 * np.max(np.abs(M_mj))
    assert np.max(np.abs(c - c_mj)) <= 1e-7 * max(1.0, np.max(np.abs(c_mj)))


def test_random_chains_match_mujoco(tmp_path):
    for seed in range(4):
        rng = np.random.default_rng(7300 + seed)
        rc = random_chain(rng, n=int(rng.integers(2, 6)))
        path = tmp_path / f"chain{seed}.xml"
        path.write_text(rc.xml)
        chain = chain_from_mjmodel(compile_xml(rc.xml))
        kin = make_kinematics(chain)
        plant = build_plant(path, chain, integrator="RK4", timestep_s=0.001)
        th = rng.uniform(-np.pi, np.pi, (3, kin.n))
        td = rng.uniform(-1.0, 1.0, (3, kin.n))
        qdd = rng.uniform(-1.0, 1.0, (3, kin.n))
        M_mj, c_mj = reduced_dynamics(plant, th, td)
        tau_mj = (M_mj @ qdd[..., None])[..., 0] + c_mj
        tau = inverse_dynamics(kin, th, td, qdd)
        assert np.max(np.abs(tau - tau_mj)) <= 1e-7 * max(1.0, np.max(np.abs(tau_mj))), seed


def test_bias_is_quadratic_in_the_rates():
    kin, _ = _pair(*CASES["light_4dof.urdf"])
    rng = np.random.default_rng(3)
    th, td = rng.uniform(-2, 2, kin.n), rng.uniform(-1, 1, kin.n)
    assert np.allclose(bias(kin, th, 3.0 * td), 9.0 * bias(kin, th, td), rtol=1e-8, atol=1e-12)
    assert np.allclose(bias(kin, th, np.zeros(kin.n)), 0.0, atol=1e-15)
