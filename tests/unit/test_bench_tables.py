"""docs/bench_tables.py: every table renders from its committed JSON in benchmarks/ as a well-formed
Markdown table, and a figure or two of each is the JSON's own (read here, not hard-coded)."""
from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs"))

import bench_tables

CELL_SPLIT = re.compile(r"(?<!\\)\|")  # a pipe that is not escaped (``\|P\|`` stays in its cell)


def _cells(line: str) -> list[str]:
    assert line.startswith("|") and line.endswith("|"), line
    return [c.strip() for c in CELL_SPLIT.split(line)[1:-1]]


def _rows(text: str) -> list[list[str]]:
    """The body rows' cells, after checking the table's shape."""
    assert not text.endswith("\n") and "\n\n" not in text
    lines = text.split("\n")
    assert len(lines) >= 3, text
    header = _cells(lines[0])
    assert all(header), header
    assert re.fullmatch(r"\|(-{3,}\|)+", lines[1]) and lines[1].count("|") == len(header) + 1, lines[1]
    rows = [_cells(line) for line in lines[2:]]
    assert all(len(r) == len(header) for r in rows), [len(r) for r in rows]
    return rows


def _load(name: str) -> dict:
    return json.loads((ROOT / "benchmarks" / bench_tables.TABLES[name][0]).read_text(encoding="utf-8"))


def _row_with(rows: list[list[str]], first: str) -> list[str]:
    return next(r for r in rows if r[0].startswith(first))


def _e(x: float, minus: str = "−") -> str:
    m, e = f"{x:.1e}".split("e")
    return f"{m}e{int(e)}".replace("-", minus)


def _check_performance(rows, d):
    st = d["stages"]
    assert _row_with(rows, "PGRS")[1] == f"{st['pgrs']['median_s'] * 1e3:.1f} ms"
    assert _row_with(rows, "A*")[2] == f"{st['astar']['min_s'] * 1e3:.1f} ms–{st['astar']['max_s'] * 1e3:.1f} ms"


def _check_step3(rows, d):
    last = d["baseline"]["sampled"][-1]
    row = _row_with(rows, f"Step 3, {last['samples_per_joint']} per joint")
    assert row[1] == str(last["poses"]) and row[5].startswith(f"{last['added']} (")


def _check_scaling(rows, d):
    g = d["scaling"]["grid"][0]
    assert _row_with(rows, f"grid {g['cells'][0]}³")[1] == f"{g['median_s'] * 1e3:.1f} ms"
    assert len(rows) == sum(len(v) for v in d["scaling"].values())


def _check_integrators(rows, d):
    assert len(rows) == len(d["rows"])
    for row, r in zip(rows, d["rows"]):
        assert row[0] == r["integrator"] and row[2] == _e(r["linear_momentum_max"])
        assert row[7] == f"{round(r['real_time_factor'])}×"


def _check_real_arms(rows, d):
    assert [r[0] for r in rows] == list(d["tasks"])
    t = next(iter(d["tasks"].values()))
    assert rows[0][1].startswith(f"{t['off']['plan_s_median']:.2f} s")
    assert rows[0][2].startswith(f"{t['on']['plan_s_median']:.2f} s")


def _check_hold_vs_ompl(rows, d):
    assert len(rows) == len(d["rows"])
    for row, r in zip(rows, d["rows"]):
        assert row[0] == r["planner"] and row[2] == f"{r['successes']}/{r['runs']}"
        assert row[5] == f"{r['peak_psi0_deg']:.3f}°"


def _check_spatial_tasks(rows, d):
    assert len(rows) == len(d["rows"])
    ran = next(i for i, r in enumerate(d["rows"]) if r["rtf"] is not None)
    assert rows[ran][8] == f"{d['rows'][ran]['predicted_deg']:.6f}°"
    assert rows[ran][10].startswith(f"{d['rows'][ran]['rtf']:.1f}×")


def _check_spatial_steps(rows, d):
    assert len(rows) == len(d["steps_s"])
    first = [b["rtf"] for r in d["rows"] for b in r.get("by_step") or [] if b["timestep_s"] == d["steps_s"][0]]
    assert rows[0][1] == f"{min(first):.1f}–{max(first):.1f}"


def _check_spatial_spaces(rows, d):
    assert [r[0] for r in rows] == list(d["models"])
    for row, m in zip(rows, d["models"].values()):
        assert row[1].startswith(m["method"]) and row[6] == str(m["pgrs_cells"])
        assert row[2] == f"{m['cells']}³" and row[8] == f"{m['mrs_cells']} / {m['grs_cells']}"


def _check_spatial_detours(rows, d):
    for row, r in zip(rows, d["rows"]):
        assert row[4] == f"{r['straight_peak_deg']:.3f}°" and row[5].startswith(f"{r['best_peak_deg']:.3f}°")


