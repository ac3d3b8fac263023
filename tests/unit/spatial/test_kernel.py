"""The compiled joint rates (rsplan.spatial.kernel) against the numpy code they replace
(rsplan.spatial.path.joint_rates) on random spatial chains and states, every mode; and the
joint-limit push: it keeps J theta_dot and moves a joint near its end back towards the middle."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rsplan.spatial import chain as sp
from rsplan.spatial import kernel
from rsplan.spatial import path as P

from test_spatial import random_chain_xml  # noqa: E402  (tests/unit/spatial, on the path as this file's folder)

pytestmark = pytest.mark.skipif(not kernel.available(), reason="numba is not installed (or RSPLAN_KERNEL=0)")


def _kernel(chain, theta, quat, v, w, held, mode, avoid):
    c = kernel.constants(chain)
    return kernel.rates(theta, quat, v, w, held, kernel.MODE_CODES[mode], avoid, *c[:10], c[10], c[11], c[12],
                        P.NULL_DAMPING)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(2, 7), held=st.booleans(),
       mode=st.sampled_from(["pinv", "min_base_rotation"]), avoid=st.booleans())
def test_the_kernel_gives_numpys_joint_rates(seed, n, held, mode, avoid):
    chain = sp.spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(random_chain_xml(seed, n)))
    rng = np.random.default_rng(seed)
    chain = _with_ranges(chain, rng)
    theta = rng.uniform(-2.5, 2.5, n)
    quat = rng.normal(size=4)
    quat /= np.linalg.norm(quat)
    v, w = rng.normal(size=3), rng.normal(size=3)
    a = P.joint_rates(chain, theta, quat, v, w, held=held, mode=mode, avoid_limits=avoid)
    b = _kernel(chain, theta, quat, v, w, held, mode, avoid)
    if not np.all(np.isfinite(a[0])):
        assert not np.all(np.isfinite(b[0]))
        return
    scale = 1.0 + np.abs(a[0]).max()
    assert np.abs(a[0] - b[0]).max() < 1e-10 * scale and np.abs(a[1] - b[1]).max() < 1e-10 * scale
    assert abs(a[2] - b[2]) < 1e-10 * (1.0 + a[2])


def _with_ranges(chain, rng):
    import dataclasses

    lo = -rng.uniform(1.0, 3.0, chain.n)
    return dataclasses.replace(chain, joint_ranges=np.stack([lo, lo + rng.uniform(2.0, 5.0, chain.n)], axis=1))


def test_the_joint_limit_push_keeps_the_task_and_turns_a_joint_back():
    """A 7-joint chain with a free end-effector (4 joints to spare), one joint in the outer
    quarter of its range: the push keeps J_p theta_dot = v and slows that joint's approach."""
    import dataclasses

    chain = sp.spatial_chain_from_mjmodel(mujoco.MjModel.from_xml_string(random_chain_xml(11, 7)))
    ranges = np.tile([-1.0, 1.0], (7, 1))
    chain = dataclasses.replace(chain, joint_ranges=ranges)
    theta = np.zeros(7)
    theta[3] = 0.95  # near its upper end
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    v, w = np.array([0.05, -0.02, 0.03]), np.zeros(3)
    J = sp.spatial_jacobians(chain, theta, quat).Jg[:3]
    plain = P.joint_rates(chain, theta, quat, v, w, held=False)[0]
    pushed = P.joint_rates(chain, theta, quat, v, w, held=False, avoid_limits=True)[0]
    assert np.allclose(J @ pushed, v, atol=1e-10)
    assert pushed[3] < plain[3]
