"""Print where each model's base-preserving distribution is bracket-generating (rsplan.hold.brackets).

    python docs/bracket_map.py [--out docs/bracket_map.md]

For every model of the suite: the rank of the fields of ker J_bm and their first Lie brackets
over sampled joint space, kappa (how far a unit-area loop in ker J_bm moves the joints across
it, 1/rad), where it is not generating, and whether the base can be reoriented. For the paper's
3-joint arm also a map over (theta2, theta3) at theta1 = 30 deg: the sign of a . curl a
('+' / '-'), and '0' where the surface a . curl a = 0 (rank 2, not generating) crosses the cell.
Writes the same text as Markdown to ``--out``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from rsplan.hold import brackets as B
from rsplan.planar.kinds import make_kinematics
from rsplan.planners.planar import load_task_model
from rsplan.tasks.planar import load_task

TASKS = ["paper_3dof.toml", "ffsm_4dof_reach.toml", "ffsm_6dof_reach.toml", "light_4dof_reach.toml",
         "servicer_5dof_reach.toml"]
MAP_CELLS = 36


def kin_of(name: str):
    task = load_task(ROOT / "tasks" / name)
    chain, _ = load_task_model(task)
    return make_kinematics(chain), task.model_path.name


def model_table() -> list[str]:
    rows = ["| model (task) | joints | samples | rank min | bracket-generating | kappa median (min) 1/rad | "
            "where not | reorientable |", "|---|---|---|---|---|---|---|---|"]
    for name in TASKS:
        kin, model = kin_of(name)
        r = B.bracket_map(kin).report()
        where = r["not_generating_on"]
        where = (f"a surface ({where['points_found']} grid-edge crossings)" if where
                 else f"{r['rank_deficient_share']:.1%} of the samples")
        rows.append(f"| {model} ({name}) | {kin.n} | {r['samples']} | "
                    f"{r['rank_min']} | {'yes' if r['bracket_generating'] else 'no'} | "
                    f"{r['kappa_per_rad']['median']:.3g} ({r['kappa_per_rad']['min']:.2g}) | {where} | "
                    f"{'yes' if r['reorientable'] else 'no'} |")
    return rows


def paper_map(theta1_deg: float = 30.0) -> list[str]:
    kin, _ = kin_of("paper_3dof.toml")
    ax = np.linspace(-180.0, 180.0, MAP_CELLS + 1)
    g2, g3 = np.meshgrid(ax, ax, indexing="ij")
    th = np.radians(np.stack([np.full_like(g2, theta1_deg), g2, g3], axis=-1))
    sc = B.contact_scalar(*B.jbm_derivative(kin, th))
    s = np.sign(sc)
    lines = [f"a . curl a of the paper arm at theta1 = {theta1_deg:g} deg: rows theta2 from -180 to 180 deg, "
             f"columns theta3 from -180 to 180 deg, {360 / MAP_CELLS:g} deg cells", "```"]
    for i in range(MAP_CELLS):
        row = ""
        for j in range(MAP_CELLS):
            corners = s[i:i + 2, j:j + 2]
            row += "0" if corners.min() < 0 < corners.max() else ("+" if corners.max() > 0 else "-")
        lines.append(row)
    lines.append("```")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "bracket_map.md"))
    args = ap.parse_args()
    text = ["# Where holding the base can reach every configuration", "",
            "Printed by `python docs/bracket_map.py` (rsplan.hold.brackets).", ""] + model_table() + [""] + paper_map()
    out = "\n".join(text) + "\n"
    print(out)
    Path(args.out).write_text(out, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
