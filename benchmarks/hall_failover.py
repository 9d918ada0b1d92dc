"""Lecture hall failover: kill one shard of a running ``python -m app --shards N`` with SIGKILL mid-class.

N headless students (the load benchmark's clients, reconnecting as viser's client does) join
through the front; after a warm-up one shard is killed. JSON on stdout: the seconds until every
student of the killed shard sees a robot walking again, and the real-time factor the other
shards' students kept through it.

    python benchmarks/hall_failover.py --shards 2 --clients 8 [--seconds 20]
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.metadata
import json
import os
import signal
import socket
import subprocess
import sys
import time
from urllib.parse import urlsplit

from load_clients import ClientStats, children, is_shard, measured_rtf, run_client, tab_socket


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def shard_of_port(server: int, port: int) -> int:
    """The pid of the shard of ``server`` that listens on ``port`` (read from /proc/net/tcp's inodes)."""
    for pid in children(server):
        if is_shard(pid) and _listens(pid, port):
            return pid
    raise LookupError(f"no shard listens on {port}")


def _listens(pid: int, port: int) -> bool:
    inodes = {os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")}
    with open("/proc/net/tcp") as table:
        rows = [line.split() for line in table.readlines()[1:]]
    return any(int(r[1].split(":")[1], 16) == port and r[3] == "0A" and f"socket:[{r[9]}]" in inodes for r in rows)


async def failover(url: str, server: int, clients: int, seconds: float, warmup: float) -> dict:
    version = importlib.metadata.version("viser")
    start = time.perf_counter() + warmup
    stop = start + seconds
    sockets = [tab_socket(url) for _ in range(clients)]
    stats = [ClientStats() for _ in sockets]
    tabs = [asyncio.create_task(run_client(str(s), version, st, start, stop, True)) for s, st in zip(sockets, stats)]
    await asyncio.sleep(warmup)
    ports = [urlsplit(str(s)).port for s in sockets]
    victim = ports[-1]
    killed = time.perf_counter()
    os.kill(shard_of_port(server, victim), signal.SIGKILL)
    lost = [st for st, port in zip(stats, ports) if port == victim]
    kept = [st for st, port in zip(stats, ports) if port != victim]
    back = None
    while time.perf_counter() < stop and back is None:
        await asyncio.sleep(0.05)
        if all(any(wall > killed + 0.5 for wall, _ in st.sim_times) for st in lost):
            back = time.perf_counter() - killed
    await asyncio.gather(*tabs)
    kept_rtf = [measured_rtf([(w, t) for w, t in st.sim_times if w >= killed]) for st in kept]
    return {
        "clients": clients,
        "lost_students": len(lost),
        "robots_again_s": None if back is None else round(back, 2),
        "kept_min_rtf": min((round(r, 3) for r in kept_rtf if r is not None), default=None),
        "kept_reconnects": sum(st.reconnects for st in kept),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--shards", type=int, default=2)
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=20.0, help="measured after the kill, at most")
    parser.add_argument("--warmup", type=float, default=8.0)
    args = parser.parse_args()
    port = free_port()
    command = [sys.executable, "-m", "app", "--shards", str(args.shards), "--port", str(port), "--teacher-port", "0"]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        assert server.stdout is not None
        while "Press Ctrl-C" not in server.stdout.readline():
            pass
        result = asyncio.run(failover(f"http://127.0.0.1:{port}", server.pid, args.clients, args.seconds, args.warmup))
    finally:
        server.send_signal(signal.SIGTERM)
        server.wait(timeout=60)
    json.dump(result, sys.stdout, indent=2)
    print()


if __name__ == "__main__":
    main()
