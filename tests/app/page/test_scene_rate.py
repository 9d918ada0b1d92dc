"""The scene frames a second a browser really gets (`app.page.scene_rate`), and what its status says of them."""

from __future__ import annotations

import pytest

from app.page.language import language
from app.page.scene_rate import SLOW_HZ, WINDOW, SceneRate
from app.page.status import Status, status_text


def a_status(scene_hz: float | None) -> Status:
    """A walking run's status, its view sent ``scene_hz`` frames a second."""
    return Status(
        time=3.0,
        steps=7,
        distance=1.8,
        paused=False,
        real_time_factor=1.0,
        speed=1.0,
        overload=None,
        lost=0.0,
        v_d=0.6,
        v_d_meaning="the mean speed of a step",
        terrain=None,
        climb=0.0,
        last_step=None,
        energy=None,
        fall=None,
        auto_reset=False,
        error=None,
        pending=(),
        notice=None,
        scene_hz=scene_hz,
    )


def frames(rate: SceneRate, hz: float, seconds: float, taken_every: int = 1, sends: bool = True) -> None:
    """Draw at ``hz`` for ``seconds`` of wall time, one message a frame (if ``sends``); the sender takes what is
    queued at every ``taken_every``-th frame only (the frames between merge into its next send)."""
    queued = taken = 0
    for k in range(round(hz * seconds)):
        if k % taken_every == 0:
            taken = queued
        before, queued = queued, queued + sends
        rate.drew(k / hz, taken, before, queued)


def test_a_browser_that_gets_every_frame_gets_the_loops_rate() -> None:
    rate = SceneRate()
    frames(rate, 30.0, 3.0)
    assert rate.hz == pytest.approx(30.0, rel=0.02)


def test_frames_the_sender_merged_do_not_count() -> None:
    rate = SceneRate()
    frames(rate, 30.0, 3.0, taken_every=3)  # the sender takes a third of the frames' turns: 10 sends a second
    assert rate.hz == pytest.approx(10.0, rel=0.05)


def test_frames_the_loop_skipped_do_not_count() -> None:
    rate, queued = SceneRate(), 0
    for k in range(90):  # 3 s at 30 Hz: the sender takes a frame only after the loop's next, which it skips.
        if k % 2:
            rate.skipped(k / 30)
        else:
            rate.drew(k / 30, queued, queued, queued + 1)
            queued += 1
    assert rate.hz == pytest.approx(15.0, rel=0.05)


def test_a_sender_that_takes_nothing_is_a_view_of_no_frames() -> None:
    rate = SceneRate()
    rate.drew(0.0, 0, 0, 1)
    for k in range(1, 90):  # Every later frame is skipped: the first is still unsent.
        rate.skipped(k / 30)
    assert rate.hz == 0.0


def test_a_slow_loop_is_a_slow_view_even_if_every_frame_is_sent() -> None:
    rate = SceneRate()
    frames(rate, 12.0, 3.0)
    assert rate.hz == pytest.approx(12.0, rel=0.02)


def test_a_scene_that_sends_nothing_is_not_slow() -> None:
    rate = SceneRate()
    frames(rate, 30.0, 3.0, taken_every=1000, sends=False)  # paused: nothing queued, nothing taken
    assert rate.hz == pytest.approx(30.0, rel=0.02)


def test_no_rate_until_half_a_window_was_measured() -> None:
    rate = SceneRate()
    assert rate.hz is None
    frames(rate, 30.0, WINDOW / 2 - 0.1)
    assert rate.hz is None
    frames(rate, 30.0, WINDOW)
    assert rate.hz is not None


def test_the_rate_recovers_once_the_sender_keeps_up_again() -> None:
    rate = SceneRate()
    frames(rate, 30.0, 3.0, taken_every=4)
    assert rate.hz is not None and rate.hz < SLOW_HZ
    queued = taken = 10**6
    for k in range(round(30 * (WINDOW + 0.5))):
        taken, queued = queued, queued + 1
        rate.drew(3.0 + k / 30, taken, queued - 1, queued)
    assert rate.hz == pytest.approx(30.0, rel=0.03)


def test_a_rate_just_below_20_is_not_said_as_20() -> None:
    assert "this view shows 19 frames a second" in status_text(a_status(SLOW_HZ - 0.3))


@pytest.mark.parametrize(("hz", "told"), [(None, False), (29.7, False), (SLOW_HZ + 0.5, False), (12.4, True)])
def test_the_status_says_when_the_view_is_slow(hz: float | None, told: bool) -> None:
    assert ("**server at capacity: this view shows 12 frames a second**" in status_text(a_status(hz))) == told
    german = status_text(a_status(hz), language("de"))
    assert ("**Server ausgelastet: Diese Ansicht zeigt 12 Bilder pro Sekunde**" in german) == told
