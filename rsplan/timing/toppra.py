"""The timing law ``limits``: each segment as fast as the joints' speed, acceleration and torque
limits allow (time-optimal path parametrization, TOPP-RA: Pham & Pham 2018, the maintained
``toppra`` package), for any chain: the joint path comes from its pipeline
(rsplan.planar.toppra, rsplan.spatial.timing) with the chain's free-floating dynamics.

With zero momentum the system is driftless: a segment's joint path theta(sigma), sigma in
[0, 1] the fraction of the straight end-effector segment covered, does not depend on how fast
it is travelled (Eq. 53-55). It is integrated once in sigma, d theta / d sigma =
J_g^+ (end - start) resolved as the trajectory resolves it, and TOPP-RA
chooses sigma(t), starting and ending at rest like the paper's quintic, under

- |theta_dot_k| <= speed_k and |theta_dd_k| <= accel_k (rad/s, rad/s^2),
- |tau_k| <= TORQUE_SHARE torque_k with tau = M~ theta_dd + c~ the free-floating joint-space
  dynamics (rsplan.planar.dynamics, rsplan.spatial.dynamics) plus what the joints' damping takes:
  the feedforward may use 90% of a joint's torque, the rest is left
  to the feedback that corrects tracking errors (MuJoCo clips a joint's actuator force at its
  ``actuatorfrcrange``; with the plan at 100% of it the clipped feedback let the joints fall
  0.3 deg behind on the light-base arm).

The parametrization is TOPP-RA's piecewise constant path acceleration over its grid
(:class:`SampledProfile`). Because the joint path is fixed, the base attitude along the path
is that of any other timing law (the quintic's, say) to the integrator's tolerance.

Limits come from the model or the task (:func:`joint_limits`): a URDF's ``<limit velocity>``,
MJCF ``actuatorfrcrange`` (which MuJoCo also reads from a URDF's ``<limit effort>``) or the
``ctrlrange`` of a motor acting on the joint times its gear, and ``[timing]
joint_speed_deg_s`` / ``joint_accel_deg_s2`` (one value for every joint, or one per joint),
which take precedence.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from rsplan.core.errors import TaskError

GRID_POINTS = 101  # TOPP-RA grid of one segment
BINDING = 0.98  # a limit binds where the motion uses this share of the segment's largest use
WINDOW_SHARE = 0.05  # the smoothing window of a segment's profile, as a share of TOPP-RA's duration
TORQUE_SHARE = 0.9  # of a joint's torque limit the plan may use: the rest is the feedback's


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits of the timing law: speed (rad/s), accel (rad/s^2), torque (N m); inf
    where there is none. ``sources``: where each kind came from, in words."""

    speed: np.ndarray
    accel: np.ndarray
    torque: np.ndarray
    sources: dict

    def report(self) -> dict:
        def deg(x):
            return [None if not np.isfinite(v) else float(np.degrees(v)) for v in x]

        return {"joint_speed_deg_s": deg(self.speed), "joint_accel_deg_s2": deg(self.accel),
                "joint_torque_nm": [None if not np.isfinite(v) else float(v) for v in self.torque],
                "sources": dict(self.sources)}


def _model_torques(model, joint_names) -> tuple[np.ndarray, str | None]:
    """Torque limits from the compiled model: the joint's actuatorfrcrange, else what the
    actuators on it can give: forcerange times gear, and for a motor (fixed gain, no bias)
    ctrlrange times gain and gear; the smaller where both are limited."""
    import mujoco

    out = np.full(len(joint_names), np.inf)
    kinds = set()
    for k, name in enumerate(joint_names):
        j = model.joint(name).id
        if model.jnt_actfrclimited[j]:
            lo, hi = model.jnt_actfrcrange[j]
            out[k] = float(min(abs(lo), abs(hi)))  # the limit both ways (the plan's bound is symmetric)
            kinds.add("the model's actuatorfrcrange (a URDF's <limit effort>)")
            continue
        for a in range(model.nu):
            if model.actuator_trntype[a] != mujoco.mjtTrn.mjTRN_JOINT or model.actuator_trnid[a, 0] != j:
                continue
            gear = abs(float(model.actuator_gear[a, 0]))
            caps = []
            if model.actuator_forcelimited[a]:  # the actuator's force, before the gear
                caps.append(gear * float(min(np.abs(model.actuator_forcerange[a]))))
                kinds.add("the actuators' forcerange times gear")
            if (model.actuator_ctrllimited[a] and model.actuator_gaintype[a] == mujoco.mjtGain.mjGAIN_FIXED
                    and model.actuator_biastype[a] == mujoco.mjtBias.mjBIAS_NONE):
                # A motor (force = gain ctrl); a servo's ctrl is a position or a speed, not a force.
                caps.append(gear * abs(float(model.actuator_gainprm[a, 0])) * float(min(np.abs(model.actuator_ctrlrange[a]))))
                kinds.add("the actuators' ctrlrange times gain and gear")
            if caps:
                out[k] = min(out[k], min(caps))
    return out, (", ".join(sorted(kinds)) or None)


