"""No module uses a private (underscore) name of another module.

A name used across modules is part of the package's internal API: it has a public name and
a docstring, or it moves to where it belongs.  Every module under ``src/obscert`` is read
from its syntax tree, and three uses of another module's private name are found:

* ``from X import _name`` (at module level, in functions, under ``if TYPE_CHECKING:``),
* the import of a private module (``from obscert import _m``, ``from .._m import f``,
  ``import obscert._m``),
* attribute access ``module._name`` on a name bound to an obscert module.

Dunder names (``__version__``) are not private.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def module_files() -> dict[str, Path]:
    """Dotted module name -> file, for every module under ``src/obscert``."""
    out = {}
    for path in sorted((SRC / "obscert").rglob("*.py")):
        parts = list(path.relative_to(SRC).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = module_files()

def resolve(module: str, path: Path, node: ast.ImportFrom) -> str:
    """Absolute name of the module a ``from ... import`` statement reads from."""
    if not node.level:
        return node.module or ""
    base = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def _private_module(dotted: str) -> str | None:
    """The private part of a dotted module name (``obscert._arrays`` -> ``_arrays``), if any."""
    return next((part for part in dotted.split(".") if _private(part)), None)


def private_uses(module: str, path: Path, modules: dict[str, Path] | None = None
                 ) -> list[tuple[str, str, int]]:
    """``(module read from, private name, line)`` for every use of another module's private name."""
    modules = MODULES if modules is None else modules
    tree = ast.parse(path.read_text(), filename=str(path))
    found: list[tuple[str, str, int]] = []
    bound: dict[str, str] = {}          # local name -> obscert module it refers to
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            target = resolve(module, path, node)
            if target.split(".")[0] != "obscert":
                continue
            hidden = _private_module(target)
            if hidden is not None and target != module:
                parent = target[: target.index(hidden)].rstrip(".")
                found.append((parent, hidden, node.lineno))
                continue
            for alias in node.names:
                sub = f"{target}.{alias.name}"
                if sub in modules:
                    bound[alias.asname or alias.name] = sub
                if _private(alias.name) and target != module:
                    found.append((target, alias.name, node.lineno))
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] != "obscert":
                    continue
                hidden = _private_module(alias.name)
                if hidden is not None:
                    parent = alias.name[: alias.name.index(hidden)].rstrip(".")
                    found.append((parent, hidden, node.lineno))
                if alias.asname:
                    bound[alias.asname] = alias.name
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and _private(node.attr)
                and isinstance(node.value, ast.Name) and node.value.id in bound
                and bound[node.value.id] != module):
            found.append((bound[node.value.id], node.attr, node.lineno))
    return found


def all_uses() -> dict[tuple[str, str, str], int]:
    """``(importing module, module read from, name)`` -> first line, over all of ``src``."""
    out: dict[tuple[str, str, str], int] = {}
    for module, path in MODULES.items():
        for source, name, line in private_uses(module, path):
            out.setdefault((module, source, name), line)
    return out


USES = all_uses()


def test_no_module_uses_another_modules_private_name() -> None:
    bad = [f"{m} uses {name} of {src} (line {line})"
           for (m, src, name), line in sorted(USES.items())]
    assert not bad, "private names used across modules:\n" + "\n".join(bad)




# ----------------------------------------------------------------- the checker itself
def _probe(tmp_path: Path, code: str) -> list[tuple[str, str, int]]:
    path = tmp_path / "probe.py"
    path.write_text(code)
    modules = {**MODULES, "obscert.structure.probe": path}
    return private_uses("obscert.structure.probe", path, modules)


def test_checker_finds_private_imports_in_functions_and_type_checking_blocks(tmp_path: Path) -> None:
    code = ("from typing import TYPE_CHECKING\n"
            "if TYPE_CHECKING:\n    from ..verify.definiteness import _hidden\n"
            "def f():\n    from .degree import _other, public\n")
    found = {(src, name) for src, name, _ in _probe(tmp_path, code)}
    assert found == {("obscert.verify.definiteness", "_hidden"), ("obscert.structure.degree", "_other")}


def test_checker_finds_private_modules_and_attribute_access(tmp_path: Path) -> None:
    code = ("from .. import _secret\nfrom .._arrays import frozen\nimport obscert._x.y as z\n"
            "from . import degree\nimport obscert.verify.floating as fl\n"
            "def f():\n    return degree._spd, fl._up, fl.__name__, degree.public\n")
    found = {(src, name) for src, name, _ in _probe(tmp_path, code)}
    assert found == {("obscert", "_secret"), ("obscert", "_arrays"), ("obscert", "_x"),
                     ("obscert.structure.degree", "_spd"), ("obscert.verify.floating", "_up")}


def test_checker_ignores_dunders_and_other_libraries(tmp_path: Path) -> None:
    code = "from numpy import _private\nfrom .. import __version__\nimport os\nos._exit\n"
    assert _probe(tmp_path, code) == []
