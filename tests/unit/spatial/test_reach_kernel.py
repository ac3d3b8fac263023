"""The compiled held-attitude reach map (rsplan.spatial.reach_kernel) against the numpy code it
replaces (rsplan.spatial.spaces.SampledReach.configurations with RSPLAN_KERNEL=0), on random
chains, attitudes and base attitudes; and each of its configurations reproduces its position with
the held attitude in the chain's own forward kinematics (rsplan.spatial.chain.frames)."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.spatial import chain as sp
from rsplan.spatial import reach_kernel, spaces

from test_spatial import random_chain_xml  # noqa: E402  (tests/unit/spatial, on the path as this file's folder)

pytestmark = pytest.mark.skipif(not reach_kernel.available(), reason="numba is not installed (or RSPLAN_KERNEL=0)")


def _unit(rng, k):
    q = rng.normal(size=k)
    return q / np.linalg.norm(q)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(4, 7))
def test_the_kernel_gives_numpys_configurations(seed, n):
    chain = sp.spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(random_chain_xml(seed, n)))
    rng = np.random.default_rng(seed)
    quat = _unit(rng, 4)
    R_ee = sp.frames(chain, rng.uniform(-2.0, 2.0, n), quat).ee_rot  # an attitude the chain reaches
    reach = spaces.sampled_reach(chain, R_ee, 500, seed=seed % 1000)
    theta_k, pos_k = reach.configurations(quat)
    import os

    os.environ["RSPLAN_KERNEL"] = "0"
    try:
        theta_n, pos_n = reach.configurations(quat)
    finally:
        del os.environ["RSPLAN_KERNEL"]
    assert theta_k.shape == theta_n.shape and len(theta_k) > 0
    assert np.abs(theta_k - theta_n).max() < 1e-9 and np.abs(pos_k - pos_n).max() < 1e-12
    fr = sp.frames(chain, theta_k, quat)
    assert np.abs(fr.ee_pos - pos_k).max() < 1e-9
    assert np.abs(fr.ee_rot - R_ee).max() < 1e-9
