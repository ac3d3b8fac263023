"""rsplan sweep --backend ray (sim.campaign.on_ray): the same figures, bit for bit, as the local backend,
on a local Ray cluster and on an existing one reached by --address; bad addresses are one line."""
from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAPER = (ROOT / "tasks" / "paper_3dof.toml").read_text()
SWEEP = ('\n[sweep]\nsamples = 7\nseed = 5\nrequire_pass_rate = 0.5\n[sweep.perturb]\n'
         'mass_rel = [{body = "link2", uniform = [-0.05, 0.05]}, {body = "link3", uniform = [-0.05, 0.05]}]\n'
         'centroid_m = {body = "link3", normal_sd = 0.001}\npayload_kg = {uniform = [0, 0.05]}\n'
         'start_joints_offset_deg = {normal_sd = 0.001}\nstart_base_attitude_offset_deg = {uniform = [-0.01, 0.01]}\n'
         '[sim]\nee_position_tol_m = 0.05\nee_attitude_tol_deg = 2.0\n')
RUN_FILES = (".sweep.json", ".sweep.rrd")  # hold the run's own keys (backend, wall_s, ...)


def _short(tmp_path) -> Path:
    text = PAPER.replace("segment_duration_s = 20.0", "segment_duration_s = 0.5").replace(
        'model = "../mjcf/', f'model = "{ROOT}/mjcf/')
    path = tmp_path / "short.toml"
    path.write_text(text + SWEEP)
    return path


def _ray():
    return pytest.importorskip("ray", reason="the Ray backend needs ray (the test extra installs it)")


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    """The task and its sweep on the local backend, one thread: the reference."""
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import run_sweep

    tmp = tmp_path_factory.mktemp("ray")
    path = _short(tmp)
    return path, tmp / "local", run_sweep(load_task(path), tmp / "local", workers=1)


def _same_files(a: Path, b: Path):
    """Every file of the sweep in ``a`` but those of the run is in ``b`` with the same bytes."""
    names = sorted(f.name for f in a.iterdir() if not f.name.endswith(RUN_FILES))
    assert any(n.endswith(".sweep.jsonl") for n in names) and any(n.endswith(".worst.toml") for n in names)
    assert sorted(f.name for f in b.iterdir() if not f.name.endswith(RUN_FILES)) == names
    for n in names:
        assert (a / n).read_bytes() == (b / n).read_bytes(), n


def _of_samples(report: dict) -> dict:
    from sim.campaign.sweep import RUN_KEYS

    return {k: v for k, v in report.items() if k not in RUN_KEYS}


def test_local_ray_cluster_gives_the_local_figures_bit_for_bit(local, monkeypatch):
    _ray()
    monkeypatch.setenv("RAY_ADDRESS", "127.0.0.1:1")  # a local cluster all the same, not this one
    from rsplan.tasks.planar import load_task
    from sim.campaign.sweep import run_sweep

    path, ref_dir, ref = local
    out = ref_dir.parent / "ray"
    got = run_sweep(load_task(path), out, workers=2, backend="ray")
    assert got["backend"] == "ray" and got["workers"] == 2 and ref["backend"] == "local"
    assert _of_samples(got) == _of_samples(ref)
    _same_files(ref_dir, out)
    import ray

    assert not ray.is_initialized()  # the local cluster is shut down after the sweep


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_existing_cluster_by_address_gives_the_local_figures_bit_for_bit(local):
    _ray()
    ray_bin = shutil.which("ray", path=os.path.dirname(sys.executable)) or shutil.which("ray")
    if ray_bin is None:
        pytest.skip("no ray command beside this Python")
    path, ref_dir, ref = local
    port = _free_port()
    env = dict(os.environ, RAY_USAGE_STATS_ENABLED="0")
    subprocess.run([ray_bin, "start", "--head", f"--port={port}", "--num-cpus=2", "--include-dashboard=false",
                    "--disable-usage-stats"], check=True, capture_output=True, env=env, timeout=120)
    try:
        out = ref_dir.parent / "address"
        got = subprocess.run([sys.executable, "-m", "sim", "sweep", str(path), "--address", f"127.0.0.1:{port}",
                              "--out", str(out)], capture_output=True, text=True, env=env, timeout=300)
        assert got.returncode == 1, got.stderr  # the task's 0.5 pass rate is not met: exit 1, as locally
        report = json.loads((out / "paper-3dof.sweep.json").read_text())
        assert report["backend"] == "ray" and report["workers"] == 2  # the cluster's CPUs
        assert _of_samples(report) == json.loads(json.dumps(_of_samples(ref)))
        _same_files(ref_dir, out)
        _verify_on_the_cluster(ref_dir.parent, port, env)
        _spatial_on_the_cluster(ref_dir.parent, port, env)
    finally:
        subprocess.run([ray_bin, "stop", "--force"], capture_output=True, env=env, timeout=120)


