"""Regenerate the figures of docs/recordings.md from a current paper run.

    python docs/recording_figures.py [--check]

Runs ``rsplan run --out TMP`` (the embedded paper example), reads the files back (the MCAP's
summary, the RRD with Rerun's chunk reader) and rewrites the table between the
``<!-- figures:begin -->`` and ``<!-- figures:end -->`` lines of docs/recordings.md.
``--check`` prints the table and exits 1 if the file's differs, writing nothing.
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "recordings.md"
BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"


def run_paper(out: Path) -> dict[str, Path]:
    exe = Path(sys.executable).parent / "rsplan"
    cmd = [str(exe)] if exe.is_file() else [sys.executable, "-m", "sim"]
    subprocess.run(cmd + ["run", "--out", str(out)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return {p.suffix[1:]: p for p in out.iterdir() if p.suffix in (".mcap", ".rrd", ".json")}


def figures(paths: dict[str, Path]) -> list[tuple[str, str]]:
    import mcap.reader
    from rerun.chunk import RrdReader

    with open(paths["mcap"], "rb") as f:
        s = mcap.reader.make_reader(f).get_summary()
    counts = {c.topic: s.statistics.channel_message_counts[i] for i, c in s.channels.items()}
    meta = {}
    with open(paths["mcap"], "rb") as f:
        meta = {m.name: m.metadata for m in mcap.reader.make_reader(f).iter_metadata()}
    rec = meta["rsplan.recording"]
    chunks = RrdReader(paths["rrd"]).stream().to_chunks()
    data_entities = sorted({c.entity_path for c in chunks if c.entity_path.startswith(("/world", "/rs", "/plots", "/run"))})
    report = json.loads(paths["json"].read_text())
    per_sample = sorted(t for t, n in counts.items() if n == int(rec["samples"]))
    once = sorted(t for t, n in counts.items() if n == 1)
    return [
        ("run", f"`rsplan run` on the paper example, verdict {report.get('verdict')}"),
        ("samples recorded", f"{rec['samples']} (every {rec['stride']}th of the simulation's samples, plus extremes)"),
        ("MCAP topics", f"{len(counts)}: {len(per_sample)} with one message a sample, {len(once)} with one message"),
        ("MCAP messages", f"{s.statistics.message_count:,}".replace(",", " ")),
        ("MCAP schemas", ", ".join(sorted({sc.name for sc in s.schemas.values()}))),
        ("PGRS cells", f"{rec['pgrs']}"),
        ("RRD data entities", f"{len(data_entities)} (under /world, /rs, /plots, /run)"),
        ("RRD chunks", str(len(chunks))),
        ("`paper-3dof.mcap`", f"{paths['mcap'].stat().st_size / 1e6:.2f} MB"),
        ("`paper-3dof.rrd`", f"{paths['rrd'].stat().st_size / 1e6:.2f} MB"),
    ]


def table(rows) -> str:
    lines = [BEGIN, "| figure | value |", "| --- | --- |"]
    lines += [f"| {k} | {v} |" for k, v in rows]
    return "\n".join(lines + [END])


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true", help="compare only; exit 1 on a difference")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="rsplan-figures-") as tmp:
        new = table(figures(run_paper(Path(tmp))))
    text = DOC.read_text()
    if BEGIN not in text or END not in text:
        print(f"{DOC}: no {BEGIN} ... {END} block", file=sys.stderr)
        return 2
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    updated = head + new + tail
    print(new)
    if args.check:
        return 0 if updated == text else 1
    DOC.write_text(updated)
    return 0


if __name__ == "__main__":
    sys.exit(main())
