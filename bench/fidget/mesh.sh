#!/usr/bin/env bash
# Meshes Fidget's colonnade model with Fidget 0.5.1's mesher and with sdfray's
# dual contouring at the same octree depth, in one process (src/bin/mesh.rs),
# and prints the medians of alternating runs, the triangle and vertex counts,
# and whether each mesh is watertight and manifold.
# Usage: mesh.sh [--runs N] [DEPTH ...] (default 5 runs, depths 7 and 8).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
(cd "$here" && cargo build --release -q --bin mesh)
exec "$here/target/release/mesh" "$@"
