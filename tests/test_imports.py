"""The package's modules import one another without a circle.

Two checks.  The static one reads every module of ``python/sphysics2d``
with ``ast`` and follows every import of a package module, those at the
top of a module and those inside its functions (which run later, but still
make the modules depend on each other), plus the names the package's
``__init__`` imports on first use: the graph must have no cycle, so the
modules form layers.  The dynamic one imports each module alone in a
fresh interpreter, in which a circle at import time would fail as a
partially initialised module, and checks that the case readers and the
generator load no compiled core.
"""

from __future__ import annotations

import ast
import functools
import json
import subprocess
import sys
from pathlib import Path

import sphysics2d
from conftest import REPO

PACKAGE = REPO / "python" / "sphysics2d"
#: Modules that must import without the compiled core.
CORE_FREE = ["sphysics2d", "sphysics2d.input.casefile",
             "sphysics2d.input.generator", "sphysics2d.input.case",
             "sphysics2d.input.spec", "sphysics2d.input.sphysics_bridge",
             "sphysics2d.io.sphysics_io", "sphysics2d.io.dataset",
             "sphysics2d.options", "sphysics2d.paths", "sphysics2d.limits"]


def module_files() -> dict[str, Path]:
    """Every module of the package by dotted name."""
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _type_checking_imports(tree: ast.AST) -> set[ast.AST]:
    """The imports under ``if TYPE_CHECKING:`` (for annotations only; they
    never run)."""
    out: set[ast.AST] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            out.update(n for stmt in node.body for n in ast.walk(stmt)
                       if isinstance(n, (ast.Import, ast.ImportFrom)))
    return out


@functools.lru_cache(maxsize=1)
def _graph() -> dict[str, frozenset[str]]:
    files = module_files()
    graph: dict[str, frozenset[str]] = {}
    for name, path in files.items():
        tree = ast.parse(path.read_text(), str(path))
        skip = _type_checking_imports(tree)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        deps: set[str] = set()
        for node in ast.walk(tree):
            if node in skip:
                continue
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name in files)
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - node.level + 1]
                    target = ".".join(base + ([node.module] if node.module
                                              else []))
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    if sub in files:
                        deps.add(sub)            # a module of the package
                    elif alias.name.startswith("_core"):
                        pass                     # the compiled extension
                    elif target in files:
                        deps.add(target)         # a name of a module
        graph[name] = frozenset(deps - {name})
    # what the package's top level imports when a name is first used
    graph["sphysics2d"] |= set(sphysics2d._PUBLIC.values())
    return graph


def import_graph() -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in its text)."""
    return {k: set(v) for k, v in _graph().items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """A cycle of the graph as the list of its modules, or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for dep in sorted(graph.get(node, ())):
            if state.get(dep) == 1:
                return stack[stack.index(dep):] + [dep]
            if dep not in state:
                found = visit(dep)
                if found:
                    return found
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            found = visit(node)
            if found:
                return found
    return None


def test_the_graph_sees_the_imports():
    graph = import_graph()
    assert "sphysics2d.input.spec" in graph["sphysics2d.simulation"]
    # an import inside a function counts
    assert "sphysics2d.io.restart" in graph["sphysics2d.simulation"]
    assert "sphysics2d.runner" in graph["sphysics2d"]


def test_a_cycle_would_be_found():
    graph = import_graph()
    graph["sphysics2d.input.spec"] = {"sphysics2d.simulation"}
    assert find_cycle(graph) is not None


def test_no_module_imports_one_that_imports_it_back():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import circle: " + " -> ".join(cycle)


_ISOLATED = r"""
import importlib, json, sys
name = sys.argv[1]
importlib.import_module(name)
print(json.dumps("sphysics2d._core" in sys.modules))
"""


def test_each_module_imports_alone(tmp_path):
    """Each module in a fresh interpreter of its own (four at a time)."""
    names = [n for n in sorted(module_files()) if n != "sphysics2d.__main__"]
    failures, loads_core = [], []
    for start in range(0, len(names), 4):
        batch = {n: subprocess.Popen([sys.executable, "-c", _ISOLATED, n],
                                     stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE, text=True,
                                     cwd=tmp_path)
                 for n in names[start:start + 4]}
        for name, proc in batch.items():
            out, err = proc.communicate(timeout=120)
            if proc.returncode:
                failures.append(f"{name}:\n{err[-2000:]}")
            elif name in CORE_FREE and json.loads(out):
                loads_core.append(name)
    assert not failures, "\n".join(failures)
    assert not loads_core, f"these load the compiled core: {loads_core}"
