"""Soak the web app: the server (``python -m app``) with five headless tabs for ten minutes.

Starts the server as a child process on a free 127.0.0.1 port with a temporary
--record-dir; every tab turns auto-reset on, and the first one records over and over
(each recording stops itself at its limit and is kept on the server). Every
``--sample`` seconds it notes the server's memory and threads, and per tab the
simulated time and scene frames received. JSON on stdout: memory, real-time factor
and scene rate over the first and the last sample window, the recordings kept.

    python benchmarks/soak_app.py [--minutes 10] [--clients 5] [--sample 30]
"""

from __future__ import annotations

import argparse
import asyncio
import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from headless import Tab

ROOT = Path(__file__).resolve().parent.parent
RECORD_AGAIN = 150.0
"""Wall seconds between the first tab's presses of Record (a recording stops itself at 120 s)."""


def proc_status(pid: int | str, field: str) -> int:
    """A number from /proc/<pid>/status (VmRSS in kB, Threads)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith(f"{field}:"):
            return int(line.split()[1])
    raise KeyError(field)


def rss_mib(pid: int | str = "self") -> float:
    """Resident memory of a process now (MiB)."""
    return proc_status(pid, "VmRSS") / 1024


def rates(first: dict, last: dict) -> dict:
    """Real-time factor and scene frame rate of each tab between two samples."""
    wall = last["wall"] - first["wall"]
    return {
        "rtf": [round((b - a) / wall, 3) for a, b in zip(first["sim"], last["sim"])],
        "scene_hz": [round((b - a) / wall, 1) for a, b in zip(first["frames"], last["frames"])],
    }


async def soak(url: str, pid: int, clients: int, seconds: float, every: float) -> list[dict]:
    tabs = [await Tab.open(url) for _ in range(clients)]
    await asyncio.gather(*(tab.pump(2.0) for tab in tabs))
    for tab in tabs:
        await tab.update("Auto-reset after a fall", True)
    samples: list[dict] = []
    begin = time.perf_counter()
    next_record = begin
    while (now := time.perf_counter()) < begin + seconds + 1e-6:
        if now >= next_record:
            await tabs[0].click("Record")
            next_record += RECORD_AGAIN
        samples.append(
            {
                "wall": now,
                "sim": [tab.sim_total for tab in tabs],
                "frames": [tab.frames for tab in tabs],
                "rss_mib": round(rss_mib(pid), 1),
                "threads": proc_status(pid, "Threads"),
            }
        )
        await asyncio.gather(*(tab.pump(min(every, begin + seconds - now + 0.01)) for tab in tabs))
    for tab in tabs:
        await tab.close()
    return samples


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0, help="length of the soak")
    parser.add_argument("--clients", type=int, default=5, help="headless tabs")
    parser.add_argument("--sample", type=float, default=30.0, help="seconds between samples (the RTF window)")
    args = parser.parse_args(argv)
    if args.minutes <= 0 or args.clients < 1 or not 0 < args.sample <= args.minutes * 30:
        parser.error("--minutes > 0, --clients >= 1, 0 < --sample <= half the soak")
    with tempfile.TemporaryDirectory(prefix="biped-lab-soak-") as folder:
        command = [sys.executable, "-m", "app", "--port", "0", "--record-dir", folder]
        with subprocess.Popen(command, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True) as app:
            try:
                assert app.stdout is not None
                url = next(re.search(r"http://\S+", line) for line in app.stdout if "running at" in line)
                assert url is not None
                samples = asyncio.run(soak(url.group(0), app.pid, args.clients, args.minutes * 60, args.sample))
                time.sleep(2.0)  # The last recording's files.
            finally:
                app.terminate()  # The server stops as on Ctrl-C, keeping any running recording.
                app.wait(timeout=60)
        kept = sorted(p.name for p in Path(folder).glob("*-replay3d.html"))
    start, end = rates(samples[0], samples[1]), rates(samples[-2], samples[-1])
    report = {
        "minutes": args.minutes,
        "clients": args.clients,
        "sample_seconds": args.sample,
        "rss_mib_start": samples[0]["rss_mib"],
        "rss_mib_after_first_window": samples[1]["rss_mib"],
        "rss_mib_end": samples[-1]["rss_mib"],
        "rss_mib_max": max(s["rss_mib"] for s in samples),
        "threads_start": samples[0]["threads"],
        "threads_end": samples[-1]["threads"],
        "rtf_start": start["rtf"],
        "rtf_end": end["rtf"],
        "scene_hz_start": start["scene_hz"],
        "scene_hz_end": end["scene_hz"],
        "recordings_kept": kept,
        "rss_mib_series": [s["rss_mib"] for s in samples],
    }
    json.dump(report, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
