"""Classroom load benchmark: N headless clients connect to a running Biped Lab server like browsers.

Each client opens the websocket with viser's version subprotocol and sends the
ViewerCameraMessage a browser sends on load (viser counts a client as connected
only after that), answers every camera move the server makes with a fresh
camera message (as a browser's orbit controls do), and decodes what it receives.
Per client it reports the rate of scene frames (websocket messages that move
a node of the robot or the world), the real-time factor of its simulation measured from the
simulated time in its status panel against the wall clock, the factor the app
itself reports, the bytes received, and what its status says of overload (the
"server at capacity" lines: the simulations' and the view's, "this view shows N frames a second") or of a
full class. JSON on stdout; "holds" is the
classroom target: every client at real time (RTF >= 0.98), >= 25 scene frames a
second and at most 50 kB/s.

    python benchmarks/load_clients.py --url http://127.0.0.1:8080 --clients 20 --seconds 20 [--pid PID]

Each client first asks the URL for its page, as a browser does: a lecture hall's front
(`python -m app --shards N`) sends it to a shard, whose websocket it then opens.
With --pid (the server's process id) it also reports the CPU use of the server and of
each of its simulation worker processes, and of each shard with its workers. With
--teacher-url one more client keeps the teacher's page open during the run (it is reported
apart, not counted among the students).
"""

from __future__ import annotations

import argparse
import asyncio
import http.client
import importlib.metadata
import json
import os
import re
import sys
import time
from dataclasses import dataclass, field
from urllib.parse import parse_qsl, urlsplit, urlunsplit

import msgspec
import websockets
import zstandard

SIM_TIME = re.compile(r"t = (-?[0-9.]+) s")
APP_RTF = re.compile(r"real-time factor \*\*([0-9.]+)\*\*")
CAPACITY = re.compile(r"server at capacity: ([0-9]+ tabs?, running at [0-9.]+x real time|this run lost [0-9.]+ s)")
SLOW_VIEW = re.compile(r"this view shows [0-9]+ frames a second")
FULL = "This class is full"
HOLDS_RTF, HOLDS_SCENE_HZ, HOLDS_KBYTES = 0.98, 25.0, 50.0
"""The classroom target every client must meet."""
SCENE_UPDATES = {"SetPositionMessage", "SetOrientationMessage", "SceneNodeUpdateMessage"}
SCENE_ROOTS = ("/robot/", "/world")


@dataclass
class ClientStats:
    """What one client saw during the measured window."""

    frames: int = 0
    messages: int = 0
    bytes: int = 0
    sim_times: list[tuple[float, float]] = field(default_factory=list)  # (wall, simulated time)
    app_rtf: float | None = None
    capacity: str | None = None  # the status's overload line, as last seen
    slow_view: str | None = None  # the status's line that the view is slow, as last seen while shown
    full: bool = False  # told the class is full
    connected_at: float | None = None
    error: str | None = None
    reconnects: int = 0  # times it connected again after its server went away


def camera_message(look_at: list[float], position: list[float]) -> bytes:
    """The camera report a browser sends (viewport 1280 x 720)."""
    return msgspec.msgpack.encode(
        {
            "type": "ViewerCameraMessage",
            "wxyz": [1.0, 0.0, 0.0, 0.0],
            "position": position,
            "fov": 0.61,
            "near": 0.01,
            "far": 1000.0,
            "image_height": 720,
            "image_width": 1280,
            "look_at": look_at,
            "up_direction": [0.0, 0.0, 1.0],
        }
    )


def decode(frame: bytes, unzstd: zstandard.ZstdDecompressor) -> list[dict]:
    """The messages of one server frame: [inner size][zstd size][zstd msgpack][binary buffers]."""
    inner_size = int.from_bytes(frame[0:8], "little")
    packed_size = int.from_bytes(frame[8:16], "little")
    inner = unzstd.decompress(frame[16 : 16 + packed_size], max_output_size=inner_size)
    return msgspec.msgpack.decode(inner)["messages"]


def tab_socket(url: str) -> str | None:
    """The websocket URL a browser opening ``url`` connects to (None: told the class is full).

    A lecture hall's front answers with a redirect to a shard; a plain server serves its page.
    """
    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname or "127.0.0.1", parts.port, timeout=10)
    try:
        connection.request("GET", (parts.path or "/") + (f"?{parts.query}" if parts.query else ""))
        response = connection.getresponse()
        status, location = response.status, response.getheader("Location")
    finally:
        connection.close()
    if status == 503:
        return None
    page = location if status in (301, 302, 303, 307, 308) and location else url
    socket = dict(parse_qsl(urlsplit(page).query)).get("websocket")
    if socket is not None:
        return socket
    if page is url:
        return re.sub(r"^http", "ws", url.rstrip("/"))
    return urlunsplit(("ws", urlsplit(page).netloc, "/", "", ""))


