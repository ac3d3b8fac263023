"""Two runs of one task into one folder write byte-identical MCAP files (docs/recordings.md): the
attached report leaves out the wall times, which the JSON report keeps."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

import rsplan
import sim

ROOT = Path(__file__).resolve().parents[2]



@pytest.mark.parametrize("task", ["tasks/spatial/spatial_6dof_reach.toml", "tasks/paper_3dof.toml"])
def test_two_runs_write_the_same_mcap_bytes(tmp_path, task):
    t = rsplan.load_task(ROOT / task)
    first = sim.run(t, out=tmp_path)
    mcap = Path(first.files["mcap"])
    once = mcap.read_bytes()
    report_once = json.loads(Path(first.files["json"]).read_text())
    again = sim.run(t, out=tmp_path)
    assert Path(again.files["mcap"]).read_bytes() == once
    assert "timings_s" in report_once and report_once["sim"]["wall_s"] > 0  # the JSON keeps the wall times
