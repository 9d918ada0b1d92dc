"""A stopped recording's files: built, sent to the browser and kept on the server, on the file worker.

The outcome comes back as one line for the status, through the callback the
session gives (its action queue), so only the loop thread changes the session.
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
from app.page.language import N_, Translate
from app.page.recording import Recording, keep
from app.sim.memory import Releaser
from biped.params import Params


class Delivery:
    """Hands recordings' files over off the loop thread; `report(line)` receives each outcome."""

    def __init__(
        self,
        files: Executor,
        releaser: Releaser,
        record_dir: Path | None,
        report: Callable[[str], None],
        t: Translate = N_,
    ) -> None:
        """``releaser``: the server's, asked to free memory after each delivery; ``record_dir``: where the server
        keeps a copy of every recording (None: nowhere); ``t``: the page's translator."""
        self._files, self._releaser, self._record_dir, self._report = files, releaser, record_dir, report
        self._t = t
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
            t = self._t
            why = t("stopped by itself: {limit}; ").format(limit=biped_text(limit, t)) if limit else ""
            done: list[str] = []
            try:
                files = recording.finish(params)
                if client is not None and not closed():
                    for download in files:
                        client.send_file_download(download.name, download.content, save_immediately=True)
                    done.append(t("sent to the browser"))
                if self._record_dir is not None:
                    done.append(t("kept on the server in `{path}`").format(path=keep(files, self._record_dir)))
                what = t(" and ").join(done) or t("dropped")
                self._report(t("Recording `{name}` {why}{what}.").format(name=recording.stem, why=why, what=what))
            except Exception as error:  # Report it in the status, keep serving.
                done.append(t("**failed**: {error}").format(error=f"{type(error).__name__}: {error}"))
                what = t(", then ").join(done)
                self._report(t("Recording `{name}` {why}{what}.").format(name=recording.stem, why=why, what=what))
                traceback.print_exception(error, file=sys.stderr)
            finally:
                with self._lock:
                    self._pending -= 1
                with contextlib.suppress(RuntimeError):  # The server is stopping: the file worker is shut down.
                    self._releaser.request()  # A recording and its files are tens of MB: give them back.

        with self._lock:
            self._pending += 1
        self._files.submit(deliver)
