#!/usr/bin/env bash
# Galin et al.'s 1,001-blob scene, segment tracing at 500², timed side by side
# with the authors' C++ (Segment-Tracing, MIT, with the two edits its README
# lists): builds it with g++ -O3 -march=native -fopenmp in a scratch folder,
# then runs it and `sdfray render scenes/suite/blobs-1001.json --size 500
# --method segment --no-shadows` by turns, RUNS times each, both on THREADS
# threads, and prints the medians and fastest times.
#
# Usage: run.sh [RUNS] (default 5)
# Environment: PEER (default ../shared/peers/segment-tracing from the
# repository root), PARTICLES (default ../shared/data/segment-tracing/
# particles.txt), THREADS (default 2), SDFRAY (default target/release/sdfray,
# built if missing), EXTRA (more `sdfray render` options, e.g. --no-prune).
#
# Same rays: both cameras sit at (0, -80, 0) looking at the origin with +z up
# and a 71.80° vertical field of view (the peer's 2·atan(1.995·25.4 / 2 / 35)),
# square images. The peer aims its rays at pixel corners (x - W/2), sdfray at
# pixel centres (x + 0.5 - W/2): the images are offset by half a pixel. The
# peer stops at the first sample inside (f < 0), sdfray within ε of the
# surface; both clip rays to the union of the blobs' supports. The peer's
# time is its own print (rays, tracing, central-difference normals and a
# Lambert term, doubles); sdfray's is its statistics' time_ms (tracing,
# normals and shading with one light, no shadows), not loading or writing.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
runs="${1:-5}"
peer="${PEER:-$root/../shared/peers/segment-tracing}"
particles="${PARTICLES:-$root/../shared/data/segment-tracing/particles.txt}"
threads="${THREADS:-2}"
sdfray="${SDFRAY:-$root/target/release/sdfray}"
for f in "$peer/Code/Source/main.cpp" "$particles"; do
  [ -f "$f" ] || { echo "run.sh: $f not found (set PEER / PARTICLES)" >&2; exit 2; }
done
if [ ! -x "$sdfray" ]; then
  (cd "$root" && cargo build --release -q -p sdfray-cli)
fi
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
g++ -O3 -march=native -fopenmp -I"$peer/Code/Include" "$peer"/Code/Source/*.cpp -o "$work/segref"
for _ in $(seq "$runs"); do
  (cd "$work" && PARTICLES="$particles" OMP_NUM_THREADS="$threads" \
    /usr/bin/time -f "%U %S" -o "$work/pcpu" ./segref >"$work/peer.txt")
  python3 -c "
import re, sys
m = re.search(r'Time: (\d+)s(\d+)ms', open(sys.argv[1]).read())
u, s = open(sys.argv[2]).read().split()[-2:]
print('peer', 1000 * int(m[1]) + int(m[2]), 1000 * (float(u) + float(s)))" "$work/peer.txt" "$work/pcpu"
  # shellcheck disable=SC2086
  /usr/bin/time -f "%U %S" -o "$work/cpu" "$sdfray" render "$root/scenes/suite/blobs-1001.json" --size 500 --method segment \
    --no-shadows --threads "$threads" -o "$work/s.png" --stats "$work/s.json" ${EXTRA:-} >/dev/null
  python3 -c "import json,sys; d=json.load(open(sys.argv[1])); u, s = open(sys.argv[2]).read().split()[-2:]; print('sdfray', d['time_ms'], d['trace_ms'], d['hits'], 1000 * (float(u) + float(s)))" "$work/s.json" "$work/cpu"
done | python3 -c "
import statistics, sys
rows = {}
for line in sys.stdin:
    k, *v = line.split()
    rows.setdefault(k, []).append([float(x) for x in v])
peer = [r[0] for r in rows['peer']]
peer_cpu = [r[1] for r in rows['peer']]
ours = [r[0] for r in rows['sdfray']]
trace = [r[1] for r in rows['sdfray']]
print('peer (authors\' C++):  median %.1f ms, fastest %.1f ms (process CPU time median %.1f ms)'
      % (statistics.median(peer), min(peer), statistics.median(peer_cpu)))
print('sdfray:               median %.1f ms, fastest %.1f ms (trace median %.1f ms; process CPU time median %.1f ms), %d pixels hit'
      % (statistics.median(ours), min(ours), statistics.median(trace),
         statistics.median(r[3] for r in rows['sdfray']), rows['sdfray'][0][2]))
print('peer / sdfray (medians): %.2f' % (statistics.median(peer) / statistics.median(ours)))
"
