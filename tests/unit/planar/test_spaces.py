"""Representation spaces on the grid (Eq. 16-22, 24, 29-34): set identities, the inclusions of
Eq. 24 on random manipulators, the three rasterizations against each other, the Psi_e band,
the paper grid's pinned counts, and FRS against MuJoCo joint sampling and numerical IK."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import least_squares

from rs_helpers import MjOracle, compile_xml, paper_kin, random_chain
from rsplan.planar.attitude import Annulus, annulus, pgrs_margin
from rsplan.core.grid import GridSpec
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.chain import chain_from_mjmodel
from rsplan.planar.spaces import bin_poses, cell_wrists, crs, crs_any_pose, crs_sampled, crs_stack, frs, spaces

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DEG = math.pi / 180


def annuli():
    return st.builds(
        lambda L0, g0, lr, la, off, ro, frac: Annulus(L0=L0, gamma0=g0, last=np.array([lr * math.cos(la), lr * math.sin(la)]),
                                                      ee_offset=off, r_in=ro * frac, r_out=ro),
        st.one_of(st.just(0.0), st.floats(0.05, 2.5)), st.floats(-np.pi, np.pi), st.floats(0.0, 2.0),
        st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi), st.floats(0.3, 3.5),
        st.one_of(st.just(0.0), st.floats(0.0, 0.9)))


def ranges():
    return st.tuples(st.floats(-np.pi, np.pi - 0.05), st.floats(0.02, 2.0)).map(
        lambda t: (t[0], min(t[0] + t[1], np.pi)))


def small_grid(an: Annulus, step_deg=3.0, psi_size=7.0):
    R = an.L0 + an.r_out + float(np.hypot(*an.last)) + 0.3
    return GridSpec(size=(2 * R, 2 * R, psi_size), cells=(16, 16, 16), base_step=math.radians(step_deg))


def own_member(an: Annulus, poses, psi0):
    """Exact CRS membership from §IV.B: |W - B(Psi0)| in [r_in, r_out], W = p - R(Psi_e - d) l^_n."""
    poses = np.asarray(poses, float)
    a = poses[..., 2] - an.ee_offset
    lx, ly = an.last
    wx = poses[..., 0] - (np.cos(a) * lx - np.sin(a) * ly)
    wy = poses[..., 1] - (np.sin(a) * lx + np.cos(a) * ly)
    g = psi0 + an.gamma0
    d = np.hypot(wx - an.L0 * np.cos(g), wy - an.L0 * np.sin(g))
    return (d >= an.r_in) & (d <= an.r_out), d


def subset(a, b):
    return not np.any(a & ~b)


# --- set identities and Eq. 24 ----------------------------------------------------------------

@SETTINGS
@given(annuli(), ranges(), st.sampled_from([1.0, 3.0, 10.0]))
def test_eq24_inclusions_and_set_identities(an, practical, step_deg):
    grid = small_grid(an, step_deg)
    sp = spaces(grid, an, practical)
    prac = grid.base_attitudes(*practical)
    # MRS and GRS sample the whole circle on the base_step lattice, plus the practical samples.
    full = np.union1d(grid.base_attitudes(-np.pi, np.pi), prac)
    np.testing.assert_array_equal(sp.full_attitudes, full)
    np.testing.assert_array_equal(sp.practical_attitudes, prac)
    assert prac[0] == practical[0] and prac[-1] == practical[1]
    S = crs_stack(grid, an, full)
    P = crs_stack(grid, an, prac)
    # Eq. 16, 18, 21: MRS, GRS, PGRS are the union / intersections of the CRS stack.
    np.testing.assert_array_equal(sp.mrs, S.any(axis=0))
    np.testing.assert_array_equal(sp.grs, S.all(axis=0))
    np.testing.assert_array_equal(sp.pgrs, P.all(axis=0))
    # Eq. 24.
    for c in S:
        assert subset(sp.grs, c) and subset(c, sp.mrs)
    for c in P:
        assert subset(sp.pgrs, c) and subset(c, sp.mrs)
    assert subset(sp.grs, sp.pgrs)
    assert subset(sp.pgrs, sp.mrs)


@SETTINGS
@given(annuli(), st.floats(-np.pi, np.pi))
def test_crs_is_exact_at_cell_centres(an, psi0):
    grid = small_grid(an)
    got = crs(grid, an, psi0)
    want, _ = own_member(an, grid.centres(), psi0)
    want &= grid.band()[None, None, :]
    np.testing.assert_array_equal(got, want)
    # The precomputed wrists are reused without changing the answer.
    np.testing.assert_array_equal(crs(grid, an, psi0, cell_wrists(grid, an)), got)


def test_grs_within_pgrs_when_the_practical_range_is_off_the_step_lattice():
    """Regression: with the practical range's ends between multiples of base_step, GRS sampled
    on the lattice alone contained a cell that CRS(lo) excludes, breaking Eq. 24."""
    # One cell, centred on the origin, whose wrist W sits so that |W - B(Psi0)| peaks at
    # Psi0 = 5 deg (r + L0 = 2.001 > r_out) but stays <= 2 at the 10-degree lattice points.
    r = 1.001
    W = r * np.array([math.cos(-175 * DEG), math.sin(-175 * DEG)])
    an = Annulus(L0=1.0, gamma0=0.0, last=-W, ee_offset=0.0, r_in=0.0, r_out=2.0)
    grid = GridSpec(size=(1.0, 1.0, 1.0), cells=(1, 1, 1), base_step=10 * DEG)
    lattice = grid.base_attitudes(-np.pi, np.pi)
    assert crs_stack(grid, an, lattice).all()  # in every lattice CRS ...
    assert not crs(grid, an, 5 * DEG).any()  # ... but not at the practical range's end
    sp = spaces(grid, an, (5 * DEG, 30 * DEG))
    assert not sp.pgrs.any()
    assert not sp.grs.any()


def test_no_practical_range_means_empty_pgrs():
    an = annulus(paper_kin())
    sp = spaces(small_grid(an), an, None)
    assert not sp.pgrs.any() and sp.mrs.any() and len(sp.practical_attitudes) == 0


def test_base_attitude_samples():
    g = GridSpec()
    full = g.base_attitudes(-np.pi, np.pi)
    assert len(full) == 361
    np.testing.assert_allclose(np.diff(full), DEG, atol=1e-12)
    prac = g.base_attitudes(-20 * DEG, 20 * DEG)
    assert len(prac) == 41  # the 41 attitudes of Step 4
    np.testing.assert_allclose(prac, np.radians(np.arange(-20, 21)), atol=1e-12)
    odd = g.base_attitudes(-20.5 * DEG, 3.2 * DEG)
    np.testing.assert_allclose(odd, np.radians([-20.5, *range(-20, 4), 3.2]), atol=1e-12)


# --- the three rasterizations ---------------------------------------------------------------------

def any_pose_witnesses(grid: GridSpec, an: Annulus, psi0: float, subsamples: int = 9):
    """Independent any-pose raster that also builds, for each claimed cell, an explicit reachable
    pose inside it (on the segment from the rectangle's nearest to its farthest point)."""
    g = grid.cell_size
    xs, ys, ps = (grid.axis_centres(i) for i in range(3))
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    out = np.zeros(grid.shape, dtype=bool)
    tie = np.zeros(grid.shape, dtype=bool)
    bx, by = an.L0 * math.cos(psi0 + an.gamma0), an.L0 * math.sin(psi0 + an.gamma0)
    for k, pc in enumerate(ps):
        if abs(pc) > np.pi:
            continue
        for o in np.linspace(-g[2] / 2, g[2] / 2, subsamples):
            a = pc + o - an.ee_offset
            cx = bx + math.cos(a) * an.last[0] - math.sin(a) * an.last[1]
            cy = by + math.sin(a) * an.last[0] + math.cos(a) * an.last[1]
            N = np.stack([np.clip(cx, X - g[0] / 2, X + g[0] / 2), np.clip(cy, Y - g[1] / 2, Y + g[1] / 2)], -1)
            F = np.stack([np.where(cx > X, X - g[0] / 2, X + g[0] / 2), np.where(cy > Y, Y - g[1] / 2, Y + g[1] / 2)], -1)
            C = np.array([cx, cy])
            near = np.linalg.norm(N - C, axis=-1)
            far = np.linalg.norm(F - C, axis=-1)
            hit = (near <= an.r_out) & (far >= an.r_in)
            # Rectangles that touch a circle exactly: the two computations may round either way.
            tie[:, :, k] |= (np.abs(near - an.r_out) < 1e-9) | (np.abs(far - an.r_in) < 1e-9)
            lo, hi = np.zeros(X.shape), np.ones(X.shape)
            need = near < an.r_in
            for _ in range(32):
                mid = (lo + hi) / 2
                f = np.linalg.norm(N + mid[..., None] * (F - N) - C, axis=-1)
                up = f >= an.r_in
                hi = np.where(up, mid, hi)
                lo = np.where(up, lo, mid)
            t = np.where(need, hi, 0.0)
            P = N + t[..., None] * (F - N)
            pose = np.concatenate([P, np.full(X.shape + (1,), pc + o)], axis=-1)
            ok, d = own_member(an, pose, psi0)
            witnessed = (d >= an.r_in - 1e-9) & (d <= an.r_out + 1e-9)
            inside = (np.abs(P[..., 0] - X) <= g[0] / 2 + 1e-12) & (np.abs(P[..., 1] - Y) <= g[1] / 2 + 1e-12)
            assert np.all(witnessed[hit] & inside[hit])
            out[:, :, k] |= hit
    return out, tie


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(annuli(), st.floats(-np.pi, np.pi))
def test_any_pose_rasterization(an, psi0):
    grid = small_grid(an)
    got = crs_any_pose(grid, an, psi0)
    # Every claimed cell holds an explicit reachable pose; the raster is the same as the
    # independent one above.
    want, tie = any_pose_witnesses(grid, an, psi0)
    np.testing.assert_array_equal(got[~tie], want[~tie])
    # A cell whose centre is reachable contains a reachable pose.
    assert subset(crs(grid, an, psi0), got)


@pytest.mark.parametrize("seed", range(5))
def test_step3_sampling_within_any_pose(seed):
    """Joint-space sampling (Step 3) only finds cells that hold a reachable pose, so it lies in
    the any-pose raster, except where any-pose's Psi_e sub-sampling misses a sliver; with a fine
    sub-sampling every such cell must be recovered (no real disagreement)."""
    rng = np.random.default_rng(600 + seed)
    kin = paper_kin() if seed == 0 else make_kinematics(chain_from_mjmodel(compile_xml(random_chain(rng, n=3).xml)))
    an = annulus(kin)
    R = an.L0 + an.r_out + an.lipschitz_psi + 0.2
    grid = GridSpec(size=(2 * R, 2 * R, 7.0), cells=(24, 24, 24))
    psi0 = float(rng.uniform(-np.pi, np.pi))
    sampled = crs_sampled(grid, kin, psi0, 36)
    anyp = crs_any_pose(grid, an, psi0)
    assert sampled.sum() > 100
    missed = sampled & ~anyp
    assert missed.sum() <= 0.01 * sampled.sum()
    if missed.any():
        fine = crs_any_pose(grid, an, psi0, psi_subsamples=257)
        assert subset(missed, fine)
    # Sampling is an under-approximation of the any-pose set at a fine Psi_e sub-sampling.
    assert subset(sampled, crs_any_pose(grid, an, psi0, psi_subsamples=257))
    # And it sees most of the exact cells (a cross-check, not an identity).
    exact = crs(grid, an, psi0)
    assert (exact & sampled).sum() >= 0.9 * exact.sum()


def test_bin_poses_follows_eq26():
    g = GridSpec(size=(2.0, 2.0, 2.0), cells=(4, 4, 2))
    poses = np.array([[-1.0, -1.0, -1.0],  # lower corner -> cell 0
                      [1.0, 1.0, 1.0],  # upper face -> last cell (Eq. 26's min)
                      [0.1, -0.1, 0.2],
                      [1.5, 0.0, 0.0]])  # outside the cuboid: dropped
    got = bin_poses(g, poses)
    assert got.sum() == 3
    assert got[0, 0, 0] and got[3, 3, 1] and got[2, 1, 1]
    for p in poses[:3]:
        assert got[g.index_of(p)]
    assert g.index_of(poses[3]) is None


# --- the Psi_e band -------------------------------------------------------------------------------

def test_cells_outside_the_band_are_never_members():
    kin = paper_kin()
    an = annulus(kin)
    grid = GridSpec(size=(16.0, 16.0, 7.0), cells=(20, 20, 40))
    band = grid.band()
    assert (~band).sum() > 0 and band.sum() > 0
    np.testing.assert_array_equal(band, np.abs(grid.axis_centres(2)) <= np.pi)
    sp = spaces(grid, an, (-20 * DEG, 20 * DEG))
    outs = [sp.mrs, sp.grs, sp.pgrs, crs(grid, an, 0.3), crs_any_pose(grid, an, 0.3),
            crs_sampled(grid, kin, 0.3, 30), frs(grid, kin, (0.1, 0.1), 15 * DEG)]
    for o in outs:
        assert not o[:, :, ~band].any()
    # ... although the unbanded formula would accept some of them (psi_e = psi_e - 2 pi there).
    ok, _ = own_member(an, grid.centres(), 0.3)
    assert ok[:, :, ~band].any()


# --- the paper grid -------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def paper_spaces():
    an = annulus(paper_kin())
    return an, GridSpec(), spaces(GridSpec(), an, (-20 * DEG, 20 * DEG))


def test_paper_grid_counts_pinned(paper_spaces):
    an, grid, sp = paper_spaces
    assert grid.total == 512000
    np.testing.assert_allclose(grid.cell_size, [0.2, 0.2, 0.0875])
    # Pinned: what the code gives on the paper task (the paper prints no counts).
    assert (int(sp.mrs.sum()), int(sp.grs.sum()), int(sp.pgrs.sum())) == (158912, 33738, 71174)
    assert len(sp.full_attitudes) == 361 and len(sp.practical_attitudes) == 41
    # Stable: recomputing gives the very same grids.
    again = spaces(grid, an, (-20 * DEG, 20 * DEG))
    for a, b in [(sp.mrs, again.mrs), (sp.grs, again.grs), (sp.pgrs, again.pgrs)]:
        np.testing.assert_array_equal(a, b)


def test_paper_grid_against_continuous_spaces(paper_spaces):
    """Sampling Psi0 every degree under-approximates MRS and over-approximates GRS and PGRS;
    the exact (continuous-Psi0) sets at the cell centres bound the counts from each side, and
    they differ only by a thin layer at the boundary."""
    an, grid, sp = paper_spaces
    c = grid.centres()
    a = c[..., 2] - an.ee_offset
    wx = c[..., 0] - (np.cos(a) * an.last[0] - np.sin(a) * an.last[1])
    wy = c[..., 1] - (np.sin(a) * an.last[0] + np.cos(a) * an.last[1])
    rw = np.hypot(wx, wy)
    band = grid.band()[None, None, :]
    dmin, dmax = np.abs(rw - an.L0), rw + an.L0  # |W - B| sweeps [dmin, dmax] as Psi0 turns
    mrs_exact = band & (dmin <= an.r_out) & (dmax >= an.r_in)
    grs_exact = band & (dmin >= an.r_in) & (dmax <= an.r_out)
    pgrs_exact = band & (pgrs_margin(an, c, -20 * DEG, 20 * DEG) >= 0)
    assert subset(sp.mrs, mrs_exact) and subset(grs_exact, sp.grs) and subset(pgrs_exact, sp.pgrs)
    for s, e in [(sp.mrs, mrs_exact), (sp.grs, grs_exact), (sp.pgrs, pgrs_exact)]:
        assert (s != e).sum() <= 0.002 * e.sum()
    # The differing cells sit within the half-degree sampling gap of the boundary.
    gap = 2 * rw * an.L0 * (1 - math.cos(0.5 * DEG))
    dm = np.sqrt(np.maximum(dmin ** 2 + gap, 0)) - dmin
    diff = sp.mrs != mrs_exact
    assert np.all(dmin[diff] - an.r_out <= dm[diff] + 1e-12)


# --- FRS ------------------------------------------------------------------------------------------

def _frs_at(kin, pose, base_centroid, base_attitude):
    """FRS membership of one arbitrary pose, through a 1-cell grid centred on the origin: move
    the whole system rigidly so that the pose lands on the cell centre (0, 0, 0)."""
    g1 = GridSpec(size=(1.0, 1.0, 1.0), cells=(1, 1, 1))
    c, s = math.cos(-pose[2]), math.sin(-pose[2])
    rel = np.asarray(base_centroid[:2], float) - pose[:2]
    r0 = np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1]])
    return bool(frs(g1, kin, r0, base_attitude - pose[2])[0, 0, 0])


