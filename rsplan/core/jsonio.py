"""Reports as JSON files: one text form, written atomically."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"{type(o).__name__} is not JSON serializable")


def json_text(data: dict) -> str:
    """A report as JSON text: indented, NaN refused, numpy values as numbers, a final newline."""
    return json.dumps(data, indent=2, allow_nan=False, default=_json_default) + "\n"


WALL_KEYS = ("timings_s",)  # a report's top-level keys that hold wall-clock times
SIM_WALL_KEYS = ("wall_s", "real_time_factor", "timings_s")  # and those of its ``sim`` block


def without_wall_times(report: dict) -> dict:
    """``report`` less what the wall clock decides (the planning stages' times, the simulation's wall
    time and real-time factor): the copy the recordings attach, so that two runs of one task write
    identical recordings. Everything else is the report's."""
    out = {k: v for k, v in report.items() if k not in WALL_KEYS}
    if isinstance(out.get("sim"), dict):
        out["sim"] = {k: v for k, v in out["sim"].items() if k not in SIM_WALL_KEYS}
    return out


def write_json_atomic(path: str | Path, data: dict) -> Path:
    """Write JSON to a temporary file beside ``path`` and rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json_text(data)  # before the temporary: a report that cannot be written leaves nothing
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        # mkstemp creates 0600; give the report the permissions a plain open() would.
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path