def _check_peer_pinocchio(rows, d):
    for row, r in zip(rows, d["rows"]):
        assert row[0] == r["model"] and row[3] == _e(r["Jg_rel_max"], "-")


def _check_sweep_throughput(rows, d):
    assert len(rows) == len(d["sweep"])
    for row, x in zip(rows, d["sweep"]):
        assert row[1] == str(x["workers"]) and row[3] == f"{x['samples_per_s']:.3f}"


def _check_arms(rows, d):
    assert [r[0] for r in rows] == [f"`{n}`" for n in d["tasks"]]
    for row, r in zip(rows, d["tasks"].values()):
        assert row[1] == f"{r['plan_s_median']:.2f} s ({r['ratio_to_paper']:.1f}×)"
        assert row[-1] == (r["verdict"].upper() if r["verdict"] != "unrealizable" else f"UNREALIZABLE: {r['reason']}")
        if r["measured_peak_deg"] is not None:
            assert row[5] == f"{r['measured_peak_deg']:.4f}°"
        if r.get("path_kind") == "joint path holding the base":
            assert row[2] == f"hold: EE {r['ee_path_length_m']:.3f} m"


def _check_arm_summary(rows, d):
    assert sum(int(r[2]) + int(r[3]) for r in rows) == sum(t["verdict"] != "unrealizable" for t in d["tasks"].values())
    assert len(rows) == len({tuple(n.split("-")[:2]) for n in d["tasks"]})


def _check_arm_models(rows, d):
    assert [r[0] for r in rows] == list(d["arms"])
    for row, (arm, a) in zip(rows, d["arms"].items()):
        assert row[1] == a["source"]
        if f"{arm}-free" in d["miss_rates"]:
            assert f"{100 * d['miss_rates'][f'{arm}-free']['rate']:.1f} %" in row[-1]


def _check_arm_holds(rows, d):
    held = {n: r for n, r in d["tasks"].items() if r.get("path_kind") == "joint path holding the base"}
    assert [r[0] for r in rows] == [f"`{n}`" for n in held]
    for row, r in zip(rows, held.values()):
        assert row[5] == f"{r['measured_peak_deg']:.4f}°" and row[-1] == r["verdict"].upper()


def _check_spatial_hold(rows, d):
    assert len(rows) == len(d["rows"])
    for row, r in zip(rows, d["rows"]):
        assert row[0] == f"`{r['task']}`" and row[1] == r["method"]
        if r["available"]:
            assert row[2] == f"{r['solved']}/{r['runs']}" and row[3] == f"{r['time_s_median']:.1f} s"


def _check_spatial_brackets(rows, d):
    assert len(rows) == len(d["models"])
    for row, m in zip(rows, d["models"].values()):
        assert row[0] == m["arm"] and row[2] == str(m["joints"]) and row[4] == f"{m['rank2_min']}–{m['rank2_max']}"
        assert row[9] == ("yes" if m["bracket_generating"] else "no")


def _check_floor(rows, d):
    s = d["single_run"]
    assert rows[0][1] == f"{s['run_no_record_s']:.3f} s" and rows[0][3] == f"{s['ratio_run_no_record']:.2f}"
    assert len(rows) == 2 + len(d["sweeps"]) and rows[-1][3] == f"{d['sweeps'][-1]['ratio']:.2f}"


def _check_floor_stages(rows, d):
    st = d["single_run"]["stages"]
    assert rows[0][1] == f"{st['floor_imports_s'] * 1e3:.0f} ms"
    assert len(rows) == 3 + len(st["plan"]) + len(st["sim"])


def _check_collision(rows, d):
    assert [r[0] for r in rows] == [f"`{Path(t['task']).stem}`" for t in d["tasks"]]
    for row, t in zip(rows, d["tasks"]):
        assert row[3] == f"{t['ratio']:.2f}" and row[6] == str(t["cells_removed"]) and row[-1] == t["reason"]


CHECKS = {name[len("_check_"):]: fn for name, fn in globals().items() if name.startswith("_check_")}


def test_every_table_has_a_check():
    assert set(CHECKS) == set(bench_tables.TABLES)


@pytest.mark.parametrize("name", sorted(bench_tables.TABLES))
def test_table_renders_from_its_json(name):
    file_name, fn = bench_tables.TABLES[name]
    assert (ROOT / "benchmarks" / file_name).is_file()
    text = bench_tables.render(name, ROOT)
    assert text == fn(_load(name))
    CHECKS[name](_rows(text), _load(name))


def test_the_shape_check_catches_a_ragged_row():
    with pytest.raises(AssertionError):
        _rows("| a | b |\n|---|---|\n| 1 |")
    assert _rows(r"| max \|P\| | b |" + "\n|---|---|\n| 1 | 2 |") == [["1", "2"]]
