"""rsplan sweep: the [sweep] table (rsplan.tasks.sweep) and the batched campaign (sim.campaign.sweep)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from rsplan.core.errors import TaskError
from rsplan.tasks.sweep import check_against_model, draws
from rsplan.tasks.planar import parse_task

ROOT = Path(__file__).resolve().parents[3]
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


# --- the campaign (sim.campaign.sweep): short paper task, 8 samples -------------------------------------------

SWEEP = ('\n[sweep]\nsamples = 8\nseed = 11\nrequire_pass_rate = {rate}\n[sweep.perturb]\n'
         'mass_rel = [{{body = "link2", uniform = [-0.05, 0.05]}}, {{body = "link3", uniform = [-0.05, 0.05]}}]\n'
         'centroid_m = {{body = "link3", normal_sd = 0.001}}\npayload_kg = {{uniform = [0, 0.05]}}\n'
         'start_joints_offset_deg = {{normal_sd = 0.001}}\nstart_base_attitude_offset_deg = {{uniform = [-0.01, 0.01]}}\n'
         '[sim]\nee_position_tol_m = 0.05\nee_attitude_tol_deg = 2.0\n')


def _short(tmp_path, rate=0.5, name="short.toml", sweep=SWEEP):
    text = PAPER.replace("segment_duration_s = 20.0", "segment_duration_s = 1.0").replace(
        'model = "../mjcf/', f'model = "{ROOT}/mjcf/')
    path = tmp_path / name
    path.write_text(text + (sweep.format(rate=rate) if "{rate}" in sweep else sweep))
    return path


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import run_sweep

    tmp = tmp_path_factory.mktemp("sweep")
    task = load_task(_short(tmp))
    return tmp, task, {w: run_sweep(task, tmp / f"w{w}", workers=w) for w in (1, 2)}


def _lines(path):
    import json

    return [json.loads(x) for x in open(path, encoding="utf-8")]


def test_same_seed_same_figures_whatever_the_worker_count(runs):
    tmp, task, reports = runs
    one, two = (_lines(tmp / f"w{w}" / "paper-3dof.sweep.jsonl") for w in (1, 2))
    assert [s["measured"] for s in one] == [s["measured"] for s in two]  # bit for bit, through JSON's repr
    assert reports[1]["figures"] == reports[2]["figures"]
    assert len({json_key(s["values"]) for s in one}) == 8  # eight different samples
    assert len({s["measured"]["base_attitude_deg"]["max"] for s in one}) == 8


def json_key(values):
    return tuple(sorted((k, tuple(v)) for k, v in values.items()))


def test_summary_and_files(runs):
    tmp, task, reports = runs
    r = reports[2]
    assert r["samples"] == 8 and 0 <= r["passed"] <= 8 and r["pass_rate"] == r["passed"] / 8
    lo, hi = r["pass_rate_wilson95"]
    assert lo <= r["pass_rate"] <= hi
    peak = r["figures"]["peak_base_attitude_deg"]
    assert peak["p50"] <= peak["p95"] <= peak["p99"] <= peak["max"]
    import pyarrow.parquet as pq

    table = pq.read_table(tmp / "w2" / "paper-3dof.sweep.parquet")
    assert table.num_rows == 8 and "mass_rel.link3" in table.column_names and "centroid_m.link3[1]" in table.column_names
    assert max(table.column("peak_base_attitude_deg").to_pylist()) == peak["max"]
    assert not list((tmp / "w2").glob(".*"))  # no temporaries left


def test_worst_sample_replays_alone_with_the_same_figures(runs, tmp_path):
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import run_sweep

    tmp, task, reports = runs
    worst = reports[1]["worst"]["sample"]
    again = run_sweep(load_task(tmp / "w1" / "paper-3dof.worst.toml"), tmp_path, workers=1)
    one = _lines(tmp / "w1" / "paper-3dof.sweep.jsonl")[worst]
    replay = _lines(tmp_path / "paper-3dof.worst.sweep.jsonl")[0]
    assert replay["measured"] == one["measured"] and replay["values"] == one["values"]
    assert again["samples"] == 1
    assert (tmp / "w1" / "paper-3dof.worst.xml").read_text().startswith("<mujoco")


def test_rsplan_run_of_the_worst_file_gives_the_sweep_figures_bit_for_bit(runs, tmp_path):
    """The worst task's [sim] (controller on the nominal model, physics on the nominal model edited
    by the sample's draws, the sample's start offsets): `rsplan run` of it is the sweep's sample."""
    import json
    import tomllib

    from sim.cli.main import main

    tmp, task, reports = runs
    worst = reports[1]["worst"]["sample"]
    path = tmp / "w1" / "paper-3dof.worst.toml"
    sim = tomllib.loads(path.read_text())["sim"]
    assert sim["controller_model"] == str(task.model_path) and "model" not in sim
    assert sim["perturb"]["payload_kg"] and len(sim["start_joints_offset_deg"]) == 3
    code = main(["run", str(path), "--out", str(tmp_path), "--no-record"])
    report = json.loads((tmp_path / "paper-3dof.worst.json").read_text())
    one = _lines(tmp / "w1" / "paper-3dof.sweep.jsonl")[worst]
    assert report["measured"] == one["measured"]  # bit for bit, through JSON's repr
    assert code == (0 if one["passed"] else 1) and report["sim"]["controller"]["model"] == str(task.model_path)


