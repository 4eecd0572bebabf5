#!/usr/bin/env bash
# Renders the shapes of this folder with Fidget (src/main.rs) and with
# `sdfray render` (with spatial pruning, and with `--no-prune`), back to back
# on this machine, and prints the fastest and median times of each, the peak
# memory of sdfray's process, and how far sdfray's hit mask agrees with
# Fidget's. Usage: run.sh [RUNS] (default 10 sdfray runs per shape and mode).
# sdfray is timed twice: RUNS fresh processes of one render each ("cold": the
# process maps its memory in as it renders), and one process rendering RUNS+1
# frames of the same view, the first one dropped ("warm": as Fidget is timed,
# after a warm-up render in the same process). MODES="prune" skips the
# `--no-prune` renders (the colonnade takes about 40 s each without pruning).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
runs="${1:-10}"
(cd "$root" && cargo build --release -q -p sdfray-cli)
(cd "$here" && cargo build --release -q)
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
"$here/target/release/fidget-side-by-side" "$out"
for shape in sphere gyroid colonnade tanglecube; do
  for mode in ${MODES:-prune no-prune}; do
    flag=""
    [ "$mode" = no-prune ] && flag="--no-prune"
    for _ in $(seq "$runs"); do
      /usr/bin/time -f "%M" -o "$out/rss" \
        "$root/target/release/sdfray" render "$here/$shape.toml" --allow-path "$root/scenes/suite" \
        -o "$out/$shape.png" --depth "$out/$shape.npy" --normal-map "$out/${shape}_normals.png" \
        --stats "$out/$shape.json" $flag >/dev/null
      python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d['trace_ms'], d['shade_ms'], d['time_ms'], d['hits'], open(sys.argv[2]).read().strip())" "$out/$shape.json" "$out/rss"
    done | python3 -c "
import sys
rows = [list(map(float, l.split())) for l in sys.stdin]
def mm(k):
    v = sorted(r[k] for r in rows)
    return 'min %.1f ms, median %.1f ms' % (v[0], v[len(v) // 2])
print('sdfray $shape ($mode): render %s (trace %s; normals and shading %s), %d pixels hit, peak RSS %.0f MiB' % (mm(2), mm(0), mm(1), rows[0][3], max(r[4] for r in rows) / 1024))"
    rm -f "$out"/warm_*.json
    "$root/target/release/sdfray" render "$here/$shape.toml" --allow-path "$root/scenes/suite" \
      -o "$out/warm.png" --depth "$out/warm.npy" --normal-map "$out/warm_normals.png" \
      --stats "$out/warm.json" --frames "$((runs + 1))" --orbit 0 $flag >/dev/null
    python3 - "$out" <<'EOF'
import glob, json, sys
frames = sorted(glob.glob(sys.argv[1] + "/warm_*.json"))[1:]
rows = [json.load(open(f)) for f in frames]
def mm(k):
    v = sorted(r[k] for r in rows)
    return "min %.1f ms, median %.1f ms" % (v[0], v[len(v) // 2])
print("  warm, in one process (%d frames after a first): render %s (trace %s)" % (len(rows), mm("time_ms"), mm("trace_ms")))
EOF
    python3 - "$out/$shape.npy" "$out/$shape.mask" <<'EOF'
import struct, sys
# sdfray's depth (.npy float32, row 0 at the top) against Fidget's mask.
raw = open(sys.argv[1], "rb").read()
header = struct.unpack("<H", raw[8:10])[0]
n = (len(raw) - 10 - header) // 4
depth = struct.unpack("<%df" % n, raw[10 + header:])
ours = [d != float("inf") and d == d for d in depth]
theirs = [b != 0 for b in open(sys.argv[2], "rb").read()]
side = int(len(theirs) ** 0.5)
flipped = [theirs[(side - 1 - i // side) * side + i % side] for i in range(len(theirs))]
for name, mask in (("as stored", theirs), ("rows flipped", flipped)):
    same = sum(a == b for a, b in zip(ours, mask)) / len(mask)
    print("  hit mask = Fidget's (%s): %.4f %%" % (name, 100 * same))
EOF
  done
done
