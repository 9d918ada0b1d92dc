"""A fingerprint of the default walking path: SHA-256 over every tick's record and every body's pose.

Five walks of 1500 control ticks (seed 3, 0.05 m/s of start noise, a 0.3 N s push at tick 700):
the final robot on pymunk with the compiled and with the Python servo, point feet on pymunk,
and the final robot and the held feet on Box2D. The same hex digest before and after a change
says the change left every default walk the same bit for bit. Needs the box2d extra.
Usage: python scripts/walk_fingerprint.py
"""

from __future__ import annotations

import hashlib
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from biped.engines import make_simulation
from biped.engines.pymunk import Simulation
from biped.params import resolve

WALKS = (
    ("pymunk", True, "feet-ankle-control"),
    ("pymunk", False, "feet-ankle-control"),
    ("pymunk", True, "point-feet"),
    ("box2d", None, "feet-ankle-control"),
    ("box2d", None, "feet-no-ankle-control"),
)


def main() -> None:
    digest = hashlib.sha256()
    for engine, compiled, variant in WALKS:
        params = resolve({"variant": variant, "engine": engine, "init_noise": 0.05})
        sim = Simulation(params, 3, compiled=compiled) if engine == "pymunk" else make_simulation(params, 3)
        for i in range(1500):
            if i == 700:
                sim.push(0.3)
            tick = sim.step()
            digest.update(repr((tick, sim.poses())).encode())
    print(digest.hexdigest())


if __name__ == "__main__":
    main()
