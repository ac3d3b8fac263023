"""DOP853: the explicit Runge-Kutta method of order 8 with its error estimators of orders 5 and 3
and its 7th-order dense output (Hairer, Norsett & Wanner, Solving Ordinary Differential
Equations I, Sec. II.10), with terminal events located by Brent's method on the dense output.

Every exact integration of the planners (the joint trajectory of Eq. 53-55, the re-timed paths,
the spatial segments and the hold planner's check) runs through :func:`solve_ivp`. It is
SciPy's ``solve_ivp(method="DOP853", dense_output=True, events=...)`` transcribed step for
step (scipy/integrate/_ivp/rk.py, common.py, ivp.py and scipy.optimize's brentq, BSD-3-Clause),
so it takes the same steps and returns the same numbers (tests/unit/core/test_ode.py compares
the two), without importing scipy.integrate: that import pulls scipy.optimize, scipy.sparse and
scipy.special with it, 0.4 s of a run that plans and simulates in about a second.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from rsplan.core import dop853_coefficients as dop

SAFETY = 0.9  # the step-size controller of rk.py
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
EPS = np.finfo(float).eps
ERROR_EXPONENT = -1.0 / (7 + 1)  # the error estimator's order is 7

_N = dop.N_STAGES
_A, _B, _C = dop.A[:_N, :_N], dop.B, dop.C[:_N]
_A_EXTRA, _C_EXTRA = dop.A[_N + 1:], dop.C[_N + 1:]


def _rms(x) -> float:
    return float(np.linalg.norm(x) / x.size ** 0.5)


class DenseStep:
    """The 7th-order interpolant of one step, t_old -> t (SciPy's Dop853DenseOutput)."""

    def __init__(self, t_old: float, t: float, y_old: np.ndarray, F: np.ndarray):
        self.t_old, self.t, self.h, self.y_old, self.F = t_old, t, t - t_old, y_old, F

    def __call__(self, t):
        t = np.asarray(t)
        x = (t - self.t_old) / self.h
        if t.ndim == 0:
            y = np.zeros_like(self.y_old)
        else:
            x = x[:, None]
            y = np.zeros((len(x), len(self.y_old)), dtype=self.y_old.dtype)
        for i, f in enumerate(reversed(self.F)):
            y += f
            if i % 2 == 0:
                y *= x
            else:
                y *= 1 - x
        y += self.y_old
        return y.T


class ConstantStep:
    """The interpolant of a step of zero length (an empty interval): the state itself."""

    def __init__(self, t_old: float, t: float, y: np.ndarray):
        self.t_old, self.t, self.value = t_old, t, y

    def __call__(self, t):
        t = np.asarray(t)
        if t.ndim == 0:
            return self.value
        out = np.empty((self.value.shape[0], t.shape[0]), dtype=self.value.dtype)
        out[:] = self.value[:, None]
        return out


class DenseSolution:
    """The solution over the whole interval: the step interpolants, each chosen by time (at a
    step boundary the earlier step's, as SciPy's OdeSolution). Called with a scalar t: (n,);
    with an array (k,): (n, k)."""

    def __init__(self, ts, steps: list):
        self.ts, self.steps = np.asarray(ts, dtype=float), steps
        self.ascending = bool(self.ts[-1] >= self.ts[0])
        self.ts_sorted = self.ts if self.ascending else self.ts[::-1]
        self.side = "left" if self.ascending else "right"

    def __call__(self, t):
        t = np.asarray(t)
        n = len(self.steps)
        if t.ndim == 0:
            seg = min(max(int(np.searchsorted(self.ts_sorted, t, side=self.side)) - 1, 0), n - 1)
            return self.steps[seg if self.ascending else n - 1 - seg](t)
        order = np.argsort(t)
        reverse = np.empty_like(order)
        reverse[order] = np.arange(order.shape[0])
        t_sorted = t[order]
        segs = np.clip(np.searchsorted(self.ts_sorted, t_sorted, side=self.side) - 1, 0, n - 1)
        if not self.ascending:
            segs = n - 1 - segs
        ys, start = [], 0
        bounds = np.flatnonzero(np.diff(segs)) + 1
        for end in [*bounds.tolist(), len(segs)]:
            ys.append(self.steps[int(segs[start])](t_sorted[start:end]))
            start = end
        return np.hstack(ys)[:, reverse]


@dataclass
class Result:
    """What :func:`solve_ivp` returns (the fields of SciPy's OdeResult that rsplan reads).

    status: 0 the end was reached, 1 a terminal event stopped it, -1 the step size fell below
    what the time's precision allows (``message`` says so)."""

    t: np.ndarray
    y: np.ndarray  # (n, steps + 1)
    sol: DenseSolution | None
    t_events: list | None
    status: int
    message: str
    nfev: int = 0
    y_events: list | None = field(default=None)

    @property
    def success(self) -> bool:
        return self.status >= 0


def brentq(f, xa: float, xb: float, xtol: float, rtol: float, maxiter: int = 100) -> float:
    """A root of f in [xa, xb] where f changes sign (scipy.optimize.brentq, its C code)."""
    xpre, xcur = float(xa), float(xb)
    xblk = fblk = spre = scur = 0.0
    fpre, fcur = float(f(xpre)), float(f(xcur))
    if fpre == 0:
        return xpre
    if fcur == 0:
        return xcur
    for _ in range(maxiter):
        if fpre != 0 and fcur != 0 and (np.signbit(fpre) != np.signbit(fcur)):
            xblk, fblk = xpre, fpre
            spre = scur = xcur - xpre
        if abs(fblk) < abs(fcur):
            xpre, xcur, xblk = xcur, xblk, xcur
            fpre, fcur, fblk = fcur, fblk, fcur
        delta = (xtol + rtol * abs(xcur)) / 2
        sbis = (xblk - xcur) / 2
        if fcur == 0 or abs(sbis) < delta:
            return xcur
        if abs(spre) > delta and abs(fcur) < abs(fpre):
            if xpre == xblk:  # interpolate
                stry = -fcur * (xcur - xpre) / (fcur - fpre)
            else:  # extrapolate
                dpre = (fpre - fcur) / (xpre - xcur)
                dblk = (fblk - fcur) / (xblk - xcur)
                stry = -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            if 2 * abs(stry) < min(abs(spre), 3 * abs(sbis) - delta):
                spre, scur = scur, stry  # a good short step
            else:
                spre = scur = sbis  # bisect
        else:
            spre = scur = sbis
        xpre, fpre = xcur, fcur
        xcur += scur if abs(scur) > delta else (delta if sbis > 0 else -delta)
        fcur = float(f(xcur))
    return xcur


class _Stepper:
    """The DOP853 stepper of one integration (SciPy's RungeKutta + DOP853 classes)."""

    def __init__(self, fun, t0: float, y0: np.ndarray, t_bound: float, rtol: float, atol: float):
        self.dtype = complex if np.iscomplexobj(y0) else float
        self.fun_raw, self.nfev = fun, 0
        self.t, self.y, self.t_bound = float(t0), np.asarray(y0, dtype=self.dtype), float(t_bound)
        self.direction = float(np.sign(t_bound - t0)) if t_bound != t0 else 1.0
        self.n = self.y.size
        self.rtol, self.atol = float(max(rtol, 100 * EPS)), float(atol)
        self.t_old = self.y_old = self.h_previous = None
        self.status = "running"
        self.f = self.fun(self.t, self.y)
        self.h_abs = self._initial_step()
        self.K_extended = np.empty((dop.N_STAGES_EXTENDED, self.n), dtype=self.dtype)
        self.K = self.K_extended[:_N + 1]

    def fun(self, t, y) -> np.ndarray:
        self.nfev += 1
        return np.asarray(self.fun_raw(t, y), dtype=self.dtype)

    def _initial_step(self) -> float:
        """common.select_initial_step for the error estimator's order 7."""
        if self.y.size == 0:
            return np.inf
        length = abs(self.t_bound - self.t)
        if length == 0.0:
            return 0.0
        scale = self.atol + np.abs(self.y) * self.rtol
        d0, d1 = _rms(self.y / scale), _rms(self.f / scale)
        h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
        h0 = min(h0, length)
        f1 = self.fun(self.t + h0 * self.direction, self.y + h0 * self.direction * self.f)
        d2 = _rms((f1 - self.f) / scale) / h0
        h1 = max(1e-6, h0 * 1e-3) if d1 <= 1e-15 and d2 <= 1e-15 else (0.01 / max(d1, d2)) ** (1 / 8)
        return min(100 * h0, h1, length, np.inf)

    def _rk_step(self, t, y, h):
        K = self.K
        K[0] = self.f
        for s, (a, c) in enumerate(zip(_A[1:], _C[1:]), start=1):
            K[s] = self.fun(t + c * h, y + np.dot(K[:s].T, a[:s]) * h)
        y_new = y + h * np.dot(K[:-1].T, _B)
        f_new = self.fun(t + h, y_new)
        K[-1] = f_new
        return y_new, f_new

    def _error_norm(self, h, scale) -> float:
        err5 = np.dot(self.K.T, dop.E5) / scale
        err3 = np.dot(self.K.T, dop.E3) / scale
        e5, e3 = np.linalg.norm(err5) ** 2, np.linalg.norm(err3) ** 2
        if e5 == 0 and e3 == 0:
            return 0.0
        return float(np.abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * len(scale)))

    def step(self) -> str | None:
        """One accepted step (or 'finished' at once when there is nothing to integrate)."""
        if self.n == 0 or self.t == self.t_bound:
            self.t_old, self.t, self.status = self.t, self.t_bound, "finished"
            return None
        t, y = self.t, self.y
        min_step = 10 * np.abs(np.nextafter(t, self.direction * np.inf) - t)
        h_abs = min(self.h_abs, np.inf)
        if h_abs < min_step:
            h_abs = min_step
        rejected = False
        while True:
            if h_abs < min_step:
                self.status = "failed"
                return "Required step size is less than spacing between numbers."
            h = h_abs * self.direction
            t_new = t + h
            if self.direction * (t_new - self.t_bound) > 0:
                t_new = self.t_bound
            h = t_new - t
            h_abs = np.abs(h)
            y_new, f_new = self._rk_step(t, y, h)
            scale = self.atol + np.maximum(np.abs(y), np.abs(y_new)) * self.rtol
            err = self._error_norm(h, scale)
            if err < 1:
                factor = MAX_FACTOR if err == 0 else min(MAX_FACTOR, SAFETY * err ** ERROR_EXPONENT)
                h_abs *= min(1, factor) if rejected else factor
                break
            h_abs *= max(MIN_FACTOR, SAFETY * err ** ERROR_EXPONENT)
            rejected = True
        self.h_previous, self.y_old, self.t_old = h, y, t
        self.t, self.y, self.h_abs, self.f = t_new, y_new, h_abs, f_new
        if self.direction * (self.t - self.t_bound) >= 0:
            self.status = "finished"
        return None

    def dense(self) -> DenseStep | ConstantStep:
        if self.n == 0 or self.t == self.t_old:
            return ConstantStep(self.t_old, self.t, self.y)
        K, h = self.K_extended, self.h_previous
        for s, (a, c) in enumerate(zip(_A_EXTRA, _C_EXTRA), start=_N + 1):
            K[s] = self.fun(self.t_old + c * h, self.y_old + np.dot(K[:s].T, a[:s]) * h)
        F = np.empty((dop.INTERPOLATOR_POWER, self.n), dtype=self.dtype)
        f_old, dy = K[0], self.y - self.y_old
        F[0] = dy
        F[1] = h * f_old - dy
        F[2] = 2 * dy - h * (self.f + f_old)
        F[3:] = h * np.dot(dop.D, K)
        return DenseStep(self.t_old, self.t, self.y_old, F)