def _per_joint(value, n: int, key: str, source: str) -> np.ndarray:
    """A [timing] limit in degrees (one value, or one per joint) as (n,) radians."""
    v = np.asarray(value, dtype=float)
    if v.ndim == 1 and len(v) != n:
        raise TaskError(f"{source}: timing.{key}: expected one value or {n} (one per joint), got {len(v)}")
    return np.radians(np.broadcast_to(v, (n,))).copy()


def joint_limits(robot, chain, timing, source: str, *, required: bool = True) -> JointLimits:
    """The joint limits of ``chain`` from the model and the task (see the module docstring); inf
    where none is given. With ``required`` (the ``limits`` law), TaskError with one line when a
    joint has no speed or no acceleration limit from anywhere."""
    n = chain.n
    names = chain.joint_names
    sources = {}
    speed = np.array([robot.joint_speed_limits.get(j, np.inf) for j in names], dtype=float)
    if np.isfinite(speed).any():
        sources["speed"] = "the URDF's <limit velocity>"
    if timing.joint_speed_deg_s is not None:
        speed = _per_joint(timing.joint_speed_deg_s, n, "joint_speed_deg_s", source)
        sources["speed"] = "[timing] joint_speed_deg_s"
    accel = np.full(n, np.inf)
    if timing.joint_accel_deg_s2 is not None:
        accel = _per_joint(timing.joint_accel_deg_s2, n, "joint_accel_deg_s2", source)
        sources["accel"] = "[timing] joint_accel_deg_s2"
    torque, tsrc = _model_torques(robot.model, names)
    if tsrc:
        sources["torque"] = tsrc
    # A torque limit bounds a joint's acceleration through the dynamics; without one, the
    # acceleration needs a limit of its own.
    for what, lacks, key in (("speed", ~np.isfinite(speed), "joint_speed_deg_s"),
                             ("acceleration or torque", ~np.isfinite(accel) & ~np.isfinite(torque),
                              "joint_accel_deg_s2")):
        if required and lacks.any():
            j = names[int(np.argmax(lacks))]
            raise TaskError(f"{source}: timing.law: \"limits\" needs a {what} limit for every joint, and joint "
                            f"'{j}' has none; give [timing] {key}")
    return JointLimits(speed=speed, accel=accel, torque=torque, sources=sources)


class SigmaPath:
    """toppra's geometric-path interface over a joint path theta(sigma), sigma in [0, 1]: a
    subclass gives ``names`` (the joints'), ``dynamics`` (the chain's free-floating joint-space
    dynamics: ``mass_matrix(q)``, ``bias(q, q')``, ``inverse_dynamics(q, qd, qdd)`` and
    ``damping``, (n,) N m s/rad), ``d`` (the end-effector displacement the segment covers, for the
    profile's distance), ``length`` (toppra's path parameter is s = length sigma),
    ``travel_rate()`` and ``__call__(sigma, order)`` (theta and its first two derivatives)."""

    names: tuple = ()
    dynamics: object = None
    length: float = 1.0

    @property
    def dof(self) -> int:
        return len(self.names)

    @property
    def path_interval(self):
        return np.array([0.0, self.length])

    @property
    def waypoints(self):
        return None

    # toppra's interface, in s = L sigma (``__call__`` is in sigma).
    def eval(self, ss):
        return self(np.asarray(ss) / self.length, 0)

    def evald(self, ss):
        return self(np.asarray(ss) / self.length, 1) / self.length

    def evaldd(self, ss):
        return self(np.asarray(ss) / self.length, 2) / self.length ** 2


