"""Base-attitude ranges of a pose (Eq. 31), the practical range (Eq. 20), CRS membership
(Eq. 30) and the PGRS margin / segment certificate, against brute force and closed-form IK."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from rs_helpers import compile_xml, paper_kin, random_chain
from rsplan.planar.attitude import (Annulus, annulus, base_attitude_ranges, in_crs, intersect_intervals,
    normalize_intervals, pgrs_margin, practical_range, segment_in_pgrs)
from rsplan.planar.kinds import make_kinematics
from rsplan.planar.kinematics import forward
from rsplan.planar.chain import chain_from_mjmodel

SETTINGS = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
DEG = math.pi / 180


# --- an independent statement of the membership test, written from the paper's §IV.B ---------

def own_wrist(an: Annulus, pose):
    """W = p_e - R(Psi_e - delta) l^_n."""
    x, y, psi = pose
    a = psi - an.ee_offset
    lx, ly = an.last
    return np.array([x - (math.cos(a) * lx - math.sin(a) * ly), y - (math.sin(a) * lx + math.cos(a) * ly)])


def own_distance(an: Annulus, pose, psi0):
    """|W - B(Psi0)| for an array of Psi0, B = R(Psi0) b^_0."""
    W = own_wrist(an, pose)
    g = np.asarray(psi0) + an.gamma0
    return np.hypot(W[0] - an.L0 * np.cos(g), W[1] - an.L0 * np.sin(g))


def in_ranges(ranges, psi):
    psi = np.asarray(psi)
    out = np.zeros(psi.shape, dtype=bool)
    for lo, hi in ranges:
        out |= (psi >= lo) & (psi <= hi)
    return out


def near_endpoint(ranges, psi, tol):
    ends = np.array([e for r in ranges for e in r] or [np.inf])
    d = np.abs(psi[:, None] - ends[None, :])
    d = np.minimum(d, 2 * np.pi - d)
    return d.min(axis=1) < tol


def annuli():
    r_out = st.floats(0.2, 5.0)
    return st.builds(
        lambda L0, g0, lr, la, off, ro, frac: Annulus(L0=L0, gamma0=g0, last=np.array([lr * math.cos(la), lr * math.sin(la)]),
                                                      ee_offset=off, r_in=ro * frac, r_out=ro),
        st.one_of(st.just(0.0), st.floats(0.05, 4.0)), st.floats(-np.pi, np.pi), st.floats(0.0, 3.0),
        st.floats(-np.pi, np.pi), st.floats(-np.pi, np.pi), r_out,
        st.one_of(st.just(0.0), st.floats(0.0, 0.95)))


def poses(scale=8.0):
    return st.tuples(st.floats(-scale, scale), st.floats(-scale, scale), st.floats(-np.pi, np.pi))


# --- ranges against brute force -----------------------------------------------------------------

PSI = np.linspace(-np.pi, np.pi, 20001)


def check_ranges(an, pose):
    rs = base_attitude_ranges(an, pose)
    # Well formed: sorted, disjoint, on [-pi, pi].
    for lo, hi in rs:
        assert -np.pi <= lo <= hi <= np.pi
    for (_, h1), (l2, _) in zip(rs[:-1], rs[1:]):
        assert h1 < l2
    assert len(rs) <= 3  # two arcs, one of them possibly split at +-pi
    d = own_distance(an, pose, PSI)
    brute = (d >= an.r_in) & (d <= an.r_out)
    got = in_ranges(rs, PSI)
    bad = (brute != got) & ~near_endpoint(rs, PSI, 1e-6)
    assert not bad.any(), (rs, PSI[bad][:5])
    # in_crs is the same test, exactly.
    agree = in_crs(an, np.broadcast_to(np.asarray(pose, float), (len(PSI), 3)), PSI) == brute
    # Distances that tie with a radius to rounding may fall either way in two computations.
    tie = (np.abs(d - an.r_in) < 1e-12) | (np.abs(d - an.r_out) < 1e-12)
    assert agree[~near_endpoint(rs, PSI, 1e-6) & ~tie].all()
    return rs


@SETTINGS
@given(annuli(), poses())
def test_ranges_against_dense_sampling(an, pose):
    check_ranges(an, pose)


@SETTINGS
@given(annuli(), st.floats(-np.pi, np.pi), st.floats(0.0, 1.0), st.floats(-np.pi, np.pi))
def test_ranges_of_poses_near_the_reachable_set(an, ang, frac, psi_e):
    """Poses whose wrist lies in the band |W| in [r_in - L0, r_out + L0], where ranges are
    non-trivial (most uniformly random poses are all-or-nothing)."""
    lo = max(an.r_in - an.L0, 0.0)
    r = lo + frac * (an.r_out + an.L0 - lo)
    W = np.array([r * math.cos(ang), r * math.sin(ang)])
    a = psi_e - an.ee_offset
    lx, ly = an.last
    pose = (W[0] + math.cos(a) * lx - math.sin(a) * ly, W[1] + math.sin(a) * lx + math.cos(a) * ly, psi_e)
    check_ranges(an, pose)


def _pose_with_wrist(an, W, psi_e=0.3):
    a = psi_e - an.ee_offset
    lx, ly = an.last
    return (W[0] + math.cos(a) * lx - math.sin(a) * ly, W[1] + math.sin(a) * lx + math.cos(a) * ly, psi_e)


def test_two_interval_case_exact():
    an = Annulus(L0=2.0, gamma0=0.0, last=np.array([1.0, 0.5]), ee_offset=0.2, r_in=1.0, r_out=3.0)
    # |W| = 2 = L0: at u = 0 the wrist sits on B (inside the hole), at u = pi it is 4 > r_out away.
    pose = _pose_with_wrist(an, np.array([2.0, 0.0]))
    rs = check_ranges(an, pose)
    # |W - B|^2 = 8 - 8 cos(Psi0) in [1, 9]  <=>  cos(Psi0) in [-1/8, 7/8].
    a, b = math.acos(7 / 8), math.acos(-1 / 8)
    np.testing.assert_allclose(rs, [(-b, -a), (a, b)], atol=1e-12)


def test_wrap_around_case_exact():
    an = Annulus(L0=1.0, gamma0=0.4, last=np.array([0.7, 0.0]), ee_offset=0.0, r_in=0.0, r_out=2.0)
    # W at angle pi - gamma0 ... the arc of admissible Psi0 is centred on Psi0 = pi and wraps.
    W = 2.5 * np.array([math.cos(np.pi + 0.4), math.sin(np.pi + 0.4)])
    rs = check_ranges(an, _pose_with_wrist(an, W))
    half = math.acos((2.5 ** 2 + 1 - 4) / (2 * 2.5))
    assert len(rs) == 2
    np.testing.assert_allclose(rs, [(-np.pi, -np.pi + half), (np.pi - half, np.pi)], atol=1e-12)
    # A two-arc case whose arcs both cross: r_in > 0 and centred on pi.
    an2 = Annulus(L0=2.0, gamma0=0.0, last=np.array([0.0, 0.0]), ee_offset=0.0, r_in=1.0, r_out=3.0)
    rs2 = check_ranges(an2, (-2.0, 0.0, 0.0))
    a, b = math.acos(7 / 8), math.acos(-1 / 8)
    np.testing.assert_allclose(rs2, [(-np.pi + a, -np.pi + b), (np.pi - b, np.pi - a)], atol=1e-12)


def test_all_or_nothing_cases():
    an = Annulus(L0=0.0, gamma0=0.0, last=np.array([1.0, 0.0]), ee_offset=0.0, r_in=0.5, r_out=2.0)
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([1.0, 0.0]))) == [(-np.pi, np.pi)]
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([0.2, 0.0]))) == []
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([2.5, 0.0]))) == []
    an = Annulus(L0=1.0, gamma0=0.0, last=np.array([1.0, 0.0]), ee_offset=0.0, r_in=0.0, r_out=2.0)
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([0.0, 0.0]))) == [(-np.pi, np.pi)]
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([0.5, 0.2]))) == [(-np.pi, np.pi)]
    assert base_attitude_ranges(an, _pose_with_wrist(an, np.array([3.5, 0.0]))) == []


def test_normalize_and_intersect_intervals():
    np.testing.assert_allclose(normalize_intervals([(3.0, 3.5)]), [(-np.pi, 3.5 - 2 * np.pi), (3.0, np.pi)],
                               atol=1e-15)
    np.testing.assert_allclose(normalize_intervals([(-4.0, -3.0)]), [(-np.pi, -3.0), (2 * np.pi - 4.0, np.pi)],
                               atol=1e-15)
    assert normalize_intervals([(-1, 1), (0.5, 2)]) == [(-1.0, 2.0)]
    assert normalize_intervals([(0, 7)]) == [(-np.pi, np.pi)]
    assert intersect_intervals([(-3, -1), (1, 3)], [(-2, 2)]) == [(-2, -1), (1, 2)]
    assert intersect_intervals([(-3, -1)], [(0, 2)]) == []


# --- the paper's ranges ---------------------------------------------------------------------------

def paper_start_pose():
    """Eq. 27-28 with the VM lengths printed after Table 2, theta = [30, 90, -30] deg, Psi0 = 0."""
    b0, l1, l2, l3 = 10 / 7, 122 / 63, 122 / 63, 125 / 63
    t1, t12, t123 = 30 * DEG, 120 * DEG, 90 * DEG
    x = b0 + l1 * math.cos(t1) + l2 * math.cos(t12) + l3 * math.cos(t123)
    y = l1 * math.sin(t1) + l2 * math.sin(t12) + l3 * math.sin(t123)
    return np.array([x, y, t123])


def test_paper_start_range():
    kin = paper_kin()
    an = annulus(kin)
    pose = forward(kin, np.radians([30, 90, -30]), 0.0)
    np.testing.assert_allclose(pose, paper_start_pose(), atol=1e-12)
    rs = base_attitude_ranges(an, pose)
    assert len(rs) == 1
    # Independent endpoints: roots of |W - b0 (cos Psi0, sin Psi0)| = l1 + l2 (l1 = l2, no hole).
    W = pose[:2] - 125 / 63 * np.array([math.cos(pose[2]), math.sin(pose[2])])
    f = lambda p: math.hypot(W[0] - 10 / 7 * math.cos(p), W[1] - 10 / 7 * math.sin(p)) - 244 / 63  # noqa: E731
    lo, hi = brentq(f, -60 * DEG, -40 * DEG, xtol=1e-15), brentq(f, 140 * DEG, 160 * DEG, xtol=1e-15)
    np.testing.assert_allclose(rs[0], (lo, hi), atol=1e-12)
    # The paper prints [-47, 149] deg; pinned at full precision (computed by this code and
    # confirmed by the root-finding above).
    assert (round(math.degrees(lo)), round(math.degrees(hi))) == (-47, 149)
    assert math.degrees(rs[0][0]) == pytest.approx(-47.18188, abs=1e-4)
    assert math.degrees(rs[0][1]) == pytest.approx(149.30638, abs=1e-4)
    check_ranges(an, pose)


def test_paper_goal_range_and_practical_range():
    kin = paper_kin()
    an = annulus(kin)
    goal = np.array([0.0, -4.0, -90 * DEG])
    g = base_attitude_ranges(an, goal)
    assert g == [(-np.pi, np.pi)]
    # Brute force: reachable at every sampled base attitude.
    d = own_distance(an, goal, PSI)
    assert np.all((d >= an.r_in) & (d <= an.r_out))
    s = base_attitude_ranges(an, forward(kin, np.radians([30, 90, -30]), 0.0))
    pr = practical_range(s, g, (-20 * DEG, 20 * DEG), 0.0)
    assert pr == pytest.approx((-20 * DEG, 20 * DEG), abs=1e-15)


def test_practical_range_picks_the_interval_with_the_start():
    s = [(-3.0, -2.0), (-1.0, 1.0), (2.0, 3.0)]
    g = [(-np.pi, np.pi)]
    assert practical_range(s, g, (-np.pi, np.pi), 0.5) == (-1.0, 1.0)
    assert practical_range(s, g, (-np.pi, np.pi), 2.5) == (2.0, 3.0)
    assert practical_range(s, g, (-np.pi, np.pi), 1.5) is None  # start between intervals
    assert practical_range(s, [(0.0, 0.5)], (-np.pi, np.pi), 0.2) == (0.0, 0.5)
    assert practical_range(s, g, (0.3, 0.4), 0.0) is None  # allowed deflection excludes the start
    assert practical_range(s, [], (-np.pi, np.pi), 0.0) is None


# --- exactness of the closed form --------------------------------------------------------------

@pytest.mark.parametrize("seed", range(12))
def test_forward_poses_are_in_crs_and_in_range(seed):
    rng = np.random.default_rng(200 + seed)
    rc = random_chain(rng, n=2 + seed % 4)
    kin = make_kinematics(chain_from_mjmodel(compile_xml(rc.xml)))
    an = annulus(kin)
    th = rng.uniform(-np.pi, np.pi, (20, kin.n))
    ps = rng.uniform(-np.pi, np.pi, 20)
    P = forward(kin, th, ps)
    d = np.array([own_distance(an, P[i], ps[i]) for i in range(20)])
    assert np.all(d >= an.r_in - 1e-9) and np.all(d <= an.r_out + 1e-9)
    if kin.n > 2:  # for n = 2 the set is a circle: membership is an fp coin toss
        assert in_crs(an, P, ps).all()
        for i in range(20):
            rs = base_attitude_ranges(an, P[i])
            assert in_ranges(rs, ps[i]) or near_endpoint(rs, np.array([ps[i]]), 1e-9)[0]


def ik3(kin, pose, psi0, elbow=1.0):
    """Closed-form IK of a 3-link VM: the wrist W - B is reached by VM links 1-2 (law of
    cosines). Returns theta, or None when |cos| > 1 (unreachable)."""
    ch, vm = kin.chain, kin.vm
    an = annulus(kin)
    W = own_wrist(an, pose)
    B = np.array([math.cos(psi0), -math.sin(psi0), math.sin(psi0), math.cos(psi0)]).reshape(2, 2) @ vm.vectors[0]
    D = W - B
    L1, L2 = vm.lengths[1], vm.lengths[2]
    c = (D @ D - L1 ** 2 - L2 ** 2) / (2 * L1 * L2)
    if abs(c) > 1 + 1e-12:
        return None
    beta = elbow * math.acos(min(1.0, max(-1.0, c)))
    a1 = math.atan2(D[1], D[0]) - math.atan2(L2 * math.sin(beta), L1 + L2 * math.cos(beta))
    a2 = a1 + beta
    g1 = math.atan2(vm.vectors[1, 1], vm.vectors[1, 0])
    g2 = math.atan2(vm.vectors[2, 1], vm.vectors[2, 0])
    phi = np.array([psi0, a1 - g1, a2 - g2, pose[2] - ch.ee_offset])
    # phi_k = Psi0 + beta_k + sum_{j<=k} s_j theta_j
    rel = np.diff(phi - ch.beta)
    return rel * ch.signs


@pytest.mark.parametrize("seed", range(8))
def test_in_crs_is_exact_by_closed_form_ik(seed):
    rng = np.random.default_rng(300 + seed)
    rc = random_chain(rng, n=3)
    kin = make_kinematics(chain_from_mjmodel(compile_xml(rc.xml)))
    an = annulus(kin)
    R = an.L0 + an.r_out + an.lipschitz_psi
    n_in = n_out = 0
    for _ in range(150):
        pose = np.array([*rng.uniform(-R, R, 2), rng.uniform(-np.pi, np.pi)])
        psi0 = rng.uniform(-np.pi, np.pi)
        member = bool(in_crs(an, pose, psi0))
        th = ik3(kin, pose, psi0, elbow=rng.choice([-1.0, 1.0]))
        if member:
            n_in += 1
            assert th is not None
            got = forward(kin, th, psi0)
            np.testing.assert_allclose(got[:2], pose[:2], atol=1e-9)
            assert abs((got[2] - pose[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-9
        else:
            n_out += 1
            assert th is None
    assert n_in > 10 and n_out > 10


@pytest.mark.parametrize("seed", range(6))
def test_annulus_radii_of_the_middle_links(seed):
    """r_out and r_in are attained by explicit configurations, and random ones stay inside."""
    rng = np.random.default_rng(400 + seed)
    rc = random_chain(rng, n=3 + seed % 3)
    kin = make_kinematics(chain_from_mjmodel(compile_xml(rc.xml)))
    an = annulus(kin)
    L = kin.vm.lengths[1:-1]
    assert an.r_out == pytest.approx(L.sum(), abs=1e-14)
    ang = rng.uniform(-np.pi, np.pi, (100000, len(L)))
    s = np.abs((L * np.exp(1j * ang)).sum(axis=1))
    assert s.max() <= an.r_out + 1e-12 and s.min() >= an.r_in - 1e-12
    # Longest link against the others, folded: the inner radius (0 if they can close up).
    k = int(np.argmax(L))
    folded = abs(L[k] - (L.sum() - L[k]))
    if L[k] >= L.sum() - L[k]:
        assert an.r_in == pytest.approx(folded, abs=1e-14)
    else:
        assert an.r_in == 0.0


# --- PGRS margin and the segment certificate --------------------------------------------------

def brute_margin(an, pose, lo, hi, k=4001):
    psi = np.linspace(lo, hi, k)
    d = own_distance(an, pose, psi)
    return float(np.min(np.minimum(d - an.r_in, an.r_out - d))), (hi - lo) / (k - 1)


@SETTINGS
@given(annuli(), st.floats(-np.pi, np.pi), st.floats(0.0, 1.0), st.floats(-np.pi, np.pi),
       st.floats(-np.pi, np.pi), st.floats(0.0, 2 * np.pi))
def test_pgrs_margin_against_brute_force(an, ang, frac, psi_e, lo, width):
    hi = min(lo + width, np.pi)
    lo_r = max(an.r_in - an.L0, 0.0)
    r = lo_r + frac * (an.r_out + an.L0 - lo_r)
    pose = _pose_with_wrist(an, np.array([r * math.cos(ang), r * math.sin(ang)]), psi_e)
    m = float(pgrs_margin(an, np.asarray(pose), lo, hi))
    mb, step = brute_margin(an, pose, lo, hi)
    # The exact minimum over the arc is below every sample, and above them by at most the
    # Lipschitz constant of |W - B(Psi0)| in Psi0 (L0) times half a step.
    assert m <= mb + 1e-12
    assert m >= mb - an.L0 * step / 2 - 1e-12
    # Sign agreement with "in CRS at every sampled Psi0".
    d = own_distance(an, pose, np.linspace(lo, hi, 4001))
    all_in = bool(np.all((d >= an.r_in) & (d <= an.r_out)))
    if abs(m) > an.L0 * step:
        assert (m >= 0) == all_in


def test_pgrs_margin_batched_and_paper_values():
    kin = paper_kin()
    an = annulus(kin)
    start = forward(kin, np.radians([30, 90, -30]), 0.0)
    goal = np.array([0.0, -4.0, -90 * DEG])
    via = np.array([2.1, 0.7, -12.5363 * DEG])
    m = pgrs_margin(an, np.array([start, via, goal]), -20 * DEG, 20 * DEG)
    assert m.shape == (3,) and np.all(m > 0)
    for p, mm in zip([start, via, goal], m):
        mb, step = brute_margin(an, p, -20 * DEG, 20 * DEG)
        assert mb - an.L0 * step / 2 - 1e-12 <= mm <= mb + 1e-12
    # Over the start's own range the start sits on the PGRS boundary.
    lo, hi = base_attitude_ranges(an, start)[0]
    assert abs(float(pgrs_margin(an, start, lo, hi))) < 1e-12


def _dense_segment_margin(an, a, b, lo, hi, k=2001):
    s = np.linspace(0, 1, k)
    pts = a + s[:, None] * (b - a)
    m = pgrs_margin(an, pts, lo, hi)
    d = b - a
    K = math.hypot(d[0], d[1]) + an.lipschitz_psi * abs(d[2])
    return float(m.min()), K / (2 * (k - 1))


@pytest.mark.parametrize("seed", range(4))
def test_segment_in_pgrs_against_dense_sampling(seed):
    rng = np.random.default_rng(500 + seed)
    kin = paper_kin() if seed == 0 else make_kinematics(chain_from_mjmodel(compile_xml(random_chain(rng, n=3).xml)))
    an = annulus(kin)
    lo = rng.uniform(-0.6, 0.0)
    hi = lo + rng.uniform(0.1, 0.8)
    R = an.r_out + an.L0 + an.lipschitz_psi
    inside = crossing = 0
    tries = 0
    while (inside < 15 or crossing < 15) and tries < 4000:
        tries += 1
        a = np.array([*rng.uniform(-R, R, 2), rng.uniform(-np.pi, np.pi)])
        if pgrs_margin(an, a, lo, hi) <= 0:
            continue
        b = a + rng.normal(0, 1, 3) * np.array([1.5, 1.5, 0.8])
        mmin, slack = _dense_segment_margin(an, a, b, lo, hi)
        if mmin > slack:  # certainly inside everywhere, by the Lipschitz bound
            inside += 1
            assert segment_in_pgrs(an, a, b, lo, hi)
            assert segment_in_pgrs(an, b, a, lo, hi)
        elif mmin < 0:
            crossing += 1
            assert not segment_in_pgrs(an, a, b, lo, hi)
    assert inside >= 15 and crossing >= 15


def test_segment_that_dips_out_between_samples_is_refused():
    """A segment whose endpoints and all 33 first samples are inside, but which leaves PGRS in
    a tiny window: the bisection must find it (or at least not certify it)."""
    an = Annulus(L0=0.0, gamma0=0.0, last=np.array([0.0, 0.0]), ee_offset=0.0, r_in=1.0, r_out=3.0)
    # Chord of the hole r < 1 at distance 0.9999 from the centre: only a short piece is inside the hole.
    a = np.array([-2.0, 0.9999, 0.0])
    b = np.array([2.3, 0.9999, 0.0])  # no sample of the first 33 lands in |x| < 0.0141
    assert np.all(pgrs_margin(an, a + np.linspace(0, 1, 33)[:, None] * (b - a), -0.1, 0.1) > 0)
    assert pgrs_margin(an, np.array([0.0, 0.9999, 0.0]), -0.1, 0.1) < 0
    assert not segment_in_pgrs(an, a, b, -0.1, 0.1)
    # Just outside the hole the same chord is certified.
    a2, b2 = a.copy(), b.copy()
    a2[1] = b2[1] = 1.01
    assert segment_in_pgrs(an, a2, b2, -0.1, 0.1)


# A V-shaped hole in PGRS, 1 cm wide, whose margin falls at exactly the Lipschitz rate: the
# bound certifies nothing between samples that straddle it, so the bisection must go down until
# a sample lands in the hole. A bound smaller than the true one (half of it, say) would certify
# the first pair of samples around the hole: the margins there sum to K h - 2 eps >= K h / 2.
V_HOLE = Annulus(L0=0.0, gamma0=0.0, last=np.array([0.0, 0.0]), ee_offset=0.0, r_in=0.005, r_out=3.0)
V_HOLE_PSI = Annulus(L0=0.0, gamma0=0.0, last=np.array([1.0, 0.0]), ee_offset=0.0, r_in=0.005, r_out=3.0)


@pytest.mark.parametrize("an, a, b, where, side", [
    # Through the centre of the hole along x: |W| = |x|, slope |dp| = K.
    (V_HOLE, [-2.0, 0.0, 0.0], [2.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.02, 0.0]),
    # Turning Psi_e at p = (1, 0): W = p - R(Psi_e) l_n, |W| = 2 |sin(Psi_e / 2)|, slope |l_n| |dPsi_e| = K.
    (V_HOLE_PSI, [1.0, 0.0, -1.3], [1.0, 0.0, 1.5], [1.0, 0.0, 0.0], [0.02, 0.0, 0.0]),
])
def test_segment_through_a_sharp_narrow_hole_is_refused(an, a, b, where, side):
    a, b = np.array(a), np.array(b)
    s = np.linspace(0, 1, 33)
    m = pgrs_margin(an, a + s[:, None] * (b - a), -0.1, 0.1)
    assert np.all(m > 0)  # every first sample is outside the hole
    assert pgrs_margin(an, np.array(where), -0.1, 0.1) == pytest.approx(-0.005)
    d = b - a
    K = math.hypot(d[0], d[1]) + an.lipschitz_psi * abs(d[2])
    # The samples that straddle the hole: the true bound does not certify them, half of it would.
    i = int(np.argmax(s > np.dot(np.array(where) - a, d) / np.dot(d, d))) - 1
    half_step = K * (s[i + 1] - s[i]) / 2
    assert (m[i] + m[i + 1]) / 2 < half_step and (m[i] + m[i + 1]) / 2 >= half_step / 2
    assert not segment_in_pgrs(an, a, b, -0.1, 0.1)
    assert not segment_in_pgrs(an, b, a, -0.1, 0.1)
    # The same segment beside the hole (shifted by 2 cm across it) is certified.
    side = np.array(side)
    assert segment_in_pgrs(an, a + side, b + side, -0.1, 0.1)
