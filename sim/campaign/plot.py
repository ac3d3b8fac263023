"""The sweep's histogram of peak base attitude, with the limits drawn (``<name>.sweep.png``).

matplotlib (the ``sweep`` extra) through its object API on the Agg canvas: no pyplot, so no
global backend and no figure registry, and nothing of the caller's matplotlib state is used. The
PNG carries no software or time stamp, so the same figures give the same bytes (with the same
matplotlib and fonts). Without matplotlib no PNG is written (:func:`available`).
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

SIZE_IN, DPI = (7.0, 4.2), 100
BAR, LIMIT = "#1f77b4", "#d62728"


def available() -> bool:
    """Whether matplotlib can be imported (the ``sweep`` extra)."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def _bins(v: np.ndarray) -> np.ndarray:
    """Edges of 10 to 60 bins over the data (about sqrt(n)); one bin of width 1e-6 for a single value."""
    lo, hi = float(v.min()), float(v.max())
    if hi - lo < 1e-12:
        return np.array([lo - 5e-7, hi + 5e-7])
    return np.linspace(lo, hi, int(np.clip(round(math.sqrt(len(v))), 10, 60)) + 1)


def histogram_png(path: Path, peaks_deg, limits_deg: tuple, *, title: str, symbol: str = "|Ψ0|") -> None:
    """Write the histogram of ``peaks_deg`` ((N,) peak |Psi0|, or ``symbol``, of each sample, deg; NaN for a
    diverged sample, counted in the title, not drawn) with the magnitudes of the base limits
    ``limits_deg`` (lo, hi) as vertical lines. The axis spans the data; a limit more than three
    times the data's spread beyond the largest peak is named in the legend with its margin but
    left off the axis, so that the bars stay readable."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    v = np.asarray(peaks_deg, float)
    finite = v[np.isfinite(v)]
    fig = Figure(figsize=SIZE_IN, dpi=DPI)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    if len(finite):
        ax.hist(finite, bins=_bins(finite), color=BAR, edgecolor="white", linewidth=0.5, label="samples")
    bottom, top = (float(finite.min()), float(finite.max())) if len(finite) else (0.0, 0.0)
    span = max(top - bottom, 0.05 * top, 1e-3)
    lo, hi = bottom - 0.3 * span, top + 0.3 * span
    for lim in limits_deg:
        mag, word = abs(float(lim)), f"limit {float(lim):+g} deg"
        if mag > top + 3 * span:  # drawn, it would squeeze the bars into a sliver
            ax.plot([], [], color=LIMIT, linestyle=":", label=f"{word}: off the axis, {mag - top:.3g} deg beyond the largest")
            continue
        ax.axvline(mag, color=LIMIT, linestyle="--" if lim < 0 else "-", linewidth=1.5, label=f"{word}: {symbol} = {mag:g}")
        lo, hi = min(lo, mag - 0.1 * span), max(hi, mag + 0.1 * span)
    ax.set_xlim(max(0.0, lo), hi)
    ax.set_xlabel(f"peak {symbol} over the run (deg)")
    ax.set_ylabel("samples")
    lost = int(len(v) - len(finite))
    ax.set_title(title + (f" ({lost} diverged, not drawn)" if lost else ""), fontsize=10)
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, alpha=0.3)
    fig.subplots_adjust(left=0.09, right=0.98, bottom=0.12, top=0.92)  # fixed: tight_layout draws twice
    fig.savefig(str(path), format="png", metadata={"Software": None})
