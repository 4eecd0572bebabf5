"""`trace` and camera rays against analytic spheres."""

from __future__ import annotations

import numpy as np
import pytest

import sdfray as sr


def ray_sphere(o: np.ndarray, d: np.ndarray, c: np.ndarray, r: float) -> np.ndarray:
    """Nearest t ≥ 0 of |o + t d − c| = r, inf when the ray misses."""
    oc = o - c
    b = np.sum(oc * d, axis=1)
    disc = b * b - (np.sum(oc * oc, axis=1) - r * r)
    t = -b - np.sqrt(np.maximum(disc, 0))
    return np.where((disc >= 0) & (t >= 0), t, np.inf)


@pytest.mark.parametrize("method", ["sphere", "relaxed", "accelerated", "auto-relaxed", "segment", "march-bisect"])
def test_depths_match_analytic_spheres(method: str) -> None:
    rng = np.random.default_rng(3)
    centre, radius = np.array([0.3, -0.2, 0.5]), 0.8
    shape = sr.sphere(radius).translate(centre)
    n = 3000
    origins = rng.uniform(-1, 1, (n, 3)) + [0, 0, -5]
    targets = centre + rng.uniform(-1.2, 1.2, (n, 3))
    d = targets - origins
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    expected = ray_sphere(origins, d, centre, radius)
    hits = sr.trace(shape, origins.astype(np.float32), d.astype(np.float32), method=method, max_steps=1024, eps=1e-5)
    hit = hits.outcome == sr.HIT
    # Rays that graze the sphere may go either way; all others must agree.
    clear = np.abs(np.linalg.norm(np.cross(centre - origins, d), axis=1) - radius) > 1e-2
    np.testing.assert_array_equal(hit[clear], np.isfinite(expected)[clear])
    both = hit & np.isfinite(expected) & clear
    np.testing.assert_allclose(hits.t[both], expected[both], atol=2e-3)
    assert np.all(np.isinf(hits.t[~hit]))
    assert np.all(hits.evals >= hits.iterations)


def test_camera_rays() -> None:
    cam = sr.Camera(position=(1, 2, 3), look_at=(1, 2, 0), up=(0, 1, 0), fov=90)
    o, d = cam.rays(4, 2)
    assert o.shape == d.shape == (8, 3)
    np.testing.assert_array_equal(o, np.tile([1, 2, 3], (8, 1)).astype(np.float32))
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1, atol=1e-6)
    # Pixel (0, 0) is top-left: it looks up (+y) and left (−x, the camera looks down −z).
    assert d[0, 0] < 0 and d[0, 1] > 0
    assert d[7, 0] > 0 and d[7, 1] < 0
    assert cam == sr.Camera((1, 2, 3), (1, 2, 0), fov=90)
    with pytest.raises(sr.InvalidParameterError, match="look_at"):
        sr.Camera(position=(0, 0, 0), look_at=(0, 0, 0)).rays(4, 4)


def test_trace_reads_rays_of_every_layout() -> None:
    cam = sr.Camera(position=(0, 0, 4))
    o, d = cam.rays(16, 16)
    shape = sr.torus(1, 0.3).rotate_x(60)
    reference = sr.trace(shape, o, d)
    for oo, dd in ((o.astype(np.float64), d.astype(np.float64)), (np.asfortranarray(o), np.asfortranarray(d)), (o.tolist(), d.tolist())):
        np.testing.assert_array_equal(sr.trace(shape, oo, dd).t, reference.t)


def test_trace_parameters_reach_the_tracer() -> None:
    shape = sr.sphere(1)
    o = np.array([[0, 0, -3.0]], np.float32)
    d = np.array([[0, 0, 1.0]], np.float32)
    assert sr.trace(shape, o, d, max_steps=1).outcome[0] == sr.EXHAUSTED
    assert sr.trace(shape, o, d, t_max=1.5).outcome[0] == sr.MISS
    assert sr.trace(shape, o, d, method="relaxed", omega=1.9).outcome[0] == sr.HIT
    assert sr.trace(shape, o, d, method="auto-relaxed", beta=0.5).outcome[0] == sr.HIT
    assert sr.trace(shape, o, d, method="accelerated", beta=0.9).outcome[0] == sr.HIT
    assert sr.trace(shape, o, d, method="march-bisect", march_step=0.05, refine="illinois").t[0] == pytest.approx(2, abs=1e-3)
    assert sr.trace(shape, o, d, lipschitz=2.0).outcome[0] == sr.HIT
    assert sr.trace(shape, o, d, refine=None).outcome[0] == sr.HIT


def test_hits_stats() -> None:
    o = np.array([[0, 0, -3.0]] * 3, np.float32)
    d = np.array([[0, 0, 1.0], [0, 1, 0], [0, 0, 1.0]], np.float32)
    hits = sr.trace(sr.sphere(1), o, d)
    s = hits.stats
    assert (s["rays"], s["hits"], s["misses"], s["exhausted"]) == (3, 2, 1, 0)
    assert s["evals"]["sum"] == int(hits.evals.sum())
    assert len(hits) == 3 and "2 hits" in repr(hits)
