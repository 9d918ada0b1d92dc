"""The library (its sub-packages too) stays free of web code; only its engine modules import a physics engine."""

import ast
import subprocess
import sys
from pathlib import Path

from helpers import ROOT

BIPED = ROOT / "biped"


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module.split(".")[0])
    return names


def test_no_biped_module_imports_viser() -> None:
    for path in BIPED.rglob("*.py"):
        assert "viser" not in imported_modules(path), path.name


def _importers(package: str) -> set[str]:
    return {p.relative_to(BIPED).as_posix() for p in BIPED.rglob("*.py") if package in imported_modules(p)}


def test_only_the_pymunk_engine_imports_pymunk() -> None:
    assert _importers("pymunk") == {"engines/pymunk.py"}


def test_only_the_box2d_engine_imports_box2d() -> None:
    assert _importers("Box2D") == {"engines/box2d.py"}


def test_running_a_walk_loads_no_viser() -> None:
    code = "import sys, biped.cli; biped.cli.main(['walk','--seconds','0.5']); print('viser' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.stdout.strip().endswith("False")
