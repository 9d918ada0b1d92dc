"""Where the loop's command batches run: in this process, or in the server's worker processes."""

from __future__ import annotations

import socket
import subprocess
import sys
from multiprocessing.connection import Connection

import pytest

from app.sim.host import Close, Failure, Frame, Push, Reset, Run, SetParams, SimHost
from app.sim.worker import READY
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
    assert worker._process.returncode == 0  # It exits when the server closes its socket.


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


def test_a_killed_worker_is_replaced_and_reset_brings_the_robot_back() -> None:
    runner = WorkerRunner()
    try:
        runner.submit({1: (Reset(PARAMS), Run(10))})
        assert frame(runner.collect()[1]).time == pytest.approx(0.1)
        runner._process.kill()
        runner._process.wait()
        runner.submit({1: (Run(10),)})
        lost = runner.collect()[1]
        assert isinstance(lost, Failure) and "restarted" in lost.error and runner.restarts == 1
        runner.submit({1: (Reset(PARAMS), Run(10))})
        assert frame(runner.collect()[1]).time == pytest.approx(0.1)
    finally:
        runner.close()


def test_the_worker_process_imports_no_viser() -> None:
    code = "import sys, app.sim.worker; print(sorted(m for m in sys.modules if m.split('.')[0] == 'viser'))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert result.stdout.strip() == "[]"


def test_a_worker_whose_server_closes_mid_batch_exits_quietly() -> None:
    ours, theirs = socket.socketpair()
    with theirs:
        worker = subprocess.Popen(
            [sys.executable, "-m", "app.sim.worker", str(theirs.fileno())],
            pass_fds=(theirs.fileno(),),
            stderr=subprocess.PIPE,
        )
    connection = Connection(ours.detach())
    assert connection.recv() == READY
    connection.send({1: (Reset(PARAMS), Run(500))})
    connection.close()  # The server stops while the worker runs the batch.
    _, stderr = worker.communicate(timeout=60)
    assert worker.returncode == 0 and b"Traceback" not in stderr, stderr.decode()
