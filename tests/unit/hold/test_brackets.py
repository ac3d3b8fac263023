"""The base-preserving distribution (rsplan.hold.brackets) against finite differences and an
integrated loop: J_bm's derivative, the brackets of the kernel fields, and what a small loop
inside ker J_bm does (it moves the joints by eps^2 [X, Y] and turns the base by nothing)."""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pytest

from rsplan.hold import brackets as B
from rsplan.planar.kinds import make_kinematics
from rsplan.planners.planar import load_task_model
from rsplan.tasks.planar import load_task

TASKS = Path(__file__).resolve().parents[3] / "tasks"


@functools.lru_cache(maxsize=None)
def kin_of(name: str):
    chain, _ = load_task_model(load_task(TASKS / f"{name}.toml"))
    return make_kinematics(chain)


MODELS = ["paper_3dof", "ffsm_6dof_reach", "light_4dof_reach"]


@pytest.mark.parametrize("name", MODELS)
def test_jbm_derivative_matches_central_differences(name):
    kin = kin_of(name)
    th = np.random.default_rng(3).uniform(-3, 3, (20, kin.n))
    a, Ja = B.jbm_derivative(kin, th)
    assert np.abs(a - B.jbm(kin, th)).max() < 1e-14
    h = 1e-6
    fd = np.stack([(B.jbm(kin, th + h * e) - B.jbm(kin, th - h * e)) / (2 * h) for e in np.eye(kin.n)], axis=-1)
    assert np.abs(Ja - fd).max() < 1e-8 * max(1.0, np.abs(Ja).max())


def _fields_fd(kin, th, h=1e-5):
    """The kernel fields' brackets with the fields differentiated numerically (same field choice
    q as at th: the fields X_p = a_q e_p - a_p e_q for a fixed q are smooth)."""
    a0, _ = B.jbm_derivative(kin, th[None])
    q = int(np.argmax(np.abs(a0[0])))
    others = [p for p in range(kin.n) if p != q]

    def fields(t):
        a = B.jbm(kin, t)
        out = []
        for p in others:
            x = np.zeros(kin.n)
            x[p], x[q] = a[q], -a[p]
            out.append(x)
        return np.array(out)

    X = fields(th)
    DX = np.stack([(fields(th + h * e) - fields(th - h * e)) / (2 * h) for e in np.eye(kin.n)], axis=-1)
    br = [DX[j] @ X[i] - DX[i] @ X[j] for i in range(len(others)) for j in range(i + 1, len(others))]
    return X, np.array(br)


@pytest.mark.parametrize("name", MODELS[:2])
def test_brackets_match_finite_differences(name):
    kin = kin_of(name)
    for th in np.random.default_rng(5).uniform(-3, 3, (4, kin.n)):
        a, Ja = B.jbm_derivative(kin, th[None])
        X, Br = B.fields_and_brackets(a, Ja)
        Xf, Brf = _fields_fd(kin, th)
        assert np.allclose(X[0], Xf, atol=1e-14)
        assert np.abs(Br[0] - Brf).max() < 1e-7 * max(1.0, np.abs(Br).max())
        assert np.abs(X[0] @ a[0]).max() < 1e-15  # the fields hold the base


def _flow(kin, th, field, eps, steps=200):
    """RK4 along one kernel field X_p (fixed q) for path length eps; (theta, base turn)."""
    def f(t):
        a = B.jbm(kin, t)
        x = np.zeros(kin.n)
        p, q = field
        x[p], x[q] = a[q], -a[p]
        return x

    h = eps / steps
    psi = 0.0
    for _ in range(steps):
        k1 = f(th)
        k2 = f(th + 0.5 * h * k1)
        k3 = f(th + 0.5 * h * k2)
        k4 = f(th + h * k3)
        d = h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        psi += float(B.jbm(kin, th + 0.5 * d) @ d)
        th = th + d
    return th, psi


def test_a_loop_in_the_kernel_moves_the_joints_by_the_bracket_and_holds_the_base():
    kin = kin_of("paper_3dof")
    th0 = np.radians([30.0, 90.0, -30.0])
    a, Ja = B.jbm_derivative(kin, th0[None])
    q = int(np.argmax(np.abs(a[0])))
    p1, p2 = [p for p in range(3) if p != q]
    X, Br = B.fields_and_brackets(a, Ja)
    errs = []
    for eps in (0.02, 0.01):
        th, turn = th0.copy(), 0.0
        for field, s in (((p1, q), eps), ((p2, q), eps), ((p1, q), -eps), ((p2, q), -eps)):
            th, dpsi = _flow(kin, th, field, s)
            turn += dpsi
        assert abs(turn) < 1e-9  # every leg lies in ker J_bm
        errs.append(np.linalg.norm((th - th0) / eps ** 2 - Br[0, 0]))
    assert errs[1] < 0.6 * errs[0]  # the loop's displacement tends to eps^2 [X1, X2] (error O(eps))
    assert errs[1] < 0.05 * np.linalg.norm(Br[0, 0])
    # ... and it leaves ker J_bm: the bracket has a component along a (kappa > 0).
    assert abs(Br[0, 0] @ a[0]) > 1e-3 * np.linalg.norm(Br[0, 0]) * np.linalg.norm(a[0])


def test_the_paper_arm_is_bracket_generating_except_on_a_surface():
    kin = kin_of("paper_3dof")
    m = B.bracket_map(kin)
    r = m.report()
    assert r["bracket_generating"] and r["rank_min"] == 3 and r["samples"] == B.GRID_PER_JOINT ** 3
    # a . curl a changes sign across the grid: a surface where the first brackets stay in D.
    z = B.zero_surface(kin, m.theta.reshape(B.GRID_PER_JOINT, B.GRID_PER_JOINT, B.GRID_PER_JOINT, 3))
    assert len(z) > 100
    a, Ja = B.jbm_derivative(kin, z)
    assert (B.bracket_rank(a, Ja) == 2).all()
    assert np.abs(B.contact_scalar(a, Ja)).max() < 1e-12
    # kappa is |a . curl a| / |a|^2 for three joints
    a, Ja = B.jbm_derivative(kin, m.theta[:50])
    assert np.allclose(B.kappa(a, Ja), np.abs(B.contact_scalar(a, Ja)) / (a * a).sum(-1), rtol=1e-9, atol=1e-15)


def test_longer_chains_have_full_rank_at_their_samples():
    for name, n in (("light_4dof_reach", 4), ("ffsm_6dof_reach", 6)):
        r = B.bracket_map(kin_of(name)).report()
        assert r["rank_full"] == n and r["rank_min"] == n and r["bracket_generating"]
