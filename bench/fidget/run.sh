#!/usr/bin/env bash
# Renders the two shapes with Fidget (src/main.rs) and with `sdfray render`,
# back to back on this machine, and prints the fastest and median times.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$here/../.."
(cd "$root" && cargo build --release -q -p sdfray-cli)
(cd "$here" && cargo build --release -q)
out="$(mktemp -d)"
"$here/target/release/fidget-side-by-side"
for shape in sphere gyroid; do
  for _ in $(seq 10); do
    "$root/target/release/sdfray" render "$here/$shape.toml" -o "$out/$shape.png" \
      --depth "$out/$shape.npy" --normal-map "$out/${shape}_normals.png" \
      --stats "$out/$shape.json" >/dev/null
    python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print(d['trace_ms'], d['shade_ms'], d['time_ms'], d['hits'])" "$out/$shape.json"
  done | python3 -c "
import sys
rows = [list(map(float, l.split())) for l in sys.stdin]
def mm(k):
    v = sorted(r[k] for r in rows)
    return 'min %.1f ms, median %.1f ms' % (v[0], v[len(v) // 2])
print('sdfray $shape: render %s (trace %s; normals and shading %s), %d pixels hit' % (mm(2), mm(0), mm(1), rows[0][3]))"
done
rm -rf "$out"
