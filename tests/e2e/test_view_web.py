"""``rsplan view --web``: the printed address opens the recording, in a real headless browser.

Rerun's web viewer draws everything on one canvas (egui), so the page's DOM holds no entity
names to find. The browser test asks the viewer itself, through the handle the page keeps in
``window._handle`` (Rerun's ``WebHandle``):

- ``save_recording()``: the recording as the viewer in the browser holds it, encoded as RRD.
  Read back with Rerun's chunk reader, its entity paths must be the served file's, every one:
  the page loaded the recording through the gRPC address in its ``?url=``.
- ``viewer_state()``: the Viewer Control API's state (protobuf). It must name the active
  recording (application ``rsplan``, the file's recording id) and the views of the file's default
  blueprint with their origins (``/world``, ``/rs``, ``/plots/...``).
- a screenshot, which must show the planned path's yellow in a real 3D view (not the welcome page).

Skipped where Playwright (``pip install playwright``) or a Chromium (``/usr/bin/chromium``,
Debian's ``chromium`` package; or ``RSPLAN_CHROMIUM``) is missing: Playwright's own browser
download is not used. ``RSPLAN_DOCS_SCREENSHOTS=1`` also writes the screenshot to
``docs/web_viewer.png``.
"""
from __future__ import annotations

import base64
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from _record_fixture import report_for, simulate_plan  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
PATH_YELLOW = (250, 210, 30)  # sim.recording.rrd's colour of the planned path


@pytest.fixture(scope="module")
def rrd(tmp_path_factory):
    from rsplan.tasks.examples import paper_task
    from rsplan.planners.planar import plan

    from sim.recording.record import record_run

    p = plan(paper_task())
    result = simulate_plan(p)
    out = tmp_path_factory.mktemp("logs")
    return record_run(p, result, report_for(p, result), out)["rrd"]


def _rsplan():
    exe = Path(sys.executable).parent / "rsplan"
    return [str(exe)] if exe.is_file() else [sys.executable, "-m", "sim"]


class Served:
    """``rsplan view --web FILE`` as a user starts it, until its address is printed."""

    def __init__(self, path, *extra, sigint_ignored: bool = False):
        def pre():  # a job started with & from a script inherits SIGINT ignored
            os.setsid()
            if sigint_ignored:
                signal.signal(signal.SIGINT, signal.SIG_IGN)

        self.proc = subprocess.Popen(_rsplan() + ["view", "--web", str(path), *extra], stdout=subprocess.PIPE,
                                     stderr=subprocess.STDOUT, text=True, preexec_fn=pre)
        self.lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = self.proc.stdout.readline()
            if not line:
                break
            self.lines.append(line.rstrip("\n"))
            if line.lstrip().startswith("ssh -L"):
                break
        self.text = "\n".join(self.lines)
        # Keep reading what the command and its server print: a full pipe would block the
        # command's last line ("rsplan: interrupted") and with it the exit being tested.
        self.drain = threading.Thread(target=lambda: [self.lines.append(ln.rstrip("\n")) for ln in self.proc.stdout],
                                      daemon=True)
        self.drain.start()
        m = re.search(r"open (http://localhost:(\d+)/\?url=\S+)", self.text)
        assert m, self.text
        self.url, self.web = m.group(1), int(m.group(2))
        g = re.search(r"rerun%2Bhttp%3A%2F%2Flocalhost%3A(\d+)%2Fproxy", self.url)
        assert g, self.url
        self.grpc = int(g.group(1))

    def close(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)  # Ctrl-C
        try:
            return self.proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            raise AssertionError("rsplan view --web did not end on Ctrl-C; it printed:\n" + "\n".join(self.lines[-40:]))
        finally:
            if self.proc.poll() is None:
                os.killpg(self.proc.pid, signal.SIGKILL)


def _listening(port):
    with socket.socket() as s:
        s.settimeout(0.5)
        return s.connect_ex(("127.0.0.1", port)) == 0


def test_web_prints_an_address_with_the_recording_and_an_ssh_line_for_both_ports(rrd):
    a = Served(rrd)
    try:
        b = Served(rrd)  # a second one while the first runs: other free ports, no failure
        try:
            assert a.web != a.grpc and len({a.web, a.grpc, b.web, b.grpc}) == 4
            for s in (a, b):
                assert _listening(s.web) and _listening(s.grpc)
                ssh = next(ln for ln in s.lines if ln.lstrip().startswith("ssh -L"))
                assert f"-L {s.web}:localhost:{s.web}" in ssh and f"-L {s.grpc}:localhost:{s.grpc}" in ssh
        finally:
            assert b.close() == 130
    finally:
        assert a.close() == 130
    assert not _listening(a.web) and not _listening(a.grpc)  # Ctrl-C stops the servers too


