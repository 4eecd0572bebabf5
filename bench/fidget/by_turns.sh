#!/usr/bin/env bash
# Renders the shapes of this folder with two or more `sdfray` binaries by
# turns (one render of each binary, then the next round), as run.sh renders
# them, and prints per binary and shape the medians of the render time
# (`time_ms` of the statistics), the tracing time (`trace_ms`), the process
# CPU time (user + system, loading and file output included) and the peak
# resident memory. By turns, slow spells of a shared machine fall on every
# binary alike; compare only figures of one run of this script.
# Usage: by_turns.sh RUNS BINARY... (SHAPES="colonnade tanglecube" picks shapes).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
runs="$1"
shift
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
for shape in ${SHAPES:-sphere gyroid colonnade tanglecube}; do
  for _ in $(seq "$runs"); do
    for bin in "$@"; do
      /usr/bin/time -f "%U %S %M" -o "$out/time" \
        "$bin" render "$here/$shape.toml" --allow-path "$root/scenes/suite" \
        -o "$out/x.png" --depth "$out/x.npy" --normal-map "$out/xn.png" \
        --stats "$out/x.json" >/dev/null
      python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(sys.argv[3], d['time_ms'], d['trace_ms'], d['hits'], open(sys.argv[2]).read().strip())" \
        "$out/x.json" "$out/time" "$bin"
    done
  done | python3 -c "
import collections, sys
rows = collections.defaultdict(list)
for line in sys.stdin:
    b, *v = line.split()
    rows[b].append([float(x) for x in v])
for b, r in rows.items():
    med = lambda k: sorted(x[k] for x in r)[len(r) // 2]
    cpu = sorted((x[3] + x[4]) * 1e3 for x in r)[len(r) // 2]
    print('$shape %s: render %.1f ms, trace %.1f ms, process CPU %.0f ms, %d hits, peak RSS %.0f MiB (medians of %d)'
          % (b, med(0), med(1), cpu, r[0][2], max(x[5] for x in r) / 1024, len(r)))"
done
