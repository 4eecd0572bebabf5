#!/usr/bin/env bash
# CPU against GPU on the same machine, one run each: `sdfray render` of the
# suite scenes the GPU backend supports, with two tracers, printing the
# tracing time from the statistics (`trace_ms`: on the GPU, shader
# compilation, dispatches and readback; on the CPU, with and without
# spatial pruning). Usage: bench/gpu/run.sh [SIZE] (default 256).
# SDFRAY names the binary (default target/release/sdfray).
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${SDFRAY:-target/release/sdfray}
size=${1:-256}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
ms() { python3 -c 'import json,sys; s=json.load(open(sys.argv[1])); print(f"{s[\"trace_ms\"]:.0f}")' "$1"; }
"$bin" info scenes/suite/primitives.toml --device gpu | grep '^gpu:'
echo "| scene | tracer | CPU, pruned (ms) | CPU, no pruning (ms) | GPU (ms) | GPU evals/ray |"
echo "|---|---|---:|---:|---:|---:|"
for scene in primitives grazing-plane twisted-bent; do
  for method in sphere auto-relaxed; do
    args=(render "scenes/suite/$scene.toml" --method "$method" --size "$size" --no-cone)
    "$bin" "${args[@]}" -o "$out/c.png" --stats "$out/c.json" >/dev/null
    "$bin" "${args[@]}" --no-prune -o "$out/n.png" --stats "$out/n.json" >/dev/null
    "$bin" "${args[@]}" --device gpu -o "$out/g.png" --stats "$out/g.json" >/dev/null
    evals=$(python3 -c 'import json,sys; print(f"{json.load(open(sys.argv[1]))[\"evals\"][\"mean\"]:.1f}")' "$out/g.json")
    echo "| $scene | $method | $(ms "$out/c.json") | $(ms "$out/n.json") | $(ms "$out/g.json") | $evals |"
  done
done