class FixedBase:
    """MuJoCo forward kinematics with the base held at a given centroid and attitude."""

    def __init__(self, xml, centroid, attitude):
        self.o = MjOracle(compile_xml(xml))
        self.att = attitude
        # Place the base frame so that its centroid lands on ``centroid``.
        self.o.set_state(np.zeros(self.o.n), attitude, base_xy=(0.0, 0.0))
        off = self.o.d.xipos[self.o.base][:2].copy()
        self.xy = np.asarray(centroid, float) - off

    def pose(self, theta):
        self.o.set_state(theta, self.att, base_xy=self.xy)
        d, s = self.o.d, self.o.site
        R = d.site_xmat[s].reshape(3, 3)
        return np.array([d.site_xpos[s][0], d.site_xpos[s][1], math.atan2(R[1, 0], R[0, 0])])

    def centroid(self):
        return self.o.d.xipos[self.o.base][:2].copy()

    def ik_residual(self, target, starts):
        def res(th):
            p = self.pose(th)
            return [p[0] - target[0], p[1] - target[1], math.cos(p[2]) - math.cos(target[2]),
                    math.sin(p[2]) - math.sin(target[2])]
        best = np.inf
        for th0 in starts:
            r = least_squares(res, th0, xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=300)
            best = min(best, float(np.linalg.norm(r.fun)))
            if best < 1e-10:
                break
        return best


