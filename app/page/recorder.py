"""The Record button's side of a session: the recording running, and its files handed to the delivery."""

from __future__ import annotations

import itertools
from collections.abc import Callable

import viser

from app.page.biped_texts import biped_text
from app.page.delivery import Delivery
from app.page.language import N_, Notice
from app.page.recording import MIN_SECONDS, Recording
from app.viser_internals import replay_serializer
from biped.params import Params


class Recorder:
    """Starts and stops one session's recordings (in the loop thread); ``say`` shows a line in its status,
    ``shown`` the seconds recorded (None: not recording), ``resend`` sends the whole scene again."""

    def __init__(
        self,
        server: viser.ViserServer,
        owner: viser.ClientHandle | None,
        delivery: Delivery,
        say: Callable[[Notice], None],
        shown: Callable[[float | None], None],
        resend: Callable[[], None],
    ) -> None:
        self._server, self._owner, self._delivery = server, owner, delivery
        self._say, self._shown, self._resend = say, shown, resend
        self.recording: Recording | None = None
        self._numbers = itertools.count(1)

    @property
    def seconds(self) -> float | None:
        """Seconds recorded so far; None when not recording."""
        return self.recording.seconds if self.recording is not None else None

    def toggle(self, client: viser.ClientHandle | None, params: Params, closed: Callable[[], bool]) -> None:
        """Stop the recording (its files to ``client``), or start one; one recording's files at a time."""
        if self.recording is not None:
            self.stop(client, params, closed)
        elif self._delivery.busy:  # A click storm queues no more.
            self._say(lambda t: t("The last recording's files are still on their way: press Record again in a moment."))
        else:
            self.start(client)

    def start(self, client: viser.ClientHandle | None) -> None:
        replay = replay_serializer(self._server, self._owner)
        if self._owner is not None:
            self._resend()  # A per-browser connection keeps no scene history to start from.
        name = "shared" if self._owner is None else f"c{self._owner.client_id}"
        self.recording = Recording(replay, client or self._owner, name, next(self._numbers))
        self._shown(0.0)

    def stop(
        self,
        client: viser.ClientHandle | None,
        params: Params,
        closed: Callable[[], bool],
        limit: str | None = None,
    ) -> None:
        """Stop; the files go to ``client`` (None: whoever started it) unless the recording is too short;
        ``limit``: why it stopped by itself; ``closed``: whether the tab has gone."""
        recording, self.recording = self.recording, None
        self._shown(None)
        if recording is not None and recording.seconds < MIN_SECONDS:  # A double click, or a click storm.
            self._say(lambda t: t("Recording dropped: shorter than {seconds} s.").format(seconds=f"{MIN_SECONDS:g}"))
        elif recording is not None:
            if limit is not None:
                self._say(
                    lambda t: t("**Recording stopped by itself:** {limit}. Its files follow.").format(
                        limit=biped_text(limit, t)
                    )
                )
            self._delivery.send(recording, client or recording.client, params, limit, closed)

    def keep(self, params: Params) -> None:
        """The tab closed: the recording's files are kept on the server."""
        recording, self.recording = self.recording, None
        if recording is not None:
            self._delivery.send(recording, None, params, N_("the tab was closed"), lambda: True)
