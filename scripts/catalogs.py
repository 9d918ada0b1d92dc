"""Update the app's gettext catalogs: extract the messages (babel.cfg) into app/data/locale/messages.pot, update
each translated language's .po from it, make the English and pseudo-locale (en-XA) catalogs, compile every .mo.

    .venv/bin/python scripts/catalogs.py            # after changing a message in the code or the help text
    .venv/bin/python scripts/catalogs.py --check    # exit 1 if any catalog is not up to date (no file written)

A new or changed message then has no translation (or a fuzzy one) in each .po: translate it there and run
the script again. docs/accessibility.md, "Languages", says how to add a language.
"""

from __future__ import annotations

import argparse
import io
import re
import sys
from datetime import datetime, timezone
from pathlib import Path

from babel.messages.catalog import Catalog
from babel.messages.extract import extract_from_dir
from babel.messages.frontend import parse_mapping_cfg
from babel.messages.mofile import write_mo
from babel.messages.pofile import read_po, write_po

ROOT = Path(__file__).resolve().parent.parent
LOCALE = ROOT / "app" / "data" / "locale"
POT = LOCALE / "messages.pot"
KEYWORDS = {"N_": None, "NP_": ((1, "c"), 2), "t": None, "_t": None, "texts": None}
"""The calls whose string literal is a message: N_ marks one (NP_ in a context), the others translate one
(babel.cfg)."""
TRANSLATED = ("de", "es", "fr", "zh")
"""The languages translated by hand, each in its .po."""
MADE = {"en": "identity", "en_XA": "pseudo"}
"""The catalogs this script makes: English (each message itself) and the pseudo-locale."""
DATE = datetime(2026, 1, 1, tzinfo=timezone.utc)
"""A fixed date in every header, so a catalog changes only when its messages do."""
PSEUDO_LETTERS = str.maketrans("aeiouycnAEIOUYCN", "áéíóúýçñÁÉÍÓÚÝÇÑ")
UNTOUCHED = re.compile(r"(\{[^{}]*\}|<[^<>]*>|`[^`]*`|&\w+;|\]\([^)]*\))")
"""Placeholders, HTML tags, code, entities and link targets: the pseudo-locale leaves them as they are."""


def pseudo(message: str) -> str:
    """``message`` accented and bracketed: ``Reset {x}`` -> ``⟦Rését {x}⟧``."""
    parts = UNTOUCHED.split(message)
    return "⟦" + "".join(part if i % 2 else part.translate(PSEUDO_LETTERS) for i, part in enumerate(parts)) + "⟧"


def extracted() -> Catalog:
    """The messages in the code and the help text now, as babel.cfg maps them."""
    with open(ROOT / "babel.cfg", encoding="utf-8") as config:
        method_map, options_map = parse_mapping_cfg(config)
    catalog = Catalog(project="Biped Lab", creation_date=DATE, revision_date=DATE, fuzzy=False)
    for _, _, message, comments, context in extract_from_dir(ROOT, method_map, options_map, KEYWORDS):
        catalog.add(message, None, [], auto_comments=comments, context=context)
    return catalog


def made(template: Catalog, locale: str, kind: str) -> Catalog:
    """The English or pseudo-locale catalog of ``template``'s messages."""
    catalog = Catalog(locale="en", project="Biped Lab", creation_date=DATE, revision_date=DATE, fuzzy=False)
    for message in template:
        if message.id:
            text = message.id if kind == "identity" else pseudo(message.id)
            catalog.add(message.id, text, context=message.context)
    return catalog


def updated(template: Catalog, locale: str) -> Catalog:
    """A translated language's catalog with ``template``'s messages (a new one untranslated, a changed one fuzzy)."""
    path = LOCALE / locale / "LC_MESSAGES" / "messages.po"
    if path.exists():
        with open(path, "rb") as file:
            catalog = read_po(file, locale=locale)
    else:  # a new language
        catalog = Catalog(locale=locale, project="Biped Lab", creation_date=DATE, fuzzy=False)
    catalog.update(template)
    catalog.revision_date = DATE
    return catalog


def po_bytes(catalog: Catalog) -> bytes:
    out = io.BytesIO()
    write_po(out, catalog, width=120, no_location=True, ignore_obsolete=True, include_previous=True)
    return out.getvalue()


def mo_bytes(catalog: Catalog) -> bytes:
    out = io.BytesIO()
    write_mo(out, catalog, use_fuzzy=False)
    return out.getvalue()


def catalogs() -> dict[Path, bytes]:
    """Every catalog file as it should be."""
    template = extracted()
    files = {POT: po_bytes(template)}
    for locale in (*TRANSLATED, *MADE):
        catalog = updated(template, locale) if locale in TRANSLATED else made(template, locale, MADE[locale])
        folder = LOCALE / locale / "LC_MESSAGES"
        files[folder / "messages.po"] = po_bytes(catalog)
        files[folder / "messages.mo"] = mo_bytes(catalog)
    return files


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.partition("\n")[0])
    parser.add_argument("--check", action="store_true", help="only say which catalogs are not up to date")
    args = parser.parse_args()
    stale = []
    for path, content in catalogs().items():
        if not path.exists() or path.read_bytes() != content:
            stale.append(path.relative_to(ROOT))
            if not args.check:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(content)
    for path in stale:
        print(f"{'not up to date' if args.check else 'wrote'}: {path}")
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
