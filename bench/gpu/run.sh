#!/usr/bin/env bash
# The GPU against the CPU on the same machine, in one run: `sdfray bench`
# of the suite scenes on the CPU (with and without spatial pruning) and on
# the GPU (`--device gpu`: the GPU's tracers, no pruning, each tracer
# compiled once and its compilation timed apart), every time the median of
# REPEATS traces. Prints the adapter and a markdown table.
#
# Usage: bench/gpu/run.sh [SIZE] [REPEATS] (default 128 and 5).
# SCENES and METHODS (comma-separated) narrow the run; EXTRA adds flags
# of `sdfray bench` to all three (`--refine itp`, `--cone-tile 8`: with
# the cone pre-pass there is no spatial pruning, so the first two agree);
# SDFRAY names the binary (default target/release/sdfray). The default scenes leave out
# colonnade (its tracers need the interval code, which lavapipe compiles
# for too long) and blobs-1001 (on lavapipe its traces could pass the
# driver's loop cap, and are refused; docs/gpu.md).
set -euo pipefail
cd "$(dirname "$0")/../.."
bin=${SDFRAY:-target/release/sdfray}
size=${1:-128}
repeats=${2:-5}
scenes=${SCENES:-grazing-plane,gyroid-sphere,primitives,twisted-bent}
methods=${METHODS:-sphere,sphere-planar,relaxed,accelerated,auto-relaxed,segment,march-bisect}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
# shellcheck disable=SC2206 # EXTRA is split into flags on purpose.
common=(bench --json --size "$size" --repeats "$repeats" --scenes "$scenes" --methods "$methods" ${EXTRA:-})
"$bin" "${common[@]}" >"$out/cpu.json"
"$bin" "${common[@]}" --no-prune >"$out/cpu-full.json"
"$bin" "${common[@]}" --device gpu >"$out/gpu.json" 2>"$out/gpu.err"
python3 - "$out" "$size" "$repeats" "${EXTRA:-}" <<'PY'
import json, sys
out, size, repeats = sys.argv[1:4]
load = lambda n: {(r["scene"], r["method"]): r for r in json.load(open(f"{out}/{n}.json"))}
cpu, full, gpu = load("cpu"), load("cpu-full"), load("gpu")
device = next(iter(gpu.values()))["device"] if gpu else "gpu: none"
extra = sys.argv[4]
print(f"{device}; {size}x{size}, median of {repeats} traces; CPU: `sdfray bench`, all cores"
      + (f"; {extra}" if extra else ""))
print()
print("| scene | tracer | CPU pruned (ms) | CPU no pruning (ms) | GPU (ms) | GPU dispatch (ms) "
      "| GPU compile (ms) | CPU no pruning / GPU | evals/ray CPU no pruning | evals/ray GPU "
      "| hit mask = reference %, GPU |")
print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for key, c in cpu.items():
    f, g = full[key], gpu.get(key)
    ms = lambda r, k: "-" if r is None or r.get(k) is None else f"{r[k]:.1f}"
    ratio = "-" if g is None else f"{f['trace_ms'] / g['trace_ms']:.2f}"
    print(f"| {key[0]} | {key[1]} | {c['trace_ms']:.1f} | {f['trace_ms']:.1f} | {ms(g, 'trace_ms')} "
          f"| {ms(g, 'dispatch_ms')} | {ms(g, 'compile_ms')} | {ratio} | {f['mean_evals']:.2f} "
          f"| {'-' if g is None else format(g['mean_evals'], '.2f')} "
          f"| {'-' if g is None else format(g['agreement'] * 100, '.2f')} |")
PY
if [ -s "$out/gpu.err" ]; then
  echo
  sed 's/^/    /' "$out/gpu.err"
fi
