#!/usr/bin/env bash
# Frame times of the GPU tracers: 1920x1080 frames of the showcase and the
# suite scenes with every GPU tracer, the median ms per frame of each scene
# and tracer after warm-up frames, and the adapter that ran them
# (crates/sdfray-gpu/examples/frames.rs; docs/gpu.md). Arguments go to the
# example, e.g. `bench/gpu/frames.sh --size 64x36 --frames 3 --scenes primitives`.
set -euo pipefail
cd "$(dirname "$0")/../.."
exec cargo run --quiet --release -p sdfray-gpu --example frames -- "$@"
