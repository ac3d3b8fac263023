"""The rasterization grid: a cuboid centred on the system centre of mass (paper Step 3, Eq. 26)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

PAPER_SIZE = (16.0, 16.0, 7.0)  # m, m, rad
PAPER_CELLS = (80, 80, 80)
PAPER_BASE_STEP = np.radians(1.0)


@dataclass(frozen=True)
class GridSpec:
    """Axis-aligned cuboid in (x_e, y_e, Psi_e) centred on the origin.

    Attributes:
      size: (3,) side lengths: m, m, rad.
      cells: (3,) cell counts per axis.
      base_step: Psi0 step used to sample CRS(Psi0), rad.
    """

    size: tuple[float, float, float] = PAPER_SIZE
    cells: tuple[int, int, int] = PAPER_CELLS
    base_step: float = float(PAPER_BASE_STEP)

    @property
    def shape(self) -> tuple[int, int, int]:
        return tuple(int(c) for c in self.cells)

    @property
    def cell_size(self) -> np.ndarray:
        """(3,) a_g: m, m, rad."""
        return np.asarray(self.size, dtype=float) / np.asarray(self.cells, dtype=float)

    @property
    def total(self) -> int:
        return int(np.prod(self.cells))

    def axis_centres(self, axis: int) -> np.ndarray:
        """Cell centres along one axis (Eq. 26: (-a + (2 s - 1) a_g) / 2 with s = 1..cells)."""
        n = self.shape[axis]
        g = self.cell_size[axis]
        return -self.size[axis] / 2.0 + (np.arange(n) + 0.5) * g

    def centres(self) -> np.ndarray:
        """(nx, ny, npsi, 3) every cell centre."""
        xs, ys, ps = (self.axis_centres(i) for i in range(3))
        X, Y, P = np.meshgrid(xs, ys, ps, indexing="ij")
        return np.stack([X, Y, P], axis=-1)

    def band(self) -> np.ndarray:
        """(npsi,) True where the cell centre's Psi_e lies in [-pi, pi] (cells outside: no RS)."""
        return np.abs(self.axis_centres(2)) <= np.pi

    def index_of(self, pose) -> tuple[int, int, int] | None:
        """Cell holding ``pose`` (Eq. 26, 0-based), or None when outside the cuboid."""
        pose = np.asarray(pose, dtype=float)
        half = np.asarray(self.size, dtype=float) / 2.0
        if np.any(pose < -half) or np.any(pose > half):
            return None
        idx = np.floor((pose + half) / self.cell_size).astype(int)
        idx = np.minimum(idx, np.asarray(self.shape) - 1)  # Eq. 26's min(): the top face
        return tuple(int(i) for i in idx)

    def centre_of(self, idx) -> np.ndarray:
        idx = np.asarray(idx, dtype=float)
        return -np.asarray(self.size) / 2.0 + (idx + 0.5) * self.cell_size

    def contains(self, pose) -> bool:
        return self.index_of(pose) is not None

    def base_attitudes(self, lo: float = -np.pi, hi: float = np.pi) -> np.ndarray:
        """Psi0 samples on [lo, hi]: both ends plus every multiple of base_step strictly inside.

        On the paper's [-20 deg, 20 deg] with 1 deg steps these are the 41 attitudes of Step 4.
        """
        step = self.base_step
        k0 = int(np.floor(lo / step + 1e-9)) + 1
        k1 = int(np.ceil(hi / step - 1e-9)) - 1
        inner = np.arange(k0, k1 + 1) * step
        inner = inner[(inner > lo + 1e-12) & (inner < hi - 1e-12)]
        vals = np.concatenate([[lo], inner, [hi]]) if hi > lo else np.array([lo])
        return vals


def sorted_unique(x) -> np.ndarray:
    """The distinct values of ``x`` (1-D), sorted: ``np.unique``'s answer, without its first call
    importing numpy.ma (11 ms of a run's start)."""
    x = np.sort(np.asarray(x).ravel())
    if len(x) == 0:
        return x
    return x[np.concatenate(([True], x[1:] != x[:-1]))]
