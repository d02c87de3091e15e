"""The package layout: a dependency order with no cycles, and where the solver lives.

Every import under ``src/obscert`` is read from the syntax tree (module level, inside
functions and under ``if TYPE_CHECKING:`` alike: an import that dodges a cycle is still an
edge) and checked against the order below.  A module may import from its own package or
from a package of a lower layer; packages of the same layer may not import each other.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
ROOT_PACKAGE = SRC / "obscert"

#: The layers, lowest first.  ``core`` is the top-level modules every package may use;
#: ``api`` is the public namespace (``obscert/__init__.py``); ``cli`` is the command line
#: (the ``cli`` package and ``__main__``), the top.
LAYERS: tuple[tuple[str, ...], ...] = (
    ("core",),
    ("verify",),
    ("structure",),
    ("models",),
    ("parametric",),
    ("filters",),
    ("lmi",),
    ("distance",),
    ("certify",),
    ("observer",),
    ("crosscheck",),
    ("export",),
    ("problems",),
    ("sweep",),
    ("testing",),
    ("report", "bench"),
    ("api",),
    ("cli",),
)
RANK = {package: rank for rank, layer in enumerate(LAYERS) for package in layer}

CORE_MODULES = {"system", "errors", "tolerances", "arrays", "_arrays", "entry"}
API_MODULES = {"__init__"}
CLI_MODULES = {"__main__"}
MAX_TOP_LEVEL_MODULES = 8
SOLVER_LIBRARIES = {"cvxpy", "clarabel"}
SOLVER_PACKAGE = "lmi"
CLUSTER_LIBRARIES = {"dask", "distributed"}
CLUSTER_PACKAGE = "sweep"


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module under ``src/obscert``."""
    out = {}
    for path in sorted(ROOT_PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = module_files()


def package_of(module: str) -> str:
    """The layer key of a module: its subpackage, ``core``, ``api`` or ``cli``."""
    parts = module.split(".")
    if len(parts) == 1:
        return "api"  # obscert/__init__.py
    if (ROOT_PACKAGE / parts[1]).is_dir():
        return parts[1]
    if parts[1] in CLI_MODULES:
        return "cli"
    return "core" if parts[1] in CORE_MODULES else "api"


def _resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    """Absolute name of the module a ``from ... import`` statement reads from."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def imports_of(module: str, path: Path) -> list[tuple[str, int]]:
    """Every imported module (obscert modules resolved to files; others by top name)."""
    found: list[tuple[str, int]] = []
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found.extend((alias.name, node.lineno) for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            target = _resolve(module, path, node)
            if target.split(".")[0] != "obscert":
                found.append((target, node.lineno))
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                found.append((sub if sub in MODULES else target, node.lineno))
    return found


def internal_graph() -> dict[str, dict[str, int]]:
    """module -> {imported obscert module: line of the first import}."""
    graph: dict[str, dict[str, int]] = {}
    for module, path in MODULES.items():
        edges: dict[str, int] = {}
        for target, line in imports_of(module, path):
            if target in MODULES and target != module:
                edges.setdefault(target, line)
        graph[module] = edges
    return graph


GRAPH = internal_graph()


def strongly_connected(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """Tarjan's strongly connected components with more than one module."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _cycle_text(component: list[str]) -> str:
    members = set(component)
    pairs = [f"{a} -> {b} (line {GRAPH[a][b]})" for a in component for b in GRAPH[a] if b in members]
    return "; ".join(pairs)


def test_every_package_has_a_layer() -> None:
    packages = {package_of(m) for m in MODULES}
    assert packages <= set(RANK), f"packages without a layer: {sorted(packages - set(RANK))}"


def test_no_import_cycle() -> None:
    cycles = strongly_connected(GRAPH)
    assert not cycles, "import cycles: " + " | ".join(_cycle_text(c) for c in cycles)


def test_no_upward_import() -> None:
    bad = []
    for module, edges in GRAPH.items():
        here = package_of(module)
        for target, line in edges.items():
            there = package_of(target)
            if there != here and RANK[there] >= RANK[here]:
                bad.append(f"{module} (layer {here}) imports {target} (layer {there}) at line {line}")
    assert not bad, "imports against the layer order:\n" + "\n".join(bad)


def test_at_most_eight_modules_at_the_top() -> None:
    top = sorted(p.name for p in ROOT_PACKAGE.glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL_MODULES, f"{len(top)} modules directly in src/obscert: {top}"
    assert {p[:-3] for p in top} <= CORE_MODULES | API_MODULES | CLI_MODULES, top


def test_only_lmi_imports_the_solver() -> None:
    bad = [f"{module} imports {target} at line {line}"
           for module, path in MODULES.items() if package_of(module) != SOLVER_PACKAGE
           for target, line in imports_of(module, path)
           if target.split(".")[0] in SOLVER_LIBRARIES]
    assert not bad, "\n".join(bad)


@pytest.mark.slow
def test_only_sweep_imports_dask() -> None:
    bad = [f"{module} imports {target} at line {line}"
           for module, path in MODULES.items() if package_of(module) != CLUSTER_PACKAGE
           for target, line in imports_of(module, path)
           if target.split(".")[0] in CLUSTER_LIBRARIES]
    assert not bad, "\n".join(bad)


def test_every_package_init_states_its_purpose_names_and_imports() -> None:
    for module, path in MODULES.items():
        if path.name != "__init__.py" or module == "obscert":
            continue
        doc = ast.get_docstring(ast.parse(path.read_text()))
        assert doc, f"{module} has no docstring"
        lines = doc.splitlines()
        assert 3 <= len(lines) <= 6, f"{module}: docstring of {len(lines)} lines"
        assert "May import" in doc, f"{module}: docstring does not say what it may import"


# ----------------------------------------------------------------- the checker itself
def _graph_of(edges: dict[str, list[str]]) -> dict[str, dict[str, int]]:
    return {m: {t: 1 for t in ts} for m, ts in edges.items()}


def test_checker_finds_a_cycle_and_names_both_modules() -> None:
    graph = _graph_of({"a": ["b"], "b": ["c"], "c": ["a"], "d": ["a"]})
    assert strongly_connected(graph) == [["a", "b", "c"]]


def test_checker_sees_imports_inside_functions_and_type_checking_blocks(tmp_path: Path) -> None:
    code = ("from typing import TYPE_CHECKING\n"
            "if TYPE_CHECKING:\n    from ..certify import certificate\n"
            "def f():\n    from ..lmi.solver import solve\n    import cvxpy\n")
    path = tmp_path / "probe.py"
    path.write_text(code)
    found = {t for t, _ in imports_of("obscert.structure.probe", path)}
    assert {"obscert.certify.certificate", "obscert.lmi.solver", "cvxpy"} <= found


@pytest.mark.parametrize(("module", "package"), [
    ("obscert", "api"), ("obscert.cli", "cli"), ("obscert.cli.parser", "cli"),
    ("obscert.__main__", "cli"), ("obscert.system", "core"),
    ("obscert.arrays", "core"), ("obscert.lmi.solver", "lmi"), ("obscert.verify", "verify"),
])
def test_checker_maps_modules_to_layers(module: str, package: str) -> None:
    assert package_of(module) == package


def modules_by_name() -> dict[str, set[str]]:
    """Module file name (without ``.py``) -> the modules of that name; ``__init__`` left out."""
    out: dict[str, set[str]] = {}
    for module, path in MODULES.items():
        if path.name != "__init__.py":
            out.setdefault(path.stem, set()).add(module)
    return out


def test_every_module_name_occurs_once_in_the_package() -> None:
    shared = {name: mods for name, mods in modules_by_name().items() if len(mods) > 1}
    bad = [f"{name}: {sorted(mods)}" for name, mods in sorted(shared.items())]
    assert not bad, "module names used more than once:\n" + "\n".join(bad)
