"""A plaque with text cut into it (after fogleman/sdf's
``examples/text.py``): the string's outlines in the bundled font,
extruded and taken out of a rounded slab. Run it to write ``text.png``."""

from __future__ import annotations

import sys

import sdfray as sr

CAMERA = sr.Camera(position=(0, -1.6, 3.2), look_at=(0, 0, 0), fov=45)

TEXT = "Hello!"


def build() -> sr.Shape:
    letters = sr.text(TEXT, size=0.8)
    (x0, y0, _), (x1, y1, _) = letters.bounds
    plaque = sr.round_box((x1 - x0 + 0.5, y1 - y0 + 0.5, 0.2), 0.05)
    # Cut halfway into the plaque's front face (z = 0.1).
    return plaque - letters.extrude(0.2).translate((0, 0, 0.1))


if __name__ == "__main__":
    out = sys.argv[1] if len(sys.argv) > 1 else "text.png"
    sr.render(build(), CAMERA, width=480, height=320).save(out)