async def run_client(
    ws_url: str, version: str, stats: ClientStats, start: float, stop: float, reconnect: bool = False
) -> None:
    """Connect, behave like a browser until ``stop`` (perf_counter), count from ``start``; with ``reconnect``,
    connect again when the server goes away, as viser's client does."""
    while True:
        await _connection(ws_url, version, stats, start, stop)
        if not reconnect or time.perf_counter() >= stop - 0.5:
            return
        await asyncio.sleep(0.5)
        stats.reconnects += 1


async def _connection(ws_url: str, version: str, stats: ClientStats, start: float, stop: float) -> None:
    unzstd = zstandard.ZstdDecompressor()
    look_at, position = [0.0, 0.0, 0.75], [-1.2, -6.0, 1.65]
    stats.error = None
    try:
        async with websockets.connect(
            ws_url, subprotocols=[websockets.Subprotocol(f"viser-v{version}")], max_size=None, compression=None
        ) as ws:
            await ws.send(camera_message(look_at, position))
            stats.connected_at = time.perf_counter()
            while (now := time.perf_counter()) < stop:
                try:
                    frame = await asyncio.wait_for(ws.recv(), timeout=stop - now)
                except asyncio.TimeoutError:
                    break
                assert isinstance(frame, bytes)
                arrived = time.perf_counter()
                measuring = arrived >= start
                messages = decode(frame, unzstd)
                camera_moved = False
                scene_frame = False
                for message in messages:
                    kind = message["type"]
                    if kind == "SetCameraPositionMessage":
                        position, camera_moved = list(message["position"]), True
                    elif kind == "SetCameraLookAtMessage":
                        look_at, camera_moved = list(message["look_at"]), True
                    elif kind in SCENE_UPDATES and str(message.get("name", "")).startswith(SCENE_ROOTS):
                        scene_frame = True
                    elif kind == "GuiMarkdownMessage" and FULL in str(message.get("props", {}).get("_markdown", "")):
                        stats.full = True
                    elif kind == "GuiUpdateMessage" and measuring:
                        text = str(message.get("updates", {}).get("_markdown", ""))
                        if (t := SIM_TIME.search(text)) is not None:
                            stats.sim_times.append((arrived, float(t.group(1))))
                            found = CAPACITY.search(text)
                            stats.capacity = None if found is None else found.group(0)
                            if (slow := SLOW_VIEW.search(text)) is not None:
                                stats.slow_view = slow.group(0)
                        if (rtf := APP_RTF.search(text)) is not None:
                            stats.app_rtf = float(rtf.group(1))
                if camera_moved:
                    await ws.send(camera_message(look_at, position))
                if measuring:
                    stats.frames += scene_frame
                    stats.messages += len(messages)
                    stats.bytes += len(frame)
    except (OSError, websockets.exceptions.WebSocketException) as error:
        stats.error = f"{type(error).__name__}: {error}"


