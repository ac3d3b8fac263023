"""Paper figures that do not reproduce, pinned to what the exact computation gives.

See the reproduction table of docs/method.md for the reasons.
"""
import numpy as np

from rsplan.planar.attitude import Annulus
from rsplan.core.grid import GridSpec
from rsplan.planar.spaces import spaces


def _case_b_area_ratio(n=1201, arcs=181):
    """Independent raster: area of the intersection of the disks |p - B(psi0)| <= 4 over
    psi0 in [0, 90 deg], |B| = 1.5, against the GRS disk of radius 4 - 1.5 (Case B)."""
    xs = np.linspace(-6, 6, n)
    X, Y = np.meshgrid(xs, xs)
    ok = np.ones_like(X, dtype=bool)
    for p in np.linspace(0, np.pi / 2, arcs):
        ok &= (X - 1.5 * np.cos(p)) ** 2 + (Y - 1.5 * np.sin(p)) ** 2 <= 16.0
    area = ok.sum() * (xs[1] - xs[0]) ** 2
    return area / (np.pi * 2.5 ** 2)


def test_case_b_pgrs_grs_volume_ratio():
    # Case B of §IV.B.5: b0 = 1.5 m, l1 = l2 = l3 = 2 m, practical range [0, 90 deg].
    an = Annulus(L0=1.5, gamma0=0.0, last=np.array([2.0, 0.0]), ee_offset=0.0, r_in=0.0, r_out=4.0)
    sp = spaces(GridSpec(), an, (0.0, np.pi / 2))
    grid_ratio = sp.pgrs.sum() / sp.grs.sum()
    exact = _case_b_area_ratio()
    # Every Psi_e section is the same shape, so the volume ratio is the area ratio.
    assert abs(grid_ratio - exact) < 0.01
    # Pinned: the paper prints 1.5607; the exact ratio is 1.686 and the 80^3 grid gives 1.6879.
    assert abs(exact - 1.6857) < 2e-3
    assert abs(grid_ratio - 1.6879) < 1e-3