def _event_roots(events, dense: DenseStep, active, t_old: float, t: float):
    """(event indices, roots) of the active events in the step, in time order up to the first
    terminal one (every event here is terminal: it stops at its first zero)."""
    roots = np.asarray([brentq(lambda tt, e=events[i]: e(tt, dense(tt)), t_old, t, xtol=4 * EPS, rtol=4 * EPS)
                        for i in active])
    order = np.argsort(roots) if t > t_old else np.argsort(-roots)
    return active[order][:1], roots[order][:1]


def solve_ivp(fun, t_span, y0, method: str = "DOP853", *, rtol: float = 1e-3, atol: float = 1e-6,
              dense_output: bool = True, events=None) -> Result:
    """Integrate y' = fun(t, y) over ``t_span`` from ``y0`` with DOP853 (the only ``method``).

    ``events``: functions g(t, y) that stop the integration where they cross zero, each with the
    attributes SciPy reads: ``terminal`` (True: every event here is terminal) and ``direction``
    (crossings counted: > 0 upward, < 0 downward, 0 either). ``t_events[i]`` holds event i's time
    (at most one, the first). The dense solution ``sol`` is always built.
    """
    if method != "DOP853":
        raise ValueError(f"unknown method {method!r}: rsplan.core.ode integrates with DOP853 only")
    if any(getattr(e, "terminal", False) is not True for e in events or ()):
        raise ValueError("rsplan.core.ode: every event must be terminal (event.terminal = True)")
    t0, tf = map(float, t_span)
    y0 = np.asarray(y0)
    solver = _Stepper(fun, t0, y0, tf, rtol, atol)
    direction = np.array([float(getattr(e, "direction", 0.0)) for e in events or ()])
    g = [e(t0, y0) for e in events or ()]
    t_events = [[] for _ in events] if events else None
    y_events = [[] for _ in events] if events else None
    ts, ys, steps, status, message = [t0], [solver.y], [], None, None
    while status is None:
        message = solver.step()
        if solver.status == "finished":
            status = 0
        elif solver.status == "failed":
            status = -1
            break
        t, y = solver.t, solver.y
        dense = solver.dense()
        steps.append(dense)
        if events:
            g_new = [e(t, y) for e in events]
            ga, gb = np.asarray(g), np.asarray(g_new)
            up, down = (ga <= 0) & (gb >= 0), (ga >= 0) & (gb <= 0)
            active = np.nonzero(up & (direction > 0) | down & (direction < 0) | (up | down) & (direction == 0))[0]
            if active.size:
                idx, roots = _event_roots(events, dense, active, solver.t_old, t)
                for e, te in zip(idx, roots):
                    t_events[e].append(te)
                    y_events[e].append(dense(te))
                status, t = 1, float(roots[-1])
                y = dense(t)
            g = g_new
        if len(ts) > 1 and ts[-1] == t:
            steps.pop()
        else:
            ts.append(t)
            ys.append(y)
    messages = {0: "The solver successfully reached the end of the integration interval.",
                1: "A termination event occurred."}
    sol = DenseSolution(ts, steps) if steps else None
    te = [np.asarray(x) for x in t_events] if t_events is not None else None
    return Result(t=np.array(ts), y=np.vstack(ys).T, sol=sol, t_events=te, status=status,
                  message=messages.get(status, message), nfev=solver.nfev, y_events=y_events)
