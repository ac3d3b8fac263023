"""What could push a free-floating system from outside: the model check of planner and sim.

A free-floating manipulator conserves its momentum (Eq. 50-51), which the whole method rests on
and which the sim checks physically. A model in which something outside the system can act on
it is not one: gravity, fluid forces (density, viscosity, wind), equality constraints,
damping, stiffness, friction loss, armature or a range on the base joints, tendons attached to
the world or running over a base joint. (A world geom that can collide is an obstacle the
planners keep clear of and the run checks for contact, rsplan.planners.collision_stage.)
:func:`check_free_floating` refuses each with one line; ``rsplan plan`` and ``rsplan run`` both
call it, so a model is not planned for that cannot be executed.

Before that, :func:`check_values` refuses a compiled model with a number that is not finite or
beyond :data:`MAX_VALUE` (a NaN damping, an axis of infinities, a link 1e300 m long): MuJoCo
compiles them, and the planner or the simulation would turn them into wrong geometry, overflow
or hundreds of warnings.
"""
from __future__ import annotations

import numpy as np

from rsplan.core.errors import ModelError

MAX_VALUE = 1e10  # |any number of a compiled model|: MuJoCo's own bound of a huge value (mjMAXVAL)
OPTION_FIELDS = ("timestep", "gravity", "wind", "magnetic", "density", "viscosity", "impratio", "tolerance")


def check_values(model, path) -> None:
    """ModelError (one line naming ``path``, the field and the element) at the first number of
    the compiled ``model`` that is not finite or beyond :data:`MAX_VALUE` in magnitude."""
    import mujoco

    fields = [(f"option {k}", np.atleast_1d(np.asarray(getattr(model.opt, k), dtype=float)), None)
              for k in OPTION_FIELDS]
    for name in sorted(dir(model)):
        if name.startswith(("_", "name")):
            continue
        v = getattr(model, name, None)
        if isinstance(v, np.ndarray) and v.dtype.kind == "f" and v.size:
            fields.append((name, v, name.split("_")[0]))
    for name, v, obj in fields:
        bad = ~np.isfinite(v) | (np.abs(np.where(np.isfinite(v), v, 0.0)) > MAX_VALUE)
        if bad.any():
            row = int(np.argwhere(bad)[0][0])
            kind = getattr(mujoco.mjtObj, f"mjOBJ_{(obj or '').upper()}", None) if obj else None
            who = (mujoco.mj_id2name(model, kind, row) if kind is not None and v.ndim >= 1 and row < v.shape[0]
                   else None)
            where = f" of {obj} {who!r}" if who else (f" [{row}]" if obj else "")
            raise ModelError(f"{path}: the model's {name}{where} is {float(v[bad][0]):g}: every number must be "
                             f"finite and within +-{MAX_VALUE:g} (MuJoCo's bound of a huge value)")


def check_free_floating(model, path, base_name: str = "base") -> None:
    """Raise ModelError (one line naming ``path``) when something outside the system can act on
    the compiled ``model`` (see the module docstring); ``base_name`` is the base body."""
    import mujoco

    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, base_name)
    base_joints = range(model.body_jntadr[base], model.body_jntadr[base] + model.body_jntnum[base])
    base_dofs = [d for d in range(model.nv) if int(model.dof_jntid[d]) in base_joints]

    g = np.asarray(model.opt.gravity, dtype=float)
    if np.any(g != 0.0):
        raise ModelError(f"{path}: gravity is {g.tolist()} m/s^2; a free-floating manipulator needs zero "
                       "gravity (<option gravity=\"0 0 0\"/>)")
    if model.opt.density != 0.0 or model.opt.viscosity != 0.0 or np.any(np.asarray(model.opt.wind) != 0.0):
        raise ModelError(f"{path}: fluid forces are on (density {model.opt.density}, viscosity "
                       f"{model.opt.viscosity}, wind {np.asarray(model.opt.wind).tolist()}); they would act on "
                       "the base from outside")
    if model.neq > 0:
        raise ModelError(f"{path}: the model has {model.neq} equality constraint(s) ({_equality_words(model, 0)}); "
                         "none may act on a free-floating system: lock the joints it couples ([robot] "
                         "locked_joints) or remove it")
    for what, arr in (("damping", model.dof_damping), ("armature", model.dof_armature),
                      ("friction loss", model.dof_frictionloss)):
        bad = [d for d in base_dofs if arr[d] != 0.0]
        if bad:
            raise ModelError(f"{path}: the base joint has {what} {float(arr[bad[0]])}; it would act on the "
                           "base from outside")
    for j in base_joints:
        if model.jnt_stiffness[j] != 0.0:
            raise ModelError(f"{path}: the base joint has stiffness {float(model.jnt_stiffness[j])}; "
                           "it would pull the base from outside")
        if model.jnt_limited[j]:
            raise ModelError(f"{path}: the base joint '{mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j)}'"
                           " has a range; a limit would push the base from outside")
    _check_tendons(model, path, base_dofs)
    # A world geom that can collide (a target, a fixture fixed to the world) is an obstacle, not
    # an external force: the planners keep the margin from it (rsplan.planners.collision_stage),
    # and the MuJoCo run arms contacts for the declared pairs alone and fails on any contact.


def _check_tendons(model, path, base_dofs: list[int]):
    """Refuse tendons that reach outside the system: a spatial tendon through a site or a
    wrapping geom on the world body, or a fixed tendon over a base joint. Either can pull the
    base from outside (a spring, damping, a limit or an actuator on it); tendons between the
    robot's own bodies are internal and allowed."""
    import mujoco

    W = mujoco.mjtWrap
    base_joints = {int(model.dof_jntid[d]) for d in base_dofs}
    for t in range(model.ntendon):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_TENDON, t) or f"#{t}"
        for w in range(model.tendon_adr[t], model.tendon_adr[t] + model.tendon_num[t]):
            kind, obj = int(model.wrap_type[w]), int(model.wrap_objid[w])
            if kind == W.mjWRAP_SITE and model.site_bodyid[obj] == 0 or (
                    kind in (W.mjWRAP_SPHERE, W.mjWRAP_CYLINDER) and model.geom_bodyid[obj] == 0):
                raise ModelError(f"{path}: tendon '{name}' is attached to the world; it would pull the base "
                               "from outside")
            if kind == W.mjWRAP_JOINT and obj in base_joints:
                raise ModelError(f"{path}: tendon '{name}' runs over the base joint; it would act on the base "
                               "from outside")


def _equality_words(model, i: int) -> str:
    """The equality ``i`` in words: its type and the joints or bodies it couples."""
    import mujoco

    kind = mujoco.mjtEq(int(model.eq_type[i])).name.removeprefix("mjEQ_").lower()
    objtype = {"joint": mujoco.mjtObj.mjOBJ_JOINT, "tendon": mujoco.mjtObj.mjOBJ_TENDON}.get(kind, mujoco.mjtObj.mjOBJ_BODY)
    names = [mujoco.mj_id2name(model, objtype, int(model.eq_obj1id[i])),
             mujoco.mj_id2name(model, objtype, int(model.eq_obj2id[i])) if model.eq_obj2id[i] >= 0 else None]
    return f"{kind} " + " = ".join(n for n in names if n) if any(names) else kind
