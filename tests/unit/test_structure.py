"""The house rules of rsplan/ and sim/, checked on their source (the AST), so a change that
breaks one fails here instead of in a review:

- imports run one way: no circle between project modules (function-local imports included, so a
  circle cannot hide behind one), rsplan never imports sim, and no module imports a private
  (underscored) name of another;
- the joint count is compared with 3 in one place only, the chain kinds (rsplan/planar/kinds.py), and
  the spatial pipeline never compares it with a number (its kind, rsplan.spatial.kinds.SpatialKind,
  says how many joints are spare);
- no function is longer than 80 lines unless its docstring says why ("Long because");
- the packages are layers (rsplan: core <- model <- tasks, timing <- planar, spatial <- hold,
  reports <- planners <- pipeline; sim: errors <- physics <- recording <- runs, summary <-
  pipelines <- campaign <- api <- cli), each importing only from the layers below it, and the
  planar and the spatial method never import each other;
- a task's pipeline (planar or spatial) is chosen in one place, rsplan.pipeline: no other module
  asks whether a task or a plan is of one kind or the other;
- no issue number stands in code, comments or docstrings, nor in the task files and models.
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("rsplan", "sim")
MAX_LINES = 80


def _modules() -> dict[str, Path]:
    out = {}
    for pkg in PACKAGES:
        for p in sorted((ROOT / pkg).rglob("*.py")):
            parts = p.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = p
    return out


MODULES = _modules()


def _runtime_nodes(tree):
    """Every node of the module but those under ``if TYPE_CHECKING:`` (imports for annotations
    only, which never run)."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING":
            skip |= {id(n) for b in node.body for n in ast.walk(b)}
    return [n for n in ast.walk(tree) if id(n) not in skip]


