#!/usr/bin/env bash
# Meshes fogleman/sdf's README example and a gyroid shell with sdfray and with
# fogleman/sdf on the same grid (see run.py). Needs sdfray installed in the
# Python in use (`pip install .`) and numpy, scipy, scikit-image, meshio.
# Usage: run.sh [run.py options], e.g. run.sh --runs 5 --steps 0.02,0.01
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
exec python3 "$here/run.py" "$@"
