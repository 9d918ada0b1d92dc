"""The real-time loop: one thread steps every session against the wall clock."""

from __future__ import annotations

import collections
import itertools
import math
import sys
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

from app.sim.host import Batch, Close, Command, Result
from app.sim.workers import BatchRunner, InProcessRunner

FRAME_HZ, TARGET_FRAME_HZ, MIN_FRAME_HZ = 30.0, 28.0, 8.0
"""Scene frames per second: every session is advanced and drawn once a frame. The loop
runs at FRAME_HZ while a frame's work fills at most BUSY of its period, slows towards
TARGET_FRAME_HZ (a margin over the classroom target of 25 Hz) as the work grows, and
below it only as far as the work needs, down to MIN_FRAME_HZ. So the scene's frame rate
gives way first (each frame costs drawing and messages for every tab) and the
simulations keep real time as long as they can; it speeds up again when the load falls."""
BEHIND = 0.25
"""Fraction of the tabs whose last frame viser's sender has not yet sent, at the start of the next
frame, beyond which the loop slows down: frames faster than the sender only pile up (the browsers
fall ever further behind). Past MIN_FRAME_HZ this slows the simulations too, and the tabs say so."""
HOLD_STEP, MAX_HOLD = 1.05, 4.0
"""Per frame behind, the period grows by HOLD_STEP, up to MAX_HOLD times what the work asks."""
BUSY = 0.8
"""Fraction of the frame period the frame's work may fill above the target rate (the rest is
left to viser's sender)."""
SMOOTHING = 0.1
"""Weight of the last frame in the running mean of the frame's work the period follows."""
MAX_LAG = 1.5 / MIN_FRAME_HZ
"""Wall seconds of backlog a session may catch up on; anything older is dropped. It covers
a frame at the lowest frame rate with a margin, so only frames later still slow the runs."""

AT_CAPACITY = 0.95
"""Real-time factor below which every tab's status says the server is at capacity."""
LOG_PERIOD = 60.0
"""Wall seconds between the server log's capacity lines while it stays at capacity."""


def frame_period(work: float, fastest: float, target: float, slowest: float) -> float:
    """The frame period (s) for ``work`` seconds of work a frame: ``work`` fills at most BUSY of it
    down to the target rate's period, then all of it, within [fastest, slowest]."""
    return min(max(min(work / BUSY, max(target, work)), fastest), slowest)


