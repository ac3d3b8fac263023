"""What a sweep writes: the summary, the per-sample table and the worst sample, as one set.

- ``DIR/<name>.sweep.jsonl``: one JSON line per sample (its drawn values, pass, the measured
  block of ``rsplan run``, the failures), written as each batch finishes;
- ``DIR/<name>.sweep.parquet`` (with pyarrow, the ``sweep`` extra) or ``.sweep.csv`` without it:
  one row per sample, its perturbation and its figures;
- ``DIR/<name>.sweep.json``: pass rate with a Wilson 95 % interval, and for each of the campaign's
  figures (planar, :data:`FIGURES`: peak |Psi0|, the end-effector errors and the momenta;
  spatial, sim.campaign.spatial.FIGURES: the peak base rotation, measured - predicted, the
  end-effector error and the momenta): mean, p50, p95, p99, max;
- ``DIR/<name>.worst.toml`` and ``.worst.xml``: the worst sample (see :func:`worst_task_text`),
  which ``rsplan sweep`` and ``rsplan run`` both replay bit for bit;
- ``DIR/<name>.sweep.png``: the histogram of peak |Psi0| (spatial: of the peak base rotation) with
  the limits (sim.campaign.plot, with matplotlib, the ``sweep`` extra) and ``DIR/<name>.sweep.rrd``:
  every sample's base attitude (spatial: rotation angle) on one plot (sim.campaign.rrd).

Every file is written under a temporary name beside its final one and renamed into place only
when all are written (sim.recording.files.temp_beside); a sweep that stops leaves nothing new but its
unfinished samples (sim.campaign.resume), which ``--resume`` continues.
"""
from __future__ import annotations

import json
import math
import stat
import tomllib
from pathlib import Path

import numpy as np

from sim.errors import SimError
from sim.recording.files import WriterLock, check_folder, remove_made, temp_beside

FIGURES = {"peak_base_attitude_deg": "deg", "ee_position_error_m_max": "m", "ee_attitude_error_deg_max": "deg",
           "linear_momentum_max": "kg m/s", "angular_momentum_max": "kg m^2/s"}
Z95 = 1.959963984540054


def figures_of(measured: dict) -> dict:
    """The sweep's figures of one sample's measured block (empty for a diverged sample)."""
    if not measured:
        return {k: math.nan for k in FIGURES}
    ba = measured["base_attitude_deg"]
    out = {"peak_base_attitude_deg": max(abs(ba["min"]), abs(ba["max"]))}
    out.update({k: float(measured[k]) for k in FIGURES if k != "peak_base_attitude_deg"})
    return out


