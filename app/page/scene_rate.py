"""How many scene frames a second one browser really gets: the loop's frames, less those merged or skipped.

viser's sender takes everything queued for a browser at once and sends it in one websocket
message. A frame queued before the sender took the one before it goes out with it, and the
browser shows one frame for the two. So a frame counts as seen when, by the time the next
frame is drawn, the sender has taken its last message; the browser's rate is the loop's rate
of frames times the share of the frames that were seen. The loop skips drawing a tab whose last
frame is still unsent (its work would only be merged), and a skipped frame is not seen.
"""

from __future__ import annotations

import collections

WINDOW = 2.0
"""Wall seconds the rate is measured over."""
SLOW_HZ = 20.0
"""Scene frames a second below which a tab's status says its view is slow."""


class SceneRate:
    """The rate of scene frames one browser is sent, from the sender's cursor at each frame of the loop."""

    def __init__(self, window: float = WINDOW) -> None:
        self._window = window
        self._frames: collections.deque[float] = collections.deque()  # wall times of the loop's frames
        self._sent: collections.deque[tuple[float, bool]] = collections.deque()  # (drawn at, seen) of frames sent
        self._pending: tuple[float, int] | None = None  # the last frame that sent something: (at, its last message)

    def drew(self, now: float, taken: int, before: int, after: int) -> None:
        """A frame drawn at wall time ``now``: when it began, the sender had taken the browser's messages up to id
        ``taken``, and its own messages took the last id queued from ``before`` to ``after`` (equal: none)."""
        if self._pending is not None:
            at, last = self._pending
            self._sent.append((at, taken >= last))
            self._pending = None
        if after > before:
            self._pending = (now, after)
        self._count(now)

    def skipped(self, now: float) -> None:
        """A frame the loop did not draw at wall time ``now``, as the sender had not taken the last one yet:
        the browser gets nothing new this frame."""
        self._sent.append((now, False))
        self._count(now)

    def _count(self, now: float) -> None:
        self._frames.append(now)
        start = now - self._window
        while self._frames[0] < start:
            self._frames.popleft()
        while self._sent and self._sent[0][0] < start:
            self._sent.popleft()

    @property
    def hz(self) -> float | None:
        """Scene frames a second the browser got over the window (None until half a window was measured)."""
        if len(self._frames) < 2 or self._frames[-1] - self._frames[0] < self._window / 2:
            return None
        drawn = (len(self._frames) - 1) / (self._frames[-1] - self._frames[0])
        if not self._sent:
            return drawn
        return drawn * sum(seen for _, seen in self._sent) / len(self._sent)
