"""Blobby: spheres of several sizes melted together by smooth unions (after
fogleman/sdf's ``examples/blobby.py``). Run it to write ``blobby.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, 1.5, -5), look_at=(0, 0, 0), fov=40)


def build() -> sr.Shape:
    body = sr.sphere(0.9)
    arms = [
        sr.sphere(0.45).translate((1.0, 0.3, 0.0)),
        sr.sphere(0.4).translate((-0.95, -0.2, 0.3)),
        sr.sphere(0.35).translate((0.1, 0.95, -0.2)),
        sr.sphere(0.3).translate((0.2, -0.9, -0.5)),
        sr.sphere(0.25).translate((-0.4, 0.5, -0.85)),
    ]
    # .k(r) on an operand: its join with what comes before is smooth by r.
    shape = body
    for arm in arms:
        shape = shape | arm.k(0.3)
    return shape


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "blobby.png"
    sr.render(build(), CAMERA, width=480, height=360).save(out)
