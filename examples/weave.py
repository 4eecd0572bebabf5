"""Weave: strips that go over and under each other, shaped by linear bends
with eased displacements (after fogleman/sdf's ``examples/weave.py``). Run
it to write ``weave.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, 5, -3.5), look_at=(0, 0, 0), fov=45)


def strip(length: float) -> sr.Shape:
    """A strip along x, 0.15 above the plane up to x = −1 and 0.15 below it
    from x = 1, an eased slope between (one linear bend)."""
    s = sr.round_box((length, 0.8, 0.16), 0.05).translate((0, 0, 0.15))
    return s.bend_linear((-1, 0, 0), (1, 0, 0), (0, 0, -0.3), sr.ease.in_out_sine)


def build() -> sr.Shape:
    s = strip(4.0)
    # Two strips along x and two along y, each over one crossing and under
    # the other: turned copies of the one strip.
    cloth = s.translate((0, -1, 0)) | s.rotate(180, sr.Z).translate((0, 1, 0))
    cloth = cloth | s.rotate(-90, sr.Z).translate((-1, 0, 0)) | s.rotate(90, sr.Z).translate((1, 0, 0))
    # Lay it flat, facing up (+z to +y).
    return cloth.rotate(-90, sr.X)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "weave.png"
    sr.render(build(), CAMERA, width=480, height=360).save(out)
