"""The suite's collision tasks run as a user runs them, in MuJoCo with contacts on for the
declared pairs: the planned clearance is what the run measures, no step is in contact, and a
spatial reach through the bus is refused naming the pair. The paper task needs no checking."""
from __future__ import annotations

import json

import pytest

from rs_helpers import ROOT
from sim.cli.main import main


def _run(task: str, out, *more) -> dict:
    code = main(["run", str(ROOT / "tasks" / task), "--out", str(out), "--no-record", *more])
    reports = [p for p in out.glob("*.json")]
    assert len(reports) == 1
    return code, json.loads(reports[0].read_text())


@pytest.mark.parametrize("task, pair", [("paper_3dof_antenna.toml", "antenna / link2_geom"),
                                        ("paper_3dof_coplanar.toml", "link1_geom / link3_geom")])
def test_a_path_routed_around_a_collision_keeps_its_clearance_in_mujoco(task, pair, tmp_path):
    code, r = _run(task, tmp_path)
    assert code == 0 and r["verdict"] == "pass", r["failures"]
    c, m = r["collision"], r["measured"]
    assert c["needed"] and c["cells_removed"] > 1000 and c["path"]["certified"]
    assert c["path"]["pair"] == pair and c["path"]["min_clearance_m"] > 0.1
    assert m["min_clearance_m"]["pair"] == pair
    assert abs(m["min_clearance_m"]["value"] - c["path"]["min_clearance_m"]) < 1e-5  # planned = measured
    assert m["contacts"]["steps"] == 0 and r["sim"]["collision"]["pairs"]


def test_the_paper_task_needs_no_checking(tmp_path):
    code, r = _run("paper_3dof.toml", tmp_path)
    assert code == 0
    c = r["collision"]
    assert c["needed"] is False and c["pairs_checked"] == [] and len(c["pairs_ruled_out"]) == 3
    assert "min_clearance_m" not in r["measured"] and "collision" not in r["sim"]


def test_a_spatial_reach_through_the_bus_is_refused_naming_the_pair(tmp_path, capsys):
    code, r = _run("spatial/spatial_6dof_through_bus.toml", tmp_path)
    assert code == 3 and r["reason"] == "no collision-free path found" and r["reason_kind"] == "search"
    assert "base_box / upper_arm/geom0" in r["detail"] and r["collision"]["path"]["min_clearance_m"] < 0
    assert "base_box / upper_arm/geom0" in capsys.readouterr().out
