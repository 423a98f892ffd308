"""The package's layering, read from the source (an AST walk; lazy imports count).

Layers, lowest first: ``errors`` (and the other base modules) -> ``geometry`` -> ``scenario``
-> ``evaluation`` -> ``planning`` -> ``online`` -> ``maps`` -> ``plotting`` -> ``api`` ->
``demo`` -> ``cli``. The yardsticks (``evaluation``) sit below the planners: every planner's
output can be checked by them, and the no-upward rule keeps them from depending on any
planner. A module may import its own layer and the layers below; the import graph
has no cycle; ``evaluation`` imports neither ``planning`` nor ``online``; nothing below
``plotting`` imports matplotlib. The one upward step allowed is a result's ``.plot()``
hand-off, a lazy import of ``gwac.plotting`` inside the methods named in ``PLOT_HANDOFFS``.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import gwac

PKG = Path(gwac.__file__).parent

#: layer of each top-level part of the package (a subpackage or a module)
LAYERS = {
    "_version": 0, "errors": 0, "_jit": 0, "_rng": 0, "progress": 0, "_optional": 0,
    "geometry": 1,
    "scenario": 2,
    "evaluation": 3,
    "planning": 4,
    "online": 5,
    "maps": 6,
    "bench": 6,
    "plotting": 7,
    "api": 8,
    "demo": 9,
    "cli": 10,
    "__init__": 11,  # the package root: lazy re-exports of the API
}
#: (module, qualified function) pairs allowed to import gwac.plotting lazily
PLOT_HANDOFFS = {
    ("gwac.planning.result", "PlanResult.plot"),
    ("gwac.online.run", "Run.plot"),
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


MODULES = _modules()


def _resolve(importer: str, is_pkg: bool, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    base = importer.split(".")
    if not is_pkg:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


class _Imports(ast.NodeVisitor):
    """Every import in a module, with the function (qualified name) it sits in."""

    def __init__(self, name: str, is_pkg: bool):
        self.name, self.is_pkg = name, is_pkg
        self.scope: list[str] = []
        self.found: list[tuple[str, str, bool]] = []  # (imported module, scope, lazy)

    def _add(self, target: str) -> None:
        self.found.append((target, ".".join(self.scope), bool(self.scope)))

    def visit_FunctionDef(self, node):  # noqa: N802 - ast API
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()

    visit_AsyncFunctionDef = visit_FunctionDef

    def visit_ClassDef(self, node):  # noqa: N802
        self.scope.append(node.name)
        self.generic_visit(node)
        self.scope.pop()

    def visit_Import(self, node):  # noqa: N802
        for alias in node.names:
            self._add(alias.name)

    def visit_ImportFrom(self, node):  # noqa: N802
        base = _resolve(self.name, self.is_pkg, node)
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            self._add(sub if sub in MODULES else base)

    def visit_Call(self, node):  # noqa: N802 - import_module(".x", __name__) in lazy inits
        f = node.func
        fname = f.id if isinstance(f, ast.Name) else getattr(f, "attr", "")
        if fname == "import_module" and node.args and isinstance(node.args[0], ast.Constant):
            target = node.args[0].value
            if isinstance(target, str) and target.startswith("."):
                pkg = self.name if self.is_pkg else self.name.rsplit(".", 1)[0]
                self._add(f"{pkg}{target}" if f"{pkg}{target}" in MODULES else pkg)
            elif isinstance(target, str) and "{" not in target:
                self._add(target)
        self.generic_visit(node)


def _imports(name: str) -> list[tuple[str, str, bool]]:
    path = MODULES[name]
    v = _Imports(name, path.name == "__init__.py")
    v.visit(ast.parse(path.read_text(), filename=str(path)))
    return v.found


GRAPH = {name: _imports(name) for name in MODULES}


def _layer(module: str) -> int:
    parts = module.split(".")
    if parts == ["gwac"]:
        return LAYERS["__init__"]
    return LAYERS[parts[1]]


def _lazy_root_reexports(name: str, target: str) -> bool:
    """The package root (and subpackage inits) import their own modules lazily: allowed."""
    return name == "gwac" and target.startswith("gwac.")


def test_every_part_of_the_package_has_a_layer():
    parts = {m.split(".")[1] for m in MODULES if m != "gwac"}
    assert parts <= set(LAYERS), f"no layer for {sorted(parts - set(LAYERS))}"


def test_no_upward_import():
    bad = []
    for name, imports in GRAPH.items():
        for target, scope, lazy in imports:
            if not target.startswith("gwac") or _lazy_root_reexports(name, target):
                continue
            if target == "gwac":
                bad.append(f"{name} imports the package root gwac (import the module instead)")
                continue
            if _layer(target) > _layer(name):
                if lazy and (name, scope) in PLOT_HANDOFFS and target.startswith("gwac.plotting"):
                    continue
                bad.append(f"{name} ({scope or 'top level'}) imports {target}, a higher layer")
    assert not bad, "\n".join(bad)


def test_no_import_cycle():
    edges = {name: {t for t, _, _ in imports if t in MODULES and t != name}
             for name, imports in GRAPH.items()}
    # the hand-off is an upward step by design; it is not part of any cycle check
    for mod, _ in PLOT_HANDOFFS:
        edges[mod] = {t for t in edges.get(mod, set()) if not t.startswith("gwac.plotting")}
    edges["gwac"] = set()  # the root's lazy re-exports
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(n: str) -> list[str] | None:
        state[n] = 1
        stack.append(n)
        for m in sorted(edges[n]):
            if state.get(m) == 1:
                return stack[stack.index(m):] + [m]
            if m not in state:
                found = visit(m)
                if found:
                    return found
        state[n] = 2
        stack.pop()
        return None

    for n in sorted(edges):
        if n not in state:
            cycle = visit(n)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_evaluation_is_independent_of_the_planners():
    bad = [f"{name} imports {t}" for name, imports in GRAPH.items()
           if name.startswith("gwac.evaluation")
           for t, _, _ in imports if t.startswith(("gwac.planning", "gwac.online"))]
    assert not bad, "\n".join(bad)


def test_only_plotting_and_above_import_matplotlib():
    bad = [f"{name} imports {t}" for name, imports in GRAPH.items()
           if name != "gwac" and _layer(name) < LAYERS["plotting"]
           for t, _, _ in imports if t.split(".")[0] == "matplotlib"]
    assert not bad, "\n".join(bad)


def test_the_audit_uses_no_compiled_code():
    bad = [f"{name} imports {t}" for name, imports in GRAPH.items()
           if name == "gwac.evaluation.audit"
           for t, _, _ in imports
           if t.split(".")[0] == "numba" or t.startswith(("gwac.geometry.predicates",
                                                          "gwac.geometry._kernels"))]
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("case", [
    # an upward import, and a cycle, in a synthetic graph: the checks above can fail
    "upward", "cycle",
])
def test_the_checks_catch_what_they_should(case, monkeypatch):
    if case == "upward":
        monkeypatch.setitem(GRAPH, "gwac.geometry.polygons",
                            [*GRAPH["gwac.geometry.polygons"], ("gwac.online.route", "f", True)])
        with pytest.raises(AssertionError, match="higher layer"):
            test_no_upward_import()
    else:
        monkeypatch.setitem(GRAPH, "gwac.planning.search",
                            [*GRAPH["gwac.planning.search"], ("gwac.planning.exact", "", False)])
        with pytest.raises(AssertionError, match="import cycle"):
            test_no_import_cycle()


def test_validation_and_the_schema_start_no_numba_and_no_matplotlib():
    code = ("import sys, io, contextlib\n"
            "from gwac.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            "    assert main(['validate', 'env2']) == 0\n"
            "    assert main(['schema']) == 0\n"
            "print(sorted(m for m in ('numba', 'matplotlib', 'scipy') if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_importing_plotting_keeps_the_backend():
    code = ("import matplotlib\n"
            "matplotlib.use('svg')\n"
            "import gwac.plotting\n"
            "print(matplotlib.get_backend())\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "svg"