def measured_rtf(samples: list[tuple[float, float]]) -> float | None:
    """Simulated seconds per wall second between the first and last status samples."""
    if len(samples) < 2 or samples[-1][0] <= samples[0][0]:
        return None
    (w0, s0), (w1, s1) = samples[0], samples[-1]
    return (s1 - s0) / (w1 - w0)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of a process (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def children(pid: int) -> list[int]:
    """Child process ids of a process (the server's simulation worker, a lecture hall's shards)."""
    found: list[int] = []
    for task in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{task}/children") as f:
            found += [int(child) for child in f.read().split()]
    return found


def descendants(pid: int) -> list[int]:
    return [p for child in children(pid) for p in (child, *descendants(child))]


def is_shard(pid: int) -> bool:
    with open(f"/proc/{pid}/cmdline", "rb") as f:
        return b"app.hall.shard" in f.read()


def cpu_by_process(pid: int) -> dict[int, float]:
    """CPU seconds of the server and of every process under it, by process id."""
    return {p: cpu_seconds(p) for p in (pid, *descendants(pid))}


def shard_cpu(pid: int, used: dict[int, float]) -> list[dict]:
    """Cores used by each shard of a lecture hall under ``pid``: its server, and its workers together."""
    return [
        {"pid": shard, "server_cpu_cores": round(used.get(shard, 0.0), 3),
         "worker_cpu_cores": round(sum(used.get(p, 0.0) for p in descendants(shard)), 3)}
        for shard in children(pid)
        if is_shard(shard)
    ]  # fmt: skip


async def benchmark(
    url: str, clients: int, seconds: float, warmup: float, pid: int | None, teacher_url: str | None = None
) -> dict:
    version = importlib.metadata.version("viser")
    begin = time.perf_counter()
    start, stop = begin + warmup, begin + warmup + seconds
    stats = [ClientStats() for _ in range(clients)]
    tasks = []
    for s in stats:
        socket = await asyncio.to_thread(tab_socket, url)
        if socket is None:
            s.full = True
        else:
            tasks.append(asyncio.create_task(run_client(socket, version, s, start, stop)))
    teacher = ClientStats()
    if teacher_url is not None:
        teacher_ws = re.sub(r"^http", "ws", teacher_url.rstrip("/"))
        tasks.append(asyncio.create_task(run_client(teacher_ws, version, teacher, start, stop)))
    cpu0: dict[int, float] = {}
    if pid is not None:
        await asyncio.sleep(max(start - time.perf_counter(), 0.0))
        cpu0 = cpu_by_process(pid)
    await asyncio.gather(*tasks)
    cpu = worker_cpu = None
    workers: list[float] = []
    shards: list[dict] = []
    if pid is not None:
        used = {p: (t - cpu0[p]) / seconds for p, t in cpu_by_process(pid).items() if p in cpu0}
        shards = shard_cpu(pid, used)
        cpu, workers = used.pop(pid), [round(c, 3) for c in used.values()]
        worker_cpu = sum(used.values())
    per_client = [
        {
            "client": i,
            "scene_hz": round(s.frames / seconds, 2),
            "rtf": None if (r := measured_rtf(s.sim_times)) is None else round(r, 3),
            "app_rtf": s.app_rtf,
            "kbytes_per_s": round(s.bytes / seconds / 1000, 1),
            "messages_per_s": round(s.messages / seconds, 1),
            "connect_s": None if s.connected_at is None else round(s.connected_at - begin, 3),
            "capacity_notice": s.capacity,
            "slow_view_notice": s.slow_view,
            "told_full": s.full,
            "error": s.error,
            "reconnects": s.reconnects,
        }
        for i, s in enumerate(stats)
    ]
    served = [c for c in per_client if not c["told_full"]] or per_client  # All full: report them anyway.
    rates = [c["scene_hz"] for c in served]
    rtfs = [c["rtf"] if c["rtf"] is not None else 0.0 for c in served]
    kbytes = [c["kbytes_per_s"] for c in served]
    return {
        "url": url,
        "clients": clients,
        "seconds": seconds,
        "told_full": sum(c["told_full"] for c in per_client),
        "min_scene_hz": min(rates),
        "mean_scene_hz": round(sum(rates) / len(served), 2),
        "min_rtf": min(rtfs),
        "mean_rtf": round(sum(rtfs) / len(served), 3),
        "max_kbytes_per_s": max(kbytes),
        "holds": min(rtfs) >= HOLDS_RTF and min(rates) >= HOLDS_SCENE_HZ and max(kbytes) <= HOLDS_KBYTES,
        "told_at_capacity": sum(c["capacity_notice"] is not None for c in served),
        "capacity_notice_example": next((c["capacity_notice"] for c in served if c["capacity_notice"]), None),
        "told_slow_view": sum(c["slow_view_notice"] is not None for c in served),
        "slow_view_notice_example": next((c["slow_view_notice"] for c in served if c["slow_view_notice"]), None),
        "server_cpu_cores": None if cpu is None else round(cpu, 3),
        "worker_cpu_cores": None if worker_cpu is None else round(worker_cpu, 3),
        "worker_cpu_cores_each": workers,
        "shards": shards,
        "cpu_per_client": None if cpu is None or worker_cpu is None else round((cpu + worker_cpu) / clients, 4),
        "teacher_page": None
        if teacher_url is None
        else {
            "scene_hz": round(teacher.frames / seconds, 2),
            "rtf": measured_rtf(teacher.sim_times),
            "error": teacher.error,
        },
        "per_client": per_client,
    }


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--url", default="http://127.0.0.1:8080", help="page URL of the running server")
    parser.add_argument("--clients", type=int, default=20, help="headless clients to open at once")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of the measured window")
    parser.add_argument("--warmup", type=float, default=5.0, help="seconds after connecting before measuring")
    parser.add_argument("--pid", type=int, help="server process id, to report its CPU use")
    parser.add_argument("--teacher-url", help="the teacher's page, kept open by one more client during the run")
    args = parser.parse_args(argv)
    if args.clients < 1 or args.seconds <= 0 or args.warmup < 0:
        parser.error("--clients must be >= 1, --seconds > 0 and --warmup >= 0")
    result = asyncio.run(benchmark(args.url, args.clients, args.seconds, args.warmup, args.pid, args.teacher_url))
    json.dump(result, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
