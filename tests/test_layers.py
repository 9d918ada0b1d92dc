"""The layers of docs/design.md hold: no import circle, each layer imports only those below it, no private names.

Layers, lowest first: `biped` (no web code), `app.sim` (no viser), `app.page` (one robot's page),
`app.classroom`, then the server and the entry points. Imports are read from the source, those
inside functions included.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("biped", "app")
LAZY_UPWARD = {("biped.gym.env", "app.episode_view")}
"""The one import that goes up a layer: `render_mode="human"` serves the episode on a viser page, imported
only when asked for (docs/design.md, "The layers")."""


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def modules() -> dict[str, Path]:
    """Every module of the project by dotted name."""
    return {module_name(path): path for package in PACKAGES for path in (ROOT / package).rglob("*.py")}


def _imports(name: str) -> list[tuple[str, list[str]]]:
    """(module, names taken from it) for each import statement in module ``name``, relative ones resolved."""
    path = modules()[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = package.split(".")[: len(package.split(".")) - node.level + 1] if node.level else []
            module = ".".join([*base, *([node.module] if node.module else [])])
            found.append((module, [alias.name for alias in node.names]))
    return found


@cache
def project_imports(name: str) -> frozenset[str]:
    """The project modules module ``name`` imports (a ``from package import module`` counts that module)."""
    known, found = modules(), set()
    for module, names in _imports(name):
        found |= {m for m in (module, *(f"{module}.{n}" for n in names)) if m in known}
    return frozenset(found - {name})


def third_party_imports(name: str) -> set[str]:
    return {module.split(".")[0] for module, _ in _imports(name)}


def test_no_module_imports_itself_around_a_circle() -> None:
    graph = {name: project_imports(name) for name in modules()}
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(name: str) -> None:
        state[name] = 1
        path.append(name)
        for other in sorted(graph[name]):
            if state.get(other) == 1:
                circle = [*path[path.index(other) :], other]
                raise AssertionError("import circle: " + " -> ".join(circle))
            if other not in state:
                visit(other)
        path.pop()
        state[name] = 2

    for name in sorted(graph):
        if name not in state:
            visit(name)


def _layer(name: str) -> int:
    for prefix, layer in (("biped", 0), ("app.data", 0), ("app.viser_internals", 1), ("app.sim", 1)):
        if name == prefix or name.startswith(prefix + "."):
            return layer
    for prefix, layer in (("app.page", 2), ("app.classroom", 3)):
        if name == prefix or name.startswith(prefix + "."):
            return layer
    return 4  # the server and the entry points


def test_each_layer_imports_only_itself_and_those_below() -> None:
    upward = {
        (name, other)
        for name in modules()
        for other in project_imports(name)
        if _layer(other) > _layer(name) and (name, other) not in LAZY_UPWARD
    }
    assert not upward


def test_the_lazy_upward_import_is_inside_a_function() -> None:
    for name, other in LAZY_UPWARD:
        tree = ast.parse(modules()[name].read_text(encoding="utf-8"))
        top = {n.module for n in tree.body if isinstance(n, ast.ImportFrom)} | {
            a.name for n in tree.body if isinstance(n, ast.Import) for a in n.names
        }
        assert other not in top and other in project_imports(name)


def test_app_sim_imports_no_viser() -> None:
    sim = sorted(name for name in modules() if name.startswith("app.sim"))
    assert sim and all("viser" not in third_party_imports(name) for name in sim)
    code = (
        f"import sys\nfor m in {sim!r}: __import__(m)\nprint(sorted(m for m in sys.modules if m.startswith('viser')))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert out.stdout.strip() == "[]"


def test_no_module_imports_another_modules_private_name() -> None:
    private = {
        (name, module, taken)
        for name in modules()
        for module, names in _imports(name)
        if module in modules()
        for taken in names
        if taken.startswith("_") and not taken.startswith("__")
    }
    assert not private


def test_no_file_is_over_400_lines_and_no_module_docstring_over_20() -> None:
    long_files = {name: n for name, path in modules().items() if (n := len(path.read_text().splitlines())) > 400}
    docstrings = {
        name: n
        for name, path in modules().items()
        if (doc := ast.get_docstring(ast.parse(path.read_text()), clean=False)) and (n := len(doc.splitlines())) > 20
    }
    assert not long_files and not docstrings
