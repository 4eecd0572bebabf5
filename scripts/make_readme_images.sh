#!/usr/bin/env bash
# Regenerates the images the README shows (docs/images/).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -p sdfray-cli
bin=target/release/sdfray
mkdir -p docs/images
"$bin" render scenes/showcase.toml -o docs/images/showcase.png
"$bin" render scenes/suite/primitives.toml --size 640x480 -o docs/images/primitives.png \
  --steps-map docs/images/primitives-steps.png
"$bin" compare scenes/suite/grazing-plane.toml --size 320x160 \
  --methods sphere,relaxed,auto-relaxed,segment -o docs/images/compare.png
python3 scripts/make_gallery.py "$bin" > /dev/null
