"""Each verify suite writes to its own folder by default: two suites never share one verify.json."""
from __future__ import annotations

from pathlib import Path

from sim.cli.verify import default_out


def test_each_suite_has_its_own_default_folder(tmp_path, monkeypatch):
    (tmp_path / "tasks" / "spatial").mkdir(parents=True)
    monkeypatch.chdir(tmp_path)
    assert default_out("tasks") == Path("logs/verify/tasks")
    assert default_out("tasks/spatial") == Path("logs/verify/tasks-spatial")
    assert default_out("./tasks/spatial/") == Path("logs/verify/tasks-spatial")
    assert default_out("tasks") != default_out("tasks/spatial")
    elsewhere = tmp_path.parent / "suite_x"
    assert default_out(elsewhere) == Path("logs/verify/suite_x")
