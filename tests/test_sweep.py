"""rsplan sweep: the [sweep] table (rsplan.sweep_spec) and the batched campaign (sim.sweep)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsplan.errors import TaskError
from rsplan.sweep_spec import check_against_model, draws, parse_sweep
from rsplan.task import parse_task

ROOT = Path(__file__).resolve().parents[1]
PAPER = (ROOT / "tasks" / "paper_3dof.toml").read_text()


def _task(extra: str, origin="t.toml"):
    return parse_task(PAPER + "\n" + extra, origin, ROOT / "tasks")


def _model():
    import mujoco

    return mujoco.MjModel.from_xml_path(str(ROOT / "mjcf" / "ffsm_3dof.xml"))


def test_sweep_table_parses_into_the_task():
    t = _task('[sweep]\nsamples = 8\nseed = 3\nrequire_pass_rate = 0.9\n[sweep.perturb]\n'
              'mass_rel = [{body = "link3", uniform = [-0.05, 0.05]}, {body = "link1", uniform = [-0.01, 0.01]}]\n'
              'payload_kg = {uniform = [0, 2]}\nstart_joints_offset_deg = {normal_sd = 0.1}\n')
    s = t.sweep
    assert (s.samples, s.seed, s.require_pass_rate) == (8, 3, 0.9)
    assert [p.label for p in s.perturb] == ["mass_rel.link3", "mass_rel.link1", "payload_kg", "start_joints_offset_deg"]
    check_against_model(s, _model(), 3)
    d = draws(s, 5, 3)
    assert d["start_joints_offset_deg"].shape == (3,) and -0.05 <= d["mass_rel.link3"][0] <= 0.05
    assert all(np.array_equal(d[k], v) for k, v in draws(s, 5, 3).items())  # the same draws again
    assert not np.array_equal(draws(s, 6, 3)["payload_kg"], d["payload_kg"])
    assert _task("").sweep is None


@pytest.mark.parametrize("extra, key", [
    ("[sweep]\nsamples = 0\n", "sweep.samples"),
    ("[sweep]\nsample = 3\n", "sweep.sample"),
    ("[sweep]\nrequire_pass_rate = 1.5\n", "sweep.require_pass_rate"),
    ("[sweep.perturb]\nmass = {body = 'link1', uniform = [0, 1]}\n", "sweep.perturb.mass"),
    ("[sweep.perturb]\nmass_rel = {body = 'link1', uniform = [0.1, -0.1]}\n", "sweep.perturb.mass_rel.uniform"),
    ("[sweep.perturb]\nmass_rel = {body = 'link1', normal_sd = 0.1, uniform = [0, 1]}\n", "sweep.perturb.mass_rel"),
    ("[sweep.perturb]\nmass_rel = {uniform = [0, 1]}\n", "sweep.perturb.mass_rel.body"),
    ("[sweep.perturb]\npayload_kg = {normal_sd = 0.1}\n", "sweep.perturb.payload_kg"),
    ("[sweep.perturb]\npayload_kg = {body = 'link1', uniform = [0, 1]}\n", "sweep.perturb.payload_kg.body"),
    ("[sweep.perturb]\nmass_rel = [{body = 'link1', uniform = [0, 1]}, {body = 'link1', fixed = 0.1}]\n",
     "sweep.perturb.mass_rel[1]"),
])
def test_bad_sweep_tables_are_one_line_naming_file_and_key(extra, key):
    with pytest.raises(TaskError) as e:
        _task(extra, "bad.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"bad.toml: {key}:"), msg


@pytest.mark.parametrize("perturb, words", [
    ("mass_rel = {body = 'link9', uniform = [0, 0.1]}", "no body named 'link9'"),
    ("mass_rel = {body = 'link2', normal_sd = 0.01}", "can make its mass"),
    ("mass_kg = {body = 'link2', uniform = [-10, 0]}", "can make its mass 0"),
    ("inertia_rel = {body = 'link1', uniform = [-1.5, 0]}", "can make its inertia"),
    ("start_joints_offset_deg = {fixed = [0.1, 0.2]}", "expected 1 or 3 values"),
])
def test_perturbations_the_model_refuses(perturb, words):
    s = _task(f"[sweep.perturb]\n{perturb}\n", "m.toml").sweep
    with pytest.raises(TaskError) as e:
        check_against_model(s, _model(), 3)
    assert words in str(e.value) and str(e.value).startswith("m.toml: sweep.perturb.")