def _spatial_on_the_cluster(tmp: Path, port: int, env: dict):
    """A spatial sweep (sim.campaign.spatial) on the cluster: the local sweep's files, byte for byte."""
    from sim_helpers import SPATIAL_SWEEP_TASK as TASK

    task = tmp / "spatial.toml"
    task.write_text(TASK.replace("samples = 4", "samples = 3"))
    outs = {"local": tmp / "spatial-local", "ray": tmp / "spatial-ray"}
    for how, extra in (("local", ["--workers", "1"]), ("ray", ["--address", f"127.0.0.1:{port}"])):
        got = subprocess.run([sys.executable, "-m", "sim", "sweep", str(task), "--out", str(outs[how]), *extra],
                             capture_output=True, text=True, env=env, timeout=300)
        assert got.returncode == 0, got.stdout + got.stderr
    assert json.loads((outs["ray"] / "s6-sweep.sweep.json").read_text())["kind"] == "spatial"
    for suffix in (".sweep.jsonl", ".sweep.parquet", ".sweep.png", ".worst.toml", ".worst.xml"):
        assert (outs["local"] / f"s6-sweep{suffix}").read_bytes() == (outs["ray"] / f"s6-sweep{suffix}").read_bytes()


def _suite(folder: Path) -> Path:
    """Two tasks of the suite, one with two planners and a simulation (1 s segments), one refused."""
    folder.mkdir()
    for name in ("paper_3dof", "goal_outside_mrs"):
        text = (ROOT / "tasks" / f"{name}.toml").read_text().replace(
            'model = "../mjcf/', f'model = "{ROOT}/mjcf/').replace("segment_duration_s = 20.0", "segment_duration_s = 1.0")
        (folder / f"{name}.toml").write_text(text)
    return folder


def _verify_on_the_cluster(tmp: Path, port: int, env: dict):
    """rsplan verify --address: the local pool's rows and reports, the reports written by the driver."""
    suite = _suite(tmp / "suite")
    outs = {}
    for how, extra in (("local", []), ("ray", ["--address", f"127.0.0.1:{port}"])):
        outs[how] = tmp / f"verify-{how}"
        outs[how].mkdir()
        (outs[how] / "paper-3dof.mcap").write_text("an older run's recording")  # replaced with the set
        got = subprocess.run([sys.executable, "-m", "sim", "verify", str(suite), "--out", str(outs[how]), *extra],
                             capture_output=True, text=True, env=env, timeout=300)
        assert got.returncode == 0, got.stdout + got.stderr
    rows = {h: json.loads((o / "verify.json").read_text())["rows"] for h, o in outs.items()}
    assert not any((o / "paper-3dof.mcap").exists() for o in outs.values())
    assert len(rows["ray"]) == 4
    for a, b in zip(rows["local"], rows["ray"]):
        assert Path(b["report"]).parent == outs["ray"]
        ra, rb = (json.loads(Path(r["report"]).read_text()) for r in (a, b))
        assert ra["measured"] == rb["measured"] and ra["predicted"] == rb["predicted"]
        a, b = ({k: v for k, v in r.items() if k not in ("planning_s", "report")} for r in (a, b))
        assert a == b


@pytest.mark.parametrize("args, words", [
    (["--address", "127.0.0.1:{port}"], "no Ray cluster answers at 127.0.0.1:"),
    (["--address", "no-port"], "expected HOST:PORT"),
    (["--address", "127.0.0.1:1", "--backend", "local"], "needs --backend ray"),
    (["--backend", "ray", "--workers", "0"], "--workers"),
])
def test_bad_ray_input_is_one_line_exit_2_and_no_files(tmp_path, capsys, args, words):
    _ray()
    from sim.cli.main import main

    out = tmp_path / "o"
    args = [a.format(port=_free_port()) for a in args]
    assert main(["sweep", str(_short(tmp_path)), "--out", str(out), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsplan: error: ") and words in err[0], err
    assert not out.exists() or not list(out.iterdir())


def test_without_ray_installed_the_ray_backend_is_one_line(tmp_path, capsys, monkeypatch):
    from sim.cli.main import main

    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    assert main(["sweep", str(_short(tmp_path)), "--backend", "ray", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Ray is not installed" in err[0], err


@pytest.mark.parametrize("args, words", [
    (["--address", "127.0.0.1:{port}"], "no Ray cluster answers at 127.0.0.1:"),
    (["--address", "127.0.0.1:1", "--backend", "local"], "needs --backend ray"),
])
def test_bad_verify_ray_input_is_one_line_exit_2(tmp_path, capsys, args, words):
    _ray()
    from sim.cli.main import main

    args = [a.format(port=_free_port()) for a in args]
    assert main(["verify", str(ROOT / "tasks"), "--out", str(tmp_path / "o"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsplan: error: ") and words in err[0], err
    assert not (tmp_path / "o").exists()
