#!/usr/bin/env python3
"""Writes a scene of N point blobs scattered uniformly at random in a cube at
fixed density (the falloff, radius and threshold of scenes/suite/blobs-1001.json),
seen from -y by the camera of that scene moved back so that the cube fills the
same part of the image whatever N. Deterministic: the points follow from the
seed alone (Python's Mersenne Twister `random.Random(seed).random()`).

With --spheres, the same points are the centres of a union of N spheres of
radius 1.2 instead (a min-chain of N children, for the n-ary pruning of unions).

Usage: gen.py N OUT.json [--seed S] [--spacing D] [--size PX] [--spheres]
"""
import argparse
import json
import math
import pathlib
import random

# The scene whose blobs, camera and light these scenes take.
REFERENCE = pathlib.Path(__file__).resolve().parents[2] / "scenes/suite/blobs-1001.json"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("n", type=int, help="number of skeletons (1 or more)")
    ap.add_argument("out", help="scene file to write")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument(
        "--spacing",
        type=float,
        default=2.5,
        help="cube side per blob: the cube is spacing·N^(1/3) wide (default 2.5)",
    )
    ap.add_argument("--size", type=int, default=500, help="image width and height")
    ap.add_argument("--spheres", action="store_true", help="a union of spheres instead")
    a = ap.parse_args()
    if a.n < 1:
        ap.error("n must be at least 1")
    if not a.spacing > 0:
        ap.error("--spacing must be positive")
    rng = random.Random(a.seed)
    half = 0.5 * a.spacing * a.n ** (1.0 / 3.0)
    points = [
        [round((2.0 * rng.random() - 1.0) * half, 5) for _ in range(3)]
        for _ in range(a.n)
    ]
    ref = json.loads(REFERENCE.read_text(encoding="utf-8"))
    blob = {k: v for k, v in ref["shape"].items() if k != "points"}
    fov = ref["camera"]["fov"]
    # The cube's front face (at y = -half) spans 80 % of the view height.
    distance = half + half / (0.8 * math.tan(math.radians(fov / 2)))
    scene = {
        "camera": {
            "position": [0, -round(distance, 4), 0],
            "look_at": [0, 0, 0],
            "up": [0, 0, 1],
            "fov": fov,
        },
        "lights": ref["lights"],
        "render": {
            "width": a.size,
            "height": a.size,
            "method": "segment",
            "max_steps": 512,
            "t_max": round(distance + 4 * half, 4),
        },
        "shape": {
            "type": "union",
            "children": [
                {
                    "type": "translate",
                    "offset": p,
                    "shape": {"type": "sphere", "radius": 1.2},
                }
                for p in points
            ],
            "color": blob["color"],
        }
        if a.spheres
        else {**blob, "points": points},
    }
    with open(a.out, "w", encoding="utf-8") as f:
        json.dump(scene, f, separators=(",", ":"))
        f.write("\n")


if __name__ == "__main__":
    main()
