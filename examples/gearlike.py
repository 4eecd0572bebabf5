"""Gear-like: a disc cut from a sphere by a slab, an axle hole and a ring
of holes, all with smooth edges (after fogleman/sdf's
``examples/gearlike.py``). Run it to write ``gearlike.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, 3.5, -4), look_at=(0, 0, 0), fov=40)


def build() -> sr.Shape:
    disc = sr.sphere(1.6) & sr.slab(z0=-0.3, z1=0.3).k(0.1)
    disc = disc - sr.infinite_cylinder(0.35).k(0.08)
    holes = sr.infinite_cylinder(0.18).circular_array(10, 1.0)
    disc = disc - holes.k(0.05)
    # Stand it up facing the camera: its axis (z) along y.
    return disc.orient(sr.Y)


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "gearlike.png"
    sr.render(build(), CAMERA, width=480, height=360).save(out)
