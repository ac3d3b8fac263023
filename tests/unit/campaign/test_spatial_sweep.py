"""``rsplan sweep`` of a spatial task (sim.campaign.spatial): one plan and controller on the nominal
6-DOF model, each sample's physics on its own perturbed model, measured and judged as
``rsplan run`` does, the same bits whatever the worker count, and the worst sample replayed."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

from sim.cli.main import main

ROOT = Path(__file__).resolve().parents[3]
from sim_helpers import SPATIAL_SWEEP_TASK as TASK  # noqa: E402 (shared with tests/e2e/test_sweep_ray.py)


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    folder = tmp_path_factory.mktemp("spatial_sweep")
    task = folder / "s6.toml"
    task.write_text(TASK)
    codes = {w: main(["sweep", str(task), "--out", str(folder / f"w{w}"), "--workers", str(w)]) for w in (1, 2)}
    return folder, codes


def _rows(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_a_spatial_sweep_measures_each_perturbed_sample_and_writes_its_files(swept):
    folder, codes = swept
    assert codes == {1: 0, 2: 0}
    out = folder / "w2"
    s = json.loads((out / "s6-sweep.sweep.json").read_text())
    assert s["kind"] == "spatial" and s["peak_figure"] == "base_rotation_deg_max" and s["passed"] == 4
    rows = _rows(out / "s6-sweep.sweep.jsonl")
    assert [r["sample"] for r in rows] == [0, 1, 2, 3]
    peaks = [r["measured"]["base_rotation_deg_max"] for r in rows]
    assert s["figures"]["base_rotation_deg_max"]["max"] == max(peaks)
    assert s["worst"]["sample"] == peaks.index(max(peaks))
    # each sample's own physics under the nominal controller: the base turns differently from the
    # plan's prediction (a few hundredths of a degree with 1-5 kg of payload), while momentum stays
    # conserved (only the joints are driven) and every sample differs from the others
    for r in rows:
        m = r["measured"]
        assert 1e-3 < m["base_rotation_diff_from_predicted_deg_max"] < 0.5
        assert m["linear_momentum_max"] < 1e-6 and m["angular_momentum_max"] < 1e-6
        assert len(r["values"]["centroid_m.forearm"]) == 3  # x, y, z for a spatial chain
    assert len({r["measured"]["base_rotation_deg_max"] for r in rows}) == 4
    assert (out / "s6-sweep.sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from rerun.chunk import RrdReader

    paths = {c.entity_path for c in RrdReader(str(out / "s6-sweep.sweep.rrd")).stream().to_chunks()}
    assert {"/sweep/base_rotation/limit", "/sweep/base_rotation/predicted", "/sweep/base_rotation/worst",
            "/sweep/base_rotation/samples/3"} <= paths


def test_the_same_seed_gives_the_same_bits_on_one_or_two_workers(swept):
    folder, _ = swept
    for suffix in (".sweep.jsonl", ".sweep.parquet", ".sweep.png", ".worst.toml", ".worst.xml"):
        assert (folder / "w1" / f"s6-sweep{suffix}").read_bytes() == (folder / "w2" / f"s6-sweep{suffix}").read_bytes()


def test_the_worst_sample_replays_alone_bit_for_bit(swept, tmp_path):
    folder, _ = swept
    out = folder / "w2"
    s = json.loads((out / "s6-sweep.sweep.json").read_text())
    worst = next(r for r in _rows(out / "s6-sweep.sweep.jsonl") if r["sample"] == s["worst"]["sample"])
    assert main(["run", str(out / "s6-sweep.worst.toml"), "--out", str(tmp_path), "--no-record"]) == 0
    run = json.loads((tmp_path / "s6-sweep.worst.json").read_text())
    # The run also measures the model's collision pairs (a sweep's samples do not): the rest is the
    # sample's, bit for bit (no step is in contact, so the contacts switched on change nothing).
    clearance = {"min_clearance_m", "clearance_m_by_pair", "contacts"}
    assert set(run["measured"]) - set(worst["measured"]) == clearance and run["measured"]["contacts"]["steps"] == 0
    assert {k: v for k, v in run["measured"].items() if k not in clearance} == worst["measured"]
    assert run["sim"]["perturb"]["payload_kg"] == worst["values"]["payload_kg"]
    assert main(["sweep", str(out / "s6-sweep.worst.toml"), "--out", str(tmp_path / "again")]) == 0
    again = _rows(tmp_path / "again" / "s6-sweep.worst.sweep.jsonl")
    assert again[0]["measured"] == worst["measured"]


def test_a_perturbation_of_an_unknown_body_is_refused_before_planning(tmp_path, capsys):
    task = tmp_path / "bad.toml"
    task.write_text(TASK.replace("[sim]\n", '[sim]\nperturb = {"mass_rel.elbow" = 0.1}\n'))
    assert main(["run", str(task), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "sim.perturb.mass_rel.elbow: no body named 'elbow' in the model" in err.strip().splitlines()[-1]
    assert "planning: spatial CRS" not in err  # refused in the model stage


@pytest.mark.parametrize("old, new, words", [
    ("start_joints_offset_deg = {normal_sd = 0.05}", "start_base_attitude_offset_deg = {normal_sd = 0.05}",
     "sweep.perturb.start_base_attitude_offset_deg: one angle offsets a planar base"),
    ('centroid_m = {body = "forearm", normal_sd = 0.005}', 'centroid_m = {body = "forearm", fixed = [0.01, 0.0]}',
     "fixed: expected 1 or 3 values"),
    ('centroid_m = {body = "forearm"', 'centroid_m = {body = "elbow"', "no body named 'elbow'"),
    ("[sim]\n", f'[sim]\ncontroller_model = "{ROOT}/mjcf/spatial_7dof.xml"\n',
     "sim.controller_model: spatial_7dof.xml: its joint names"),
])
def test_bad_spatial_sweeps_are_one_line_exit_2(tmp_path, capsys, old, new, words):
    task = tmp_path / "bad.toml"
    text = TASK.replace("{{", "{").replace("}}", "}")
    assert old in text
    task.write_text(text.replace(old, new))
    assert main(["sweep", str(task), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert words in err and err.startswith("rsplan: error:"), err
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())
