"""The lecture hall's class URL: a small HTTP server that sends each new tab to the least-loaded shard.

A page asked of the front is redirected (HTTP 303) to the same path and query on a shard; a
scenario link's ``?websocket=`` (`app.classroom.scenario`), which names the front, is moved to
that shard, so links, ``name=`` and the QR code work unchanged. The shard then serves the page and
its websocket; a tab that reconnects after its shard was restarted goes straight back to it. The
server is the standard library's (`http.server`), threaded.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from html import escape
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from urllib.parse import parse_qsl, urlencode, urlsplit, urlunsplit

from app.page.language import DEFAULT, N_, accepted, language

PAGES = ("/", "/index.html")
"""The paths that are a new tab (anything else, a browser's favicon say, is not found)."""
FULL = N_(
    "This class is full: all {tabs} places are in use. Reload this page when a tab has been closed, or ask your"
    " teacher."
)
STARTING = N_("The class's servers are starting. Reload this page in a few seconds.")
"""What a tab is told when no shard can take it: the class is full, or no shard serves yet."""


def shard_location(path: str, front_port: int, shard: str) -> str:
    """The URL on ``shard`` (``host:port``) of ``path`` (with its query) asked of the front on ``front_port``."""
    parts = urlsplit(path)
    query = []
    for key, value in parse_qsl(parts.query, keep_blank_values=True):
        socket = urlsplit(value) if key == "websocket" else None
        if socket is not None and socket.port == front_port:
            value = urlunsplit(socket._replace(netloc=shard))
        query.append((key, value))
    return urlunsplit(("http", shard, parts.path or "/", urlencode(query), ""))


class Front:
    """The class URL's server: ``place(host)`` names the shard for a new tab (None: the class is full)."""

    def __init__(self, host: str, port: int, place: Callable[[str], str | None], max_tabs: int | None) -> None:
        front = self

        class Handler(BaseHTTPRequestHandler):
            def do_GET(self) -> None:
                front.answer(self)

            def log_message(self, format: str, *args: object) -> None:
                pass  # A class of browsers would fill the terminal.

        self._place, self._max_tabs = place, max_tabs
        self.server = ThreadingHTTPServer((host, port), Handler)
        self.server.daemon_threads = True
        self._thread = threading.Thread(target=self.server.serve_forever, name="biped-lab-front", daemon=True)
        self._thread.start()

    @property
    def port(self) -> int:
        return self.server.server_address[1]

    def answer(self, request: BaseHTTPRequestHandler) -> None:
        """A redirect to a shard, the full page, or not found."""
        if urlsplit(request.path).path not in PAGES:
            request.send_error(HTTPStatus.NOT_FOUND)
            return
        host = urlsplit("//" + (request.headers.get("Host") or "")).hostname or ""
        shard = self._place(host)
        if shard is not None:
            request.send_response(HTTPStatus.SEE_OTHER)
            request.send_header("Location", shard_location(request.path, self.port, shard))
            request.send_header("Cache-Control", "no-store")
            request.end_headers()
            return
        code = next(accepted(request.headers.get("Accept-Language") or ""), DEFAULT)
        t = language(code)
        text = escape(t(FULL).format(tabs=self._max_tabs) if self._max_tabs is not None else t(STARTING))
        body = f'<!doctype html><html lang="{code}"><meta charset="utf-8"><title>Biped Lab</title><p>{text}</p>'
        data = body.encode()
        request.send_response(HTTPStatus.SERVICE_UNAVAILABLE)
        request.send_header("Content-Type", "text/html; charset=utf-8")
        request.send_header("Content-Length", str(len(data)))
        request.send_header("Retry-After", "30")
        request.end_headers()
        request.wfile.write(data)

    def stop(self) -> None:
        self.server.shutdown()
        self.server.server_close()
