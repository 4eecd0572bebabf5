"""Orthographic cameras from Python: parallel rays from the image plane,
analytic depths, scene files, and clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def test_rays_are_parallel_from_the_image_plane() -> None:
    cam = sr.Camera(position=(0, 0, 5), projection="orthographic", height=2.0)
    o, d = cam.rays(4, 2)
    assert (d == np.array([0, 0, -1], dtype=np.float32)).all()
    assert np.allclose(o[:, 2], 5.0)
    # Square pixels 1 world unit wide (the view is 2 units tall, 2 pixels high).
    assert np.allclose(sorted(set(np.round(o[:, 0], 4))), [-1.5, -0.5, 0.5, 1.5])
    assert np.allclose(sorted(set(np.round(o[:, 1], 4))), [-0.5, 0.5])


def test_a_sphere_has_its_analytic_depth() -> None:
    cam = sr.Camera(position=(0, 0, 5), projection="orthographic", height=2.5)
    img = sr.render(sr.sphere(1), cam, 40, 40, method="sphere")
    o, _ = cam.rays(40, 40)
    r2 = (o[:, 0] ** 2 + o[:, 1] ** 2).reshape(40, 40)
    inside = r2 < 0.98
    want = 5 - np.sqrt(np.clip(1 - r2, 0, None))
    assert np.isfinite(img.depth[inside]).all()
    assert np.abs(img.depth[inside] - want[inside]).max() < 2e-3
    assert not np.isfinite(img.depth[r2 > 1.02]).any()


def test_bad_cameras_are_refused() -> None:
    with pytest.raises(sr.InvalidParameterError, match="height"):
        sr.Camera(projection="orthographic")
    with pytest.raises(sr.InvalidParameterError, match="orthographic"):
        sr.Camera(height=2)
    with pytest.raises(sr.InvalidParameterError, match="projection"):
        sr.Camera(projection="fisheye", height=1)
    with pytest.raises(sr.InvalidParameterError):
        sr.render(sr.sphere(1), sr.Camera(projection="orthographic", height=-1), 8, 8)


def test_scene_files_keep_the_projection(tmp_path: Path) -> None:
    cam = sr.Camera(position=(0, 0, 5), projection="orthographic", height=3.0)
    path = tmp_path / "ortho.toml"
    sr.Scene(sr.sphere(1), cam, {"width": 16, "height": 16}).save(path)
    text = path.read_text()
    assert 'projection = "orthographic"' in text
    loaded = sr.load(path)
    assert loaded.camera == cam
    assert loaded.camera.projection == "orthographic" and loaded.camera.height == 3.0
    a = loaded.render()
    b = sr.render(sr.sphere(1), cam, 16, 16)
    assert (np.isfinite(a.depth) == np.isfinite(b.depth)).all()