def _frs_cases():
    from rs_helpers import PAPER_MJCF

    rng = np.random.default_rng(77)
    return [("paper", PAPER_MJCF.read_text()), ("random", random_chain(rng, n=3).xml)]


@pytest.mark.parametrize("name,xml", _frs_cases(), ids=["paper", "random"])
def test_frs_against_joint_sampling_and_ik(name, xml):
    kin = make_kinematics(chain_from_mjmodel(compile_xml(xml)))
    centroid, att = np.array([0.1, 0.1]), 15 * DEG  # the paper's Fig. 7 base
    fb = FixedBase(xml, centroid, att)
    fb.pose(np.zeros(kin.n))
    np.testing.assert_allclose(fb.centroid(), centroid, atol=1e-12)
    rng = np.random.default_rng(5)
    # (1) Every pose MuJoCo reaches with the base held fixed is in FRS.
    for th in rng.uniform(-np.pi, np.pi, (200, kin.n)):
        assert _frs_at(kin, fb.pose(th), centroid, att)
    # (2) On a grid: member cell centres are reached by numerical IK, non-members are not.
    grid = GridSpec(size=(16.0, 16.0, 2 * np.pi), cells=(20, 20, 8))
    F = frs(grid, kin, centroid, att)
    assert F.any() and not F.all()
    idx_in = np.argwhere(F)
    idx_out = np.argwhere(~F)
    starts = rng.uniform(-np.pi, np.pi, (8, kin.n))
    for idx in idx_in[rng.choice(len(idx_in), 12, replace=False)]:
        assert fb.ik_residual(grid.centre_of(idx), starts) < 1e-8
    # Non-members near the reachable set (the far ones are trivially unreachable).
    L = kin.chain.link_vectors
    reach = np.hypot(*L[1:].T).sum()
    c = grid.centre_of(idx_out)
    near = np.linalg.norm(c[:, :2] - centroid, axis=1) < np.hypot(*L[0]) + reach
    cand = idx_out[near]
    for idx in cand[rng.choice(len(cand), 12, replace=False)]:
        assert fb.ik_residual(grid.centre_of(idx), starts) > 1e-6


