"""Shared helpers for the sim tests: cached paper plan and run, task files and model variants.

Plans and simulations are deterministic, so one paper run serves every test module
(``functools.cache``; the tests treat the results as read-only).
"""
from __future__ import annotations

import functools
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PAPER_MJCF = ROOT / "mjcf" / "ffsm_3dof.xml"
PAPER_TASK = ROOT / "tasks" / "paper_3dof.toml"


@functools.cache
def paper_plan():
    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    return plan(paper_task(), compute_spaces=False)


@functools.cache
def paper_run():
    from sim.physics.execute import simulate

    return simulate(paper_plan())


def task_text(*, limits=None, sim: dict | None = None, planner: str | None = "paper",
              model: Path | None = None, goal=None) -> str:
    """The paper task's TOML with the model as an absolute path and optional changes.

    ``planner="paper"`` pins the path to the paper's (the via point, cut by the PGRS search).
    """
    text = PAPER_TASK.read_text(encoding="utf-8")
    text = re.sub(r'^model = .*$', f'model = "{(model or PAPER_MJCF).as_posix()}"', text, flags=re.M)
    if planner is not None:
        text = f'planner = "{planner}"\n' + text
    if limits is not None:
        text = re.sub(r'^base_attitude_deg = \[-20\.0, 20\.0\].*$',
                      f"base_attitude_deg = [{limits[0]!r}, {limits[1]!r}]", text, flags=re.M)
    if goal is not None:
        text = re.sub(r'^pose = .*$', f"pose = [{goal[0]!r}, {goal[1]!r}, {goal[2]!r}]", text, flags=re.M)
    if sim:
        lines = ["", "[sim]"]
        for k, v in sim.items():
            if isinstance(v, str):
                v = f'"{v}"'
            elif isinstance(v, Path):
                v = f'"{v.as_posix()}"'
            lines.append(f"{k} = {v}")
        text += "\n".join(lines) + "\n"
    return text


def write_task(folder: Path, **kw) -> Path:
    path = Path(folder) / "task.toml"
    path.write_text(task_text(**kw), encoding="utf-8")
    return path


def model_variant(folder: Path, name: str, old: str, new: str) -> Path:
    """A copy of the paper MJCF with one exact substring replaced (it must occur)."""
    text = PAPER_MJCF.read_text(encoding="utf-8")
    assert old in text, old
    path = Path(folder) / name
    path.write_text(text.replace(old, new), encoding="utf-8")
    return path


def perturbed_base_mass(folder: Path, mass: float) -> Path:
    """The paper MJCF with the base mass changed (inertia kept): a model the plan did not assume."""
    return model_variant(folder, f"ffsm_base{mass:g}.xml", 'mass="600" diaginertia="900 900 900"',
                         f'mass="{mass!r}" diaginertia="900 900 900"')


# A spatial task with a short [sweep]: tests/unit/campaign/test_spatial_sweep.py and tests/e2e/test_sweep_ray.py.
SPATIAL_SWEEP_TASK = f"""
name = "s6-sweep"
model = "{ROOT}/mjcf/spatial_6dof.xml"

[start]
joints_deg = [20.0, 40.0, -70.0, 30.0, 25.0, 15.0]

[goal]
position_m = [0.60, 0.32, 2.85]
orientation_rpy_deg = [-59.903, 25.3567, 95.6401]

[limits]
base_rotation_deg = 2.0

[grid]
cells = 24

[sim]
rotation_tol_deg = 0.5
ee_position_tol_m = 0.01

[sweep]
samples = 4
seed = 3
require_pass_rate = 0.99

[sweep.perturb]
mass_rel = [{{body = "upper_arm", uniform = [-0.05, 0.05]}}, {{body = "forearm", uniform = [-0.05, 0.05]}}]
centroid_m = {{body = "forearm", normal_sd = 0.005}}
payload_kg = {{uniform = [1.0, 5.0]}}
start_joints_offset_deg = {{normal_sd = 0.05}}
"""