@dataclass(frozen=True)
class SampledProfile:
    """sigma(t) of one segment (the Profile interface of rsplan.timing.quintic: duration_s, progress,
    progress_rate): TOPP-RA's profile (constant path acceleration between its grid times
    ``knots``) smoothed by a moving average over a window of ``window`` s and slowed by the
    factor ``stretch`` >= 1:

        sigma(t) = (1/w) int_{t'-w}^{t'} sigma_T(tau) d tau,   t' = t / stretch,

    sigma_T being 0 before the start and 1 after the end. TOPP-RA's path acceleration jumps
    where it switches from accelerating to cruising and at both ends, so the joint torque jumps;
    MuJoCo's fixed physics step straddles each jump, and on the light-base arm the joints then
    fell 0.02 deg behind. The average makes the path acceleration continuous and zero at rest
    (the jerk is bounded by the jumps over w); the stretch brings back inside its limits any
    joint the average pushed past one (rates scale by 1 / stretch, accelerations and torques by
    1 / stretch^2) and makes the duration a whole number of physics steps. Exact: sigma is
    evaluated from the closed-form integral of the piecewise-quadratic sigma_T.

    Attributes:
      knots: (g,) TOPP-RA's grid times, s; s: (g,) sigma there; sd: (g,) d sigma / dt there.
      window, stretch: as above. binding: the limit that binds most ("speed", "accel",
        "torque"), its joint, the share of samples using some limit to BINDING or more, and the
        largest use of each limit (1 = at the limit), of the profile as executed.
    """

    knots: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    window: float
    stretch: float = 1.0
    binding: dict = None
    distance: float = 0.0
    travelled: float = 1.0
    coefficients: None = None

    @property
    def duration_s(self) -> float:
        return float((self.knots[-1] + self.window) * self.stretch)

    def _raw(self, t, order: int):
        """sigma_T's integral (order -1), value (0) or rate (1) at times t (TOPP-RA's clock)."""
        k, s, sd = self.knots, self.s, self.sd
        T = k[-1]
        tc = np.clip(t, 0.0, T)
        i = np.clip(np.searchsorted(k, tc, side="right") - 1, 0, len(k) - 2)
        dt = k[i + 1] - k[i]
        u = np.where(dt > 0, (sd[i + 1] - sd[i]) / np.where(dt > 0, dt, 1.0), 0.0)
        tau = tc - k[i]
        if order == 1:
            return np.where((t > 0) & (t < T), sd[i] + u * tau, 0.0)
        if order == 0:
            return np.where(t <= 0, 0.0, np.where(t >= T, 1.0, s[i] + sd[i] * tau + u * tau ** 2 / 2))
        F = self._F[i] + s[i] * tau + sd[i] * tau ** 2 / 2 + u * tau ** 3 / 6
        return np.where(t <= 0, 0.0, F + np.maximum(t - T, 0.0))

    def __post_init__(self):
        # The integral of sigma_T at each knot (for progress), computed once.
        k, s, sd = self.knots, self.s, self.sd
        dt = np.diff(k)
        u = np.where(dt > 0, np.diff(sd) / np.where(dt > 0, dt, 1.0), 0.0)
        pieces = s[:-1] * dt + sd[:-1] * dt ** 2 / 2 + u * dt ** 3 / 6
        object.__setattr__(self, "_F", np.concatenate([[0.0], np.cumsum(pieces)]))

    def progress(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s) / self.stretch
        w = self.window
        return np.clip((self._raw(t, -1) - self._raw(t - w, -1)) / w, 0.0, 1.0)

    def progress_rate(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s) / self.stretch
        w = self.window
        return (self._raw(t, 0) - self._raw(t - w, 0)) / (w * self.stretch)

    def progress_accel(self, t):
        t = np.clip(np.asarray(t, dtype=float), 0.0, self.duration_s) / self.stretch
        w = self.window
        return (self._raw(t, 1) - self._raw(t - w, 1)) / (w * self.stretch ** 2)


