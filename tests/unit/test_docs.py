"""The documents: the README stays short and its links resolve, every generated block of docs/
has a renderer (docs/figures.py) and the benchmark tables are those the committed JSON gives.
The suite and paper blocks are checked against fresh runs in tests/e2e (test_verify.py,
test_paper_example.py)."""
from __future__ import annotations

import re
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "docs"))

import figures  # noqa: E402


def test_the_readme_is_short_and_its_links_resolve():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 250
    links = re.findall(r"\]\(([^)#]+)\)", text)
    assert links and all((ROOT / link).exists() for link in links if "://" not in link), links


def test_the_docs_links_resolve():
    bad = []
    for doc in sorted((ROOT / "docs").glob("*.md")):
        for link in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text(encoding="utf-8")):
            if "://" not in link and not (doc.parent / link).exists():
                bad.append(f"{doc.name}: {link}")
    assert bad == []


def test_every_block_has_a_renderer_and_every_renderer_a_block():
    found = figures.docs_blocks()
    assert set(found) - set(figures.BLOCKS) == set()
    assert set(figures.BLOCKS) - set(found) == set()


def test_the_benchmark_tables_are_fresh():
    names = [n for n, b in figures.BLOCKS.items() if b.source == "bench"]
    assert names and figures.stale(names, figures.Sources()) == []


def test_a_stale_block_is_found(tmp_path, monkeypatch):
    doc = tmp_path / "x.md"
    doc.write_text("a\n<!-- figures:integrators -->\n| old |\n<!-- /figures:integrators -->\nb\n", encoding="utf-8")
    monkeypatch.setattr(figures, "DOCS", tmp_path)
    assert figures.stale(["integrators"], figures.Sources()) == ["integrators"]
    figures.write(["integrators"], figures.Sources())
    assert figures.stale(["integrators"], figures.Sources()) == []
    assert doc.read_text(encoding="utf-8").startswith("a\n<!-- figures:integrators -->\n|")


def test_the_bracket_map_is_fresh(tmp_path):
    """docs/bracket_map.md is what docs/bracket_map.py writes now (the whole file is generated)."""
    import subprocess

    out = tmp_path / "bm.md"
    subprocess.run([sys.executable, str(ROOT / "docs" / "bracket_map.py"), "--out", str(out)], check=True,
                   capture_output=True, cwd=ROOT)
    assert out.read_text(encoding="utf-8") == (ROOT / "docs" / "bracket_map.md").read_text(encoding="utf-8")
