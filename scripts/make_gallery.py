#!/usr/bin/env python3
"""Renders one thumbnail per primitive and operator into docs/images/gallery/ (or
OUT_DIR/gallery) and prints the Markdown table the README shows.
Usage: scripts/make_gallery.py [sdfray binary] [OUT_DIR]"""
import pathlib
import subprocess
import sys
import tempfile

BIN = sys.argv[1] if len(sys.argv) > 1 else "target/release/sdfray"
OUT = pathlib.Path(sys.argv[2] if len(sys.argv) > 2 else "docs/images") / "gallery"
ITEMS = [
    ("sphere", '{ type = "sphere", radius = 0.8 }'),
    ("box", '{ type = "box", size = [1.2, 1.0, 0.9] }'),
    ("round_box", '{ type = "round_box", size = 1.2, radius = 0.2 }'),
    ("torus", '{ type = "torus", major = 0.7, minor = 0.25 }'),
    ("capped_torus", '{ type = "capped_torus", major = 0.7, minor = 0.2, angle = 240 }'),
    ("capsule", '{ type = "capsule", a = [-0.6, -0.4, 0], b = [0.6, 0.4, 0], radius = 0.3 }'),
    ("cylinder", '{ type = "cylinder", radius = 0.6, height = 1.4 }'),
    ("cone", '{ type = "cone", height = 1.4, bottom = 0.7, top = 0.2 }'),
    ("ellipsoid", '{ type = "ellipsoid", radii = [0.9, 0.5, 0.6] }'),
    ("octahedron", '{ type = "octahedron", size = 0.9 }'),
    ("hex_prism", '{ type = "hex_prism", radius = 0.6, height = 1.2 }'),
    ("tri_prism", '{ type = "tri_prism", radius = 0.45, height = 1.2 }'),
    ("smooth union", '{ type = "union", k = 0.3, children = [{ type = "sphere", radius = 0.6 }, { type = "translate", offset = [0.7, 0, 0], shape = { type = "box", size = 0.8 } }] }'),
    ("difference", '{ type = "difference", children = [{ type = "box", size = 1.2 }, { type = "sphere", radius = 0.75 }] }'),
    ("onion ∩ box", '{ type = "intersection", children = [{ type = "onion", thickness = 0.05, shape = { type = "sphere", radius = 0.8 } }, { type = "box", size = [2, 0.8, 2] }] }'),
    ("twist", '{ type = "twist", rate = 90, shape = { type = "box", size = [0.8, 1.6, 0.8] } }'),
    ("bend", '{ type = "bend", rate = 40, shape = { type = "box", size = [1.8, 0.3, 0.5] } }'),
    ("repeat", '{ type = "repeat", period = [0.6, 0, 0.6], count = [1, 0, 1], shape = { type = "sphere", radius = 0.22 } }'),
    ("blobs", '{ type = "blobs", points = [[-0.4, 0, 0], [0.4, 0.1, 0], [0, 0.5, 0.2]], radius = 0.8, threshold = 0.35 }'),
    ("gyroid ∩ sphere", '{ type = "intersection", children = [{ type = "sphere", radius = 0.9 }, { type = "expr", expr = "abs(sin(6*x)*cos(6*y) + sin(6*y)*cos(6*z) + sin(6*z)*cos(6*x)) / 6 - 0.02" }] }'),
]
SCENE = """[camera]
position = [1.8, 1.6, 2.6]
look_at = [0, 0, 0]
fov = 40
[render]
width = 160
height = 120
method = "segment"
shadows = true
ao = true
[shape]
type = "union"
color = [0.85, 0.45, 0.25]
children = [{shape}]
"""


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    cells = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, shape in ITEMS:
            slug = name.replace(" ", "-").replace("∩", "and")
            scene = pathlib.Path(tmp) / f"{slug}.toml"
            scene.write_text(SCENE.replace("{shape}", shape))
            image = OUT / f"{slug}.png"
            subprocess.run([BIN, "render", str(scene), "-o", str(image)], check=True, capture_output=True)
            cells.append(f"![{name}](docs/images/gallery/{slug}.png)<br>`{name}`")
    rows = [cells[i : i + 5] for i in range(0, len(cells), 5)]
    print("| " + " | ".join([" "] * 5) + " |")
    print("|" + "---|" * 5)
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