def test_blocked_crs_stack_equals_crs_attitude_by_attitude():
    """crs_stack computes block by block over cells (cache-friendly); it must equal crs() per
    attitude bit for bit, also with blocks that split the candidate cells unevenly."""
    from rsplan.planar.spaces import crs_stack_candidates

    kin = paper_kin()
    an = annulus(kin)
    grid = GridSpec(cells=(24, 24, 20))
    cw = cell_wrists(grid, an)
    psis = np.radians([-180.0, -47.0, 0.0, 13.5, 90.0, 179.0])
    stack = crs_stack(grid, an, psis)
    for k, p in enumerate(psis):
        assert np.array_equal(stack[k], crs(grid, an, float(p)))
    assert np.array_equal(crs_stack_candidates(cw, an, psis, chunk=777), stack.reshape(len(psis), -1)[:, cw.flat])


def _plain_union_intersection(cw, an, psi0s):
    """Union and intersection of the CRS test at every attitude, one after another."""
    tests = np.array([(lambda d: (d >= cw.lo_thr) & (d <= cw.hi_thr))(
        cw.wx * np.cos(float(p) + an.gamma0) + cw.wy * np.sin(float(p) + an.gamma0)) for p in psi0s])
    return tests.any(axis=0), tests.all(axis=0)


