"""Where the loop's command batches run: in this process, or in the server's worker processes."""

from __future__ import annotations

import itertools
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from app.sim import workers
from app.sim.host import Close, Failure, Frame, Push, Reset, Run, SetParams, SimHost
from app.sim.workers import InProcessRunner, WorkerPool, WorkerRunner, default_workers
from biped.params import Params, with_overrides

PARAMS = Params()


def frame(result: object) -> Frame:
    assert isinstance(result, Frame), result
    return result


def test_the_worker_runs_the_same_simulations_bit_for_bit() -> None:
    faster = with_overrides(PARAMS, {"v_d": 0.9})
    batches = [
        {1: (Reset(PARAMS), Run(50)), 2: (Reset(PARAMS),)},
        {1: (SetParams(faster), Run(20), Push(0.2), Run(30)), 2: (Run(5),)},
    ]
    local, worker = InProcessRunner(), WorkerRunner()
    try:
        for batch in batches:
            local.submit(batch)
            worker.submit(batch)
            assert worker.collect() == local.collect()
    finally:
        worker.close()
    assert worker._process.exitcode == 0  # It exits when the server closes its pipe.


@pytest.mark.slow
def test_a_pool_puts_each_new_session_on_the_least_loaded_worker_and_runs_them_the_same() -> None:
    local, pool = InProcessRunner(), WorkerPool(2)
    try:
        batches = [
            {key: (Reset(PARAMS), Run(10 * key)) for key in (1, 2, 3)},
            {1: (Close(),), 2: (Push(0.1), Run(20)), 3: (Run(20),)},
            {4: (Reset(PARAMS), Run(5)), 2: (Run(1),), 3: (Run(1),)},
        ]
        loads = []
        for batch in batches:
            local.submit(batch)
            pool.submit(batch)
            assert pool.collect() == local.collect()
            loads.append(pool.load())
        assert loads == [[2, 1], [1, 1], [2, 1]] and pool.simulations == 3
        assert len(set(pool.pids)) == 2 and os.getpid() not in pool.pids and pool.restarts == 0
    finally:
        pool.close()
    assert default_workers() >= 1


def test_a_frame_says_what_the_batch_did() -> None:
    host = SimHost()
    first = frame(host.handle({7: (Reset(PARAMS), Run(40))})[7])
    assert first.restarted and first.params == PARAMS and first.view is not None
    assert len(first.ticks) == 40 and first.time == pytest.approx(0.4) and first.last == first.ticks[-1]
    sampled = frame(host.handle({7: (Run(40, sample=0.05),)})[7])
    assert [round(tick.t, 2) for tick in sampled.ticks] == [0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8]
    assert sampled.last is not None and sampled.last.t == pytest.approx(0.8)
    assert [step.index for step in first.steps] == list(range(1, first.step_count + 1))
    idle = frame(host.handle({7: ()})[7])
    assert not idle.restarted and idle.ticks == () and idle.view is None and idle.params is None
    assert idle.time == sampled.time and idle.last is None
    assert host.handle({7: (Close(),)}) == {} and len(host) == 0
    assert isinstance(host.handle({7: (Run(1),)})[7], Failure)


@pytest.mark.slow
def test_a_killed_worker_is_replaced_and_reset_brings_the_robot_back() -> None:
    runner = WorkerRunner()
    try:
        runner.submit({1: (Reset(PARAMS), Run(10))})
        assert frame(runner.collect()[1]).time == pytest.approx(0.1)
        killed = runner.pid
        os.kill(killed, signal.SIGKILL)
        runner._process.join()
        runner.submit({1: (Run(10),)})
        lost = runner.collect()[1]
        assert isinstance(lost, Failure) and lost.error == (
            f"the simulation process stopped (exit code {-signal.SIGKILL}) and was restarted"
        )
        assert runner.restarts == 1 and runner.simulations == 0 and runner.pid != killed
        runner.submit({1: (Reset(PARAMS), Run(10))})
        assert frame(runner.collect()[1]).time == pytest.approx(0.1) and runner.simulations == 1
    finally:
        runner.close()


def test_a_worker_that_does_not_stop_in_time_is_killed(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(workers, "WORKER_STOP_SECONDS", 0.2)
    runner = WorkerRunner()
    os.kill(runner.pid, signal.SIGSTOP)  # It cannot see its pipe close.
    runner.close()
    assert runner._process.exitcode == -signal.SIGKILL


def test_a_worker_whose_server_closes_mid_batch_exits_quietly(capfd: pytest.CaptureFixture[str]) -> None:
    runner = WorkerRunner()
    runner.submit({1: (Reset(PARAMS), Run(500))})
    runner.close()  # The server stops while the worker runs the batch.
    assert runner._process.exitcode == 0
    assert "Traceback" not in capfd.readouterr().err  # The worker writes to this process's stderr.


SITECUSTOMIZE = """
import atexit, os, sys
atexit.register(lambda: open(os.path.join({folder!r}, str(os.getpid())), "w").write("\\n".join(sorted(sys.modules))))
"""
"""Run by every Python process started with it on PYTHONPATH: at exit, it writes the modules it imported."""


@pytest.mark.slow
def test_the_server_s_worker_imports_neither_viser_nor_the_server(tmp_path: Path) -> None:
    """multiprocessing's spawn runs the parent's main module again in the child, unless it is a package's
    ``__main__`` as ``python -m app``'s is: the worker must not import the server, let alone start one."""
    (tmp_path / "site").mkdir()
    (tmp_path / "modules").mkdir()
    (tmp_path / "site" / "sitecustomize.py").write_text(SITECUSTOMIZE.format(folder=str(tmp_path / "modules")))
    path = os.pathsep.join(filter(None, (str(tmp_path / "site"), os.environ.get("PYTHONPATH"))))
    command = [sys.executable, "-m", "app", "--port", "0", "--teacher-port", "0", "--workers", "1"]
    command += ["--record-dir", str(tmp_path / "recordings")]
    env = {**os.environ, "PYTHONPATH": path}
    with subprocess.Popen(command, stdout=subprocess.PIPE, text=True, env=env) as server:
        try:
            assert server.stdout is not None
            printed = list(itertools.takewhile(lambda line: not line.startswith("Press Ctrl-C"), server.stdout))
        finally:
            server.terminate()  # As Ctrl-C: the server stops its worker, which exits.
            server.wait(timeout=60)
    assert server.returncode == 0 and sum("Biped Lab is running at" in line for line in printed) == 1, printed
    imported = {int(file.name): file.read_text().split() for file in (tmp_path / "modules").iterdir()}
    worker = [modules for pid, modules in imported.items() if pid != server.pid and "app.sim.worker" in modules]
    assert len(worker) == 1 and "viser" in imported[server.pid], sorted(imported)
    ours = {name for name in worker[0] if name.split(".")[0] in ("app", "viser")}
    assert ours == {"app", "app.sim", "app.sim.host", "app.sim.memory", "app.sim.scene_frame", "app.sim.worker"}
