"""``python -m app``: start the Biped Lab server and print where to open it."""

from __future__ import annotations

import argparse
import importlib.util
import signal
import socket
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import NoReturn

import segno

from app.hall.hall import Fleet
from app.hall.lecture import LectureHall
from app.hall.process import CORES_PER_SHARD, default_shards, local_shards, workers_per_shard
from app.hall.shard import ShardLostError, ShardOptions
from app.page import atlas
from app.server import App
from app.sim.memory import collect_rarely
from app.sim.workers import default_workers
from biped.cli import OneLineParser, positive_int
from biped.parallel import CLUSTER_EXTRA
from biped.params import ParamError


def port_number(text: str) -> int:
    """A TCP port, 0 meaning any free one."""
    try:
        port = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}; use 0-65535 (0: any free port)") from None
    if not 0 <= port <= 65535:
        raise argparse.ArgumentTypeError(f"port must be between 0 and 65535 (0: any free port), got {port}")
    return port


def record_dir(text: str) -> Path:
    """A folder the server can write recordings into (it need not exist yet)."""
    path = Path(text).expanduser()
    existing = next(p for p in (path, *path.parents) if p.exists())  # "." and "/" always exist
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is not a folder: {existing} is a file")
    try:
        tempfile.TemporaryFile(dir=existing).close()  # The only honest test of writability (root, /proc).
    except OSError as error:
        raise argparse.ArgumentTypeError(f"cannot write recordings to {text!r}: {error.strerror or error}") from None
    return path


def host_address(text: str) -> str:
    """A host name or address this machine can listen on."""
    try:
        family, kind, proto, _, address = socket.getaddrinfo(text, 0, type=socket.SOCK_STREAM)[0]
        with socket.socket(family, kind, proto) as probe:
            probe.bind(address)
    except OSError as error:
        raise argparse.ArgumentTypeError(f"cannot listen on {text!r}: {error.strerror or error}") from None
    return text


def lan_address() -> str:
    """This machine's address on the local network (no packet is sent)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as probe:
        try:
            probe.connect(("10.255.255.255", 1))
            return probe.getsockname()[0]
        except OSError:
            return socket.gethostname()


def parse_args(argv: Sequence[str] | None = None) -> argparse.Namespace:
    parser = OneLineParser(
        prog="python -m app", description="Biped Lab: a walking biped under LIPM control, in your browser."
    )
    parser.add_argument(
        "--host", type=host_address, default="127.0.0.1",
        help="address to listen on (default %(default)s; 0.0.0.0 for a classroom network)",
    )  # fmt: skip
    parser.add_argument(
        "--port", type=port_number, default=8080, help="port (default %(default)s; the next free one if taken)"
    )
    parser.add_argument(
        "--teacher-port", type=port_number, default=8081,
        help="port of the teacher's page, on 127.0.0.1 only (default %(default)s; the next free one if taken)",
    )  # fmt: skip
    parser.add_argument(
        "--shared", action="store_true", help="one robot that every browser sees and controls (for a projector)"
    )
    parser.add_argument(
        "--record-dir", type=record_dir, default=Path("recordings"), metavar="DIR",
        help="folder where the server keeps every recording, created on demand (default: %(default)s)",
    )  # fmt: skip
    parser.add_argument(
        "--atlas", type=atlas_file, metavar="FILE",
        help="a `python -m biped sweep` CSV for the Atlas tab (default: the atlas shipped for each tab's engine)",
    )  # fmt: skip
    parser.add_argument(
        "--workers", type=positive_int, default=None, metavar="N",
        help=f"simulation worker processes, of each shard (default {default_workers()}: one per core but one,"
        " at least 1; with shards, each shard's share of the cores but one)",
    )  # fmt: skip
    parser.add_argument(
        "--shards", type=positive_int, default=None, metavar="N",
        help=f"class servers behind the one class URL, for a lecture hall (default {default_shards()}: one per"
        f" {CORES_PER_SHARD} cores; with --scheduler, one per cluster worker)",
    )  # fmt: skip
    parser.add_argument(
        "--scheduler", metavar="ADDRESS",
        help="run the shards on the workers of this Dask cluster, e.g. tcp://HOST:8786 (needs the cluster extra)",
    )  # fmt: skip
    parser.add_argument(
        "--max-tabs", type=positive_int, default=None, metavar="N",
        help="most tabs served at once, over every shard; tab N+1 is told the class is full (default: no limit)",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.shards is None:
        args.shards = None if args.scheduler else default_shards()
    args.hall = args.scheduler is not None or args.shards > 1
    if args.hall and args.shared:
        parser.error("--shared runs one robot for every browser; it cannot be split over shards or a cluster")
    if args.scheduler is not None and importlib.util.find_spec("distributed") is None:
        parser.error(CLUSTER_EXTRA)
    if args.workers is None:
        args.workers = workers_per_shard(args.shards or 1) if args.hall else default_workers()
    return args


def atlas_file(text: str) -> atlas.Atlas:
    """A `biped sweep` CSV to show in the Atlas tab."""
    try:
        return atlas.load_atlas(text)
    except ParamError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _interrupt(signum: int, frame: object) -> NoReturn:
    raise KeyboardInterrupt


def start_hall(args: argparse.Namespace, lan: str | None) -> LectureHall:
    """The front, the shards on this machine or the cluster, and the teacher's page."""
    options = ShardOptions(
        host=args.host, port=args.port + 2 if args.port else 0, front="", workers=args.workers,
        record_dir=str(args.record_dir), atlas=args.atlas.source if args.atlas is not None else None,
    )  # fmt: skip

    def start_shards(front: str) -> Fleet:
        if args.scheduler is None:
            return local_shards(args.shards, replace(options, front=front))
        from app.hall.cluster import cluster_shards

        return cluster_shards(args.scheduler, args.shards, replace(options, front=front))

    return LectureHall(args.host, args.port, start_shards, args.teacher_port, lan, args.max_tabs,
                       args.record_dir, args.atlas)  # fmt: skip


