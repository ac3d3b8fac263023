"""Pass or fail: what the measured run must show, and every failure as a readable line.

A run passes when all of these hold (each is one :class:`Check`):

- the measured base attitude stays inside the allowed deflection ``[limits] base_attitude_deg``
  and inside the practical range of Eq. 20 (which lies inside the allowed deflection), as Eq. 41
  requires along the whole path;
- momentum stays conserved (Eq. 50-52 with zero initial momentum): max |P| <=
  ``[sim] linear_momentum_tol`` (default 1e-6 kg m/s) and max |L| about the centre of mass <=
  ``[sim] angular_momentum_tol`` (default 1e-6 kg m^2/s), over every physics step;
- the end-effector follows the planned path in the centre-of-mass frame: position error <=
  ``[sim] ee_position_tol_m`` (default 1e-3 m) and attitude error <= ``[sim] ee_attitude_tol_deg``
  (default 0.05 deg);
- for a model with limited joints, every joint stays inside its range at every physics step
  (the measured margin to the range ends is >= 0);
- where the model or the task gives joint speed or torque limits (rsplan.planar.toppra: URDF
  ``<limit velocity>`` / ``effort``, MJCF ``actuatorfrcrange``, a motor's ``ctrlrange``,
  ``[timing] joint_speed_deg_s``), each joint's measured |rate| and |torque| over every physics
  step stay within them, whatever the timing law, to LIMIT_TOL (the ``limits`` law drives a
  joint to its limit exactly, and tracking adds a little);
- where the plan declares geom pairs (``plan.collision``), no pair is ever in contact and every
  pair's smallest distance over every physics step is at least the margin
  (sim.physics.clearance.ClearanceRun.checks).

The defaults are those of :class:`rsplan.tasks.planar.SimSpec`. They sit well above what RK4 at 1 ms
achieves on the paper task (|P|, |L| ~ 5e-9, end-effector error ~ 3e-9 m) and far below what a
base that is not free, or a model that differs from the planning model, produces.

:func:`precheck` runs before any simulation: an unrealizable plan gets the verdict
"unrealizable"; a plan whose *predicted* base attitude (the planner's Psi0(t), Eq. 53) already
leaves the limits gets "fail" from the prediction (``rsplan run`` then simulates it all the same,
so that its report also holds the measurement).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rsplan.core.outcome import FAIL, PASS, UNREALIZABLE  # noqa: F401 (the verdict words, importable here)

from sim.physics.measure import Measured

LIMIT_TOL = 0.01  # relative allowance of a measured joint rate or torque over its limit


@dataclass(frozen=True)
class Tolerances:
    """Verdict tolerances, SI units and radians."""

    linear_momentum: float = 1e-6
    angular_momentum: float = 1e-6
    ee_position_m: float = 1e-3
    ee_attitude: float = math.radians(0.05)

    @classmethod
    def from_spec(cls, spec) -> "Tolerances":
        """From a task's :class:`rsplan.tasks.planar.SimSpec`."""
        return cls(linear_momentum=spec.linear_momentum_tol, angular_momentum=spec.angular_momentum_tol,
                   ee_position_m=spec.ee_position_tol_m, ee_attitude=math.radians(spec.ee_attitude_tol_deg))


@dataclass(frozen=True)
class Check:
    """One figure against its limit. ``ok`` is whether it holds; ``failure`` the line when not."""

    figure: str
    value: float
    limit: str
    ok: bool
    failure: str = ""


@dataclass(frozen=True)
class Verdict:
    """status: "pass", "fail" or "unrealizable"; failures: one readable line per failed figure."""

    status: str
    failures: tuple[str, ...]
    checks: tuple[Check, ...] = ()
    simulated: bool = True

    @property
    def passed(self) -> bool:
        return self.status == PASS


def _fmt(x: float) -> str:
    return f"{x:.4g}" if (x != 0 and (abs(x) < 1e-3 or abs(x) >= 1e4)) else f"{x:.4f}"


def _ceiling(figure: str, value: float, limit: float, unit: str) -> Check:
    ok = bool(value <= limit)
    fail = "" if ok else (f"{figure} {_fmt(value)} {unit} exceeds its tolerance {_fmt(limit)} {unit} "
                          f"by {_fmt(value - limit)} {unit} ({value / limit:.3g} times the tolerance)")
    return Check(figure, float(value), f"<= {_fmt(limit)} {unit}", ok, fail)


def _bounds(what: str, lo_val: float, hi_val: float, limits, practical, tol: float = 0.0) -> list[Check]:
    """Base attitude extremes (rad) against the allowed deflection and the practical range, each
    widened by ``tol`` (``[limits] base_attitude_tol_deg``, rad).

    One check per extreme; a failure names the allowed deflection when that is left, else the
    practical range (which lies inside it).
    """
    d = math.degrees
    ranges = [("allowed deflection", limits)] + ([("practical range", practical)] if practical else [])
    ranges = [(name + (f" widened by {d(tol):g} deg" if tol > 0 else ""), (lo - tol, hi + tol)) for name, (lo, hi) in ranges]
    limit = " and ".join(f"inside the {name} [{d(lo):.4f}, {d(hi):.4f}] deg" for name, (lo, hi) in ranges)
    checks = []
    for side, val in (("min", lo_val), ("max", hi_val)):
        fig = f"{what} {side}"
        fail = ""
        for name, (lo, hi) in ranges:
            by = (lo - val) if side == "min" else (val - hi)
            if by > 0:
                fail = (f"{fig} {d(val):.4f} deg leaves the {name} [{d(lo):.4f}, {d(hi):.4f}] deg "
                        f"by {d(by):.4f} deg")
                break
        checks.append(Check(fig, float(d(val)), limit, not fail, fail))
    return checks


