"""`render`: arrays, parameters, and the GIL released while it runs."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def test_depth_of_a_sphere_is_the_ray_parameter() -> None:
    cam = sr.Camera(position=(0, 0, 4), fov=30)
    img = sr.render(sr.sphere(1), cam, 33, 33, eps=1e-5)
    o, d = cam.rays(33, 33)
    b = np.sum(o * d, axis=1)
    disc = b * b - (np.sum(o * o, axis=1) - 1)
    t = np.where(disc > 0, -b - np.sqrt(np.maximum(disc, 0)), np.inf).reshape(33, 33)
    hit = img.outcome == sr.HIT
    np.testing.assert_array_equal(hit, np.isfinite(t))
    np.testing.assert_allclose(img.depth[hit], t[hit], atol=1e-3)
    assert np.all(np.isinf(img.depth[~hit]))
    assert img.depth[16, 16] == pytest.approx(3.0, abs=1e-4)
    np.testing.assert_allclose(img.normal[16, 16], [0, 0, 1], atol=1e-3)
    assert np.all(img.normal[~hit] == 0)
    assert img.stats["hits"] == int(hit.sum())
    assert img.stats["evals"]["sum"] == int(img.evals.sum(dtype=np.uint64))


def test_shading_parameters() -> None:
    shape = sr.sphere(1).color((1, 0, 0))
    cam = sr.Camera()
    plain = sr.render(shape, cam, 16, 16, shadows=False, ao=False, background=(0, 0, 1), lights=[])
    assert plain.rgb[0, 0].tolist() == [0, 0, 255]
    lit = sr.render(
        shape,
        cam,
        16,
        16,
        background="sky",
        lights=[{"direction": (0, 0, -1), "intensity": 2.0}, {"position": (0, 3, 3), "color": (1, 1, 0)}],
        ambient=0.1,
        specular=0.0,
    )
    assert lit.rgb[8, 8, 0] > lit.rgb[8, 8, 2]
    assert sr.render(shape, cam, 8, 8, pixel_eps=True, t_min=0.5, t_max=20, packet=64).stats["settings"]["pixel_eps"]


def test_render_accepts_an_expression_string() -> None:
    img = sr.render("sqrt(x*x + y*y + z*z) - 1", sr.Camera(), 8, 8, lipschitz=1.0)
    assert img.stats["hits"] > 0


def test_render_eval_and_load_vm_release_the_gil(tmp_path: Path) -> None:
    shape = sr.blobs(np.random.default_rng(0).uniform(-1, 1, (300, 3)), radius=0.6, threshold=0.4)
    points = np.random.default_rng(1).uniform(-1.5, 1.5, (400_000, 3)).astype(np.float32)
    # A long chain of clauses: reading and parsing it takes a while.
    vm = tmp_path / "chain.vm"
    lines = ["_0 var-x", "_1 const 0.5"]
    lines += [f"_{i + 2:x} {'add' if i % 2 else 'mul'} _{i + 1:x} _1" for i in range(60_000)]
    vm.write_text("\n".join(lines) + "\n")

    def longest_pause(work: Callable[[], object]) -> tuple[float, float]:
        span: list[float] = []

        def run() -> None:
            span.append(time.perf_counter())
            work()
            span.append(time.perf_counter())

        worker = threading.Thread(target=run)
        ticks = []
        worker.start()
        while worker.is_alive():
            ticks.append(time.perf_counter())
        worker.join()
        start, end = span
        inside = [t for t in ticks if start <= t <= end]
        gaps = np.diff([start, *inside, end])
        return float(gaps.max()), end - start

    for work in (
        lambda: shape.eval(points),
        lambda: sr.render(shape, sr.Camera(), 96, 96, ao=False),
        lambda: sr.load_vm(vm),
    ):
        pause, duration = longest_pause(work)
        if duration < 0.05:
            pytest.skip("too fast on this machine to tell")
        # Holding the GIL would stop this thread for the whole call.
        assert pause < 0.5 * duration, (pause, duration)


def test_samples_per_pixel_are_the_finer_grid_of_rays() -> None:
    """With spp = n², a pixel's coverage is the share of hits among the rays of
    the n-times-finer image that fall in it, traced here by ``trace``."""
    shape = sr.sphere(1) | sr.box((0.6, 0.6, 0.6)).rotate_z(30).translate((1.1, 0.4, 0))
    cam = sr.Camera(position=(0.3, 0.2, 4.5), look_at=(0.3, 0.2, 0), fov=40)
    w, h = 24, 18
    one = sr.render(shape, cam, w, h, shadows=False)
    assert set(np.unique(one.coverage)) <= {0.0, 1.0}
    assert ((one.coverage == 1.0) == (one.outcome == sr.HIT)).all()
    for side in (2, 3):
        img = sr.render(shape, cam, w, h, spp=side * side, shadows=False)
        assert img.stats["samples"] == w * h * side * side
        assert img.stats["pixels"] == w * h
        o, d = cam.rays(w * side, h * side)
        hits = sr.trace(shape, o, d, method=img.stats["settings"]["method"]).outcome == sr.HIT
        share = hits.reshape(h, side, w, side).mean(axis=(1, 3))
        np.testing.assert_allclose(img.coverage, share, atol=1e-6)
        assert ((share > 0) & (share < 1)).sum() > 20
        assert ((img.outcome == sr.HIT) == (share > 0)).all()
        # Depth is the nearest hit among a pixel's samples.
        assert np.isfinite(img.depth[share > 0]).all() and np.isinf(img.depth[share == 0]).all()
    for bad in (2, 0, 65):
        with pytest.raises(sr.InvalidParameterError, match="spp"):
            sr.render(shape, cam, w, h, spp=bad)
    with pytest.raises(sr.ParameterTypeError):
        sr.render(shape, cam, w, h, spp=4.0)
