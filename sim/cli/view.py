"""``rsplan view LOG``: open a recording (``.rrd``, or ``.mcap``, which the Rerun viewer reads too).

The viewer is the ``rerun`` program that ships with rerun-sdk, started as a child process; the
command waits for it to close and returns its exit status.

Where no display is available (Linux and other X11/Wayland systems with neither ``DISPLAY`` nor
``WAYLAND_DISPLAY`` set) it opens nothing: it says so on stderr, prints the command to run on a
machine with a display (and the one that serves the recording to a browser from here), and
exits 0. That is a normal outcome on a headless CI machine or an SSH session, not an error;
errors (a missing file, a file that is not a recording, a port that is taken) exit 2 as
everywhere in the CLI.

``--web`` serves the recording to a browser instead (``rerun --serve-web``), which works
headless. Rerun then runs two servers: the web viewer (HTTP) and the gRPC proxy that holds the
recording, and the page finds the recording only through its ``?url=`` parameter. Both ports are
free ones unless given (``--port``, ``--grpc-port``), both listen on ``--bind`` (default
127.0.0.1), and the printed address is the one that opens the recording, with the ``ssh -L``
line that forwards both ports from another machine.

An ``.mcap`` is converted first (``rerun mcap convert --timeline-type duration``, into a
temporary folder): its log times are simulation time from the start of the run, and Rerun
reads them as dates (1970-01-01) unless it is told they are durations.
"""
from __future__ import annotations

import getpass
import os
import shlex
import shutil
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from urllib.parse import quote

from rsplan.core.errors import RsplanError

SUFFIXES = (".rrd", ".mcap")
READY_TIMEOUT_S = 30.0


class ViewError(RsplanError):
    """The recording cannot be opened (missing, not a .rrd/.mcap file, a port that is taken)."""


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
    check_whole(p)
    return p.resolve()


MCAP_MAGIC = b"\x89MCAP0\r\n"
RRD_FOOTER = b"RRF2FOOT"  # an .rrd file ends with it and a 4-byte version (Rerun 0.41)


def check_whole(path: Path) -> None:
    """ViewError unless the recording is whole: an .mcap with both magics, a summary and its
    messages readable; an .rrd that ends with its footer and that Rerun's ``rrd verify`` passes
    (every chunk) and finds a recording in."""
    if path.suffix.lower() == ".mcap":
        from mcap.reader import make_reader

        size = path.stat().st_size
        with open(path, "rb") as f:
            head = f.read(len(MCAP_MAGIC))
            f.seek(max(0, size - len(MCAP_MAGIC)))
            tail = f.read()
        if head != MCAP_MAGIC or tail != MCAP_MAGIC:
            raise ViewError(f"{path}: not a whole MCAP file ({'no MCAP header' if head != MCAP_MAGIC else 'cut short: no footer'})")
        try:
            with open(path, "rb") as f:
                reader = make_reader(f)
                summary = reader.get_summary()
                count = sum(1 for _ in reader.iter_messages())
        except Exception as exc:  # the mcap package raises several kinds for a damaged file
            raise ViewError(f"{path}: not a whole MCAP file ({type(exc).__name__}: {' '.join(str(exc).split())[:200]})") from None
        if summary is None or count == 0:
            raise ViewError(f"{path}: an MCAP file without messages")
        return
    if path.stat().st_size == 0:  # Rerun's rrd verify passes an empty file: no recording at all
        raise ViewError(f"{path}: an empty file, not a Rerun recording")
    with open(path, "rb") as f:  # and one cut just before its footer (the last 12 bytes)
        f.seek(max(0, path.stat().st_size - len(RRD_FOOTER) - 4))
        if f.read(len(RRD_FOOTER)) != RRD_FOOTER:
            raise ViewError(f"{path}: not a whole Rerun recording (cut short: no footer)")
    try:
        done = subprocess.run(rerun_program() + ["rrd", "verify", str(path)], capture_output=True, text=True,
                              env=dict(os.environ, RUST_LOG="warn"), timeout=120)
    except FileNotFoundError:
        raise ViewError(f"cannot start Rerun to check {path}; install rerun-sdk>=0.41,<0.42") from None
    except subprocess.TimeoutExpired:
        raise ViewError(f"{path}: Rerun's rrd verify did not finish in 120 s") from None
    if done.returncode != 0:
        lines = [x.strip() for x in (done.stderr + done.stdout).splitlines() if x.strip()]
        why = next((x for x in lines if not x.startswith("Error:")), lines[0] if lines else "no message")
        raise ViewError(f"{path}: not a whole Rerun recording ({why[:200]})")
    if "0 files verified" in done.stdout + done.stderr:  # a header, or a cut at a message's end: nothing in it
        raise ViewError(f"{path}: not a whole Rerun recording (Rerun finds no recording in it: cut short?)")


