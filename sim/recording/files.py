"""The files of one run as one transaction: its report and recordings, or nothing new.

``DIR/<name>.json`` (the report), ``.mcap`` and ``.rrd`` (the recordings) belong together: a
report names the recordings beside it. :class:`RunFiles` keeps them so:

- :meth:`RunFiles.check` runs before any work: the folder exists or can be made, is a folder,
  and takes a file with the longest name a run writes there (a temporary beside the final
  names); no final name is taken by a folder or another kind of file.
- Every file is written under a temporary name (:meth:`RunFiles.temp`) beside its final one.
- :meth:`RunFiles.commit` moves the older set aside, renames the new files into place, removes
  the older run's files that this run does not write (recordings beside a report that no longer
  names them), and only then deletes the older set. If any step fails the older set is put
  back, so the folder holds the previous complete run as it was.
- :meth:`RunFiles.discard` removes the temporaries of a run that stops for any reason (errors,
  a full disk, SIGINT and SIGTERM, which the CLI turns into exceptions).
"""
from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from sim.errors import SimError

SUFFIXES = {"json": ".json", "mcap": ".mcap", "rrd": ".rrd"}
TEMP_SUFFIX = ".tmp"  # temporaries: .<final name>.XXXXXXXX.tmp
OLD_SUFFIX = ".old"  # the older set while a commit runs: .<final name>.XXXXXXXX.old


def sha256_hex(data: bytes) -> str:
    """hashlib.sha256(data).hexdigest() from CPython's own SHA-256 module: importing hashlib loads
    OpenSSL, 11 ms of a run's start, for a lock's name."""
    try:
        from _sha2 import sha256  # CPython 3.12 and later
    except ImportError:
        try:
            from _sha256 import sha256  # CPython 3.11
        except ImportError:  # pragma: no cover - another Python
            from hashlib import sha256
    return sha256(data).hexdigest()


def temp_beside(final: Path, suffix: str = TEMP_SUFFIX, register=None) -> Path:
    """An empty file beside ``final``, with the permissions a plain ``open`` would give it (os.open
    applies the umask to 0o666). ``register`` hears its path before the file exists, so that a
    signal arriving between its creation and the caller's bookkeeping cannot leave it behind (a
    SIGTERM under load once did, with the path known only after mkstemp returned)."""
    while True:
        tmp = Path(final).parent / f".{Path(final).name}.{os.urandom(4).hex()}{suffix}"
        if register is not None:
            register(tmp)
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        return tmp


def check_folder(folder: Path, longest_name: str, what: str = "--out") -> None:
    """Before any work: ``folder`` is a folder that takes a file named like ``longest_name`` (the
    longest final name a run writes there) with its temporary's prefix and suffix; SimError
    with one line otherwise. Probed by doing it: the missing folders are made, a temporary is
    written and removed, and the folders made are removed again (which finds read-only mounts,
    immutable folders and over-long names alike, and leaves nothing)."""
    folder = Path(folder)
    made: list[Path] = []
    try:
        missing = folder
        while not missing.exists() and missing != missing.parent:
            made.append(missing)
            missing = missing.parent
        if not missing.is_dir():
            raise SimError(f"{what}: {missing} is not a folder")
        for p in reversed(made):
            p.mkdir(exist_ok=True)  # another process may make it at the same time (verify's pool)
        temp_beside(folder / longest_name).unlink()
    except SimError:
        raise
    except OSError as exc:
        raise SimError(f"{what}: cannot write in {folder}: {exc.strerror or exc}") from None
    finally:
        for p in made:
            try:
                p.rmdir()
            except OSError:
                pass


def refuse_empty(path, what: str = "--out") -> None:
    """SimError for an output path given as an empty string: ``Path("")`` is the working folder,
    which the user did not name (``.`` does)."""
    if path is not None and not isinstance(path, Path) and not str(path).strip():
        raise SimError(f"{what}: an empty path; name a folder ('.' for this one)")


LOCK_DIR = "rsplan-locks"  # in the system's temporary folder: nothing of the lock lands in the output folder