def test_web_refuses_a_taken_port_in_one_line(rrd):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        taken = s.getsockname()[1]
        for flag in ("--port", "--grpc-port"):
            done = subprocess.run(_rsplan() + ["view", "--web", str(rrd), flag, str(taken)], capture_output=True,
                                  text=True, timeout=60)
            assert done.returncode == 2, done.stderr
            err = [ln for ln in done.stderr.splitlines() if ln.startswith("rsplan: error")]
            assert len(err) == 1 and f"port {taken} ({flag}) is taken" in err[0] and "Traceback" not in done.stderr


def _chromium():
    for c in (os.environ.get("RSPLAN_CHROMIUM"), shutil.which("chromium"), "/usr/bin/chromium",
              shutil.which("chromium-browser")):
        if c and Path(c).is_file():
            return c
    return None


def _entity_paths(path) -> set[str]:
    from rerun.chunk import RrdReader

    return {c.entity_path for c in RrdReader(path).stream().to_chunks()}


def _yellow_pixels(png: bytes) -> int:
    import io

    import numpy as np
    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)
    return int((np.abs(a - np.array(PATH_YELLOW)).sum(axis=-1) < 40).sum())


def _viewer_recording(page, timeout_s=150.0) -> bytes:
    """The recording as the viewer in the page holds it (RRD bytes), once it has arrived."""
    page.wait_for_function("window._handle !== undefined", timeout=timeout_s * 1000)
    js = """() => { try { const b = window._handle.save_recording(); let s = '';
              for (let i = 0; i < b.length; i += 0x8000) s += String.fromCharCode.apply(null, b.subarray(i, i + 0x8000));
              return btoa(s); } catch (e) { return null; } }"""
    deadline = time.monotonic() + timeout_s
    last = b""
    while time.monotonic() < deadline:
        data = page.evaluate(js)
        if data:
            got = base64.b64decode(data)
            if got and len(got) == len(last):  # two reads alike: the stream has arrived
                return got
            last = got
        time.sleep(1.0)
    raise AssertionError("the web viewer never held a recording")


BROWSER_ENV = "RSPLAN_BROWSER_TESTS"  # the browser test takes 1-2 minutes (wasm load, software WebGL): opt in


def test_browser_shows_the_recording_at_the_printed_address(rrd, tmp_path):
    if not os.environ.get(BROWSER_ENV):
        pytest.skip(f"the headless-browser test takes 1-2 minutes; {BROWSER_ENV}=1 runs it")
    pw = pytest.importorskip("playwright.sync_api", reason="playwright is not installed (pip install playwright)")
    chromium = _chromium()
    if chromium is None:
        pytest.skip("no chromium to drive (apt-get install chromium, or set RSPLAN_CHROMIUM)")
    from rerun.chunk import RrdReader

    served = Served(rrd)
    try:
        with pw.sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--enable-unsafe-swiftshader"])
            try:
                page = browser.new_page(viewport={"width": 1600, "height": 1000})
                page.goto(served.url)  # the address exactly as printed
                held = _viewer_recording(page)
                state = bytes(page.evaluate("Array.from(window._handle.viewer_state())"))
                page.wait_for_timeout(3000)  # a few frames drawn with the data
                png = page.screenshot()
            finally:
                browser.close()
    finally:
        served.close()
    (tmp_path / "web_viewer.png").write_bytes(png)
    if os.environ.get("RSPLAN_DOCS_SCREENSHOTS"):
        (ROOT / "docs" / "web_viewer.png").write_bytes(png)
    (tmp_path / "held.rrd").write_bytes(held)

    served_paths = {e for e in _entity_paths(rrd) if e.startswith(("/world", "/rs", "/plots", "/run"))}
    assert {"/world/base/link1/link2/link3", "/rs/pgrs", "/plots/base_attitude/measured", "/run/report"} <= served_paths
    assert served_paths <= _entity_paths(tmp_path / "held.rrd")  # every entity of the file is in the page

    rec = RrdReader(rrd).recordings()[0]
    assert f"app_id=rsplan&recording_id={rec.recording_id}".encode() in state  # the active recording is the file's
    for view, origin in ((b"Manipulator", b"/world"), (b"Representation space", b"/rs"),
                         (b"Base attitude", b"/plots/base_attitude"), (b"Report", b"/run/report")):
        assert view in state and origin in state, view  # the file's blueprint is the layout on the page
    assert _yellow_pixels(png) > 200  # the path is drawn: a 3D view, not the welcome page


def test_a_killed_view_leaves_no_server(rrd):
    # SIGKILL gives rsplan no chance to clean up: the kernel must end the server with it.
    s = Served(rrd)
    os.kill(s.proc.pid, signal.SIGKILL)
    s.proc.wait(timeout=30)
    deadline = time.monotonic() + 20
    while time.monotonic() < deadline and (_listening(s.web) or _listening(s.grpc)):
        time.sleep(0.2)
    assert not _listening(s.web) and not _listening(s.grpc)


def test_ctrl_c_stops_the_view_even_where_sigint_came_in_ignored(rrd):
    s = Served(rrd, sigint_ignored=True)
    assert s.close() == 130
    assert not _listening(s.web) and not _listening(s.grpc)
