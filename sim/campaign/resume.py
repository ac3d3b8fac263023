"""What an unfinished sweep leaves on disk, and ``rsplan sweep --resume`` reading it back.

While a sweep runs, three files in ``DIR`` hold what it has done (each batch's samples are
appended and flushed as the batch finishes):

- ``<name>.sweep.partial.jsonl``: the per-sample JSON lines, in sample order (it becomes
  ``<name>.sweep.jsonl`` when the sweep ends);
- ``<name>.sweep.partial.json``: the campaign's fingerprint (sha256 of the task file's text,
  the model file's bytes and the ``[sweep]`` table as run: samples, seed, laws) and the length of
  an overlay row;
- ``<name>.sweep.partial.series``: float64 rows, the Rerun overlay's points of the first
  sim.campaign.rrd.OVERLAY_SAMPLES samples (the JSON lines keep only figures).

A sweep that is interrupted (SIGINT, SIGTERM) or crashes leaves them; ``--resume`` checks the
fingerprint (another campaign's files: one line, exit 2), drops a line or row cut short by a
crash, reads the samples done back into the tally and runs the rest. Every figure of a sample is
in its JSON line as Python's ``repr`` of the float, which reads back to the same float, and
nothing of a sample depends on another, so the resumed sweep's summary, table and worst sample
are those of an uninterrupted run, bit for bit (tests/unit/campaign/test_sweep.py). A sweep that ends removes
the three; one started without ``--resume`` starts them again.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

from rsplan.core.errors import TaskError
from sim.campaign.files import SweepFiles

LINES, STATE, SERIES = SweepFiles.PARTIAL


def fingerprint(task, spec) -> str:
    """sha256 of what decides a sweep's samples: the task text, the model's bytes, the spec."""
    h = hashlib.sha256()
    h.update(task.text.encode())
    h.update(Path(task.model_path).read_bytes())
    h.update(json.dumps({"samples": spec.samples, "seed": spec.seed, "rate": spec.require_pass_rate,
                         "perturb": [[p.key, p.body, p.law.kind, list(p.law.params)] for p in spec.perturb]},
                        sort_keys=True).encode())
    return h.hexdigest()


def line_of(o, figures: dict) -> str:
    """Sample ``o``'s JSON line (``figures``: sim.campaign.files.figures_of of its measured block)."""
    return json.dumps({"sample": o.index, "passed": o.passed, "diverged": o.diverged, "values": o.values,
                       "figures": figures, "measured": o.figures, "failures": list(o.failures)}) + "\n"


def outcome_of(line: dict):
    """The sim.campaign.batch.Outcome a JSON line was written from (without its base attitude series)."""
    from sim.campaign.batch import Outcome

    return Outcome(int(line["sample"]), line["values"], bool(line["passed"]), bool(line["diverged"]),
                   line["measured"], tuple(line["failures"]))


def _line_ok(raw: bytes, index: int) -> bool:
    """Whether ``raw`` is sample ``index``'s complete line as :func:`line_of` writes it (every key,
    of its type): a line that is not is where the unfinished sweep is cut, and redone from."""
    try:
        line = json.loads(raw)
        ok = (isinstance(line, dict) and line.get("sample") == index and type(line["sample"]) is int
              and isinstance(line["passed"], bool) and isinstance(line["diverged"], bool)
              and isinstance(line["values"], dict) and isinstance(line["figures"], dict)
              and isinstance(line["measured"], dict) and isinstance(line["failures"], list))
        if ok:
            outcome_of(line)
        return ok
    except (ValueError, KeyError, TypeError, AttributeError):
        return False


