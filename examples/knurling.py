"""Knurling: a rod with a band of two crossing sets of tilted grooves cut round it,
a diamond knurl (after fogleman/sdf's ``examples/knurling.py``, whose
grooves are helical; tilted straight grooves are a close stand-in). Run it
to write ``knurling.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, 0.5, -5), look_at=(0, 0, 0), fov=40)


def build(grooves: int = 16) -> sr.Shape:
    rod = sr.infinite_cylinder(0.8) & sr.slab(z0=-1.5, z1=1.5)
    groove = sr.box((0.12, 0.12, 4.0))
    left = groove.rotate(25, sr.X).circular_array(grooves, 0.8)
    right = groove.rotate(-25, sr.X).circular_array(grooves, 0.8)
    knurl = rod - (left | right)
    # The rod along x, across the view.
    return knurl.orient(sr.X)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "knurling.png"
    sr.render(build(), CAMERA, width=480, height=360).save(out)