@pytest.mark.parametrize("sim, key", [
    ("start_joints_offset_deg = [0.1, 0.2]", "sim.start_joints_offset_deg"),
    ("start_joints_offset_deg = [0.1, 0.2, nan]", "sim.start_joints_offset_deg"),
    ("start_base_attitude_offset_deg = inf", "sim.start_base_attitude_offset_deg"),
    ("start_base_attitude_offset_deg = [0.1]", "sim.start_base_attitude_offset_deg"),
    ("controller_model = 'nope.xml'", "sim.controller_model"),
    ("perturb = {mass = [0.1]}", "sim.perturb.mass"),
    ("perturb = {'mass_rel' = [0.1]}", "sim.perturb.mass_rel"),
    ("perturb = {'centroid_m.link3' = [0.1]}", "sim.perturb.centroid_m.link3"),
    ("perturb = {payload_kg = -1.0}", "sim.perturb.payload_kg"),
    ("perturb = {start_joints_offset_deg = [0, 0, 0]}", "sim.perturb.start_joints_offset_deg"),
])
def test_bad_sim_replay_keys_are_one_line_naming_the_key(sim, key):
    with pytest.raises(TaskError) as e:
        _task(f"[sim]\n{sim}\n", "bad.toml")
    msg = str(e.value)
    assert "\n" not in msg and msg.startswith(f"bad.toml: {key}:"), msg


def test_an_unperturbed_sample_is_rsplan_run(runs):
    """The sweep's own stepping and measuring against sim.physics.execute.simulate: bit for bit."""
    import dataclasses

    from rsplan.planners.planar import plan
    from sim.physics.execute import simulate
    from sim.physics.measure import measure
    from sim.campaign.batch import Campaign

    _, task, _ = runs
    p = plan(task)
    o = Campaign(p, dataclasses.replace(task.sweep, perturb=()), 1).run([0])[0]
    assert o.figures == measure(simulate(p)).report()


def test_payload_merge_keeps_the_system_mass_and_centre(runs):
    import mujoco

    from rsplan.planners.planar import plan
    from sim.campaign.batch import Campaign, perturbed_model

    _, task, _ = runs
    c = Campaign(plan(task), task.sweep, 1)
    base = c.plant.model
    m = perturbed_model(c.plant, dataclasses_replace_payload(task.sweep), {"payload_kg": np.array([2.0])})
    assert m.body_subtreemass[1] == pytest.approx(base.body_subtreemass[1] + 2.0)
    d0, d1 = mujoco.MjData(base), mujoco.MjData(m)
    for mm, dd in ((base, d0), (m, d1)):
        mujoco.mj_kinematics(mm, dd)
        mujoco.mj_comPos(mm, dd)
    expect = (base.body_subtreemass[1] * d0.subtree_com[1] + 2.0 * d0.site_xpos[c.plant.site]) / m.body_subtreemass[1]
    assert np.allclose(d1.subtree_com[1], expect, atol=1e-12)


def dataclasses_replace_payload(spec):
    import dataclasses

    return dataclasses.replace(spec, perturb=tuple(p for p in spec.perturb if p.key == "payload_kg"))


@pytest.mark.parametrize("rate, code", [(0.0, 0), (1.0, 1)])
def test_exit_code_from_require_pass_rate(tmp_path, rate, code, capsys):
    from sim.cli.main import main

    sweep = SWEEP.replace("samples = 8", "samples = 2").replace("ee_position_tol_m = 0.05", "ee_position_tol_m = 1e-9")
    assert main(["sweep", str(_short(tmp_path, rate, sweep=sweep)), "--out", str(tmp_path / "o")]) == code
    out = capsys.readouterr().out
    assert "verdict: " + ("PASS" if code == 0 else "FAIL") in out
    if code == 1:  # a failed sweep names the figure that failed, its value and limit, and the replay command
        assert "failed: 2 samples; the worst, sample" in out and "end-effector position error max" in out
        assert "exceeds its tolerance 1e-09 m" in out
        assert f"replay the worst: rsplan run {tmp_path / 'o'}" in out and ".worst.toml" in out