@SETTINGS
@given(annuli(), ranges(), st.sampled_from([0.5, 1.0, 3.0, 10.0]), st.booleans())
def test_union_intersection_is_the_plain_loop_bit_for_bit(an, practical, step_deg, full):
    """The bounded intersection (most cells decided by the arc's extremes) and the union that
    stops at a cell's first hit give the plain loop's sets exactly, on full circles and arcs."""
    from rsplan.planar.spaces import union_intersection

    grid = small_grid(an, step_deg=step_deg)
    cw = cell_wrists(grid, an)
    psi0s = grid.base_attitudes(-np.pi, np.pi) if full else grid.base_attitudes(*practical)
    u, i = union_intersection(cw, an, psi0s)
    pu, pi_ = _plain_union_intersection(cw, an, psi0s)
    assert np.array_equal(u, pu) and np.array_equal(i, pi_)


def test_union_intersection_on_the_paper_grid_is_the_plain_loop():
    from rsplan.planar.spaces import union_intersection

    kin = paper_kin()
    an = annulus(kin)
    grid = GridSpec(cells=(40, 40, 40))
    cw = cell_wrists(grid, an)
    for psi0s in (grid.base_attitudes(-np.pi, np.pi), grid.base_attitudes(math.radians(-20), math.radians(25)),
                  np.radians([-30.0, 5.0, 2.0, 40.0])):  # not increasing: the loop alone
        u, i = union_intersection(cw, an, psi0s)
        pu, pi_ = _plain_union_intersection(cw, an, psi0s)
        assert np.array_equal(u, pu) and np.array_equal(i, pi_)
        assert 0 < i.sum() < len(i)  # neither set trivial, or nothing is compared