def _imports(name: str, path: Path) -> list[tuple[str, list[str], int]]:
    """(imported project module, names taken from it, line) for every import that runs."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    pkg = name if path.stem == "__init__" else name.rsplit(".", 1)[0]  # the package a relative import starts in
    out = []
    for node in _runtime_nodes(tree):
        if isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = pkg + ("." + base if base else "")
            names = [a.name for a in node.names]
            if base in MODULES:
                # "from . import x" or "from rsplan import x" may name submodules.
                subs = [f"{base}.{n}" for n in names if f"{base}.{n}" in MODULES]
                out += [(s, [], node.lineno) for s in subs]
                rest = [n for n in names if f"{base}.{n}" not in MODULES]
                if rest:
                    out.append((base, rest, node.lineno))
        elif isinstance(node, ast.Import):
            out += [(a.name, [], node.lineno) for a in node.names if a.name in MODULES]
    return out


GRAPH = {m: sorted({t for t, _, _ in _imports(m, p) if t != m}) for m, p in MODULES.items()}


def _cycle() -> list[str] | None:
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in GRAPH[m]:
            if state.get(t) == 1:
                return stack[stack.index(t):] + [t]
            if t not in state:
                found = visit(t)
                if found:
                    return found
        stack.pop()
        state[m] = 2
        return None

    for m in GRAPH:
        if m not in state:
            found = visit(m)
            if found:
                return found
    return None


def test_the_checker_sees_the_packages():
    assert {"rsplan.planners.planar", "rsplan.planar.kinds", "sim.physics.execute", "sim.recording.record"} <= set(MODULES)
    assert "rsplan.planar.kinematics" in GRAPH["rsplan.planar.kinds"] and "rsplan.planar.kinds" in GRAPH["rsplan.planners.planar"]


def test_no_import_circle():
    assert _cycle() is None, " -> ".join(_cycle())


def test_rsplan_never_imports_sim():
    bad = [(m, t) for m, ts in GRAPH.items() if m.startswith("rsplan") for t in ts if t.startswith("sim")]
    assert bad == []


def test_no_module_imports_a_private_name_of_another():
    bad = [(m, t, n, line) for m, p in MODULES.items() for t, names, line in _imports(m, p)
           for n in names if n.startswith("_") and t != m]
    assert bad == []


def _compares_joint_count_with_3(node: ast.Compare) -> bool:
    parts = [node.left, *node.comparators]

    def count(e):  # n, kin.n, chain.n, self.n, or n - 3
        if isinstance(e, ast.Name) and e.id == "n" or isinstance(e, ast.Attribute) and e.attr == "n":
            return True
        return isinstance(e, ast.BinOp) and (count(e.left) or count(e.right))

    def three(e):  # 3, n - 3, or (6 if held else 3)
        if isinstance(e, ast.Constant) and e.value == 3:
            return True
        if isinstance(e, ast.IfExp):
            return three(e.body) or three(e.orelse)
        return isinstance(e, ast.BinOp) and isinstance(e.right, ast.Constant) and e.right.value == 3

    return any(three(e) for e in parts) and any(count(e) for e in parts)


def _compares_joint_count_with_a_number(node: ast.Compare) -> bool:
    def count(e):
        if isinstance(e, ast.Name) and e.id == "n" or isinstance(e, ast.Attribute) and e.attr == "n":
            return True
        return isinstance(e, ast.BinOp) and (count(e.left) or count(e.right))

    def number(e):
        if isinstance(e, ast.Constant) and type(e.value) is int:
            return True
        if isinstance(e, ast.IfExp):
            return number(e.body) or number(e.orelse)
        return isinstance(e, ast.BinOp) and (number(e.left) or number(e.right))

    parts = [node.left, *node.comparators]
    return any(count(e) for e in parts) and any(number(e) for e in parts)


def test_the_joint_count_is_tested_in_the_chain_kinds_only():
    found = {}
    for m, p in MODULES.items():
        tree = ast.parse(p.read_text(encoding="utf-8"))
        hits = [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Compare) and _compares_joint_count_with_3(n)]
        if hits:
            found[m] = hits
    assert set(found) == {"rsplan.planar.kinds"}, found
    tree = ast.parse(MODULES["rsplan.planar.kinds"].read_text(encoding="utf-8"))
    kind_of = next(f for f in ast.walk(tree) if isinstance(f, ast.FunctionDef) and f.name == "kind_of")
    assert all(kind_of.lineno <= line <= kind_of.end_lineno for line in found["rsplan.planar.kinds"])


# The spatial pipeline's stages: every spatial module but the chain reader (rsplan.spatial.chain
# checks the model's degrees of freedom) and the closed form that decides a kind
# (rsplan.spatial.reach.shell_of: a spherical-wrist shell has six joints).
SPATIAL_PIPELINE = tuple(m for m in MODULES if (m.startswith("rsplan.spatial.") or m.endswith(".spatial"))
                         and m not in ("rsplan.spatial.chain", "rsplan.spatial.reach"))


def test_the_spatial_pipeline_asks_its_chain_kind_not_the_joint_count():
    found = {}
    for m in SPATIAL_PIPELINE:
        tree = ast.parse(MODULES[m].read_text(encoding="utf-8"))
        hits = [ast.unparse(n) for n in ast.walk(tree)
                if isinstance(n, ast.Compare) and _compares_joint_count_with_a_number(n)]
        if hits:
            found[m] = hits
    assert found == {}


def test_the_checks_catch_what_they_are_for():
    def cmp(src):
        return ast.parse(src).body[0].value

    assert _compares_joint_count_with_3(cmp("chain.n <= (6 if held else 3)"))
    assert _compares_joint_count_with_3(cmp("n - 3 > 0")) and not _compares_joint_count_with_3(cmp("n > 4"))
    assert _compares_joint_count_with_a_number(cmp("chain.n > task_dim + 1"))
    assert not _compares_joint_count_with_a_number(cmp("chain.n > kind.rows"))


@pytest.mark.parametrize("module", sorted(MODULES))
def test_functions_are_short_or_say_why(module):
    tree = ast.parse(MODULES[module].read_text(encoding="utf-8"))
    long = [(f.name, f.end_lineno - f.lineno + 1) for f in ast.walk(tree)
            if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef)) and f.end_lineno - f.lineno + 1 > MAX_LINES
            and "Long because" not in (ast.get_docstring(f) or "")]
    assert long == []


LAYERS = {  # package -> rank: a package imports only from packages of a lower rank
    "rsplan.core": 0, "rsplan.model": 1, "rsplan.tasks": 2, "rsplan.timing": 2, "rsplan.planar": 3,
    "rsplan.spatial": 3, "rsplan.hold": 4, "rsplan.reports": 4, "rsplan.planners": 5, "rsplan.pipeline": 6,
    "rsplan": 7, "sim.errors": 10, "sim.physics": 11, "sim.recording": 12, "sim.runs": 13, "sim.summary": 13,
    "sim.pipelines": 14, "sim.campaign": 15, "sim.api": 16, "sim": 17, "sim.cli": 18, "sim.pytest_plugin": 19,
    "sim.__main__": 19,
}


def _layer(module: str) -> str:
    return ".".join(module.split(".")[:2])


def test_every_module_is_in_a_layer():
    assert sorted({_layer(m) for m in MODULES} - set(LAYERS)) == []


def test_the_packages_are_layers():
    bad = [(m, t) for m, ts in GRAPH.items() for t in ts
           if _layer(m) != _layer(t) and not LAYERS[_layer(m)] > LAYERS[_layer(t)]]
    assert bad == []


KIND_TYPES = {"Task", "SpatialTask", "Plan", "SpatialPlan"}


def _kind_questions(tree) -> list[str]:
    """Every isinstance(x, T) with T a task or plan type: a question of which pipeline x is of."""
    out = []
    for n in ast.walk(tree):
        if isinstance(n, ast.Call) and isinstance(n.func, ast.Name) and n.func.id == "isinstance" and len(n.args) == 2:
            names = {e.id if isinstance(e, ast.Name) else getattr(e, "attr", None)
                     for e in (n.args[1].elts if isinstance(n.args[1], ast.Tuple) else [n.args[1]])}
            if names & KIND_TYPES:
                out.append(ast.unparse(n))
    return out


def test_the_pipeline_is_chosen_in_one_place():
    found = {m: q for m, p in MODULES.items() if (q := _kind_questions(ast.parse(p.read_text(encoding="utf-8"))))}
    assert set(found) == {"rsplan.pipeline"}, found
    assert _kind_questions(ast.parse("isinstance(task, SpatialTask)")) and not _kind_questions(ast.parse("isinstance(x, dict)"))


ISSUE_NUMBER = re.compile(r"\b[Ii]ssues? ?#?\d+|\(#\d+\)")


def test_no_issue_numbers():
    files = [p for d in ("rsplan", "sim", "tests", "benchmarks") for p in (ROOT / d).rglob("*.py")]
    files += [p for d in ("tasks", "mjcf") for p in (ROOT / d).rglob("*") if p.suffix in (".toml", ".xml", ".urdf")]
    files += sorted((ROOT / "docs").glob("*.py"))
    files = [p for p in files if p != Path(__file__).resolve()]  # this file's own examples below
    bad = [f"{p.relative_to(ROOT)}:{i}" for p in files
           for i, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1) if ISSUE_NUMBER.search(line)]
    assert bad == []
    assert ISSUE_NUMBER.search("(issue 14, item 3)") and ISSUE_NUMBER.search("Issue 6 §2") and not ISSUE_NUMBER.search("tissue")
