#!/usr/bin/env bash
# Make the small atlas the app ships (app/atlas.csv): v_d x T_step x h_c, 6 x 6 x 3 walks of 200 steps, and its page.
# Extra arguments go to `biped sweep`, e.g. --scheduler tcp://HOST:8786 to run it on a Dask cluster, or --jobs N.
set -euo pipefail
cd "$(dirname "$0")/.."
.venv/bin/python -m biped sweep \
    --param v_d=0.3:1.0:6 --param T_step=0.3:0.55:6 --param h_c=0.9,1.11,1.3 --steps 200 \
    --csv app/atlas.csv --html "${ATLAS_HTML:-atlas.html}" "$@"
