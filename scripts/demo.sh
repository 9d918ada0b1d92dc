#!/usr/bin/env bash
# Set up Biped Lab in .venv (once) and start the classroom web app; prints the URL.
# Extra arguments go to the app, e.g. `bash scripts/demo.sh --host 0.0.0.0 --port 8080`.
set -euo pipefail
cd "$(dirname "$0")/.."
[ -x .venv/bin/python ] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check -e .
exec .venv/bin/python -m app "$@"
