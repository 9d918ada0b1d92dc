#!/usr/bin/env bash
# Make the small atlases the app ships, v_d x T_step x h_c, 6 x 6 x 3 walks of 200 steps each, and their pages:
# app/data/atlas.csv on pymunk and, with the box2d extra installed, app/data/atlas_box2d.csv on Box2D's defaults.
# Extra arguments go to both sweeps, e.g. --scheduler tcp://HOST:8786 to run them on a Dask cluster, or --jobs N
# (not --csv or --resume, which would make both write one file).
set -euo pipefail
cd "$(dirname "$0")/.."
grid=(--param v_d=0.3:1.0:6 --param T_step=0.3:0.55:6 --param h_c=0.9,1.11,1.3 --steps 200)
.venv/bin/python -m biped sweep "${grid[@]}" --csv app/data/atlas.csv --html "${ATLAS_HTML:-atlas.html}" "$@"
if .venv/bin/python -c "import Box2D" 2>/dev/null; then
    .venv/bin/python -m biped sweep "${grid[@]}" --engine box2d --csv app/data/atlas_box2d.csv \
        --html "${ATLAS_BOX2D_HTML:-atlas_box2d.html}" "$@"
else
    echo "app/data/atlas_box2d.csv left as it is: Box2D's atlas needs the box2d extra: pip install -e '.[box2d]'" >&2
fi
