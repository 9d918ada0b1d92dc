"""Churn: headless tabs connect and disconnect, closing while recording, pushed, paused or abruptly.

Serves the app in this process on a free 127.0.0.1 port with a temporary --record-dir,
keeps one witness tab open throughout, and runs the cycles one after the other, each
tab doing one of SCENARIOS before it goes. Afterwards it checks that every closed tab's
session is gone from the loop, stopped and garbage-collected, that the worker process
holds only the witness's simulation (then none once it closed), that the recordings of
tabs closed mid-recording were kept whole on the server, that the witness still walks,
and compares the process's threads and memory with the start (after a warm-up). JSON
on stdout; exit status 1 when a check failed.

viser runs GUI callbacks on a thread pool that starts a thread whenever none is idle
(up to 32) and keeps it for reuse: its size is reported apart (``viser_pool_*``), as
it follows the most callbacks ever running at once, not the number of tabs gone.

The script holds closed sessions only weakly (holding them would itself grow memory by
about a session per cycle), and measures memory settled: after a full garbage collection,
and both as is and after ``malloc_trim`` hands freed heap back. The untrimmed RSS also
counts freed heap that glibc keeps (fragmentation, not retention); what is really held
shows in the trimmed RSS, glibc's heap in use and Python's allocated blocks.

    python benchmarks/churn.py [--cycles 200]
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import ctypes
import gc
import json
import sys
import tempfile
import threading
import time
import weakref
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from headless import Tab
from soak_app import rss_mib

from app.page.session import Session
from app.server import App
from app.sim.memory import trim_heap

SCENARIOS = ("plain", "recording", "push", "paused", "at_once", "killed")
"""What a tab does before it goes: nothing, Record, a push, Pause; or it closes before its panel
arrives, or its connection is cut without a websocket close (a killed browser)."""
WARMUP = 6
"""Cycles before the start figures are taken (viser's thread pool and caches fill up)."""
RSS_SLACK_MIB = 20.0
"""How far the settled, trimmed RSS may end above the start (MiB)."""
MEMORY = ("rss_mib", "rss_mib_untrimmed", "heap_in_use_mib", "python_blocks", "worker_rss_mib")
"""The settled memory figures reported at the start and the end (see :func:`settled_memory`)."""
_LIBC = ctypes.CDLL(None)


class _MallInfo2(ctypes.Structure):
    """glibc's ``struct mallinfo2`` (glibc 2.33 and later)."""

    _fields_ = [
        (name, ctypes.c_size_t)
        for name in (
            "arena",
            "ordblks",
            "smblks",
            "hblks",
            "hblkhd",
            "usmblks",
            "fsmblks",
            "uordblks",
            "fordblks",
            "keepcost",
        )
    ]


def heap_in_use_mib() -> float | None:
    """Bytes glibc's malloc has handed out and not got back (MiB), None without glibc 2.33."""
    try:
        mallinfo2 = _LIBC.mallinfo2
    except AttributeError:
        return None
    mallinfo2.restype = _MallInfo2
    info = mallinfo2()
    return (info.uordblks + info.hblkhd) / 2**20


def settled_memory(app: App) -> dict:
    """This process's memory after a full collection: RSS as is and after ``malloc_trim``, glibc heap and Python
    blocks in use; and the RSS of the worker processes that run the simulations (summed)."""
    gc.collect()
    untrimmed = rss_mib()
    trim_heap()
    heap = heap_in_use_mib()
    return {
        "rss_mib": round(rss_mib(), 1),
        "rss_mib_untrimmed": round(untrimmed, 1),
        "heap_in_use_mib": None if heap is None else round(heap, 1),
        "python_blocks": sys.getallocatedblocks(),
        "worker_rss_mib": round(sum(rss_mib(pid) for pid in app.workers.pids), 1),
    }


async def cycle(app: App, scenario: str) -> Session | None:
    """One tab's life; returns its session (None if it closed before it had one)."""
    known = set(app.sessions)
    tab = await Tab.open(app.url())
    if scenario == "at_once":
        await tab.close()
        return None
    deadline = time.perf_counter() + 10.0
    while tab.sim_time is None and time.perf_counter() < deadline:
        await tab.pump(0.1)
    session = next((s for key, s in app.sessions.items() if key not in known), None)
    if scenario == "recording":
        await tab.click("Record")
    elif scenario == "push":
        await tab.update("Push the torso", "push forward ▶")
    elif scenario == "paused":
        await tab.click("Pause")
    await tab.pump(0.4)
    if scenario == "killed":
        tab.ws.transport.abort()
    else:
        await tab.close()
    return session


async def churn(app: App, cycles: int, record_dir: Path) -> dict:
    witness = await Tab.open(app.url())
    await witness.pump(2.0)
    keep_pumping = asyncio.create_task(witness.pump(1e9))
    gone: list[weakref.ref[Session]] = []
    recordings = 0
    start: dict = {}
    for index in range(cycles):
        if index == min(WARMUP, cycles - 1):
            await asyncio.sleep(1.0)
            start = {**threads(app), **settled_memory(app)}
        scenario = SCENARIOS[index % len(SCENARIOS)]
        session = await cycle(app, scenario)
        recordings += scenario == "recording"
        if session is not None:
            gone.append(weakref.ref(session))
        del session
    deadline = time.perf_counter() + 15.0
    while len(app.sessions) > 1 and time.perf_counter() < deadline:
        await asyncio.sleep(0.1)
    await asyncio.wrap_future(app.lab.files.submit(lambda: None))  # A closed tab's recording job holds its session.
    gc.collect()
    left = [session for session in (ref() for ref in gone) if session is not None]  # A freed one runs nothing.
    times = [s.mirror.time for s in left]
    await asyncio.sleep(1.0)
    still_running = sum(s.mirror.time != t or not s.closed for s, t in zip(left, times))
    held_with_witness = app.workers.simulations  # The worker's count: the witness's simulation alone.
    not_freed = len(left)
    del left
    before = witness.sim_time or 0.0
    await asyncio.sleep(1.0)
    witness_walking = (witness.sim_time or 0.0) > before
    keep_pumping.cancel()
    await witness.close()
    await asyncio.sleep(1.0)
    app.lab.files.submit(lambda: None).result(timeout=120)  # The file worker has written everything.
    end = {**threads(app), **settled_memory(app)}
    kept = sorted(record_dir.glob("*-replay3d.html"))
    return {
        "cycles": cycles,
        "scenarios": {name: len(range(i, cycles, len(SCENARIOS))) for i, name in enumerate(SCENARIOS)},
        "sessions_left": len(app.sessions),
        "closed_sessions_still_running": still_running,
        "closed_sessions_not_freed": not_freed,
        "witness_kept_walking": witness_walking,
        "recordings_expected": recordings,
        "recordings_kept": len(kept),
        "torn_files": len(list(record_dir.glob(".*.part"))),
        "threads_start": start["threads"],
        "threads_end": end["threads"],
        "new_threads": sorted(set(end["names"]) - set(start["names"])),
        "viser_pool_start": start["pool"],
        "viser_pool_end": end["pool"],
        "worker_restarts": app.workers.restarts,
        "worker_simulations_with_witness": held_with_witness,
        "worker_simulations_end": app.workers.simulations,
        **{f"{key}_{when}": figures[key] for key in MEMORY for when, figures in (("start", start), ("end", end))},
    }


def threads(app: App) -> dict:
    """Live threads but viser's callback pool (its names and count apart)."""
    pool = {thread.name for thread in app.server._thread_executor._threads}  # viser 1.1 internals
    names = [thread.name for thread in threading.enumerate() if thread.name not in pool]
    return {"threads": len(names), "names": names, "pool": len(pool)}


def verdict(report: dict) -> bool:
    """The checks: nothing left, nothing running, files whole, threads and (trimmed) RSS back near the start."""
    return (
        report["sessions_left"] == 0
        and report["closed_sessions_still_running"] == 0
        and report["closed_sessions_not_freed"] == 0
        and report["witness_kept_walking"]
        and report["recordings_kept"] == report["recordings_expected"]
        and report["torn_files"] == 0
        and report["threads_end"] <= report["threads_start"] + 2
        and report["worker_restarts"] == 0
        and report["worker_simulations_with_witness"] == 1
        and report["worker_simulations_end"] == 0
        and report["rss_mib_end"] <= report["rss_mib_start"] + RSS_SLACK_MIB
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cycles", type=int, default=200, help="connect / disconnect cycles")
    args = parser.parse_args(argv)
    if args.cycles < 1:
        parser.error("--cycles must be >= 1")
    # viser prints a banner and a goodbye: stdout is for the JSON.
    with tempfile.TemporaryDirectory(prefix="biped-lab-churn-") as folder, contextlib.redirect_stdout(sys.stderr):
        app = App(host="127.0.0.1", port=0, record_dir=Path(folder))
        try:
            report = asyncio.run(churn(app, args.cycles, Path(folder)))
        finally:
            app.stop()
    report["ok"] = verdict(report)
    json.dump(report, sys.stdout, indent=2)
    print()
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
