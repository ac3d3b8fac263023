"""Error lines stay lines: a 100 kB value is cut and says so; an absurd end-effector offset is
refused before it turns into warnings and a pose of 300 digits."""
from __future__ import annotations

from pathlib import Path

from sim.cli.main import MAX_LINE, main

ROOT = Path(__file__).resolve().parents[3]


def test_a_huge_name_is_cut_in_the_error_line(tmp_path, capsys):
    text = (ROOT / "tasks" / "paper_3dof.toml").read_text().replace('model = "../mjcf/', f'model = "{ROOT}/mjcf/')
    name = "a/" * 50_000
    path = tmp_path / "t.toml"
    path.write_text(text.replace('name = "paper-3dof"', f'name = "{name}"', 1))
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "name: expected a non-empty file-name-safe string" in err[0]
    assert len(err[0]) < MAX_LINE + 100 and "more characters)" in err[0]


def test_an_absurd_end_effector_offset_is_one_line(tmp_path, capsys):
    text = (ROOT / "tasks" / "arms" / "ur5e_bus60_reach30_held_5deg.toml").read_text()
    text = text.replace('model = "../../mjcf/', f'model = "{ROOT}/mjcf/').replace(
        "end_effector_offset_m = [0.0000, 0.1000, 0.0000]", "end_effector_offset_m = [1e300, 0.0, 0.0]")
    path = tmp_path / "t.toml"
    path.write_text(text)
    assert main(["plan", str(path), "--json", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"rsplan: error: {path}: robot.end_effector_offset_m: 1e+300 m is farther than 100 m from the "
                   "body (an end-effector is on its arm)"]


def test_a_huge_option_value_is_cut_too(capsys):
    import pytest

    with pytest.raises(SystemExit) as e:
        main(["sweep", "--samples", "9" * 100_000])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("rsplan: error: rsplan sweep: argument --samples")
    assert len(err[0]) < MAX_LINE + 150 and "more characters)" in err[0]