def wilson(passed: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a pass rate (95 % by default)."""
    if n == 0:
        return 0.0, 1.0
    p = passed / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return max(0.0, mid - half), min(1.0, mid + half)


def stats(values) -> dict:
    """mean, p50, p95, p99, max of the finite ``values`` (None each when there are none)."""
    v = np.asarray([x for x in values if math.isfinite(x)], float)
    if not len(v):
        return {k: None for k in ("mean", "p50", "p95", "p99", "max")}
    p50, p95, p99 = np.percentile(v, [50, 95, 99])
    return {"mean": float(v.mean()), "p50": float(p50), "p95": float(p95), "p99": float(p99), "max": float(v.max())}


class SweepFiles:
    """The set of files of one sweep in ``out_dir`` (see the module docstring)."""

    SUFFIXES = (".sweep.json", ".sweep.jsonl", ".sweep.parquet", ".sweep.csv", ".worst.toml", ".worst.xml",
                ".sweep.png", ".sweep.rrd")
    PARTIAL = (".sweep.partial.jsonl", ".sweep.partial.json", ".sweep.partial.series")  # sim.campaign.resume's

    def __init__(self, out_dir, name: str):
        self.out_dir, self.name = Path(out_dir), name
        self.temps: dict[str, Path] = {}
        self.kept: set[Path] = set()  # adopted files: renamed on commit, left alone on discard

    def final(self, suffix: str) -> Path:
        return self.out_dir / f"{self.name}{suffix}"

    def check(self):
        """Before any work: the folder takes the sweep's files, and no other command writes this
        sweep's files there now (sim.recording.files.WriterLock). The folder is made here; the
        folders made are removed again by :meth:`release` when the sweep wrote nothing."""
        check_folder(self.out_dir, f"{self.name}.sweep.partial.series")
        self.lock = WriterLock(self.out_dir, f"{self.name}.sweep", "sweep").acquire()
        for suffix in self.SUFFIXES + self.PARTIAL:  # a folder would fail the commit, a FIFO block the writes
            try:
                mode = self.final(suffix).lstat().st_mode
            except FileNotFoundError:
                continue
            if not stat.S_ISREG(mode):
                self.lock.release()
                raise SimError(f"--out: {self.final(suffix)} exists and is not a file; remove it or choose another "
                               "folder")
        missing, self.made = self.out_dir, []
        while not missing.exists() and missing != missing.parent:
            self.made.append(missing)
            missing = missing.parent
        self.out_dir.mkdir(parents=True, exist_ok=True)

    def release(self):
        """The sweep is over, however it ended: the folders it made and left empty go, the lock too."""
        remove_made(getattr(self, "made", []))
        self.made = []
        lock = getattr(self, "lock", None)
        if lock is not None:
            lock.release()

    def temp(self, suffix: str) -> Path:
        if suffix not in self.temps:
            temp_beside(self.final(suffix), register=lambda path: self.temps.__setitem__(suffix, path))
        return self.temps[suffix]

    def adopt(self, suffix: str, path: Path) -> None:
        """``path`` becomes ``suffix``'s file at :meth:`commit`; :meth:`discard` leaves it (the
        unfinished sweep's JSON lines, sim.campaign.resume)."""
        self.temps[suffix] = Path(path)
        self.kept.add(Path(path))

    def commit(self) -> dict[str, Path]:
        """Rename every temporary into place; remove the older sweep's files this one does not write."""
        done = {}
        for suffix, tmp in self.temps.items():
            tmp.replace(self.final(suffix))
            done[suffix] = self.final(suffix)
        for suffix in self.SUFFIXES:
            if suffix not in done and self.final(suffix).is_file():
                self.final(suffix).unlink()
        self.temps, self.kept = {}, set()
        return done

    def discard(self):
        for tmp in self.temps.values():
            if tmp in self.kept:
                continue
            try:
                tmp.unlink()
            except OSError:
                pass
        self.temps, self.kept = {}, set()


def write_table(files: SweepFiles, jsonl: Path, labels: list[str]) -> str:
    """The per-sample table from the JSON lines: Parquet with pyarrow, else CSV; its suffix."""
    rows = []
    with open(jsonl, encoding="utf-8") as fh:
        for line in fh:
            s = json.loads(line)
            row = {"sample": s["sample"], "passed": s["passed"], "diverged": s["diverged"]}
            for label in labels:
                for j, x in enumerate(s["values"].get(label, [])):
                    row[label if len(s["values"][label]) == 1 else f"{label}[{j}]"] = x
            row.update(s["figures"])
            rows.append(row)
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        import csv

        with open(files.temp(".sweep.csv"), "w", encoding="utf-8", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)
        return ".sweep.csv"
    pq.write_table(pa.Table.from_pylist(rows), files.temp(".sweep.parquet"))
    return ".sweep.parquet"


def _key(k: str) -> str:
    return k if k and all(c.isascii() and (c.isalnum() or c in "_-") for c in k) else json.dumps(k)


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_toml_value(x)}" for k, x in v.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def toml_text(data: dict, prefix: str = "") -> str:
    """A TOML document of ``data`` (plain values, lists, inline tables in lists, sub-tables)."""
    lines = [f"{_key(k)} = {_toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            head = f"{prefix}{_key(k)}"
            lines.append(f"\n[{head}]")
            lines.append(toml_text(v, head + "."))
    return "\n".join(x for x in lines if x)


def worst_task_text(task, outcome, xml_name: str | None) -> str:
    """The worst sample as a task file: the task as it was, the planning model by its absolute
    path, ``[sweep]`` replaced by one sample of fixed laws (the sample's own draws, so
    ``rsplan sweep`` of the file replays it: the same figures, bit for bit), and ``[sim]`` set so
    that ``rsplan run`` executes the sample as the sweep did (the same figures, bit for bit): the
    controller on the nominal model (``controller_model``), physics on the nominal model edited
    by the sample's draws (``[sim.perturb]``, as sim.campaign.batch edits it; the ``.worst.xml``,
    rounded by MjSpec.to_xml, is for other tools), the sample's start offsets."""
    data = tomllib.loads(task.text)
    data["name"] = f"{task.name}.worst"
    data["model"] = str(task.model_path)
    data.pop("expect", None)
    perturb: dict = {}
    for p in task.sweep.perturb:
        entry = {"fixed": outcome.values[p.label]}
        if p.body is not None:
            perturb.setdefault(p.key, []).append({"body": p.body, **entry})
        else:
            perturb[p.key] = entry
    data["sweep"] = {"samples": 1, "seed": task.sweep.seed, "require_pass_rate": 1.0, "perturb": perturb}
    data["sim"] = _worst_sim(data.get("sim", {}), task, outcome.values)
    xml = (f"# {xml_name} is the perturbed model as MjSpec.to_xml writes it (6 significant digits), for other\n"
           "# tools: it is not what runs here.\n") if xml_name is not None else ""
    head = (f"# The worst of {task.sweep.samples} samples of {task.source} (sample {outcome.index}, seed "
            f"{task.sweep.seed}): `rsplan sweep` of this file\n"
            "# replays it exactly, and so does `rsplan run`: the controller on the nominal model ([sim] controller_model),\n"
            "# physics on the nominal model edited by the sample's draws ([sim.perturb], as the sweep edits it), from\n"
            "# the sample's start ([sim] start_*_offset_deg).\n" + xml)
    return head + toml_text(data) + "\n"


def _worst_sim(sim: dict, task, values: dict) -> dict:
    """The worst task's ``[sim]``: the task's settings and tolerances, with the sample's controller
    model, model changes and start offsets (any of the task's own replaced)."""
    sim = {k: v for k, v in sim.items() if k not in ("model", "controller_model", "perturb", "start_joints_offset_deg",
                                                     "start_base_attitude_offset_deg")}
    sim["controller_model"] = str(task.model_path)
    for key in ("start_joints_offset_deg", "start_base_attitude_offset_deg"):
        if key in values:
            v = [float(x) for x in values[key]]
            sim[key] = v if key == "start_joints_offset_deg" else v[0]
    changes = {p.label: [float(x) for x in values[p.label]] for p in task.sweep.perturb
               if p.body is not None or p.key == "payload_kg"}
    if changes:
        sim["perturb"] = changes
    return sim


def worst_xml(task, model) -> str | None:
    """The perturbed ``model``'s inertials written into the task's MJCF (MjSpec.to_xml); None for URDF."""
    import mujoco

    if Path(task.model_path).suffix.lower() == ".urdf":
        return None
    spec = mujoco.MjSpec.from_file(str(task.model_path))
    for b in range(1, model.nbody):
        body = spec.body(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b))
        if body is None:
            continue
        body.explicitinertial = True
        body.mass = float(model.body_mass[b])
        body.ipos = [float(x) for x in model.body_ipos[b]]
        body.iquat = [float(x) for x in model.body_iquat[b]]
        body.inertia = [float(x) for x in model.body_inertia[b]]
        body.fullinertia = [math.nan] + [0.0] * 5
    return spec.to_xml()
