"""rsplan.planar.redundancy.square_rates_one (the exact integrator's one-state joint rates in
Python floats) against the batched numpy joint rates, and its sigma_min bound against the SVD."""
from __future__ import annotations

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from rsplan.planar import redundancy
from rsplan.planar.kinematics import generalized_jacobian
from rsplan.tasks.examples import paper_task
from rsplan.planners.planar import plan

_KIN = plan(paper_task(), compute_spaces=False, with_cross_check=False).kin


@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-6.0, 6.0), min_size=3, max_size=3), st.floats(-3.0, 3.0),
       st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
def test_the_same_rates_as_the_numpy_code(theta, psi0, xi_dot):
    theta, xi_dot = np.array(theta), np.array(xi_dot)
    Jg, _ = generalized_jacobian(_KIN, theta, psi0)
    assume(np.linalg.svd(Jg, compute_uv=False)[-1] > 1e-6)  # the integrator stops below (SINGULAR_SIGMA)
    td, pd, sigma = redundancy.joint_rates(_KIN, theta, psi0, xi_dot)
    ours, pd_ours, low = redundancy.square_rates_one(_KIN, theta, psi0, xi_dot)
    cond = np.linalg.norm(Jg) / sigma  # near a singularity both lose digits alike, by J_g's condition number
    tol = 1e-13 * cond * (1 + np.abs(td).max())
    np.testing.assert_allclose(ours, td, rtol=0, atol=tol)
    assert abs(pd_ours - pd) <= tol * (1 + np.abs(Jg).max())
    assert 0.0 <= low <= sigma * (1 + 1e-12)


def test_the_bound_is_within_a_factor_of_the_singular_value_on_the_paper_path():
    p = plan(paper_task(), compute_spaces=False, with_cross_check=False)
    tr = p.trajectory
    ratios = []
    for k in range(0, len(tr.t), 20):
        _, _, low = redundancy.square_rates_one(_KIN, tr.theta[k], float(tr.psi0[k]), np.ones(3))
        ratios.append(low / tr.sigma_min[k])
    assert min(ratios) > 0.1 and max(ratios) <= 1 + 1e-12


def test_an_exactly_singular_state_gives_a_zero_bound_and_no_rates():
    td, pd, low = redundancy.square_rates_one(_KIN, np.zeros(3), 0.0, np.ones(3))
    assert low == 0.0 and np.isnan(td).all() and np.isnan(pd)
