"""The page's languages: the gettext catalogs in app/data/locale, one language's translator, and how a tab's
language is chosen (a link's ``lang=``, the panel's dropdown, the teacher's class language, the browser's
Accept-Language). How to add a language or update the catalogs: docs/accessibility.md, "Languages".
"""

from __future__ import annotations

import gettext
import re
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from functools import lru_cache

from app.data import data_path

LOCALE_DIR = data_path("locale")
DOMAIN = "messages"
LANGUAGES = {"en": "English", "de": "Deutsch", "es": "Español", "fr": "Français", "zh": "简体中文"}
"""The languages a student can choose, by code, each named in itself."""
PSEUDO = "en-XA"
"""A generated pseudo-locale (every message accented and bracketed): only by a link, for tests."""
DEFAULT = "en"
Translate = Callable[[str], str]
"""A translator: a message (its English text, the catalog's msgid) to the text shown."""
Notice = Callable[[Translate], str]
"""A notice for the status, made in the language it is shown in (so it is said again after a switch)."""


def N_(message: str) -> str:
    """Mark ``message`` for the catalogs (Babel extracts it) without translating it here."""
    return message


def NP_(context: str, message: str) -> str:
    """Mark ``message`` for the catalogs in ``context`` (a word that elsewhere is a name, not a message)."""
    return message


@dataclass(frozen=True)
class Language:
    """One language's catalog: calling it translates a message (an unknown message stays as it is)."""

    code: str
    catalog: gettext.NullTranslations

    def __call__(self, message: str) -> str:
        return self.catalog.gettext(message) if message else message  # gettext("") is the catalog's header

    def pgettext(self, context: str, message: str) -> str:
        """``message`` translated in ``context`` (`NP_`)."""
        return self.catalog.pgettext(context, message)

    def __contains__(self, message: str) -> bool:
        return bool(message) and message in getattr(self.catalog, "_catalog", {})

    @property
    def name(self) -> str:
        return LANGUAGES.get(self.code, self.code)


@lru_cache(maxsize=len(LANGUAGES) + 1)
def language(code: str) -> Language:
    """The language ``code`` (one of LANGUAGES, or PSEUDO), read once from its compiled catalog."""
    if code not in (*LANGUAGES, PSEUDO):
        raise KeyError(code)
    folder = code.replace("-", "_")
    return Language(code, gettext.translation(DOMAIN, LOCALE_DIR, languages=[folder]))


def code_of(tag: str) -> str | None:
    """The shipped language (or PSEUDO) a language tag asks for (``de-AT`` → ``de``, ``zh-CN`` → ``zh``), else
    None. Traditional Chinese (``zh-TW``, ``zh-Hant``) is not Simplified: None."""
    tag = tag.strip().replace("_", "-").lower()
    if tag == PSEUDO.lower():
        return PSEUDO
    parts = tag.split("-")
    if parts[0] == "zh" and {"tw", "hk", "mo", "hant"} & set(parts[1:]):
        return None
    return parts[0] if parts[0] in LANGUAGES else None


def accepted(header: str) -> Iterator[str]:
    """The shipped languages of an Accept-Language header, most wanted first (``de-DE,de;q=0.9,en;q=0.8``)."""
    wanted: list[tuple[float, int, str]] = []
    for index, part in enumerate(header.split(",")):
        tag, _, rest = part.partition(";")
        match = re.fullmatch(r"\s*q\s*=\s*([0-9.]+)\s*", rest) if rest else None
        try:
            weight = float(match.group(1)) if match else 1.0
        except ValueError:
            weight = 0.0
        code = code_of(tag)
        if code is not None and code != PSEUDO and weight > 0:
            wanted.append((-weight, index, code))
    return (code for _, _, code in sorted(wanted))


def page_language(code: str) -> str:
    """HTML that sets the page's ``lang`` attribute (WCAG 3.1.1) to ``code``'s BCP 47 tag when the browser shows
    it: viser's page says ``lang="en"``, and an element viser adds cannot run a script, but an image's error
    handler runs."""
    tag = {"zh": "zh-Hans"}.get(code, code)
    return f'<img alt="" hidden src="data:," onerror="document.documentElement.lang=\'{tag}\'">'


def choose(own: str | None, class_language: str | None, accept_language: str) -> str:
    """A tab's language: its own choice (a link's ``lang=`` or the panel's dropdown), else the class's (the
    teacher's), else the browser's first shipped one, else English."""
    return own or class_language or next(accepted(accept_language), DEFAULT)
