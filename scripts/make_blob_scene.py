#!/usr/bin/env python3
"""Writes scenes/suite/blobs-1001.json from scenes/data/particles.txt.

The scene is the reference scene of Segment Tracing (Galin et al. 2020):
1,001 point skeletons with the cubic fall-off, radius 2.25, energy 1 and
threshold 0.5, seen from (0, -80, 0) looking at the origin with z up and a
vertical field of view of about 71.8 degrees, lit from above the camera. Scene files cannot reference
a points file, so the points are inlined; run this script again whenever
particles.txt changes:

    python3 scripts/make_blob_scene.py
"""

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SOURCE = ROOT / "scenes" / "data" / "particles.txt"
TARGET = ROOT / "scenes" / "suite" / "blobs-1001.json"


def read_points(path):
    points = []
    for number, line in enumerate(path.read_text().splitlines(), start=1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        fields = line.split()
        if len(fields) != 3:
            raise SystemExit(f"{path}:{number}: expected three numbers, got {line!r}")
        points.append([float(v) for v in fields])
    return points


def main():
    points = read_points(SOURCE)
    # Written by hand rather than by json.dumps so that vectors stay on one
    # line and each point has a line of its own (readable, small diffs).
    rows = ",\n        ".join(json.dumps(p) for p in points)
    text = f"""{{
  "camera": {{ "position": [0, -80, 0], "look_at": [0, 0, 0], "up": [0, 0, 1], "fov": 71.8 }},
  "lights": [{{ "direction": [0.5, 1.0, -0.7], "intensity": 1.0 }}],
  "render": {{ "width": 512, "height": 512, "method": "segment", "max_steps": 512, "t_max": 200 }},
  "shape": {{
    "type": "blobs",
    "radius": 2.25,
    "energy": 1.0,
    "threshold": 0.5,
    "falloff": "cubic",
    "color": [0.85, 0.55, 0.35],
    "points": [
        {rows}
    ]
  }}
}}
"""
    json.loads(text)  # the file must stay valid JSON
    TARGET.write_text(text)
    print(f"wrote {TARGET.relative_to(ROOT)} with {len(points)} points")


if __name__ == "__main__":
    main()
