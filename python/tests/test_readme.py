"""The README's Python examples: the ```python block of its section "Python"
as it is printed there, and the longer example written for it below."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def test_the_python_block_of_the_readme_runs(tmp_path: Path) -> None:
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## Python", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None, "README.md's section Python has no ```python block"
    os.chdir(tmp_path)
    exec(compile(block.group(1), "README.md", "exec"), {"__name__": "readme"})


def test_the_dask_block_of_the_readme_runs(tmp_path: Path) -> None:
    pytest.importorskip("distributed")
    text = README.read_text(encoding="utf-8")
    section = text.split("\n## On a Dask cluster", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```python\n(.*?)```", section, re.S)
    assert block is not None, "README.md's section On a Dask cluster has no ```python block"
    os.chdir(tmp_path)
    exec(compile(block.group(1), "README.md", "exec"), {"__name__": "readme"})
    assert sorted(os.listdir(tmp_path)) == [f"turn_{i:04d}.png" for i in range(8)]


def test_longer_readme_example(tmp_path: Path) -> None:
    os.chdir(tmp_path)
    # --- README example starts here ---
    import numpy as np

    import sdfray as sr

    # Operators and named forms; every call returns a new shape.
    body = (sr.sphere(1.0) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2)
    part = body - sr.cylinder(0.3, 3).rotate_x(90)
    part = part.color((0.8, 0.3, 0.2)) | sr.plane((0, 1, 0), -1).color((0.6, 0.6, 0.6))

    # Fields on numpy arrays, in parallel, without Python loops.
    points = np.random.default_rng(0).uniform(-2, 2, size=(100_000, 3)).astype(np.float32)
    distances = part.eval(points)  # (N,) float32
    normals = part.gradient(points)  # (N, 3) float32
    print(part.exactness, part.lipschitz(), part.bounds)

    # Render: numpy arrays out, statistics, PNG.
    camera = sr.Camera(position=(0, 1.5, -4.5), look_at=(0.4, 0, 0), fov=40)
    image = sr.render(part, camera, width=160, height=120, method="auto-relaxed", cone_tile=8)
    print(image.stats["evals"]["mean"], "evaluations per ray")
    image.save("part.png")

    # Trace any rays, compare tracers.
    origins, directions = camera.rays(160, 120)
    for method in ("sphere", "relaxed", "auto-relaxed"):
        hits = sr.trace(part, origins, directions, method=method, max_steps=512)
        print(method, hits.evals.mean(), np.count_nonzero(hits.outcome == sr.HIT))
    # --- README example ends here ---
    assert distances.shape == (100_000,) and normals.shape == (100_000, 3)
    assert image.rgb.shape == (120, 160, 3)
    assert Path("part.png").exists()