def main(argv: Sequence[str] | None = None) -> None:
    """Run the server until Ctrl-C or SIGTERM (both stop it cleanly, keeping running recordings)."""
    args = parse_args(argv)
    collect_rarely()
    signal.signal(signal.SIGTERM, _interrupt)
    everywhere = args.host in ("0.0.0.0", "::")
    lan = lan_address() if everywhere else None
    if args.hall:
        try:
            app: App | LectureHall = start_hall(args, lan)
        except (OSError, TimeoutError, ShardLostError) as error:
            print(f"python -m app: error: the lecture hall did not start: {error}", file=sys.stderr)
            sys.exit(2)
        mode = f"a lecture hall of {len(app.hall.shards()) if app.hall else 0} shards"
    else:
        app = App(
            host=args.host, port=args.port, shared=args.shared, record_dir=args.record_dir,
            workers=args.workers, max_tabs=args.max_tabs, teacher_port=args.teacher_port, lan=lan, atlas=args.atlas,
        )  # fmt: skip
        mode = "one robot shared by every browser" if args.shared else "one robot per browser tab"
    try:  # From here on, Ctrl-C or SIGTERM stops the server cleanly, also while it says where it runs.
        _announce(app, args, mode, everywhere)
        (app.sleep_forever if isinstance(app, LectureHall) else app.server.sleep_forever)()
    except KeyboardInterrupt:
        print("Stopping.")
    finally:
        app.stop()


def _announce(app: App | LectureHall, args: argparse.Namespace, mode: str, everywhere: bool) -> None:
    """Where the class and the teacher's page are, where recordings go, the workers, and how to stop."""
    if everywhere:
        print(f"Biped Lab is listening on all network interfaces, port {app.port} ({mode}).")
        print(f"Anyone on this network can open {app.class_url()}")
        print(f"On this machine: {app.url('localhost')}")
    else:
        print(f"Biped Lab is running at {app.url()} ({mode}).")
    if app.teacher is not None:
        print(f"Teacher's page (this machine only, not for students): {app.teacher.url()}")
        print(f"Students join at {app.class_url()}, or scan:")
        segno.make(app.class_url(), error="m").terminal(compact=True)
    print(f"Recordings are also kept in {args.record_dir.resolve()}.")
    limit = f", at most {args.max_tabs} tabs" if args.max_tabs is not None else ""
    each = " in each shard" if args.hall else ""
    print(f"{args.workers} simulation worker process{'es' if args.workers > 1 else ''}{each}{limit}.")
    print("Press Ctrl-C to stop.", flush=True)


if __name__ == "__main__":
    main()
