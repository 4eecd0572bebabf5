"""The Python API of docs/product.md, end to end (small sizes)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def test_the_product_snippet_runs(tmp_path: Path, data: Path) -> None:
    shape = (sr.sphere(1.0) | sr.box((0.8, 0.8, 0.8)).translate((1, 0, 0))).smooth(0.2)
    shape = shape - sr.cylinder(0.3, 3).rotate_x(90)
    cam = sr.Camera(position=(0, 1, -4), look_at=(0, 0, 0), fov=45)
    img = sr.render(shape, cam, width=48, height=32, method="segment")
    assert img.depth.shape == (32, 48) and img.depth.dtype == np.float32
    assert img.normal.shape == (32, 48, 3) and img.normal.dtype == np.float32
    assert img.steps.shape == img.evals.shape == (32, 48)
    assert img.steps.dtype == img.evals.dtype == np.uint32
    assert img.rgb.shape == (32, 48, 3) and img.rgb.dtype == np.uint8
    for key in ("iterations", "evals", "bound_evals"):
        assert set(img.stats[key]) == {"sum", "mean", "max"}
    assert img.stats["time_ms"] > 0
    img.save(tmp_path / "out.png")
    assert (tmp_path / "out.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    o, d = cam.rays(48, 32)
    assert o.shape == d.shape == (48 * 32, 3) and o.dtype == d.dtype == np.float32
    hits = sr.trace(shape, o, d, method="relaxed")
    assert hits.t.dtype == np.float32
    for a in (hits.iterations, hits.evals, hits.bound_evals):
        assert a.dtype == np.uint32 and a.shape == (48 * 32,)
    assert hits.outcome.dtype == np.uint8
    assert set(np.unique(hits.outcome)) <= {sr.HIT, sr.MISS, sr.EXHAUSTED}
    assert np.all(np.isinf(hits.t[hits.outcome != sr.HIT]))

    points = np.random.default_rng(1).uniform(-2, 2, (100, 3))
    assert shape.eval(points).shape == (100,)
    assert shape.gradient(points).shape == (100, 3)
    assert shape.lipschitz() >= 1.0
    assert shape.exactness in ("exact", "bound", "field")
    lo, hi = shape.bounds
    assert len(lo) == len(hi) == 3

    sphere = sr.expr("sqrt(x*x+y*y+z*z) - 1")
    assert sphere.eval([[0, 0, 3]]).tolist() == [2.0]
    assert sr.load_vm(data / "sphere.vm").eval([[0, 0, 3]]).tolist() == [2.0]
    assert sr.load(data / "scene.toml").shape.kind == "union"
    blobs = sr.blobs(np.array([[0.0, 0, 0], [1, 0, 0]]), radius=2.25, energy=1.0, threshold=0.5, falloff="cubic")
    assert blobs.eval([[0.5, 0, 0]])[0] < 0

    sr.trace(shape, o, d, method="segment", kappa=1.5, min_step=1e-3, eps=1e-4, max_steps=512)
    sr.trace(shape, o, d, method="relaxed", omega=1.6)
    img = sr.render(shape, cam, 32, 32, method="sphere", cone_tile=8, refine="itp", normals="dual")
    assert img.stats["settings"]["cone_tile"] == 8
    assert img.stats["settings"]["refine"] == "itp"


def test_every_method_refiner_and_normal_estimator_renders() -> None:
    shape = sr.sphere(1) | sr.box(0.8).translate((1, 0, 0))
    cam = sr.Camera(position=(0, 1, -4))
    for method in sr.METHODS:
        img = sr.render(shape, cam, 16, 16, method=method)
        assert img.stats["settings"]["method"] == method
    for refine in sr.REFINERS:
        sr.render(shape, cam, 16, 16, method="sphere", refine=refine)
    for normals in sr.NORMALS:
        img = sr.render(shape, cam, 16, 16, normals=normals)
        hit = img.outcome == sr.HIT
        lengths = np.linalg.norm(img.normal[hit], axis=1)
        np.testing.assert_allclose(lengths, 1.0, atol=1e-3)


def test_image_shows_itself_in_jupyter() -> None:
    img = sr.render(sr.sphere(1), sr.Camera(), 20, 10)
    png = img._repr_png_()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert "20x10" in repr(img)


def test_image_files(tmp_path: Path) -> None:
    img = sr.render(sr.sphere(1), sr.Camera(), 24, 16)
    img.save_depth(tmp_path / "d.npy")
    np.testing.assert_array_equal(np.load(tmp_path / "d.npy"), img.depth)
    img.save_depth(tmp_path / "d.exr")
    img.save_normal_map(tmp_path / "n.png")
    img.save_steps_map(tmp_path / "s.png", quantity="iterations", colormap="turbo")
    img.save_stats(tmp_path / "stats.json")
    assert json.loads((tmp_path / "stats.json").read_text())["pixels"] == 24 * 16
    with pytest.raises(sr.InvalidParameterError, match="png"):
        img.save(tmp_path / "out.bmp")
    with pytest.raises(sr.InvalidParameterError, match="quantity"):
        img.save_steps_map(tmp_path / "s.png", quantity="nope")
