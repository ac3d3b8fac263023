"""Make docs/viewer.png: a real paper run, recorded, opened in the Rerun viewer, screenshotted.

    python docs/make_viewer_screenshot.py [--out docs/viewer.png] [--at 20]

Plans and simulates the embedded paper example, records it with ``sim.record.record_run`` and
starts ``rerun RUN.rrd POSE.rbl --screenshot-to OUT``. POSE.rbl is the recording's own default
blueprint (``sim.rerun_log.blueprint``) with only the time panel changed, so that playback is
running when the viewer takes its picture (a picture of t = 0 shows the robot at rest).

Needs a display; headless, run it under Xvfb (``xvfb-run -s "-screen 0 1920x1200x24" python ...``).
Software rendering (Mesa llvmpipe through Vulkan) is enough.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=str(ROOT / "docs" / "viewer.png"))
    ap.add_argument("--speed", type=float, default=2.0, help="playback speed while the viewer loads")
    ap.add_argument("--size", default="1600x1000")
    args = ap.parse_args()

    import rerun.blueprint as rrb

    from rsplan.examples import paper_task
    from rsplan.planner import plan
    from rsplan.report import plan_report
    from sim import rerun_log
    from sim.execute import simulate
    from sim.record import record_run
    from sim.rundata import prepare

    p = plan(paper_task())
    result = simulate(p)
    report = plan_report(p)
    work = Path(tempfile.mkdtemp(prefix="rsplan-shot-"))
    paths = record_run(p, result, report, work)
    data = prepare(p, result, report)
    pose = rerun_log.blueprint(data, time_panel=rrb.TimePanel(state="collapsed", timeline=rerun_log.TIMELINE,
                                                              play_state="playing", playback_speed=args.speed))
    rbl = work / "pose.rbl"
    pose.save("rsplan", str(rbl))
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", str(work))
    cmd = [str(Path(sys.executable).parent / "rerun"), str(paths["rrd"]), str(rbl), "--window-size", args.size,
           "--screenshot-to", args.out]
    print(" ".join(cmd))
    return subprocess.call(cmd, env=env)


if __name__ == "__main__":
    sys.exit(main())
