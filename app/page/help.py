"""The "How it works" tab: app/data/help_text.md, translated one message at a time.

A message is a paragraph, a heading's text, a list item or a table cell (its lines joined
by spaces, as Markdown shows them); code blocks and table rules stay as they are. The same
split gives Babel the messages (`extract`, named in babel.cfg) and the page its text.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from typing import IO, Any

import viser

from app.data import data_path
from app.page.language import Translate
from app.page.texts import Texts

HELP = data_path("help_text.md")

Piece = tuple[str, bool]
"""Markdown as it stands (False), or a message (True)."""


def pieces(markdown: str) -> Iterator[tuple[int, Piece]]:
    """The pieces of ``markdown``, each with its first line's number."""
    lines = markdown.rstrip("\n").split("\n")
    block: list[tuple[int, str]] = []
    for number, line in [*enumerate(lines, 1), (len(lines) + 1, "")]:
        if line.strip():
            block.append((number, line))
        elif block:
            yield from _block(block)
            yield number, ("\n\n", False)
            block = []


def _block(block: list[tuple[int, str]]) -> Iterator[tuple[int, Piece]]:
    first, text = block[0]
    if all(line.startswith("    ") for _, line in block):  # a code block
        yield first, ("\n".join(line for _, line in block), False)
    elif text.startswith("#"):
        marks, _, title = text.partition(" ")
        yield first, (marks + " ", False)
        yield first, (" ".join([title, *(line for _, line in block[1:])]), True)
    elif text.startswith("|"):
        for index, (number, line) in enumerate(block):
            yield number, ("\n" if index else "", False)
            if re.fullmatch(r"[|:\- ]+", line):
                yield number, (line, False)
                continue
            for cell in line.strip().strip("|").split("|"):
                yield number, ("| ", False)
                yield number, (cell.strip(), True)
                yield number, (" ", False)
            yield number, ("|", False)
    elif text.startswith("- "):
        items: list[tuple[int, list[str]]] = []
        for number, line in block:
            if line.startswith("- "):
                items.append((number, [line[2:]]))
            else:
                items[-1][1].append(line.strip())
        for index, (number, words) in enumerate(items):
            yield number, (("\n" if index else "") + "- ", False)
            yield number, (" ".join(words), True)
    else:
        yield first, (" ".join(line.strip() for _, line in block), True)


def help_markdown(t: Translate) -> str:
    """The help text in ``t``'s language."""
    return "".join(t(text) if message else text for _, (text, message) in pieces(HELP.read_text(encoding="utf-8")))


def add_help(gui: viser.GuiApi) -> viser.GuiMarkdownHandle:
    """The help text where ``gui`` adds elements now, said again when the page's language changes."""
    texts = Texts.of(gui)
    handle = gui.add_markdown(help_markdown(texts))
    texts.on_switch(lambda: setattr(handle, "content", help_markdown(texts)))
    return handle


def extract(fileobj: IO[bytes], keywords: Any, comment_tags: Any, options: Any) -> Iterator[tuple]:
    """Babel's extraction method for the help text: its messages with their line numbers."""
    for number, (text, message) in pieces(fileobj.read().decode("utf-8")):
        if message and re.search(r"[^\W\d_]{2}", text):
            yield number, None, text, []
