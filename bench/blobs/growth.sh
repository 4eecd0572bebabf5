#!/usr/bin/env bash
# Cost growth with the number of soft objects: random point blobs at fixed
# density (bench/blobs/gen.py: a cube 2.5·N^(1/3) wide, the blobs of
# scenes/suite/blobs-1001.json), N = 1,000, 10,000 and 100,000, each seen
# whole by a camera moved back with the cube, rendered with segment tracing
# at a fixed size; RUNS renders of each size by turns, medians printed.
#
# Usage: growth.sh [RUNS] [SIZE] (default 5 runs, 500²)
# Environment: SDFRAY (default target/release/sdfray, built if missing),
# THREADS (default 2), COUNTS (default "1000 10000 100000"), EXTRA (more
# `sdfray render` options, e.g. --no-prune). The process CPU time (user +
# system, scene loading included) is printed too, for loaded machines.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
runs="${1:-5}"
size="${2:-500}"
sdfray="${SDFRAY:-$root/target/release/sdfray}"
threads="${THREADS:-2}"
counts="${COUNTS:-1000 10000 100000}"
if [ ! -x "$sdfray" ]; then
  (cd "$root" && cargo build --release -q -p sdfray-cli)
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
for n in $counts; do
  python3 "$here/gen.py" "$n" "$work/blobs-$n.json" --size "$size"
done
for _ in $(seq "$runs"); do
  for n in $counts; do
    # shellcheck disable=SC2086
    /usr/bin/time -f "%U %S" -o "$work/cpu" "$sdfray" render "$work/blobs-$n.json" --method segment --no-shadows --threads "$threads" \
      -o "$work/b.png" --stats "$work/b.json" ${EXTRA:-} >/dev/null
    python3 -c "import json,sys; d=json.load(open(sys.argv[1])); u, s = open(sys.argv[3]).read().split()[-2:]; print(sys.argv[2], d['time_ms'], d['trace_ms'], d['hits'], 1000 * (float(u) + float(s)))" "$work/b.json" "$n" "$work/cpu"
  done
done | python3 -c "
import statistics, sys
rows = {}
for line in sys.stdin:
    n, *v = line.split()
    rows.setdefault(int(n), []).append([float(x) for x in v])
first = None
for n in sorted(rows):
    t = statistics.median(r[0] for r in rows[n])
    first = first or t
    print('%7d blobs: median %.1f ms (trace %.1f ms; process CPU time %.1f ms), %d pixels hit, %.2f x the smallest'
          % (n, t, statistics.median(r[1] for r in rows[n]), statistics.median(r[3] for r in rows[n]),
             rows[n][0][2], t / first))
"
