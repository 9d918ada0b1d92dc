"""A stopped recording's files: built, sent to the browser and kept on the server, on the file worker.

The outcome comes back as one line for the status (in the page's language when it is shown), through the
callback the session gives (its action queue), so only the loop thread changes the session.
"""

from __future__ import annotations

import contextlib
import sys
import threading
import traceback
from collections.abc import Callable
from concurrent.futures import Executor
from pathlib import Path

import viser

from app.page.biped_texts import biped_text
from app.page.language import Notice, Translate
from app.page.recording import Recording, keep
from app.sim.memory import Releaser
from biped.params import Params


class Delivery:
    """Hands recordings' files over off the loop thread; `report(notice)` receives each outcome."""

    def __init__(
        self, files: Executor, releaser: Releaser, record_dir: Path | None, report: Callable[[Notice], None]
    ) -> None:
        """``releaser``: the server's, asked to free memory after each delivery; ``record_dir``: where the server
        keeps a copy of every recording (None: nowhere)."""
        self._files, self._releaser, self._record_dir, self._report = files, releaser, record_dir, report
        self._pending = 0
        self._lock = threading.Lock()

    @property
    def busy(self) -> bool:
        """True while a recording's files are still being built or sent."""
        with self._lock:
            return self._pending > 0

    def send(
        self,
        recording: Recording,
        client: viser.ClientHandle | None,
        params: Params,
        limit: str | None,
        closed: Callable[[], bool],
    ) -> None:
        """Queue the files of ``recording`` for ``client`` (None, or ``closed()``: keep them only)."""

        def deliver() -> None:  # On the file worker.
            done: list[Notice] = []
            try:
                files = recording.finish(params)
                if client is not None and not closed():
                    for download in files:
                        client.send_file_download(download.name, download.content, save_immediately=True)
                    done.append(lambda t: t("sent to the browser"))
                if self._record_dir is not None:
                    path = keep(files, self._record_dir)
                    done.append(lambda t: t("kept on the server in `{path}`").format(path=path))
                self._report(_outcome(recording.stem, limit, done, None))
            except Exception as error:  # Report it in the status, keep serving.
                self._report(_outcome(recording.stem, limit, done, f"{type(error).__name__}: {error}"))
                traceback.print_exception(error, file=sys.stderr)
            finally:
                with self._lock:
                    self._pending -= 1
                with contextlib.suppress(RuntimeError):  # The server is stopping: the file worker is shut down.
                    self._releaser.request()  # A recording and its files are tens of MB: give them back.

        with self._lock:
            self._pending += 1
        self._files.submit(deliver)


def _outcome(name: str, limit: str | None, done: list[Notice], error: str | None) -> Notice:
    """What became of recording ``name``: why it stopped by itself, what was ``done`` with its files, and the
    ``error`` that stopped the rest (None: none)."""

    def said(t: Translate) -> str:
        why = t("stopped by itself: {limit}; ").format(limit=biped_text(limit, t)) if limit else ""
        parts = [part(t) for part in done]
        if error is None:
            what = t(" and ").join(parts) or t("dropped")
        else:
            what = t(", then ").join([*parts, t("**failed**: {error}").format(error=error)])
        return t("Recording `{name}` {why}{what}.").format(name=name, why=why, what=what)

    return said