def _use(path: SigmaPath, prof: SampledProfile, limits: JointLimits, samples: int = 400) -> dict:
    """How much of each limit the profile uses at ``samples`` times: (k, n) arrays, 1 = at it
    (the torque the dynamics need plus what the joints' damping takes, against TORQUE_SHARE of
    the limit)."""
    t = np.linspace(0.0, prof.duration_s, samples)
    s, sd, sdd = prof.progress(t), prof.progress_rate(t), prof.progress_accel(t)
    qs, qd_s, qdd_s = path(s, 0), path(s, 1), path(s, 2)
    qd = qd_s * sd[:, None]
    qdd = qdd_s * sd[:, None] ** 2 + qd_s * sdd[:, None]
    use = {"speed": np.abs(qd) / limits.speed}
    if np.isfinite(limits.accel).any():
        use["accel"] = np.abs(qdd) / limits.accel
    if np.isfinite(limits.torque).any():
        tau = path.dynamics.inverse_dynamics(qs, qd, qdd)
        damping = np.asarray(path.dynamics.damping, dtype=float)
        if np.any(damping != 0):
            tau = tau + damping * qd
        use["torque"] = np.abs(tau) / (TORQUE_SHARE * limits.torque)
    return use


def _binding(use: dict, names) -> dict:
    """The limit the profile presses hardest (the kind and joint of the largest use), and the
    share of the samples where some limit is used to within BINDING of that."""
    peak = {k: float(v.max()) for k, v in use.items()}
    best = max(peak, key=peak.get)
    per_sample = np.max(np.stack([np.max(v, axis=1) for v in use.values()]), axis=0)
    joint = int(np.argmax(np.max(use[best], axis=0)))
    return {"limit": best, "joint": names[joint], "share_binding": float(np.mean(per_sample >= BINDING * peak[best])),
            "use_max": peak}


def _torque_constraint(path: SigmaPath, tau_max, speed):
    """|tau| <= tau_max as TOPP-RA's canonical linear constraint, held at both ends of every grid
    interval with the interval's constant sigma_dd (toppra's "interpolation" discretization:
    collocation holds it at the start only, and a limit was then exceeded by 20% at the next
    grid point); the constraint a u + b x + c = tau (u = sigma_dd,
    x = sigma_dot^2), all grid points at once: with theta_dot = theta' sigma_dot and
    theta_dd = theta' sigma_dd + theta'' sigma_dot^2, tau = M~ theta' u + (M~ theta'' + c~(theta,
    theta')) x, since c~ is quadratic in the rates and there is no gravity (c = 0). toppra's own
    JointTorqueConstraint calls the inverse dynamics once per grid point. A joint's damping D
    takes D |theta'| sigma_dot, which is not linear in x: the torque left to the dynamics is the
    limit less that at the fastest sigma_dot the speed limits allow at the grid point (a bound)."""
    import toppra.constraint as constraint
    from toppra.constraint.linear_constraint import canlinear_colloc_to_interpolate

    dyn = path.dynamics
    n = path.dof
    damping = np.abs(np.asarray(dyn.damping, dtype=float))

    class _Torque(constraint.JointTorqueConstraint):
        def compute_constraint_params(self, path_, gridpoints):
            q, qs, qss = path_.eval(gridpoints), path_.evald(gridpoints), path_.evaldd(gridpoints)
            M = dyn.mass_matrix(q)
            a = (M @ qs[..., None])[..., 0]
            b = (M @ qss[..., None])[..., 0] + dyn.bias(q, qs)
            F = np.vstack([np.eye(n), -np.eye(n)])
            if np.any(damping != 0):
                with np.errstate(divide="ignore"):
                    sd_max = np.min(np.where(np.abs(qs) > 0, speed / np.abs(qs), np.inf), axis=1)
                left = np.maximum(tau_max - damping * np.abs(qs) * np.minimum(sd_max, 1e12)[:, None], 0.0)
                g = np.concatenate([left, left], axis=1)
                Fk = np.ascontiguousarray(np.broadcast_to(F, (len(gridpoints),) + F.shape))  # per grid point
                return canlinear_colloc_to_interpolate(a, b, np.zeros_like(a), Fk, g, None, None, gridpoints,
                                                       identical=False)
            g = np.concatenate([tau_max, tau_max])
            return canlinear_colloc_to_interpolate(a, b, np.zeros_like(a), F, g, None, None, gridpoints,
                                                   identical=True)

    cons = _Torque(None, np.stack([-tau_max, tau_max], axis=1), np.zeros(n))
    cons.identical = not np.any(damping != 0)  # with damping, the bound varies along the path
    return cons


