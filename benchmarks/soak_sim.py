"""Soak the headless simulation: one simulated hour of walking with bounded telemetry.

Prints JSON: memory (RSS) and real-time factor at the start and the end, steps walked, falls.
Usage: python benchmarks/soak_sim.py [--minutes 60]
"""

from __future__ import annotations

import argparse
import json
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from biped.engines.pymunk import Simulation
from biped.params import Params

WINDOW_S = 60.0  # simulated seconds per real-time-factor sample


def rss_mib() -> float:
    """Resident memory of this process now (MiB)."""
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def main() -> None:
    """Walk for the given simulated minutes, restarting after any fall, and report."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--minutes", type=float, default=60.0, help="simulated minutes")
    args = parser.parse_args()
    sim = Simulation(Params(), max_ticks=1000, max_steps=1000)
    samples, memory, falls, steps = [], [rss_mib()], 0, 0
    total = args.minutes * 60.0
    elapsed = 0.0
    while elapsed < total - 1e-9:
        started, window = time.perf_counter(), 0.0
        while window < WINDOW_S - 1e-9:
            sim.step()
            window += sim.params.sim.control_dt
            if sim.fall is not None:
                falls += 1
                steps += sim.step_count
                sim.reset()
        elapsed += WINDOW_S
        samples.append(WINDOW_S / (time.perf_counter() - started))
        memory.append(rss_mib())
    print(
        json.dumps(
            {
                "simulated_minutes": args.minutes,
                "steps_walked": steps + sim.step_count,
                "falls": falls,
                "rss_mib_start": memory[0],
                "rss_mib_after_first_minute": memory[1],
                "rss_mib_end": memory[-1],
                "real_time_factor_first_minute": samples[0],
                "real_time_factor_last_minute": samples[-1],
                "real_time_factor_min": min(samples),
                "telemetry_ticks_kept": len(sim.telemetry.ticks),
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
