"""A heart-shaped charm from a picture (after fogleman/sdf's ``image``):
the white pixels of ``data/heart.png`` (a 128 × 128 mask drawn from the
curve (x² + y² − 1)³ = x²y³) as a 2D shape, extruded, rounded and set on a
disc. Run it to write ``image.png``."""

from __future__ import annotations

import sys
from pathlib import Path

import sdfray as sr

CAMERA = sr.Camera(position=(0, -1.8, 3.0), look_at=(0, 0, 0), fov=45)

MASK = Path(__file__).resolve().parent / "data" / "heart.png"


def build() -> sr.Shape:
    heart = sr.image(MASK, height=1.6).extrude(0.3).round(0.04)
    disc = sr.cylinder(1.0, 0.1).rotate(90, (1, 0, 0)).translate((0, 0, -0.2))
    return heart.union(disc, k=0.05)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "image.png"
    sr.render(build(), CAMERA, width=480, height=320).save(out)
