"""Check that a change left behaviour alone: the same runs give the same JSON at two commits.

    python scripts/compare_runs.py [REF]        (default REF: HEAD; the working tree is compared with it)

Runs `walk --json` for every foot-placement law on every robot version and on a slope and
stairs, and `track --json`, in a temporary checkout of REF and in this tree, and compares the
JSON without its wall-clock fields. Prints one JSON object and exits 1 when anything differs.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from biped.params import STRATEGIES, VARIANTS  # noqa: E402
from biped.walk import WALL_CLOCK_FIELDS  # noqa: E402

WALK = ["walk", "--steps", "40"]
TERRAINS = ("slope:5", "stairs:0.04:0.45")
RUNS = [
    *([*WALK, "--robot", robot, "--param", f"strategy={law}"] for robot in VARIANTS for law in STRATEGIES),
    *([*WALK, "--terrain", ground, "--param", f"strategy={law}"] for ground in TERRAINS for law in STRATEGIES),
    ["track", "--steps", "40", "--speeds", "0.3,0.9"],
]


def _strip(value: Any) -> Any:
    """The JSON without wall-clock fields, at any depth."""
    if isinstance(value, dict):
        return {k: _strip(v) for k, v in value.items() if k not in WALL_CLOCK_FIELDS}
    if isinstance(value, list):
        return [_strip(v) for v in value]
    return value


def _run(tree: Path, args: list[str]) -> Any:
    out = subprocess.run(
        [sys.executable, "-m", "biped", *args, "--json"], cwd=tree, capture_output=True, text=True, check=True
    )
    return _strip(json.loads(out.stdout))


def main() -> None:
    """Compare every run at REF with the working tree."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("ref", nargs="?", default="HEAD", help="git commit to compare with (default HEAD)")
    ref = parser.parse_args().ref
    with tempfile.TemporaryDirectory() as tmp:
        base = Path(tmp) / "base"
        subprocess.run(["git", "worktree", "add", "--detach", "-q", str(base), ref], cwd=ROOT, check=True)
        try:
            differ = [" ".join(args) for args in RUNS if _run(base, args) != _run(ROOT, args)]
        finally:
            subprocess.run(["git", "worktree", "remove", "--force", str(base)], cwd=ROOT, check=True)
    print(json.dumps({"ref": ref, "runs": len(RUNS), "differ": differ}, indent=2))
    sys.exit(1 if differ else 0)


if __name__ == "__main__":
    main()
