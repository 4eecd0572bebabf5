#!/usr/bin/env bash
# Regenerates the images the README shows (docs/images/).
# Usage: scripts/make_readme_images.sh [SDFRAY_BINARY [OUT_DIR]]
# With no binary, builds the release one; OUT_DIR defaults to docs/images.
# crates/sdfray-cli/tests/readme_images.rs runs this into a temporary folder
# and checks that the committed images are what the code renders now.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ge 1 ]; then
  bin=$1
else
  cargo build --release -p sdfray-cli
  bin=target/release/sdfray
fi
out=${2:-docs/images}
mkdir -p "$out"
"$bin" render scenes/showcase.toml -o "$out/showcase.png"
"$bin" render scenes/suite/primitives.toml --size 640x480 -o "$out/primitives.png" \
  --steps-map "$out/primitives-steps.png"
"$bin" compare scenes/suite/grazing-plane.toml --size 320x160 \
  --methods sphere,relaxed,auto-relaxed,segment -o "$out/compare.png"
python3 scripts/make_gallery.py "$bin" "$out" > /dev/null