@pytest.mark.parametrize("sweep, args, words", [
    ("\n[sweep.perturb]\nmass_rel = {body = 'nope', uniform = [0, 0.1]}\n", [], "no body named 'nope'"),
    ("\n[sweep]\nsamples = 0\n", [], "sweep.samples"),
    ("\n[sweep]\nsamples = 2\n", ["--samples", "0"], "--samples"),
    ("\n[sweep.perturb]\nmass_kg = {body = 'link1', normal_sd = 1}\n", [], "refused, not clipped"),
    ("", [], "has no [sweep] table: nothing is perturbed, so all 100 samples would be the same run"),
    ("\n[sweep]\nsamples = 2\n", ["--workers", "1000", "--unperturbed"], "--workers: 1000 is over the budget of"),
    ("\n[sweep]\nsamples = 3\n", [], "has no [sweep.perturb] keys: nothing is perturbed, so all 3 samples"),
])
def test_bad_input_is_one_line_exit_2_and_no_files(tmp_path, capsys, sweep, args, words):
    from sim.cli.main import main

    out = tmp_path / "o"
    assert main(["sweep", str(_short(tmp_path, sweep=sweep)), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsplan: error: ") and words in err[0], err
    assert not out.exists()  # nothing new: not even the folder


def test_a_second_command_writing_the_same_sweep_is_refused(tmp_path, capsys):
    """While one sweep writes its files into a folder, another of the same task there is one line and
    exit 2, and leaves the first one's files alone."""
    from sim.cli.main import main
    from sim.recording.files import WriterLock

    out = tmp_path / "o"
    lock = WriterLock(out, "paper-3dof.sweep", "sweep").acquire()  # as a running sweep holds it
    try:
        assert main(["sweep", str(_short(tmp_path)), "--out", str(out)]) == 2
    finally:
        lock.release()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "another rsplan command (pid" in err[0] and "is writing paper-3dof.sweep's files" in err[0]
    assert not out.exists()


def test_an_unperturbed_sweep_runs_when_asked_for(tmp_path, capsys):
    from sim.cli.main import main

    out = tmp_path / "o"
    assert main(["sweep", str(_short(tmp_path, sweep="\n[sweep]\nsamples = 2\n")), "--out", str(out),
                 "--unperturbed"]) == 0
    assert "2/2 samples pass" in capsys.readouterr().out


# --- the histogram (sim.campaign.plot) and the Rerun overlay (sim.campaign.rrd) ---------------------------

def test_histogram_png_is_written_with_the_set_and_is_deterministic(runs, tmp_path):
    from sim.campaign.plot import histogram_png

    tmp, _, reports = runs
    one, two = ((tmp / f"w{w}" / "paper-3dof.sweep.png").read_bytes() for w in (1, 2))
    assert one.startswith(b"\x89PNG") and one == two  # the same figures, the same bytes
    assert reports[1]["files"][".sweep.png"].endswith("paper-3dof.sweep.png")
    peaks = np.array([2.0, 2.1, 2.15, np.nan])
    histogram_png(tmp_path / "a.png", peaks, (-2.2, 20.0), title="t")
    histogram_png(tmp_path / "b.png", peaks, (-2.2, 20.0), title="t")
    histogram_png(tmp_path / "c.png", peaks, (-2.0, 20.0), title="t")
    a = (tmp_path / "a.png").read_bytes()
    assert a == (tmp_path / "b.png").read_bytes() and a != (tmp_path / "c.png").read_bytes()  # the limit is drawn


def _rrd_series(path):
    from rerun.chunk import RrdReader

    out: dict[str, list] = {}
    for c in RrdReader(str(path)).stream().to_chunks():
        rb = c.to_record_batch()
        if not c.is_static and "Scalars:scalars" in rb.schema.names:
            out.setdefault(c.entity_path, []).extend(v[0] for v in rb.column("Scalars:scalars").to_pylist())
    return out


def test_rerun_overlay_has_every_sample_the_worst_the_plan_and_the_limits(runs):
    import json

    tmp, task, reports = runs
    series = _rrd_series(tmp / "w2" / "paper-3dof.sweep.rrd")
    root = "/sweep/base_attitude"
    assert {f"{root}/samples/{i}" for i in range(8)} | {f"{root}/{k}" for k in ("worst", "predicted", "limit_lo",
                                                                                 "limit_hi")} == set(series)
    lines = _lines(tmp / "w2" / "paper-3dof.sweep.jsonl")
    for i, s in enumerate(lines):  # each sample's own curve: its peak is its measured peak
        assert max(abs(x) for x in series[f"{root}/samples/{i}"]) == pytest.approx(s["figures"]["peak_base_attitude_deg"],
                                                                                  abs=1e-3)
    worst = reports[2]["worst"]["sample"]
    assert series[f"{root}/worst"] == series[f"{root}/samples/{worst}"]
    assert set(series[f"{root}/limit_lo"]) == {-20.0}
    assert json.loads((tmp / "w2" / "paper-3dof.sweep.json").read_text())["files"][".sweep.rrd"].endswith(".sweep.rrd")


# --- --resume (sim.campaign.resume) ---------------------------------------------------------------------

def test_resume_after_an_interruption_gives_the_same_files_bit_for_bit(runs, tmp_path, capsys):
    import json

    from sim.cli.main import main
    from sim.campaign.sweep import RUN_KEYS, run_sweep

    tmp, task, reports = runs
    out = tmp_path / "r"

    def stop(msg, *args):
        if msg.startswith("sweep: 4/"):  # after the first batch of 4 (1 worker): as a Ctrl-C there
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(task, out, workers=1, progress=stop)
    partial = out / "paper-3dof.sweep.partial.jsonl"
    assert len(_lines(partial)) == 4 and not (out / "paper-3dof.sweep.json").exists()
    assert "--resume continues" in capsys.readouterr().err
    with open(partial, "a", encoding="utf-8") as fh:
        fh.write('{"sample": 4, "passed": tr')  # a crash in the middle of a line
    assert main(["sweep", str(_short(tmp_path)), "--out", str(out), "--resume", "--seed", "12"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "fingerprint differs" in err[0], err
    again = run_sweep(task, out, workers=2, resume=True)

    def of_samples(r):
        return json.dumps({k: v for k, v in r.items() if k not in RUN_KEYS})

    assert again["resumed_from"] == 4 and of_samples(again) == of_samples(reports[1])  # bit for bit, via repr
    for suffix in (".sweep.jsonl", ".worst.toml", ".worst.xml", ".sweep.png"):
        assert (out / f"paper-3dof{suffix}").read_bytes() == (tmp / "w1" / f"paper-3dof{suffix}").read_bytes(), suffix
    import pyarrow.parquet as pq

    assert pq.read_table(out / "paper-3dof.sweep.parquet").equals(pq.read_table(tmp / "w1" / "paper-3dof.sweep.parquet"))
    assert _rrd_series(out / "paper-3dof.sweep.rrd") == _rrd_series(tmp / "w1" / "paper-3dof.sweep.rrd")
    assert not list(out.glob("*.partial*")) and not list(out.glob(".*"))


@pytest.mark.parametrize("damage", [
    lambda d: d.pop("measured"),  # a key missing
    lambda d: d.__setitem__("failures", "none"),  # a key of the wrong type
    lambda d: d.__setitem__("values", None),
])
def test_resume_redoes_from_a_line_with_missing_keys_or_wrong_types(runs, tmp_path, damage):
    import json

    from sim.campaign.sweep import RUN_KEYS, run_sweep

    tmp, task, reports = runs
    out = tmp_path / "r"

    def stop(msg, *args):
        if msg.startswith("sweep: 4/"):
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(task, out, workers=1, progress=stop)
    partial = out / "paper-3dof.sweep.partial.jsonl"
    lines = partial.read_text().splitlines()
    third = json.loads(lines[2])
    damage(third)
    partial.write_text("\n".join(lines[:2] + [json.dumps(third)] + lines[3:]) + "\n")
    again = run_sweep(task, out, workers=1, resume=True)
    assert again["resumed_from"] == 2  # the damaged line and those after it are done again
    assert json.dumps({k: v for k, v in again.items() if k not in RUN_KEYS}) == \
        json.dumps({k: v for k, v in reports[1].items() if k not in RUN_KEYS})
    assert not list(out.glob("*.partial*")) and not list(out.glob(".*"))


def test_resume_without_an_unfinished_sweep_is_one_line_exit_2(tmp_path, capsys):
    from sim.cli.main import main

    out = tmp_path / "o"
    assert main(["sweep", str(_short(tmp_path)), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no unfinished sweep" in err[0], err
    assert not out.exists() or not list(out.iterdir())
