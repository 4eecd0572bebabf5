"""A chess pawn: a 2D profile (head, collar, waist and foot, smoothly
joined) revolved about the axis (after fogleman/sdf's
``examples/pawn.py``). Run it to write ``pawn.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, 1.2, -4.5), look_at=(0, 0.9, 0), fov=40)


def build() -> sr.Shape:
    # The profile in (distance from the axis, height); revolve turns the
    # section at z = 0 about the z axis.
    head = sr.circle(0.32).translate((0, 1.75, 0))
    collar = sr.rounded_rectangle((0.9, 0.1), 0.04).translate((0, 1.38, 0))
    waist = sr.polygon([(0, 1.35), (0.2, 1.35), (0.38, 0.35), (0, 0.35)])
    foot = sr.rounded_rectangle((1.2, 0.25), 0.08).translate((0, 0.2, 0))
    base = sr.rectangle((1.4, 0.12)).translate((0, 0.06, 0))
    profile = head | collar.k(0.06) | waist.k(0.08) | foot.k(0.1) | base.k(0.04)
    pawn = profile.revolve()
    # Stand it along y.
    return pawn.rotate(-90, sr.X)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "pawn.png"
    sr.render(build(), CAMERA, width=480, height=360).save(out)
