"""``rsplan view LOG``: open a recording (``.rrd``, or ``.mcap``, which the Rerun viewer reads too).

The viewer is the ``rerun`` program that ships with rerun-sdk, started as a child process; the
command waits for it to close and returns its exit status.

Where no display is available (Linux and other X11/Wayland systems with neither ``DISPLAY`` nor
``WAYLAND_DISPLAY`` set) it opens nothing: it says so on stderr, prints the command to run on a
machine with a display (and the one that serves the recording to a browser from here), and
exits 0. That is a normal outcome on a headless CI machine or an SSH session, not an error;
errors (a missing file, a file that is not a recording) exit 2 as everywhere in the CLI.
``--web`` serves the recording to a browser instead (``rerun --serve-web``), which works headless.
"""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from rsplan.errors import RsplanError

SUFFIXES = (".rrd", ".mcap")
WEB_PORT = 9090


class ViewError(RsplanError):
    """The recording cannot be opened (missing, or not a .rrd/.mcap file)."""


def rerun_program() -> list[str]:
    """The ``rerun`` viewer of the running environment."""
    exe = Path(sys.executable).parent / "rerun"
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def has_display(env=None) -> bool:
    """Whether a native window can be opened (macOS and Windows always can)."""
    env = os.environ if env is None else env
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return bool(env.get("DISPLAY") or env.get("WAYLAND_DISPLAY"))


def check_log(path) -> Path:
    p = Path(path)
    if p.suffix.lower() not in SUFFIXES:
        raise ViewError(f"{path}: not a recording (expected a .rrd or .mcap file)")
    if not p.is_file():
        raise ViewError(f"{path}: no such recording")
    return p.resolve()


def headless_message(path: Path) -> str:
    here = shlex.join(rerun_program() + ["--serve-web", "--web-viewer-port", str(WEB_PORT), str(path)])
    return (f"rsplan view: no display here (DISPLAY and WAYLAND_DISPLAY are unset), so no viewer was opened.\n"
            f"  On a machine with a display (pip install 'rerun-sdk>=0.41,<0.42'), run:\n"
            f"    rerun {shlex.quote(str(path))}\n"
            f"  or serve it to a browser from here (rsplan view --web), then open http://localhost:{WEB_PORT}:\n"
            f"    {here}")


def cmd_view(args) -> int:
    path = check_log(args.log)
    if args.web:
        cmd = rerun_program() + ["--serve-web", "--web-viewer-port", str(args.port), str(path)]
        print(f"rsplan view: serving {path} on http://localhost:{args.port} (Ctrl-C to stop)", file=sys.stderr)
    elif not has_display():
        print(headless_message(path), file=sys.stderr)
        return 0
    else:
        cmd = rerun_program() + [str(path)]
    try:
        return subprocess.call(cmd)
    except FileNotFoundError:
        raise ViewError(f"cannot start the viewer ({cmd[0]}); install rerun-sdk>=0.41,<0.42") from None


def build(subparsers) -> None:
    p = subparsers.add_parser("view", help="open a run's recording (.rrd or .mcap) in the Rerun viewer")
    p.add_argument("log", help="recording to open, e.g. logs/paper-3dof.rrd")
    p.add_argument("--web", action="store_true", help="serve it to a browser instead of opening a window")
    p.add_argument("--port", type=int, default=WEB_PORT, help=f"port for --web (default {WEB_PORT})")
    p.set_defaults(func=cmd_view)
