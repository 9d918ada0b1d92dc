#!/usr/bin/env bash
# Take the documentation's screenshots again: the browser tests write docs/screenshot*.png with UPDATE_DOCS=1.
set -euo pipefail
cd "$(dirname "$0")/.."
UPDATE_DOCS=1 exec .venv/bin/python -m pytest tests/app/page/test_page_browser.py tests/app/classroom/test_classroom_browser.py \
    tests/app/page/test_atlas_browser.py tests/app/page/test_languages_browser.py "$@"
