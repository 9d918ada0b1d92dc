#!/usr/bin/env bash
# Set up Biped Lab with its test tools in .venv (once), lint, and run the whole test suite.
# The browser tests drive Debian's /usr/bin/chromium (apt-get install chromium); extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -e '.[test]'
.venv/bin/python -m ruff check .
exec .venv/bin/python -m pytest "$@"
