"""Sweeps on a Dask cluster: a LocalCluster of 2 worker processes gives the local run's CSV, survives a lost worker."""

import math
import os
import signal
import sys
import threading
import time

import pytest
from distributed import Client, LocalCluster

from biped import parallel
from biped.cli import main
from biped.parallel import CLUSTER_EXTRA, ClusterError, parallel_map
from biped.params import Params
from biped.pushes import push_recovery
from biped.sweep import WalkTask, run_walks, sweep
from biped.track import track

pytestmark = pytest.mark.slow  # servers, processes or a cluster of their own

AXES = [("v_d", [0.4, 0.6, 0.8]), ("T_step", [0.35, 0.4])]
GRID = ["--param", "v_d=0.4:0.8:3", "--param", "T_step=0.35,0.4"]
STEPS = 24  # past sweep.FROM_STEP, so every row has float results to compare


@pytest.fixture(scope="module")
def cluster():
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    ) as local:
        yield local


@pytest.fixture(scope="module")
def local_rows():
    return sweep(Params(), AXES, STEPS, jobs=2)


def test_the_cluster_writes_the_local_runs_csv(cluster, tmp_path, capsys: pytest.CaptureFixture[str]) -> None:
    tables = {}
    for where, extra in (("local", ["--jobs", "2"]), ("cluster", ["--scheduler", cluster.scheduler_address])):
        tables[where] = tmp_path / f"{where}.csv"
        html = tmp_path / f"{where}.html"
        assert (
            main(["sweep", *GRID, "--steps", str(STEPS), "--html", str(html), "--csv", str(tables[where]), *extra]) == 0
        )
    assert tables["cluster"].read_bytes() == tables["local"].read_bytes()
    assert len(tables["cluster"].read_text().splitlines()) == 7
    assert "6/6 walks" in capsys.readouterr().err


def test_a_killed_worker_s_walks_are_redone(cluster, local_rows) -> None:
    with Client(cluster.scheduler_address, set_as_default=False) as client:
        pids = client.run(os.getpid)
        victim = next(iter(pids))
        result: dict[str, list] = {}
        runner = threading.Thread(
            target=lambda: result.setdefault("rows", sweep(Params(), AXES, STEPS, scheduler=cluster.scheduler_address))
        )
        runner.start()
        deadline = time.monotonic() + 60
        while not client.processing().get(victim) and time.monotonic() < deadline:
            time.sleep(0.02)
        assert runner.is_alive(), "the sweep ended before a worker could be killed"
        os.kill(pids[victim], signal.SIGKILL)
        runner.join(timeout=120)
        assert not runner.is_alive()
        assert set(client.run(os.getpid).values()) != set(pids.values())  # the nanny started a new worker
    assert result["rows"] == local_rows


def test_a_walk_that_raises_keeps_its_row_with_the_error(cluster) -> None:
    tasks = [WalkTask(Params(), (("v_d", 0.5),), 3), WalkTask(Params(), (("v_d", 99.0),), 3)]
    here, there = run_walks(tasks, jobs=2), run_walks(tasks, scheduler=cluster.scheduler_address)
    assert here == there
    assert here[0]["error"] is None and here[0]["steps"] == 3
    assert here[1]["v_d"] == 99.0 and here[1]["steps"] is None and "ParamError" in here[1]["error"]
    assert parallel_map(math.sqrt, [4, -1], scheduler=cluster.scheduler_address, on_error=lambda x, e: e) == [
        2.0,
        "ValueError: math domain error",
    ]


def test_without_the_extra_scheduler_says_how_to_install_it(
    monkeypatch: pytest.MonkeyPatch, tmp_path, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed now raises ImportError
    with pytest.raises(SystemExit) as exit_info:
        main(["sweep", *GRID, "--html", str(tmp_path / "a.html"), "--scheduler", "tcp://127.0.0.1:8786"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "pip install -e '.[cluster]'" in err[0]
    with pytest.raises(ClusterError, match=r"\[cluster\]"):
        parallel_map(abs, [1], scheduler="tcp://127.0.0.1:8786")
    assert "[cluster]" in CLUSTER_EXTRA


def test_an_unreachable_scheduler_is_one_line(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT", 1.0)
    with pytest.raises(SystemExit) as exit_info:
        main(["track", "--speeds", "0.5", "--steps", "3", "--scheduler", "tcp://127.0.0.1:1"])
    assert exit_info.value.code == 2
    assert "cannot reach the Dask scheduler" in capsys.readouterr().err


def test_track_and_pushes_give_the_local_results_on_the_cluster(cluster) -> None:
    address = cluster.scheduler_address
    laws = ("thesis", "regression")
    assert track(Params(), laws, (0.5,), steps=3, scheduler=address) == track(Params(), laws, (0.5,), steps=3, jobs=1)
    here = push_recovery(Params(), (0.5,), phases=2, jobs=1)
    assert push_recovery(Params(), (0.5,), phases=2, scheduler=address) == here
