"""A customizable box: an open box with rounded edges and walls of a given
thickness, and its lid beside it (after fogleman/sdf's
``examples/customizable_box.py``). Change the numbers below; run it to
write ``customizable_box.png`` (or pass a path ending in ``.stl`` to save
a mesh)."""

from __future__ import annotations

import sys

import sdfray as sr

WIDTH, DEPTH, HEIGHT = 2.0, 1.4, 0.9
WALL = 0.08
RADIUS = 0.1
LID = 0.15
CAMERA = sr.Camera(position=(0, 3.2, -4.2), look_at=(0.8, 0, 0), fov=42)


def build() -> sr.Shape:
    outer = sr.round_box((WIDTH, HEIGHT, DEPTH), RADIUS)
    inner = sr.round_box((WIDTH - 2 * WALL, HEIGHT, DEPTH - 2 * WALL), max(RADIUS - WALL, 0.01))
    box = outer - inner.translate((0, WALL, 0))
    lid = sr.round_box((WIDTH, LID, DEPTH), min(RADIUS, LID / 2))
    rim = sr.box((WIDTH - 2 * WALL - 0.02, LID, DEPTH - 2 * WALL - 0.02)).translate((0, -LID * 0.5, 0))
    lid = (lid | rim).translate((WIDTH + 0.4, -HEIGHT / 2 + LID, 0))
    return box | lid


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "customizable_box.png"
    if out.endswith(".stl"):
        build().save(out, resolution=128)
    else:
        sr.render(build(), CAMERA, width=480, height=360).save(out)