def precheck(plan) -> Verdict | None:
    """The verdict that needs no simulation, or None when the plan must be simulated."""
    if not plan.realizable or plan.trajectory is None:
        why = plan.reason + (f": {plan.detail}" if getattr(plan, "detail", "") else "")
        return Verdict(UNREALIZABLE, (f"the task is not realizable: {why}",), simulated=False)
    psi = plan.trajectory.psi0
    checks = _bounds("predicted base attitude", float(psi.min()), float(psi.max()),
                     plan.task.limits, plan.practical, plan.task.base_attitude_tol)
    failures = tuple(c.failure + " (planner's prediction, before simulation)" for c in checks if c.failure)
    if failures:
        return Verdict(FAIL, failures, tuple(checks), simulated=False)
    return None


def judge(plan, measured: Measured, tol: Tolerances | None = None) -> Verdict:
    """Judge a measured run of ``plan`` (see the module docstring)."""
    tol = Tolerances.from_spec(plan.task.sim) if tol is None else tol
    checks = _bounds("measured base attitude", measured.base_attitude_min, measured.base_attitude_max,
                     plan.task.limits, plan.practical, plan.task.base_attitude_tol)
    checks += _final_checks(plan, measured)
    checks += [
        _ceiling("linear momentum max", measured.linear_momentum_max, tol.linear_momentum, "kg m/s"),
        _ceiling("angular momentum max", measured.angular_momentum_max, tol.angular_momentum, "kg m^2/s"),
        _ceiling("end-effector position error max", measured.ee_position_error_max, tol.ee_position_m, "m"),
        _ceiling("end-effector attitude error max", float(np.degrees(measured.ee_attitude_error_max)),
                 float(np.degrees(tol.ee_attitude)), "deg"),
    ]
    if measured.joint_limit_margin_min is not None:
        m = float(np.degrees(measured.joint_limit_margin_min))
        ok = m >= 0.0
        checks.append(Check("joint limit margin min", m, ">= 0 deg (inside every joint range)", ok,
                            "" if ok else f"joint limit margin min {_fmt(m)} deg: a joint went "
                                          f"{_fmt(-m)} deg past the end of its range"))
    checks += _joint_limit_checks(plan, measured)
    if measured.clearance is not None:
        checks += [Check(*c) for c in measured.clearance.checks()]
    failures = tuple(c.failure for c in checks if c.failure)
    return Verdict(FAIL if failures else PASS, failures, tuple(checks))


def _final_checks(plan, measured: Measured) -> list[Check]:
    """A goal base attitude (``[goal] base_attitude_deg``): the measured final attitude within its
    tolerance of it, and the end-effector within the [sim] tolerances of the goal pose at the end."""
    goal = plan.task.goal_base_attitude
    if goal is None or measured.base_attitude_final is None:
        return []
    tol = Tolerances.from_spec(plan.task.sim)
    err = abs(math.degrees(measured.base_attitude_final - goal))
    return [_ceiling("final base attitude error", err, math.degrees(plan.task.goal_base_attitude_tol), "deg"),
            _ceiling("final end-effector position error", measured.ee_position_error_final, tol.ee_position_m, "m"),
            _ceiling("final end-effector attitude error", math.degrees(measured.ee_attitude_error_final),
                     math.degrees(tol.ee_attitude), "deg")]


def _joint_limit_checks(plan, measured: Measured) -> list[Check]:
    """Each joint's measured peak rate and torque against the known limits (see the module docstring)."""
    lim = getattr(plan, "timing_limits", None)
    if lim is None:
        return []
    return joint_limit_checks(plan.kin.chain.joint_names, lim, measured.joint_rate_max, measured.joint_torque_max)


def joint_limit_checks(names, lim, rate_max, torque_max) -> list[Check]:
    """Each joint's measured peak rate (rad/s) and torque (N m) against the limits ``lim``
    (rsplan.timing.toppra.JointLimits), within LIMIT_TOL; planar and spatial runs alike."""
    out = []
    for what, peaks, limits, unit, scale in (("rate", rate_max, lim.speed, "deg/s", math.degrees(1)),
                                            ("torque", torque_max, lim.torque, "N m", 1.0)):
        if peaks is None:
            continue
        for name, v, cap in zip(names, peaks, limits):
            if not (np.isfinite(cap) and cap > 0):
                continue
            v, cap = float(v) * scale, float(cap) * scale
            ok = v <= cap * (1 + LIMIT_TOL)
            fail = "" if ok else (f"joint '{name}' {what} max {_fmt(v)} {unit} exceeds its limit {_fmt(cap)} {unit} "
                                  f"({v / cap:.3g} times the limit)")
            out.append(Check(f"joint '{name}' {what} max", v, f"<= {_fmt(cap)} {unit} (+{LIMIT_TOL:.0%})", ok, fail))
    return out