class SimClock:
    """Turns elapsed wall time into a number of fixed control ticks.

    A backlog larger than ``max_lag`` is dropped rather than caught up, so a
    machine that cannot keep up runs slower than real time (and says so through
    :attr:`real_time_factor`) instead of falling ever further behind.
    """

    def __init__(self, control_dt: float, max_lag: float = MAX_LAG, window: float = 2.0) -> None:
        self.control_dt = control_dt
        self.max_lag = max_lag
        self._window = window
        self._owed = 0.0
        self._history: collections.deque[tuple[float, float]] = collections.deque()
        self._sim_total = 0.0
        self.dropped = 0.0
        """Wall seconds of simulation dropped as backlog since this was last set to 0 (at a run's start)."""

    def due(self, wall_dt: float, speed: float) -> int:
        """Ticks to run now for ``wall_dt`` seconds of wall time at ``speed``."""
        self._owed += max(wall_dt, 0.0) * speed
        limit = max(1, int(self.max_lag * speed / self.control_dt + 0.5))
        ticks = int(self._owed / self.control_dt + 1e-9)
        if ticks > limit:
            ticks = limit
            self.dropped += (self._owed - ticks * self.control_dt) / max(speed, 1e-9)
            self._owed = ticks * self.control_dt
        self._owed -= ticks * self.control_dt
        return ticks

    def clear(self) -> None:
        """Forget any owed time (on pause, step or reset)."""
        self._owed = 0.0
        self._history.clear()

    def record(self, wall_now: float, sim_advanced: float) -> None:
        """Note that ``sim_advanced`` simulated seconds were run by ``wall_now``."""
        self._sim_total += sim_advanced
        self._history.append((wall_now, self._sim_total))
        while len(self._history) > 2 and wall_now - self._history[0][0] > self._window:
            self._history.popleft()

    @property
    def real_time_factor(self) -> float | None:
        """Simulated seconds per wall second over the last window, None if unknown."""
        if len(self._history) < 2:
            return None
        (w0, s0), (w1, s1) = self._history[0], self._history[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else None


@dataclass
class Capacity:
    """How the loop keeps up: the tabs it drives and the real-time factor it gives them."""

    tabs: int = 0
    real_time_factor: float | None = None  # simulated s per wall s at speed 1, None until known

    def message(self) -> str | None:
        """What every tab and the log say while the simulations cannot keep real time (else None)."""
        rtf = self.real_time_factor
        if rtf is None or rtf >= AT_CAPACITY:
            return None
        tabs = f"{self.tabs} tab" + ("s" if self.tabs != 1 else "")
        return f"server at capacity: {tabs}, running at {rtf:.2f}x real time"


class Steppable(Protocol):
    """What the loop drives: a session that asks for simulation work, then draws what came back."""

    key: int
    """The key of this session's simulation in the batches, unique in the process."""
    browser: bool
    """True if it draws for a browser page of its own (a tab, the teacher's page); a ghost draws into its owner's."""

    def prepare(self, now: float, wall_dt: float) -> tuple[Command, ...]:
        """Run queued actions; the commands for this session's simulation this frame."""

    def receive(self, result: Result | None) -> None:
        """Take the runner's answer to the commands (None: none came)."""

    def draw(self, now: float) -> None:
        """Show the state received last."""

    def fail(self, error: Exception) -> None:
        """A method above raised: stop and say so (must not raise)."""


S = TypeVar("S", bound=Steppable)
T = TypeVar("T")


class RealTimeLoop(Generic[S]):
    """Owns the frame schedule: every frame, one batch of every session's commands goes to the runner.

    While the runner steps the simulations (in worker processes for the server) this
    thread draws the frame before, so drawing shows each simulation one frame late and
    the two run on two cores.
    """

    def __init__(
        self,
        runner: BatchRunner | None = None,
        frame_hz: float = FRAME_HZ,
        min_frame_hz: float = MIN_FRAME_HZ,
        target_frame_hz: float = TARGET_FRAME_HZ,
        clock: Callable[[], float] = time.perf_counter,
        cpu_clock: Callable[[], float] = time.process_time,
        sleep: Callable[[float], None] = time.sleep,
        behind: Callable[[], int] = lambda: 0,
        drawn: Callable[[], None] = lambda: None,
    ) -> None:
        """``cpu_clock``: this process's CPU time (all threads: the frame's work includes what
        viser's sender spends on it); ``behind``: how many tabs have not yet been sent what was
        drawn for them; ``drawn``: called once every session has drawn a frame (it wakes their senders)."""
        self.runner: BatchRunner = runner or InProcessRunner()
        self._behind, self._drawn = behind, drawn
        self._hold = 1.0  # how much longer than its work asks the period is, while the sender lags
        self.period = self._fastest = 1.0 / frame_hz
        self._slowest = 1.0 / min_frame_hz
        self._target = 1.0 / target_frame_hz
        self._clock, self._cpu_clock = clock, cpu_clock
        self._cpu_at = cpu_clock()
        self._sleep = sleep
        self._sessions: dict[object, S] = {}
        self._closed: list[int] = []
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._last: float | None = None
        self.frame_seconds = 0.0
        """Wall time the last frame's work took (all sessions)."""
        self._work = 0.0  # s, running mean of a frame's work: its wall time, or the process's CPU time if more
        self.capacity = Capacity()
        """Shared with the sessions, whose status shows it."""
        self._pace = SimClock(MAX_LAG, window=5.0)
        self._next_log = -math.inf
        self._keys = itertools.count(1)

    def new_key(self) -> int:
        """A key for a new session's simulation in the batch runner, unique in this loop."""
        with self._lock:
            return next(self._keys)

    def add(self, key: object, session: S) -> None:
        with self._lock:
            self._sessions[key] = session

    def remove(self, key: object) -> S | None:
        """Stop driving a session; the runner frees its simulation with the next batch."""
        with self._lock:
            session = self._sessions.pop(key, None)
            if session is not None:
                self._closed.append(session.key)
            return session

    def sessions(self) -> dict[object, S]:
        """A snapshot of the registered sessions by key."""
        with self._lock:
            return dict(self._sessions)

    def run_once(self) -> None:
        """One frame: take the results of the last frame's commands, send this frame's, draw meanwhile.

        The runner steps the simulations from one frame's submit to the next frame's
        collect (through the drawing and the pause between frames), and what is drawn
        is what came back, so the scene shows each simulation one frame late.
        """
        now = self._clock()
        wall_dt = 0.0 if self._last is None else now - self._last
        self._last = now
        with self._lock:
            sessions, closed, self._closed = dict(self._sessions), self._closed, []
        tabs = sum(session.browser for session in sessions.values())
        lagging = self._behind() > BEHIND * tabs
        results = self.runner.collect()
        for session in sessions.values():
            self._guard(session, session.receive, results.get(session.key))
        batch: Batch = dict.fromkeys(closed, (Close(),))
        for session in sessions.values():
            batch[session.key] = self._guard(session, session.prepare, now, wall_dt) or ()
        self.runner.submit(batch)
        for session in sessions.values():
            self._guard(session, session.draw, now)
        self._drawn()
        self._keep_pace(now, wall_dt, tabs)
        self.frame_seconds = self._clock() - now
        cpu_at = self._cpu_clock()
        cpu, self._cpu_at = cpu_at - self._cpu_at, cpu_at  # Since the last frame's end: a whole cycle.
        self._work += SMOOTHING * (max(self.frame_seconds, cpu) - self._work)
        self._hold = min(self._hold * HOLD_STEP, MAX_HOLD) if lagging else max(self._hold / HOLD_STEP, 1.0)
        self.period = frame_period(self._work, self._fastest, self._target, self._slowest) * self._hold

    def _keep_pace(self, now: float, wall_dt: float, tabs: int) -> None:
        """Update the capacity the tabs show (a frame later than MAX_LAG drops the rest); log it once a minute."""
        self._pace.record(now, min(wall_dt, MAX_LAG))
        self.capacity.tabs, self.capacity.real_time_factor = tabs, self._pace.real_time_factor
        message = self.capacity.message() if tabs else None
        if message is not None and now >= self._next_log:
            self._next_log = now + LOG_PERIOD
            print(f"{time.strftime('%H:%M:%S')} Biped Lab: {message}", file=sys.stderr, flush=True)

    @staticmethod
    def _guard(session: S, method: Callable[..., T], *args: object) -> T | None:
        try:
            return method(*args)
        except Exception as error:  # One broken session must not stop the others.
            session.fail(error)
            return None

    def _run(self) -> None:
        deadline = self._clock()
        while not self._stop.is_set():
            self.run_once()
            deadline += self.period
            delay = deadline - self._clock()
            if delay > 0:
                self._sleep(delay)
            else:
                deadline = self._clock()  # Late: start a fresh schedule, no burst.

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="biped-lab-loop", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        """Stop the frames and the runner (the worker processes exit)."""
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2.0)
        self.runner.close()
