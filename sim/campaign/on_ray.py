"""``rsplan sweep --backend ray [--address ADDR]``: a sweep's samples as Ray tasks.

The campaign (sim.campaign.batch.Campaign, or sim.campaign.spatial.SpatialCampaign for a spatial task:
the nominal plan, plant and control table) is put into
Ray's object store once; each Ray task (one CPU) runs a chunk of consecutive sample indices with
``Campaign.run`` on one thread and returns their outcomes. A sample's figures depend on nothing
but the sample (its own draws, its own model, a rollout from zero warmstart), so a Ray sweep
gives the local sweep's figures bit for bit, whatever the chunking or the cluster
(tests/e2e/test_sweep_ray.py).

- Without ``--address``: a local Ray cluster of ``--workers`` CPUs (default: every core), started
  for the sweep and shut down after it.
- With ``--address HOST:PORT`` (or ``ray://HOST:PORT``, or ``auto``): an existing cluster. The
  address is probed first (TCP, then an HTTP/2 preface that a Ray head's gRPC answers, :data:`PROBE_S`), so that an unreachable one, or a port that is not Ray's, is one line and
  exit 2 at once instead of Ray's own retries; ``--workers`` defaults to the cluster's CPUs.
  The ``rsplan`` and ``sim`` packages travel to the cluster with the job (Ray's ``py_modules``);
  the nodes need the packages rsplan needs (``pip install mujoco numpy scipy``) at the versions
  the driver has.

Results come back in sample order, at most ``2 x workers`` chunks in flight, so the driver holds
a bounded number of outcomes whatever the number of samples, and ``--resume`` works as for the
local backend (the JSON lines are written by the driver).
"""
from __future__ import annotations

import contextlib
import logging
import math
import os
import socket
from pathlib import Path

from rsplan.core.errors import TaskError

from sim.errors import SimError

PROBE_S = 5.0  # seconds the address probe waits for a TCP answer
SOURCE = Path(__file__).resolve().parents[2]  # the folder that holds the rsplan and sim packages


def available() -> bool:
    try:
        import ray  # noqa: F401
    except ImportError:
        return False
    return True


def _require():
    try:
        import ray
    except ImportError:
        raise TaskError("--backend ray: Ray is not installed (pip install 'rsplan[ray]', or 'ray' itself)") from None
    return ray


def probe(address: str) -> None:
    """Refuse an address nothing answers at: one line, at once (TaskError)."""
    if address == "auto":
        return
    hostport = address.split("://", 1)[1] if "://" in address else address
    host, sep, port = hostport.rpartition(":")
    if not sep or not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise TaskError(f"--address: expected HOST:PORT, ray://HOST:PORT or auto, got {address!r}")
    try:
        conn = socket.create_connection((host.strip("[]"), int(port)), timeout=PROBE_S)
    except OSError as exc:
        why = exc.strerror or str(exc) or type(exc).__name__
        raise TaskError(f"--address: no Ray cluster answers at {address} ({why})") from None
    # Ray's head (its GCS, or the Ray client server of ray://) speaks gRPC over HTTP/2: to a client's
    # connection preface it answers with a SETTINGS frame. Anything else there (another server, or
    # one that says nothing) would leave ray.init waiting for ever.
    try:
        with conn:
            conn.sendall(b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + bytes([0, 0, 0, 4, 0, 0, 0, 0, 0]))
            head = b""
            while len(head) < 9:
                chunk = conn.recv(9 - len(head))
                if not chunk:
                    break
                head += chunk
    except OSError:
        head = b""
    if len(head) < 9 or head[3] != 4:
        raise TaskError(f"--address: the server at {address} does not speak Ray's protocol (gRPC): no answer to an "
                        f"HTTP/2 preface within {PROBE_S:g} s; is it a Ray head's port (6379, or 10001 for ray://)?")


@contextlib.contextmanager
def cluster(address: str | None, workers: int | None):
    """Ray, connected (``address``) or a local cluster of ``workers`` CPUs started here; yields
    the number of CPUs the sweep uses. Shuts down what it started (and disconnects) on the way out."""
    ray = _require()
    quiet = dict(logging_level=logging.ERROR, log_to_driver=False, include_dashboard=False)
    if address is not None:
        probe(address)
        packages = [str(SOURCE / "rsplan"), str(SOURCE / "sim")]  # the folders, which Ray ships as modules
        try:
            ray.init(address=address, runtime_env={"py_modules": packages}, **quiet)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise TaskError(f"--address: cannot connect to the Ray cluster at {address}: "
                            f"{' '.join(str(exc).split())}") from None
    else:
        try:  # "local": a new cluster here, even when RAY_ADDRESS or a `ray start` names another
            ray.init(address="local", num_cpus=int(workers or os.cpu_count() or 1), **quiet)
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise TaskError(f"--backend ray: cannot start a local Ray cluster: {' '.join(str(exc).split())}") from None
    try:
        cpus = int(ray.cluster_resources().get("CPU", 1))
        yield max(1, int(workers) if workers else cpus)
    finally:
        ray.shutdown()


def _chunk(campaign, indices):
    """One Ray task: the outcomes of samples ``indices`` (Campaign.run on one thread)."""
    return campaign.run(list(indices))


class RayRunner:
    """The sweep's samples as Ray tasks: ``batches(indices)`` yields their outcomes chunk by chunk,
    in sample order (sim.campaign.sweep's local runner yields them batch by batch the same way)."""

    def __init__(self, campaign, workers: int):
        ray = _require()
        self.ray, self.workers = ray, max(1, int(workers))
        self.remote = ray.remote(num_cpus=1, max_retries=0)(_chunk)
        self.ref = ray.put(campaign)
        per_thread = max(1, campaign.batch // max(1, len(campaign.datas)))  # the local batch's share of a thread
        self.per_thread = per_thread

    def chunk_size(self, n: int) -> int:
        """Samples per Ray task: at most a local thread's share of a batch, and small enough that
        every CPU gets about four tasks (so the last ones do not leave CPUs idle for long)."""
        return max(1, min(self.per_thread, math.ceil(n / (4 * self.workers))))

    def batches(self, indices):
        indices = list(indices)
        size = self.chunk_size(len(indices))
        chunks = [indices[k:k + size] for k in range(0, len(indices), size)]
        pending, nxt = [], 0
        try:
            while nxt < len(chunks) or pending:
                while nxt < len(chunks) and len(pending) < 2 * self.workers:
                    pending.append(self.remote.remote(self.ref, chunks[nxt]))
                    nxt += 1
                try:
                    outcomes = self.ray.get(pending.pop(0))
                except self.ray.exceptions.RayError as exc:  # a task or a node that failed
                    first = (str(exc).strip().splitlines() or [type(exc).__name__])[-1]
                    raise SimError(f"a Ray task of the sweep failed: {type(exc).__name__}: {first[:300]}") from None
                yield outcomes
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):
                    self.ray.cancel(ref, force=True)
