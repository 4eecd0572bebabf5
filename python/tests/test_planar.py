"""2D work from Python: distance images of 2D shapes, image masks, the 2D
nodes, and the world's up axis."""

from __future__ import annotations

import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def _png(path: Path, rows: np.ndarray) -> None:
    """An 8-bit greyscale PNG of ``rows`` (written here, so the test does not
    depend on an image library)."""
    h, w = rows.shape
    raw = b"".join(b"\x00" + bytes(r.astype(np.uint8)) for r in rows)

    def chunk(tag: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data))

    head = struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)
    path.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", head) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def test_render_2d_samples_the_field_at_pixel_centres(tmp_path: Path) -> None:
    shape = sr.rectangle((2, 1)) - sr.circle(0.3)
    img = sr.render_2d(shape, 80, 60)
    x0, y0, x1, y1 = img.view
    assert img.rgb.shape == (60, 80, 3) and img.distance.shape == (60, 80)
    # Square pixels, the box (±1, ±0.5) with a margin inside the view.
    assert abs((x1 - x0) / 80 - (y1 - y0) / 60) < 1e-6
    assert x0 < -1 and x1 > 1 and y0 < -0.5 and y1 > 0.5
    px = (x1 - x0) / 80
    xs = x0 + (np.arange(80) + 0.5) * px
    ys = y1 - (np.arange(60) + 0.5) * px
    gx, gy = np.meshgrid(xs, ys)
    pts = np.stack([gx.ravel(), gy.ravel(), np.zeros(gx.size)], axis=1)
    np.testing.assert_allclose(img.distance.ravel(), shape.eval(pts), atol=1e-5)
    d = img.distance
    far = np.abs(d) > 2 * px
    r, b = img.rgb[..., 0].astype(int), img.rgb[..., 2].astype(int)
    assert np.all((r > b)[far] == (d > 0)[far]), "warm outside, cool inside"
    assert np.all(img.rgb[np.abs(d) < 0.5 * px] == 255), "the zero contour is white"
    img.save(tmp_path / "a.png")
    assert (tmp_path / "a.png").read_bytes()[:4] == b"\x89PNG"
    # A view given, widened to the image's aspect about its centre.
    assert sr.render_2d(shape, 40, 20, bounds=(0, 0, 1, 1)).view == (-0.5, 0.0, 1.5, 1.0)
    with pytest.raises(sr.Error, match="2D shape"):
        sr.render_2d(sr.sphere(1), 8)
    with pytest.raises(sr.Error):
        sr.render_2d(shape, 8, bounds=(1, 0, 0, 1))


def test_image_masks_are_signed_distance_grids(tmp_path: Path) -> None:
    rows = np.zeros((10, 12))
    rows[3:7, 2:6] = 255  # a 4 × 4 block
    _png(tmp_path / "m.png", rows)
    s = sr.image(tmp_path / "m.png", width=12)
    assert (s.kind, s.exactness, s.planar) == ("image", "field", True)
    assert s.lipschitz() == pytest.approx(np.sqrt(2))
    # Pixel centres: the exact distance to the block [-4, 0] × [-2, 2].
    cx = np.arange(12) - 5.5
    cy = 4.5 - np.arange(10)
    gx, gy = np.meshgrid(cx, cy)
    pts = np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, 3.0)], axis=1)
    q = np.stack([np.abs(gx.ravel() + 2) - 2, np.abs(gy.ravel()) - 2], axis=1)
    box = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    np.testing.assert_allclose(s.eval(pts), box, atol=1e-5)
    # Inverted: the dark pixels; the picture's outside counts as outside.
    inv = sr.image(tmp_path / "m.png", height=10, invert=True)
    assert inv.eval([[5.5, 4.5, 0]])[0] == pytest.approx(-0.5)
    # Sampled Lipschitz ratios stay under √2.
    rng = np.random.default_rng(3)
    a = rng.uniform(-8, 8, (4000, 3))
    b = a + rng.normal(0, 0.3, (4000, 3))
    ratio = np.abs(s.eval(a) - s.eval(b)) / np.linalg.norm((a - b)[:, :2], axis=1)
    assert ratio.max() <= np.sqrt(2) * 1.001
    # Pickled, it evaluates the same.
    import pickle

    back = pickle.loads(pickle.dumps(s))
    np.testing.assert_array_equal(back.eval(a), s.eval(a))
    # Scene files read it relative to themselves.
    (tmp_path / "s.toml").write_text('[shape]\ntype = "image"\npath = "m.png"\nwidth = 12\n')
    np.testing.assert_array_equal(sr.load(tmp_path / "s.toml").shape.eval(a), s.eval(a))
    # Errors name the file.
    with pytest.raises(sr.ShapeError, match="none.png"):
        sr.image(tmp_path / "none.png")
    (tmp_path / "junk.png").write_bytes(b"junk")
    with pytest.raises(sr.ShapeError, match="junk.png is not a readable PNG"):
        sr.image(tmp_path / "junk.png")
    with pytest.raises(sr.ShapeError, match="not both"):
        sr.image(tmp_path / "m.png", width=1, height=1)


def test_two_d_nodes_follow_quilez_and_fogleman() -> None:
    p = np.random.default_rng(5).uniform(-2, 2, (2000, 3))
    x, y = np.abs(p[:, 0]), np.abs(p[:, 1])
    m = np.minimum(x + y, 1.5) * 0.5
    np.testing.assert_allclose(sr.rounded_x(1.5, 0.2).eval(p), np.hypot(x - m, y - m) - 0.2, atol=1e-5)
    r, d = 1.0, 0.4
    b = np.sqrt(r * r - d * d)
    ves = np.where((y - b) * d > x * b, np.hypot(x, y - b), np.hypot(x + d, y) - r)
    np.testing.assert_allclose(sr.vesica(r, d).eval(p), ves, atol=1e-5)
    n = np.array([1.0, 1.0]) / np.sqrt(2)
    np.testing.assert_allclose(sr.line((1, 1), (0.5, 0)).eval(p), (np.array([0.5, 0]) - p[:, :2]) @ n, atol=1e-5)
    # fogleman's 2D slab, array and elongation are 2D shapes.
    assert sr.slab(x0=-1, y1=2).planar and not sr.slab(z0=0).planar
    assert sr.circle(0.2).circular_array(5, 1).planar
    assert sr.circle(0.2).elongate((1, 0.5, 0)).planar


def test_the_up_axis_turns_sky_light_and_default_camera() -> None:
    ball = sr.sphere(1)
    y_up = sr.render(ball, None, 24, 24)
    z_up = sr.render(ball, None, 24, 24, up="z")
    # The whole setup turned y → z: the same picture (up to rounding).
    assert np.abs(y_up.rgb.astype(int) - z_up.rgb.astype(int)).max() <= 1
    # A z-up camera without the axis keeps the y-up key light, which then
    # shines from behind the ball; with the axis, the same picture again.
    cam = sr.Camera(position=(0, -4, 0), up="z")
    assert cam.up == (0.0, 0.0, 1.0)
    assert np.abs(sr.render(ball, cam, 24, 24, up="z").rgb.astype(int) - y_up.rgb.astype(int)).max() <= 1
    assert np.abs(sr.render(ball, cam, 24, 24).rgb.astype(int) - y_up.rgb.astype(int)).max() > 10
    with pytest.raises(sr.Error, match="not an axis"):
        sr.render(ball, cam, 8, 8, up="upward")
