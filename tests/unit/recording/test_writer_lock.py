"""Two commands writing one set of files into one folder: the second is refused with one line
(sim.recording.files.WriterLock), and the first's files are whole; the lock leaves nothing in the
output folder, and goes with the process."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from sim.recording.files import WriterLock

ROOT = Path(__file__).resolve().parents[3]


def test_a_run_while_another_writes_the_same_files_is_refused(tmp_path, capsys):
    from sim.cli.main import main

    out = tmp_path / "o"
    lock = WriterLock(out, "paper-3dof", "run").acquire()
    try:
        assert main(["run", str(ROOT / "tasks" / "paper_3dof.toml"), "--out", str(out), "--no-record"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "is writing paper-3dof's files" in err[0] and "give this run another --out" in err[0]
        assert not out.exists()
        other = WriterLock(out, "paper-3dof.sweep", "sweep").acquire()  # another set in the same folder: free
        other.release()
    finally:
        lock.release()
    assert main(["run", str(ROOT / "tasks" / "paper_3dof.toml"), "--out", str(out), "--no-record"]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["paper-3dof.json"]  # no lock file, no temporary


def test_two_verifies_into_one_folder(tmp_path, capsys):
    from sim.cli.main import main

    out = tmp_path / "v"
    lock = WriterLock(out, "verify.json", "verify").acquire()
    try:
        assert main(["verify", str(ROOT / "tasks" / "spatial"), "--out", str(out)]) == 2
    finally:
        lock.release()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "is writing verify.json's files" in err[0] and "give this verify another --out" in err[0]


def test_the_lock_goes_with_the_process(tmp_path):
    code = ("import sys; from sim.recording.files import WriterLock; "
            f"WriterLock({str(tmp_path)!r}, 'x', 'run').acquire(); sys.exit(0)")
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0
    WriterLock(tmp_path, "x", "run").acquire().release()  # free again: the kernel dropped the dead process's lock


def test_the_locks_digest_is_sha256():
    """The lock's name comes from CPython's builtin SHA-256 (hashlib would load OpenSSL): the same digest."""
    import hashlib

    from sim.recording.files import sha256_hex

    for data in (b"", b"/tmp/x/paper_3dof", "é/ü".encode()):
        assert sha256_hex(data) == hashlib.sha256(data).hexdigest()