class WriterLock:
    """An exclusive lock on one set of files (``name`` in ``out_dir``) while a command writes it:
    a second command that would write the same set at the same time is refused with one line
    (two sweeps into one --out otherwise mixed their files). ``fcntl.flock`` on a file under the
    system's temporary folder, keyed by the set's resolved path; the kernel releases it when the
    process ends, however it ends. Where flock is missing the lock is a no-op."""

    def __init__(self, out_dir, name: str, what: str):
        self.out_dir, self.name, self.what, self.fd = Path(out_dir), name, what, None

    def acquire(self) -> WriterLock:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX
            return self
        key = sha256_hex(str(self.out_dir.resolve() / self.name).encode())[:24]
        folder = Path(tempfile.gettempdir()) / LOCK_DIR
        try:
            folder.mkdir(mode=0o777, exist_ok=True)
            fd = os.open(folder / f"{key}.lock", os.O_RDWR | os.O_CREAT, 0o666)
        except OSError:  # no lock where none can be made: the files stay a transaction each
            return self
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            other = os.read(fd, 32).decode(errors="replace").strip() or "?"
            os.close(fd)
            raise SimError(f"--out: another rsplan command (pid {other}) is writing {self.name}'s files in "
                           f"{self.out_dir}; wait for it to end, or give this {self.what} another --out") from None
        os.ftruncate(fd, 0)
        os.write(fd, str(os.getpid()).encode())
        self.fd = fd
        return self

    def release(self) -> None:
        if self.fd is not None:
            os.close(self.fd)  # closing the descriptor releases the flock
            self.fd = None


class RunFiles:
    """The report and recordings of one run in ``out_dir`` under ``name`` (see the module doc)."""

    def __init__(self, out_dir, name: str, keys=tuple(SUFFIXES)):
        self.out_dir = Path(out_dir)
        self.finals = {k: self.out_dir / f"{name}{SUFFIXES[k]}" for k in keys}
        self.temps: dict[str, Path] = {}
        self.lock = WriterLock(self.out_dir, name, "run")
        self.made: list[Path] = []  # the folders this run made, removed again when it writes nothing

    def check(self) -> None:
        longest = max((p.name for p in self.finals.values()), key=len)
        check_folder(self.out_dir, longest)
        self.lock.acquire()
        for path in self.finals.values():
            try:
                mode = path.lstat().st_mode
            except FileNotFoundError:
                continue
            if not stat.S_ISREG(mode):
                raise SimError(f"--out: {path} exists and is not a file; remove it or choose another folder")

    def temp(self, key: str) -> Path:
        """A fresh temporary for the file ``key`` ("json", "mcap", "rrd")."""
        try:
            missing = self.out_dir
            while not missing.exists() and missing != missing.parent:
                self.made.append(missing)
                missing = missing.parent
            self.out_dir.mkdir(parents=True, exist_ok=True)
            temp_beside(self.finals[key], register=lambda path: self.temps.__setitem__(key, path))
        except OSError as exc:
            raise SimError(f"{self.out_dir}: cannot write: {exc.strerror or exc}") from None
        return self.temps[key]

    def commit(self) -> dict[str, Path]:
        """Rename the written temporaries into place, as one set (see the module doc); return the
        final paths of what was written."""
        moved: list[tuple[Path, Path]] = []  # (final, where the older one went)
        placed: list[Path] = []
        try:
            for final in self.finals.values():
                if final.exists():
                    old = temp_beside(final, OLD_SUFFIX)
                    os.replace(final, old)
                    moved.append((final, old))
            for key, tmp in self.temps.items():
                os.replace(tmp, self.finals[key])
                placed.append(self.finals[key])
        except BaseException as exc:
            for final in placed:
                _unlink(final)
            for final, old in moved:
                os.replace(old, final)
            self.discard()
            if isinstance(exc, OSError):
                raise SimError(f"{self.out_dir}: cannot write the run's files: {exc.strerror or exc}; "
                               "the previous run's files are as they were") from None
            raise
        for _, old in moved:
            _unlink(old)
        written = {key: self.finals[key] for key in self.temps}
        self.temps, self.made = {}, []
        self.lock.release()
        return written

    def discard(self) -> None:
        """Remove every temporary not committed, and the folders this run made when they are empty."""
        for tmp in self.temps.values():
            _unlink(tmp)
        self.temps = {}
        remove_made(self.made)
        self.made = []
        self.lock.release()


def remove_made(made) -> None:
    """Remove the folders of ``made`` (innermost first) that are empty."""
    for p in made:
        try:
            p.rmdir()
        except OSError:
            pass


def _unlink(path: Path) -> None:
    try:
        path.unlink()
    except (FileNotFoundError, IsADirectoryError, PermissionError):
        pass


def run_name(task, planner: str | None = None) -> str:
    """The stem of a run's files: the task's name with the task's own planner (``planner`` None
    or the same), ``<name>.<planner>`` with another (``--planner paper`` on a task of the
    default planner: ``logs/<name>.paper.json``, ``.mcap``, ``.rrd``), so that the runs of two
    planners keep apart and every run without an override keeps the names it always had."""
    return task.name if planner in (None, task.planner) else f"{task.name}.{planner}"
