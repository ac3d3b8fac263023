"""--address is probed before any work: nothing listening, or a server that is not a Ray head
(it never answers gRPC's HTTP/2 preface, and ray.init would wait for ever), is one line at once."""
from __future__ import annotations

import socket
import threading
import time

import pytest

from rsplan.core.errors import TaskError
from sim.campaign import on_ray


@pytest.fixture
def silent_server():
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(4)
    held = []

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            held.append(conn)  # accepts, then says nothing

    threading.Thread(target=serve, daemon=True).start()
    yield srv.getsockname()[1]
    srv.close()
    for c in held:
        c.close()


def test_a_server_that_is_not_ray_is_refused_in_bounded_time(silent_server, monkeypatch):
    monkeypatch.setattr(on_ray, "PROBE_S", 0.5)
    t0 = time.perf_counter()
    with pytest.raises(TaskError, match="does not speak Ray's protocol"):
        on_ray.probe(f"127.0.0.1:{silent_server}")
    assert time.perf_counter() - t0 < 5


def test_nothing_listening_is_refused():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    with pytest.raises(TaskError, match="no Ray cluster answers"):
        on_ray.probe(f"127.0.0.1:{port}")
