"""The package's layers, read from the source: no import cycles, nothing imports the command line, the
reproductions' orchestrators are imported by the command line only.

The import graph is built here from the files' syntax (``ast``), not by importing them, so a cycle that
Python resolves by import order (or a lazy import inside a function) is still seen. Module-level imports
count for the cycles (imports under ``if TYPE_CHECKING:`` are for annotations and never run); every import,
module-level or inside a function, counts for the direction rules.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "raildrive"


def _module_name(path: Path) -> tuple[str, str]:
    """(module, package the relative imports start from) of a source file."""
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    if parts[-1] == "__init__":
        name = ".".join(parts[:-1])
        return name, name
    name = ".".join(parts)
    return name, name.rsplit(".", 1)[0]


def _imports(nodes, package: str) -> set[str]:
    """Dotted names an import statement may bind: the module and ``module.name`` for each name."""
    found: set[str] = set()
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            found.add(module)
            found.update(f"{module}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
    return found


def _module_level(body) -> list[ast.stmt]:
    """Import statements that run when the module is imported (not those under ``if TYPE_CHECKING:``)."""
    out: list[ast.stmt] = []
    for node in body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            out.append(node)
        elif isinstance(node, ast.If):
            if "TYPE_CHECKING" not in ast.unparse(node.test):
                out += _module_level(node.body) + _module_level(node.orelse)
        elif isinstance(node, ast.Try):
            out += _module_level(node.body) + _module_level(node.orelse) + _module_level(node.finalbody)
            for handler in node.handlers:
                out += _module_level(handler.body)
    return out


def _graphs() -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(module-level import graph, graph of every import) between raildrive's own modules."""
    trees = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        name, package = _module_name(path)
        trees[name] = (ast.parse(path.read_text(encoding="utf-8")), package)
    top, every = {}, {}
    for name, (tree, package) in trees.items():
        nodes = [n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
        every[name] = {m for m in _imports(nodes, package) if m in trees and m != name}
        top[name] = {m for m in _imports(_module_level(tree.body), package) if m in trees and m != name}
    return top, every


TOP, EVERY = _graphs()


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on_stack.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on_stack:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                component = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    component.append(w)
                    if w == v:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return found


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_the_cycle_finder_finds_a_cycle():
    # the finder itself, on a hand-made graph: a -> b -> c -> a is one cycle, d hangs off it
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert _cycles(graph) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_the_package():
    assert len(TOP) > 100 and "raildrive.cli.main" in TOP
    assert "raildrive.reproduce.resonance_record" in TOP["raildrive.report.resonance"]


def test_no_module_level_import_cycles():
    assert _cycles(TOP) == []


def test_nothing_below_the_command_line_imports_it():
    upward = sorted((a, b) for a, deps in EVERY.items() for b in deps if _layer(b) == "cli" and _layer(a) != "cli")
    assert upward == []


@pytest.mark.parametrize("orchestrator", ["raildrive.reproduce.resonance", "raildrive.reproduce.adhesion"])
def test_the_reproductions_are_driven_from_the_command_line_only(orchestrator):
    # figures and reports read the record (a leaf module), never the module that runs the study
    users = sorted(a for a, deps in EVERY.items() if orchestrator in deps and _layer(a) != "reproduce")
    assert all(_layer(a) == "cli" for a in users), users


def test_the_reproductions_hold_no_command_line():
    for path in sorted((PACKAGE / "reproduce").glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        imported = _imports([n for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))], "")
        assert "argparse" not in imported, path.name
        calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "print"]
        assert calls == [], f"{path.name} prints (the command line does that)"
