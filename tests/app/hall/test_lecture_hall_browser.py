"""A lecture hall of two shards, on this machine and on a Dask cluster: the teacher's page over both, and a
shard killed mid-class. The students are headless tabs; the teacher's page is in the browser."""

from __future__ import annotations

import csv
import io
import os
import signal
import time
from collections.abc import Callable, Iterator

import pytest
from helpers import HeadlessStudents, wait_until
from playwright import sync_api

from app.hall.hall import Fleet, Shard
from app.hall.lecture import LectureHall
from app.hall.process import ShardProcess, local_shards
from app.hall.shard import ShardOptions

pytestmark = pytest.mark.slow  # servers, processes or a cluster of their own

MARGIN = 4.0
"""Room for a loaded machine in the waits that are not what a test measures."""
NAMES = ("Ann", "Bo", "Cy")


def start_hall(kind: str) -> tuple[LectureHall, list[Shard], Callable[[], None]]:
    """A lecture hall of two shards of one worker each; its shards; and what else to stop after it."""
    started: list[Shard] = []
    stop_cluster: Callable[[], None] = lambda: None  # noqa: E731
    if kind == "dask":
        distributed = pytest.importorskip("distributed")
        cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=2, processes=True, dashboard_address=None)
        stop_cluster = cluster.close
        from app.hall.cluster import cluster_shards

    def start(front: str) -> Fleet:
        options = ShardOptions(host="127.0.0.1", port=0, front=front, workers=1)
        if kind == "local":
            fleet = local_shards(2, options)
        else:
            fleet = cluster_shards(cluster.scheduler_address, None, options)
        started.extend(fleet.shards)
        return fleet

    return LectureHall("127.0.0.1", 0, start, teacher_port=0), started, stop_cluster


@pytest.fixture(scope="module", params=["local", "dask"])
def lecture(request: pytest.FixtureRequest) -> Iterator[tuple[LectureHall, list[Shard]]]:
    hall, shards, stop_cluster = start_hall(request.param)
    yield hall, shards
    hall.stop()
    stop_cluster()


@pytest.fixture
def teacher_page(browser: sync_api.Browser, lecture: tuple[LectureHall, list[Shard]]) -> Iterator[sync_api.Page]:
    hall, _ = lecture
    assert hall.teacher is not None
    context = browser.new_context(viewport={"width": 1280, "height": 800}, accept_downloads=True)
    context.set_default_timeout(30_000 * MARGIN)
    page = context.new_page()
    page.goto(hall.teacher.url())
    yield page
    context.close()


def test_the_teacher_sees_every_shards_students_sends_them_a_setup_and_downloads_their_results(
    lecture: tuple[LectureHall, list[Shard]], teacher_page: sync_api.Page
) -> None:
    hall, _ = lecture
    assert hall.teacher is not None and hall.hall is not None
    students = HeadlessStudents(hall.class_url(), list(NAMES))
    try:
        assert len(set(students.shards.values())) == 2  # the front spread them over both shards
        table = teacher_page.locator(".class-table")
        wait_until(lambda: table.count() and all(n in table.inner_text() for n in NAMES), 20 * MARGIN, "3 names")
        wait_until(lambda: table.inner_text().count("walking") >= 3, 15 * MARGIN, "their robots walking")
        assert "Shard" in table.inner_text()
        hall.teacher.session.set_param("v_d", 0.9)
        wait_until(lambda: hall.teacher.session.setup()[1]["v_d"] == 0.9, what="the teacher's own v_d")
        teacher_page.get_by_role("button", name="Send my setup to all").click()
        teacher_page.get_by_text("Sent my setup to 3 tabs.").wait_for()
        wait_until(lambda: table.inner_text().count("/ 0.90") >= 3, 15 * MARGIN, "every student at the new v_d")
        with teacher_page.expect_download() as download:
            teacher_page.get_by_role("button", name="Download class results").click()
        rows = list(csv.DictReader(io.StringIO(download.value.path().read_text())))
        now = {r["student"]: r for r in rows if r["record"] == "student"}
        assert sorted(now) == sorted(NAMES) and {r["v_d"] for r in now.values()} == {"0.9"}
        assert {r["shard"] for r in now.values()} == {"1", "2"}
        assert {r["student"] for r in rows if r["record"] == "run"} == set(NAMES)
    finally:
        students.stop()


@pytest.mark.parametrize("lecture", ["local"], indirect=True)  # a shard process this test can kill
def test_a_shard_killed_mid_class_is_named_and_its_tabs_have_robots_again_within_10_s(
    lecture: tuple[LectureHall, list[Shard]], teacher_page: sync_api.Page
) -> None:
    hall, shards = lecture
    assert isinstance(shards[1], ShardProcess)
    students = HeadlessStudents(hall.class_url(), ["Di", "Ed", "Flo", "Gus"])
    try:
        victim = shards[1]
        port = int(victim.address("").rsplit(":", 1)[1])
        lost = [name for name, at in students.shards.items() if at == port]
        kept = [name for name in students.stats if name not in lost]
        assert lost and kept
        table = teacher_page.locator(".class-table")
        assert hall.hall is not None
        served = {s.name: len(lost if s.name == victim.name else kept) for s in shards}
        wait_until(lambda: {s.name: s.tabs for s in hall.hall.shards()} == served, 20 * MARGIN, "only these 4 tabs")
        wait_until(lambda: table.count() and table.inner_text().count("walking") >= 4, 20 * MARGIN, "4 walking")
        killed = time.perf_counter()
        assert victim.pid is not None
        os.kill(victim.pid, signal.SIGKILL)
        back = wait_until(lambda: all(students.walking_since(n, killed + 0.5) for n in lost), 30, "robots again")
        assert back <= 10.0
        teacher_page.get_by_text(f"with {len(lost)} students").wait_for()
        wait_until(lambda: all(n in table.inner_text() for n in lost), 15 * MARGIN, "their names kept")
        time.sleep(1.0)
        for name in kept:  # The other shard's tabs kept real time through it all.
            samples = [(w, t) for w, t in students.stats[name].sim_times if w >= killed]
            (w0, t0), (w1, t1) = samples[0], samples[-1]
            assert (t1 - t0) / (w1 - w0) >= 0.95
            assert students.stats[name].reconnects == 0
    finally:
        students.stop()
