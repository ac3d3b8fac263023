"""A spatial run reports its progress while simulating, and doing so changes nothing it measures:
the rollout in pieces, each from the state the last ended in, gives the same states bit for bit."""
from __future__ import annotations

from pathlib import Path

import numpy as np

import rsplan
from sim.physics.spatial import PROGRESS_CHUNKS, execute

ROOT = Path(__file__).resolve().parents[3]


def test_progress_in_pieces_measures_the_same_run_bit_for_bit():
    task = rsplan.load_task(ROOT / "tasks" / "spatial" / "spatial_6dof_reach.toml")
    traj = rsplan.plan(task).trajectory
    seen = []
    whole = execute(task.model_path, traj, robot=task.robot)
    pieces = execute(task.model_path, traj, robot=task.robot, progress=lambda f, t: seen.append((f, t)))
    assert len(seen) == PROGRESS_CHUNKS and seen[-1][0] == 1.0 and abs(seen[-1][1] - traj.duration_s) < 1e-3
    assert all(a[0] < b[0] for a, b in zip(seen, seen[1:]))
    for key in ("rotation_deg", "ee_pos", "body_quat", "joint_rate_max", "joint_torque_max", "final_quat"):
        assert np.array_equal(getattr(whole, key), getattr(pieces, key)), key
    assert whole.report() | {"wall_s": 0} == pieces.report() | {"wall_s": 0}