def web_address(web_port: int, grpc_port: int, host: str = "localhost") -> str:
    """The web viewer's address that opens the recording: the page, told where the gRPC proxy is.

    Without ``?url=`` the page shows Rerun's welcome screen and no recording."""
    proxy = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={quote(proxy, safe='')}"


def ssh_line(web_port: int, grpc_port: int) -> str:
    """The command that forwards both servers' ports from another machine to this one."""
    try:
        user = getpass.getuser()
    except Exception:  # no user name in the environment or the password database
        user = "USER"
    host = socket.gethostname() or "HOST"
    return f"ssh -L {web_port}:localhost:{web_port} -L {grpc_port}:localhost:{grpc_port} {user}@{host}"


def free_port(bind: str = "127.0.0.1") -> int:
    """A port no one listens on now (the kernel's choice)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((bind, 0))
        return s.getsockname()[1]


def port_is_free(port: int, bind: str) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((bind, port))
        except OSError:
            return False
        return True


def _listening(port: int, bind: str) -> bool:
    host = "127.0.0.1" if bind in ("0.0.0.0", "") else bind
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((host, port)) == 0


def rerun_binary() -> list[str]:
    """The Rerun binary itself (rerun-sdk's ``rerun`` script is a Python wrapper that starts it
    as a child): a server started from it dies with rsplan (:func:`_die_with_parent`), which a
    wrapper's child would not. The wrapper where the binary is not found."""
    try:
        import rerun_cli

        exe = Path(rerun_cli.__file__).parent / ("rerun.exe" if sys.platform.startswith("win") else "rerun")
        if exe.is_file() and os.access(exe, os.X_OK):
            return [str(exe)]
    except ImportError:
        pass
    return rerun_program()


def serve_command(path: Path, web_port: int, grpc_port: int, bind: str) -> list[str]:
    return rerun_binary() + ["--serve-web", "--bind", bind, "--web-viewer-port", str(web_port),
                             "--port", str(grpc_port), str(path)]


def _die_with_parent():
    """In the server, before exec: its own process group (stop() ends it as a group) and, on
    Linux, the kernel ends it when rsplan dies however it dies (a SIGKILLed ``rsplan view --web``
    left two servers serving at 60 % of a core each)."""
    os.setsid()
    if sys.platform.startswith("linux"):
        import ctypes
        import signal

        try:
            ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):
            pass


def _ports(web_port: int, grpc_port: int, bind: str) -> tuple[int, int]:
    """The two ports to use: the ones given (checked free), the others picked free."""
    for name, port in (("--port", web_port), ("--grpc-port", grpc_port)):
        if port and not port_is_free(port, bind):
            raise ViewError(f"port {port} ({name}) is taken, perhaps by another Rerun; "
                            f"leave {name} out to use a free port")
    if web_port and web_port == grpc_port:
        raise ViewError(f"--port and --grpc-port are both {web_port}: the two servers need two ports")
    web = web_port or free_port(bind)
    grpc = grpc_port or free_port(bind)
    while grpc == web:  # only where both were picked here
        grpc = free_port(bind)
    return web, grpc


def start_web(path: Path, *, web_port: int = 0, grpc_port: int = 0, bind: str = "127.0.0.1",
              timeout_s: float = READY_TIMEOUT_S, tries: int = 3):
    """Start ``rerun --serve-web`` on ``path``; return ``(process, web_port, grpc_port)`` once both
    servers accept connections. A port 0 is a free one; a free port taken by someone else between
    the choice and the start is chosen again (``tries`` times)."""
    env = dict(os.environ)
    env.setdefault("RUST_LOG", "warn")  # its INFO lines print 0.0.0.0 addresses that open nothing
    for attempt in range(tries):
        web, grpc = _ports(web_port, grpc_port, bind)
        # Its own process group: the venv's ``rerun`` is a Python wrapper around the binary, and
        # stop() must end both (a terminated wrapper leaves the binary serving).
        proc = subprocess.Popen(serve_command(path, web, grpc, bind), env=env, stdin=subprocess.DEVNULL,
                                preexec_fn=_die_with_parent)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and proc.poll() is None:
            if _listening(web, bind) and _listening(grpc, bind):
                return proc, web, grpc
            time.sleep(0.05)
        stop(proc)
        if web_port and grpc_port:
            break
    raise ViewError(f"the Rerun web viewer did not start on ports {web} and {grpc} ({bind})")