def _any_pose_one_sample_at_a_time(grid, an, psi0, psi_subsamples=9):
    """crs_any_pose as the plain loop over every Psi_e layer and sample, one (nx, ny) test each."""
    nx, ny, npsi = grid.shape
    g = grid.cell_size
    xs, ys, ps = (grid.axis_centres(i) for i in range(3))
    out = np.zeros(grid.shape, dtype=bool)
    bx, by = an.L0 * np.cos(psi0 + an.gamma0), an.L0 * np.sin(psi0 + an.gamma0)
    x0, x1 = (xs - g[0] / 2)[:, None], (xs + g[0] / 2)[:, None]
    y0, y1 = (ys - g[1] / 2)[None, :], (ys + g[1] / 2)[None, :]
    band = grid.band()
    for k in range(npsi):
        if not band[k]:
            continue
        hit = np.zeros((nx, ny), dtype=bool)
        for o in np.linspace(-g[2] / 2, g[2] / 2, psi_subsamples):
            f = ps[k] + o - an.ee_offset
            cx = bx + (np.cos(f) * an.last[0] - np.sin(f) * an.last[1])
            cy = by + (np.sin(f) * an.last[0] + np.cos(f) * an.last[1])
            near2 = np.maximum(np.maximum(x0 - cx, 0.0), cx - x1) ** 2 + np.maximum(np.maximum(y0 - cy, 0.0), cy - y1) ** 2
            far2 = np.maximum(np.abs(x0 - cx), np.abs(x1 - cx)) ** 2 + np.maximum(np.abs(y0 - cy), np.abs(y1 - cy)) ** 2
            hit |= (near2 <= an.r_out ** 2) & (far2 >= an.r_in ** 2)
        out[:, :, k] = hit
    return out


@SETTINGS
@given(annuli(), st.floats(-np.pi, np.pi))
def test_any_pose_is_the_sample_by_sample_loop(an, psi0):
    grid = small_grid(an)
    assert np.array_equal(crs_any_pose(grid, an, psi0), _any_pose_one_sample_at_a_time(grid, an, psi0))
