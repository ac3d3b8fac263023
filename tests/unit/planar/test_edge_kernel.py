"""The compiled edge kernel (rsplan.planar.edge_kernel) computes what the numpy edges of the
attitude-aware search compute (rsplan.planar.attitude_search._edges), on random chains of 3 to 6 joints
(off-axis centroids, rotated frames, -z axes), with and without joint ranges, for each
resolution of a redundant chain, at random states: the same neighbours, the same states to 1e-9.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rs_helpers import compile_xml, random_chain
from rsplan.planar import edge_kernel
from rsplan.planar.attitude_search import SIGMA_FLOOR, _edges, compiled_edges, start_side
from rsplan.planar.kinds import make_kinematics
from rsplan.core.grid import GridSpec
from rsplan.planar.kinematics import forward
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.planar.search import OFFSETS

pytestmark = pytest.mark.skipif(not edge_kernel.available(), reason="numba is not installed")


def _case(seed: int, n: int, mode: str, ranged: bool):
    rng = np.random.default_rng(8800 + 31 * seed + n)
    chain = chain_from_mjmodel(compile_xml(random_chain(rng, n=n).xml))
    if ranged:
        lo = rng.uniform(-3.0, -0.5, n)
        chain = dataclasses.replace(chain, joint_ranges=np.stack([lo, lo + rng.uniform(1.5, 4.0, n)], axis=1))
    kin = make_kinematics(chain, redundancy=mode, avoid_limits=ranged)
    reach = float(kin.vm.lengths.sum())
    grid = GridSpec(size=(2.4 * reach, 2.4 * reach, 2 * np.pi), cells=(40, 40, 40), base_step=np.radians(2.0))
    return rng, kin, grid


@pytest.mark.parametrize("n", [3, 4, 6])
@pytest.mark.parametrize("mode", ["pinv", "min_base_rotation"])
@pytest.mark.parametrize("ranged", [False, True])
def test_kernel_matches_numpy(n, mode, ranged):
    rng, kin, grid = _case(0, n, mode, ranged)
    free = rng.random(grid.shape) < 0.9
    step_cost = np.linalg.norm(OFFSETS * np.asarray(grid.cell_size), axis=1)
    compared = kept = 0
    for _ in range(12):
        if ranged:
            r = kin.chain.joint_ranges
            th = rng.uniform(r[:, 0] + 0.1, r[:, 1] - 0.1)
        else:
            th = rng.uniform(-np.pi, np.pi, n)
        ps = float(rng.uniform(-0.3, 0.3))
        cell = grid.index_of(forward(kin, th, ps))
        if cell is None:
            continue
        # Start the state exactly at its cell's centre, as the search's states are.
        th = th + kin.kind.correct(
            np.asarray(__import__("rsplan.planar.kinematics", fromlist=["theta_jacobian"]).theta_jacobian(kin, th, ps)),
            grid.centre_of(cell) - forward(kin, th, ps))
        det = start_side(kin, th, ps)
        lo, hi = ps - 0.5, ps + 0.5
        fast = compiled_edges(kin, grid, free, step_cost, lo, hi, SIGMA_FLOOR, det)
        assert fast is not None
        c1, k1, t1, p1 = fast(np.asarray(cell), th, ps)
        _, c2, k2, t2, p2 = _edges(kin, grid, free, np.array([cell]), th[None], np.array([ps]), lo, hi, step_cost,
                                   SIGMA_FLOOR, det)
        assert np.array_equal(c1, c2)
        assert np.array_equal(k1, k2)
        assert np.allclose(t1, t2, rtol=0, atol=1e-9)
        assert np.allclose(p1, p2, rtol=0, atol=1e-9)
        compared += 1
        kept += len(c1)
    assert compared >= 4 and kept >= 40


def test_kind_without_kernel_uses_numpy():
    rng, kin, grid = _case(1, 2, "pinv", False)
    assert kin.kind.edge_kernel is None
    assert compiled_edges(kin, grid, np.ones(grid.shape, bool), np.ones(26), -1.0, 1.0, 0.0, 0.0) is None