def check_resumable(folder: Path, state_name: str, print_: str, where: str) -> None:
    """Before any work: ``folder`` holds an unfinished sweep of fingerprint ``print_``; TaskError
    with one line otherwise."""
    state_path = Path(folder) / state_name
    if not state_path.is_file() or not (Path(folder) / state_name.replace(STATE, LINES)).is_file():
        raise TaskError(f"--resume: no unfinished sweep in {where} (no {state_name}); run without --resume")
    try:
        state = json.loads(state_path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        raise TaskError(f"--resume: {state_path} cannot be read; run without --resume to start again") from None
    if not isinstance(state, dict) or state.get("fingerprint") != print_:
        raise TaskError(f"--resume: the unfinished sweep in {where} is of another task, model or [sweep] "
                        "(its fingerprint differs); run without --resume to start again")


class Partial:
    """The three files of an unfinished sweep (see the module docstring)."""

    def __init__(self, files, print_: str, row_len: int, overlay_samples: int):
        self.lines, self.state, self.series = (files.final(s) for s in (LINES, STATE, SERIES))
        self.print, self.row_len, self.k = print_, int(row_len), int(overlay_samples)
        self._fh = self._sf = None

    def fresh(self) -> None:
        """Start the files empty (an older unfinished sweep's are overwritten)."""
        self.state.write_text(json.dumps({"fingerprint": self.print, "row_len": self.row_len}) + "\n",
                              encoding="utf-8")
        self._fh, self._sf = open(self.lines, "w", encoding="utf-8"), open(self.series, "wb")

    def _check_state(self, where: str):
        check_resumable(self.state.parent, self.state.name, self.print, where)
        state = json.loads(self.state.read_text(encoding="utf-8"))
        if state.get("row_len") != self.row_len:
            raise TaskError(f"--resume: the unfinished sweep in {where} recorded {state.get('row_len')} overlay "
                            f"points a sample, this one {self.row_len}; run without --resume to start again")

    def _valid(self, samples: int) -> tuple[int, int]:
        """(samples done, bytes of their lines): complete lines of indices 0, 1, ... in order."""
        done = size = 0
        with open(self.lines, "rb") as fh:
            for raw in fh:
                if not raw.endswith(b"\n") or done >= samples:
                    break
                if not _line_ok(raw, done):
                    break
                done, size = done + 1, size + len(raw)
        rows = self.series.stat().st_size // (8 * self.row_len) if self.series.is_file() else 0
        if rows < min(done, self.k):  # a crash between the two files: redo the samples without a row
            done = rows
            with open(self.lines, "rb") as fh:
                size = sum(len(next(fh)) for _ in range(done))
        return done, size

    def resume(self, samples: int, where: str):
        """Check and trim the files (TaskError, one line, for missing or foreign ones); an iterator
        of (Outcome, overlay row or None) of each sample done, in order, that leaves the files
        open for appending when it is through."""
        self._check_state(where)
        done, size = self._valid(samples)
        with open(self.lines, "r+b") as fh:
            fh.truncate(size)
        with open(self.series, "ab") as sf:
            sf.truncate(8 * self.row_len * min(done, self.k))
        return self._replay()

    def _replay(self):
        with open(self.lines, encoding="utf-8") as fh, open(self.series, "rb") as sf:
            for i, raw in enumerate(fh):
                row = np.frombuffer(sf.read(8 * self.row_len), float) if i < self.k else None
                yield outcome_of(json.loads(raw)), row
        self._fh, self._sf = open(self.lines, "a", encoding="utf-8"), open(self.series, "ab")

    def write(self, o, figures: dict, row) -> None:
        """Append sample ``o`` (its overlay row first: a row without its line is harmless)."""
        if o.index < self.k:
            self._sf.write(np.asarray(row, float).tobytes())
        self._fh.write(line_of(o, figures))

    def flush(self) -> None:
        self._sf.flush()
        self._fh.flush()

    def close(self) -> None:
        for f in (self._sf, self._fh):
            if f is not None:
                f.close()
        self._fh = self._sf = None

    def remove_side_files(self) -> None:
        """After the sweep ends (its lines renamed into ``.sweep.jsonl``)."""
        for p in (self.state, self.series):
            p.unlink(missing_ok=True)