def limits_profile(path: SigmaPath, limits: JointLimits, quantum_s: float = 0.0) -> SampledProfile:
    """sigma(t) of one segment's joint path, at rest at both ends, as fast as ``limits`` allow;
    with ``quantum_s`` the duration is rounded up to a whole number of it (the physics step, so
    that the rest between segments, where the torque jumps, falls on a step boundary)."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    INTERPOLATION = constraint.DiscretizationType.Interpolation
    ta.setup_logging("CRITICAL")
    cons = [constraint.JointVelocityConstraint(np.stack([-limits.speed, limits.speed], axis=1))]
    if np.isfinite(limits.accel).any():
        acc = np.where(np.isfinite(limits.accel), limits.accel, 1e12)
        cons.append(constraint.JointAccelerationConstraint(np.stack([-acc, acc], axis=1),
                                                           discretization_scheme=INTERPOLATION))
    if np.isfinite(limits.torque).any():
        tau = np.where(np.isfinite(limits.torque), TORQUE_SHARE * limits.torque, 1e12)
        cons.append(_torque_constraint(path, tau, limits.speed))
    for length in (1.0, float(np.clip(path.travel_rate(), 1e-12, 1.0))):
        path.length = length
        grid = np.linspace(0.0, path.length, GRID_POINTS)  # in s = L sigma (_JointPath)
        inst = algo.TOPPRA(cons, path, gridpoints=grid, parametrizer="ParametrizeConstAccel")
        sdd, sd, _ = inst.compute_parameterization(0.0, 0.0)  # toppra 0.6: path acceleration, path velocity
        if sdd is not None and sd is not None and np.all(np.isfinite(sd)):
            break
    if sdd is None or sd is None or not np.all(np.isfinite(sd)):
        raise TaskError("timing.law: no parametrization of a segment meets the joint limits (TOPP-RA found none)")
    sd = np.maximum(np.asarray(sd, float), 0.0)
    dt = 2 * np.diff(grid) / np.maximum(sd[:-1] + sd[1:], 1e-300)
    knots = np.concatenate([[0.0], np.cumsum(dt)])
    prof = SampledProfile(knots=knots, s=grid / path.length, sd=sd / path.length, window=WINDOW_SHARE * knots[-1],
                          distance=float(np.linalg.norm(path.d)))
    use = _use(path, prof, limits)
    over = max([float(use["speed"].max())] + [float(np.sqrt(use[k].max())) for k in ("accel", "torque") if k in use])
    stretch = max(1.0, over)
    if quantum_s > 0:  # the segment ends on the physics step grid
        T = prof.duration_s * stretch
        stretch *= np.ceil(T / quantum_s - 1e-9) * quantum_s / T
    # The stretched profile passes the same path points at 1/stretch of the rates: speed uses
    # scale by 1/stretch, accelerations and torques (no gravity; c~ quadratic in the rates) by
    # 1/stretch^2, so the use is scaled, not evaluated again.
    use = {k: v / (stretch if k == "speed" else stretch ** 2) for k, v in use.items()}
    return dataclasses.replace(prof, stretch=float(stretch), binding=_binding(use, path.names))


def segment_samples(t0: float, duration_s: float, interval_s: float, first: bool) -> np.ndarray:
    """The sample times of a ``limits`` segment from ``t0``, about ``interval_s`` apart with both
    ends (the segment's start only for the ``first``); TaskError, one line, when the limits make
    the path longer than the sample budget allows (rsplan.core.budget)."""
    from rsplan.core import budget

    n = budget.samples_per_segment(t0 + duration_s, interval_s)
    if n > budget.MAX_SAMPLES:
        raise TaskError("timing.law: the joint limits make the path " + budget.over(
            f"at least {t0 + duration_s:.4g} s long: trajectory samples at interval_s = {interval_s:g} s", n,
            budget.MAX_SAMPLES))
    tt = t0 + np.linspace(0.0, duration_s, max(1, int(round(duration_s / interval_s))) + 1)
    return tt if first else tt[1:]
