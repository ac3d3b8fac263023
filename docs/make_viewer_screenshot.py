"""Make docs/viewer.png: a real paper run, recorded, opened in the Rerun viewer, screenshotted.

    python docs/make_viewer_screenshot.py [--out docs/viewer.png] [--speed 2] [--size 1600x1000]
    python docs/make_viewer_screenshot.py --mcap [--out docs/mcap_in_rerun.png]

Runs ``rsplan run`` on the embedded paper example (the current code, the files a user gets) and
starts ``rerun RUN.rrd POSE.rbl --screenshot-to OUT``. POSE.rbl is the recording's own default
blueprint (``sim.recording.rrd.blueprint``) with only the time panel changed, so that playback is
running when the viewer takes its picture (a picture of t = 0 shows the robot at rest).
``--mcap`` shows the run's MCAP instead, converted as ``rsplan view`` converts it (log times as
durations), with Rerun's own default layout.

Needs a display. Where there is none (no ``DISPLAY``), it starts its own Xvfb, *without the
Composite extension*: with it, Rerun's native viewer under Xvfb draws a black window. Software
rendering (Mesa llvmpipe through Vulkan) is enough.
"""
from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def start_xvfb(size: str):
    """A private Xvfb without Composite; (process, display name)."""
    exe = shutil.which("Xvfb")
    if exe is None:
        raise SystemExit("no display and no Xvfb (apt-get install xvfb)")
    r, w = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(w), "-screen", "0", f"{size}x24", "-extension", "Composite",
                             "-nolisten", "tcp"], pass_fds=(w,), stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    if not number:
        proc.kill()
        raise SystemExit("Xvfb did not start")
    return proc, f":{number}"


def rsplan_run(work: Path) -> dict:
    """``rsplan run --out WORK``, the paper run exactly as a user makes it; its files."""
    exe = Path(sys.executable).parent / "rsplan"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "sim"]
    subprocess.run(cmd + ["run", "--out", str(work)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    found = {p.suffix[1:]: p for p in work.iterdir() if p.suffix in (".rrd", ".mcap", ".json")}
    if set(found) != {"rrd", "mcap", "json"}:
        raise SystemExit(f"rsplan run left {sorted(p.name for p in work.iterdir())} in {work}")
    return found


def record_paper_run(work: Path):
    """The run's files, and its RunData bundle (planned and simulated again here, with the run's
    own report) for the posed blueprint."""
    import json

    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan
    from sim.physics.execute import simulate
    from sim.recording.rundata import prepare

    paths = rsplan_run(work)
    p = plan(paper_task())
    return paths, prepare(p, simulate(p), json.loads(paths["json"].read_text()))


def viewer_inputs(args, work: Path) -> list[str]:
    import rerun.blueprint as rrb

    from sim.recording import rrd as rerun_log
    from sim.cli import view

    paths, data = record_paper_run(work)
    if args.mcap:
        return [str(view.mcap_as_rrd(paths["mcap"], work))]
    pose = rerun_log.blueprint(data, time_panel=rrb.TimePanel(state="collapsed", timeline=rerun_log.TIMELINE,
                                                              play_state="playing", playback_speed=args.speed))
    rbl = work / "pose.rbl"
    pose.save("rsplan", str(rbl))
    return [str(paths["rrd"]), str(rbl)]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=None, help="default docs/viewer.png (docs/mcap_in_rerun.png with --mcap)")
    ap.add_argument("--mcap", action="store_true", help="screenshot the run's MCAP in Rerun instead of the RRD")
    ap.add_argument("--speed", type=float, default=2.0, help="playback speed while the viewer loads")
    ap.add_argument("--size", default="1600x1000")
    args = ap.parse_args()
    out = args.out or str(ROOT / "docs" / ("mcap_in_rerun.png" if args.mcap else "viewer.png"))

    work = Path(tempfile.mkdtemp(prefix="rsplan-shot-"))
    inputs = viewer_inputs(args, work)
    env = dict(os.environ)
    env.setdefault("XDG_RUNTIME_DIR", str(work))
    xvfb = None
    if not env.get("DISPLAY") and sys.platform.startswith("linux"):
        xvfb, env["DISPLAY"] = start_xvfb(args.size)
        env.pop("WAYLAND_DISPLAY", None)
    cmd = [str(Path(sys.executable).parent / "rerun"), *inputs, "--window-size", args.size, "--screenshot-to", out]
    print(" ".join(cmd), f"(DISPLAY={env.get('DISPLAY')})")
    try:
        rc = subprocess.call(cmd, env=env)
    finally:
        if xvfb is not None:
            xvfb.terminate()
            xvfb.wait()
    if rc == 0:
        shrink(Path(out), args.size)
    return rc


def shrink(png: Path, size: str) -> None:
    """The viewer renders at twice the window size (pixels per point 2): keep the window's size,
    a quarter of the bytes in the repository."""
    from PIL import Image

    w, h = (int(v) for v in size.split("x"))
    with Image.open(png) as im:
        if im.size[0] > w:
            small = im.convert("RGB").resize((w, h), Image.LANCZOS)
        else:
            return
    small.save(png, optimize=True)


if __name__ == "__main__":
    sys.exit(main())