def stop(proc) -> None:
    """End a server started by :func:`start_web` and everything in its process group: politely,
    then for sure."""
    import signal

    def send(sig):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            pass

    send(signal.SIGTERM)
    try:
        proc.wait(timeout=5)
    except subprocess.TimeoutExpired:
        pass
    send(signal.SIGKILL)  # the binary behind the wrapper, had it outlived it
    proc.wait()


def web_message(path: Path, web: int, grpc: int, bind: str) -> str:
    lines = [f"rsplan view: serving {path} (Ctrl-C to stop)",
             f"  open {web_address(web, grpc)}",
             f"  web viewer on port {web}, recording (gRPC) on port {grpc}, listening on {bind}",
             "  from another machine, forward both ports, then open the same address there:",
             f"    {ssh_line(web, grpc)}"]
    return "\n".join(lines)


def headless_message(path: Path) -> str:
    q = shlex.quote(str(path))
    if Path(path).suffix == ".mcap":  # plain `rerun x.mcap` would show its log times as 1970 dates
        rrd = shlex.quote(str(Path(path).with_suffix(".from-mcap.rrd").name))
        run = f"    rerun mcap convert --timeline-type duration {q} -o {rrd} && rerun {rrd}\n"
    else:
        run = f"    rerun {q}\n"
    return ("rsplan view: no display here (DISPLAY and WAYLAND_DISPLAY are unset), so no viewer was opened.\n"
            "  On a machine with a display (pip install 'rerun-sdk>=0.41,<0.42'), run:\n"
            + run +
            "  or serve it to a browser from here (it prints the address and the ssh line):\n"
            f"    rsplan view --web {q}")


def mcap_as_rrd(path: Path, folder: Path) -> Path:
    """The MCAP converted for Rerun with its log times as durations (simulation time)."""
    out = folder / (path.stem + ".rrd")
    cmd = rerun_program() + ["mcap", "convert", "--timeline-type", "duration", str(path), "-o", str(out)]
    done = subprocess.run(cmd, capture_output=True, text=True, env=dict(os.environ, RUST_LOG="warn"))
    if done.returncode != 0 or not out.is_file():
        last = (done.stderr.strip().splitlines() or ["no message"])[-1]
        raise ViewError(f"{path}: Rerun cannot read this MCAP ({last})")
    return out


def check_bind(bind: str) -> None:
    """ViewError naming --bind unless ``bind`` is an address this machine can listen on."""
    try:
        infos = socket.getaddrinfo(bind, None, type=socket.SOCK_STREAM)
        with socket.socket(infos[0][0], socket.SOCK_STREAM) as s:
            s.bind((infos[0][4][0], 0))
    except (OSError, UnicodeError, IndexError) as exc:
        raise ViewError(f"--bind {bind[:100]!r}: not an address this machine can listen on ({exc})") from None


def _serve(path: Path, args) -> int:
    check_bind(args.bind)
    proc, web, grpc = start_web(path, web_port=args.port, grpc_port=args.grpc_port, bind=args.bind)
    try:
        print(web_message(path, web, grpc, args.bind), file=sys.stderr, flush=True)
        return proc.wait()
    finally:
        stop(proc)


def cmd_view(args) -> int:
    path = check_log(args.log)
    if not args.web and not has_display():
        print(headless_message(path), file=sys.stderr)
        return 0
    with tempfile.TemporaryDirectory(prefix="rsplan-view-") as tmp:
        shown = mcap_as_rrd(path, Path(tmp)) if path.suffix.lower() == ".mcap" else path
        if args.web:
            return _serve(shown, args)
        cmd = rerun_program() + [str(shown)]
        try:
            return subprocess.call(cmd)
        except FileNotFoundError:
            raise ViewError(f"cannot start the viewer ({cmd[0]}); install rerun-sdk>=0.41,<0.42") from None


def _port(text: str) -> int:
    import argparse

    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}") from None
    if not 0 <= n <= 65535:
        raise argparse.ArgumentTypeError(f"port out of range (0 to 65535): {n}")
    return n


def build(subparsers) -> None:
    p = subparsers.add_parser("view", help="open a run's recording (.rrd or .mcap) in the Rerun viewer")
    p.add_argument("log", help="recording to open, e.g. logs/paper-3dof.rrd")
    p.add_argument("--web", action="store_true",
                   help="serve it to a browser instead of opening a window (prints the address and an ssh line)")
    p.add_argument("--port", type=_port, default=0, help="web viewer port for --web (default: a free one)")
    p.add_argument("--grpc-port", type=_port, default=0,
                   help="port of the server that holds the recording, for --web (default: a free one)")
    p.add_argument("--bind", default="127.0.0.1",
                   help="address both --web servers listen on (default 127.0.0.1; 0.0.0.0 for every interface)")
    p.set_defaults(func=cmd_view)
