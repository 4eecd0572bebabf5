"""2D work from Python: distance images of 2D shapes, image masks, the 2D
nodes, and the world's up axis."""

from __future__ import annotations

import pickle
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


def test_image_masks_from_numpy_arrays_match_their_png(tmp_path: Path) -> None:
    rows = np.zeros((10, 12))
    rows[3:7, 2:6] = 255
    rows[1, 9] = 128
    _png(tmp_path / "m.png", rows)
    p = np.random.default_rng(5).uniform(-7, 7, (2000, 3))
    want = sr.image(tmp_path / "m.png", width=12, threshold=0.4).eval(p)
    # The same picture as uint8, uint16, float and (thresholded) bool arrays.
    as_u8 = rows.astype(np.uint8)
    for arr in (as_u8, (rows * 257).astype(np.uint16), rows / 255.0, rows.astype(np.float32) / 255):
        np.testing.assert_allclose(sr.image(arr, width=12, threshold=0.4).eval(p), want, atol=1e-6)
    np.testing.assert_allclose(sr.image(rows / 255.0 >= 0.4, width=12).eval(p), want, atol=1e-6)
    # Views and Fortran-ordered arrays are read as numpy sees them.
    np.testing.assert_allclose(sr.image(np.asfortranarray(as_u8), width=12, threshold=0.4).eval(p), want, atol=1e-6)
    inv = sr.image(as_u8, height=10, invert=True)
    assert inv.eval([[5.5, 4.5, 0]])[0] == pytest.approx(-0.5)
    # Bad arrays are refused with the reason.
    with pytest.raises(sr.InvalidParameterError, match="two-dimensional.*rgb.mean"):
        sr.image(np.zeros((4, 4, 3)))
    with pytest.raises(sr.InvalidParameterError, match="empty"):
        sr.image(np.zeros((0, 4)))
    with pytest.raises(sr.ParameterTypeError, match="int64"):
        sr.image(np.zeros((4, 4), dtype=np.int64))
    bad = np.ones((3, 4))
    bad[1, 2] = 1.5
    with pytest.raises(sr.Error, match="row 1, column 2 is 1.5"):
        sr.image(bad)
    bad[1, 2] = np.nan
    with pytest.raises(sr.Error, match="row 1, column 2"):
        sr.image(bad)
    with pytest.raises(sr.Error, match="no pixel is inside"):
        sr.image(np.zeros((3, 3), dtype=bool))
    with pytest.raises(sr.ParameterTypeError):
        sr.image(42)  # type: ignore[arg-type]


def _densify(loop: np.ndarray, step: float = 1e-4) -> np.ndarray:
    """The closed polygon ``loop`` with points at most ``step`` apart."""
    a, b = loop, np.roll(loop, -1, axis=0)
    parts = []
    for p, q in zip(a, b):
        n = max(1, int(np.ceil(np.linalg.norm(q - p) / step)))
        parts.append(p + (q - p) * (np.arange(n)[:, None] / n))
    return np.concatenate(parts)


def _nearest(points: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """The distance from each point's (x, y) to the nearest sample."""
    out = [np.sqrt(((points[i : i + 20, None, :2] - samples[None]) ** 2).sum(axis=2)).min(axis=1) for i in range(0, len(points), 20)]
    return np.concatenate(out)


def test_quilez_shapes_are_their_outlines_distance() -> None:
    q = np.random.default_rng(11).uniform(-1.6, 1.6, (300, 3))

    def arc_points(c: tuple[float, float], r: float, a0: float, a1: float, n: int = 20000) -> np.ndarray:
        a = np.linspace(a0, a1, n)
        return np.stack([c[0] + r * np.cos(a), c[1] + r * np.sin(a)], axis=1)

    def inside(p: np.ndarray, loop: np.ndarray) -> np.ndarray:
        a, b = loop, np.roll(loop, -1, axis=0)
        x, y = p[:, None, 0], p[:, None, 1]
        crosses = ((a[:, 1] > y) != (b[:, 1] > y)) & (x < a[:, 0] + (y - a[:, 1]) / (b[:, 1] - a[:, 1] + 1e-300) * (b[:, 0] - a[:, 0]))
        return crosses.sum(axis=1) % 2 == 1

    ra, rb, d = 1.0, 0.8, 0.5
    a = (ra * ra - rb * rb + d * d) / (2 * d)
    b = np.sqrt(ra * ra - a * a)
    tip, psi = np.arctan2(b, a), np.arctan2(b, a - d)
    moon = np.concatenate([arc_points((0, 0), ra, tip, 2 * np.pi - tip), arc_points((d, 0), rb, 2 * np.pi - psi, psi)])
    r = np.sqrt(2) / 4
    heart = np.concatenate([[[0, 0]], arc_points((0.25, 0.75), r, -np.pi / 4, 3 * np.pi / 4), arc_points((-0.25, 0.75), r, np.pi / 4, 5 * np.pi / 4)])
    heart = heart * (1.5 / (0.75 + r)) - [0, 0.75]
    pie = np.concatenate([[[0, 0]], arc_points((0, 0), 1.2, np.pi / 2 - np.pi / 3, np.pi / 2 + np.pi / 3)])
    cases = {
        "moon": (sr.moon(ra, rb, d), moon),
        "heart": (sr.heart(1.5), heart),
        "pie": (sr.pie(1.2, 120), pie),
    }
    for name, (shape, loop) in cases.items():
        assert (shape.kind, shape.exactness, shape.planar) == (name, "exact", True)
        dist = _nearest(q, _densify(loop))
        want = np.where(inside(q, loop), -dist, dist)
        np.testing.assert_allclose(shape.eval(q), want, atol=2e-4, err_msg=name)
    # Rounded rectangles: one radius or four, fogleman/sdf's order.
    four = sr.rounded_rectangle((2, 1), (0.5, 0.1, 0.0, 0.3))
    assert (four.kind, four.exactness) == ("rounded_rectangle", "exact")
    corners = [[1, 0.5, 0], [1, -0.5, 0], [-1, -0.5, 0], [-1, 0.5, 0]]
    np.testing.assert_allclose(four.eval(corners), [(np.sqrt(2) - 1) * r_ for r_ in (0.5, 0.1, 0.0, 0.3)], atol=1e-6)
    with pytest.raises(sr.InvalidParameterError, match="one number or four"):
        sr.rounded_rectangle((2, 1), (0.1, 0.2))
    with pytest.raises(sr.Error, match="half the smaller side"):
        sr.rounded_rectangle((2, 1), 0.6)
    # Polygon shapes, arcs and eggs: kinds, exactness and bad input.
    assert sr.star(5, 1, 0.4).kind == "polygon" and sr.cross(2, 0.5).exactness == "exact"
    assert sr.arc(1, 0.8, 340).exactness == "bound" and sr.arc(1, 0.2, 300).exactness == "exact"
    assert sr.egg(1, 0.3).eval([[0, -1, 0]])[0] == pytest.approx(0, abs=1e-6)
    for bad in (lambda: sr.pie(1, 360), lambda: sr.moon(1, 0.5, 2), lambda: sr.egg(1, 1),
                lambda: sr.star(5, 0.5, 1), lambda: sr.regular_polygon(2, 1), lambda: sr.arc(-1, 0.1, 90)):
        with pytest.raises(sr.Error):
            bad()
    with pytest.raises(sr.ParameterTypeError):
        sr.regular_polygon(5.5, 1)  # type: ignore[arg-type]


def test_scene_files_hold_the_new_2d_shapes_and_views(tmp_path: Path) -> None:
    scene = sr.Scene(
        sr.moon(1, 0.8, 0.5) | sr.heart(1).translate((2, 0, 0)) | sr.rounded_rectangle((1, 1), (0.1, 0.2, 0.3, 0.4)),
        settings={"view": "2d", "bounds_2d": [-2, -2, 3, 2], "width": 20, "height": 16},
    )
    scene.save(tmp_path / "s.toml")
    text = (tmp_path / "s.toml").read_text()
    assert 'view = "2d"' in text and "bounds_2d" in text and 'type = "moon"' in text
    back = sr.load(tmp_path / "s.toml")
    p = np.random.default_rng(2).uniform(-2, 3, (500, 3))
    np.testing.assert_array_equal(back.shape.eval(p), scene.shape.eval(p))
    img = back.render()
    assert isinstance(img, sr.Image2D) and img.view == (-2.0, -2.0, 3.0, 2.0)
    # sr.render traces rays: a 2D view is refused with the way to draw it.
    with pytest.raises(sr.InvalidParameterError, match="render_2d"):
        sr.render(scene.shape, None, 8, 8, view="2d")
    with pytest.raises(sr.InvalidParameterError, match="auto"):
        sr.render(scene.shape, None, 8, 8, view="flat")
    three = sr.render(scene.shape, None, 8, 8, view="3d")
    assert three.rgb.shape == (8, 8, 3)


def test_vm_export_reads_back(tmp_path: Path) -> None:
    s = (sr.star(5, 1, 0.4).extrude(0.3) | sr.torus(1, 0.2)).smooth(0.1) - sr.sphere(0.5).repeat((1.5, 0, 0), 2)
    (tmp_path / "m.vm").write_text(s.to_vm())
    p = np.random.default_rng(4).uniform(-2, 2, (2000, 3))
    np.testing.assert_allclose(sr.load_vm(tmp_path / "m.vm").eval(p), s.eval(p), atol=1e-5)
    with pytest.raises(sr.ShapeError, match="soft objects"):
        sr.blobs(points=[(0, 0, 0)], radius=1, threshold=0.5).to_vm()


def test_more_quilez_shapes_are_their_outlines() -> None:
    """Horseshoe, rounded cross, hexagram and the Bézier stroke against
    brute-force distances to dense samples of their outlines (the
    curve itself for the stroke)."""
    rng = np.random.default_rng(7)
    q = np.column_stack([rng.uniform(-2, 2, (400, 2)), np.zeros(400)])
    # The stroke: the distance to the curve less half the thickness.
    a, b, c = np.array([-1.0, -0.5]), np.array([0.2, 1.5]), np.array([1.0, -0.3])
    t = np.linspace(0, 1, 20001)[:, None]
    curve = a * (1 - t) ** 2 + b * 2 * t * (1 - t) + c * t * t
    stroke = sr.quadratic_bezier(a, b, c, 0.2)
    assert (stroke.kind, stroke.exactness, stroke.planar) == ("quadratic_bezier", "bound", True)
    np.testing.assert_allclose(stroke.eval(q), _nearest(q, curve) - 0.1, atol=1e-4)
    # A hexagram of tips 1 out: every vertex on the zero contour.
    tips = [[np.sin(k * np.pi / 6) * (1 if k % 2 == 0 else 3 ** -0.5),
             np.cos(k * np.pi / 6) * (1 if k % 2 == 0 else 3 ** -0.5), 0] for k in range(12)]
    np.testing.assert_allclose(sr.hexagram(1).eval(tips), 0, atol=1e-6)
    # Rounded cross: tips on the contour, the arcs' circles about the corners.
    cross = sr.rounded_cross(2, 1)
    np.testing.assert_allclose(cross.eval([[1, 0, 0], [0, 0.5, 0], [-1, 0, 0], [0, -0.5, 0]]), 0, atol=1e-6)
    k = (1 + 0.25) / 1.0  # (a² + b²) / 2b with a = 1, b = 0.5
    assert cross.eval([[0, 0, 0]])[0] == pytest.approx(k - np.hypot(1, k), abs=1e-6)
    # Horseshoe: on the centre line at the bottom, half the band inside.
    shoe = sr.horseshoe(1, 120, 0.5, 0.2)
    assert shoe.eval([[0, -1, 0]])[0] == pytest.approx(-0.1, abs=1e-6)
    leg_end = np.array([np.sin(np.pi / 3), np.cos(np.pi / 3)]) + 0.5 * np.array([-np.cos(np.pi / 3), np.sin(np.pi / 3)])
    assert shoe.eval([[leg_end[0], leg_end[1], 0]])[0] == pytest.approx(0, abs=1e-6)
    for bad, name in ((lambda: sr.horseshoe(1, 90, 1.5, 0.2), "length"), (lambda: sr.rounded_cross(0, 1), "width"),
                      (lambda: sr.quadratic_bezier((0, 0), (0, 0), (0, 0), 0.1), "c"),
                      (lambda: sr.hexagram(-1), "radius")):
        with pytest.raises(sr.Error, match=name):
            bad()


def test_ellipses_parabolas_and_cubic_strokes_are_their_distances(tmp_path: Path) -> None:
    """The ellipse, parabola, parabola segment and cubic Bézier stroke
    against brute-force distances to dense samples of their outlines, in
    scene files by the same names, and refusing bad parameters by name."""
    rng = np.random.default_rng(11)
    q = np.column_stack([rng.uniform(-2, 2, (400, 2)), np.zeros(400)])
    t = np.linspace(0, 2 * np.pi, 40001)[:, None]
    ellipse = sr.ellipse((1.2, 0.5))
    outline = np.hstack([1.2 * np.cos(t), 0.5 * np.sin(t)])
    inside = (q[:, 0] / 1.2) ** 2 + (q[:, 1] / 0.5) ** 2 < 1
    assert (ellipse.kind, ellipse.exactness, ellipse.planar) == ("ellipse", "exact", True)
    np.testing.assert_allclose(ellipse.eval(q), np.where(inside, -1, 1) * _nearest(q, outline), atol=1e-4)
    x = np.linspace(-6, 6, 200001)[:, None]
    parabola = sr.parabola(0.8)
    inside = q[:, 1] > 0.8 * q[:, 0] ** 2
    np.testing.assert_allclose(
        parabola.eval(q), np.where(inside, -1, 1) * _nearest(q, np.hstack([x, 0.8 * x * x])), atol=1e-4
    )
    segment = sr.parabola_segment(2, 1.5)
    x = np.linspace(-1, 1, 20001)[:, None]
    edges = np.vstack([np.hstack([x, 1.5 * (1 - x * x)]), np.hstack([x, 0 * x])])
    inside = (q[:, 1] > 0) & (q[:, 1] < 1.5 * (1 - q[:, 0] ** 2))
    np.testing.assert_allclose(segment.eval(q), np.where(inside, -1, 1) * _nearest(q, edges), atol=1e-4)
    pts = np.array([[-1.0, -0.5], [-0.5, 1.5], [0.5, -1.5], [1.0, 0.5]])
    u = np.linspace(0, 1, 40001)[:, None]
    curve = (pts[0] * (1 - u) ** 3 + pts[1] * 3 * u * (1 - u) ** 2 + pts[2] * 3 * u * u * (1 - u)
             + pts[3] * u ** 3)
    stroke = sr.cubic_bezier(*pts, 0.2)
    assert (stroke.kind, stroke.exactness, stroke.planar) == ("cubic_bezier", "bound", True)
    np.testing.assert_allclose(stroke.eval(q), _nearest(q, curve) - 0.1, atol=1e-4)
    # Scene files: the same names and keys, read back to the same values.
    for shape in (ellipse, parabola, segment, stroke):
        sr.Scene(shape).save(tmp_path / "s.toml")
        np.testing.assert_array_equal(sr.load(tmp_path / "s.toml").shape.eval(q), shape.eval(q))
        np.testing.assert_array_equal(pickle.loads(pickle.dumps(shape)).eval(q), shape.eval(q))
    for bad, name in ((lambda: sr.ellipse((1, 0)), "radii"), (lambda: sr.parabola(0), "k"),
                      (lambda: sr.parabola_segment(1, 0), "height"),
                      (lambda: sr.cubic_bezier((0, 0), (0, 0), (0, 0), (0, 0), 0.1), "d"),
                      (lambda: sr.cubic_bezier((0, 0), (1, 0), (0, 1), (1, 1), -1), "thickness")):
        with pytest.raises(sr.Error, match=name):
            bad()


def test_2d_colour_maps_are_a_setting(tmp_path: Path) -> None:
    shape = sr.circle(1)
    signed = sr.render_2d(shape, 32)
    turbo = sr.render_2d(shape, 32, colormap="turbo")
    np.testing.assert_array_equal(signed.distance, turbo.distance)
    assert not np.array_equal(signed.rgb, turbo.rgb)
    scene = sr.Scene(shape, settings={"view": "2d", "colormap_2d": "turbo", "width": 32, "height": 32})
    scene.save(tmp_path / "c.toml")
    assert 'colormap_2d = "turbo"' in (tmp_path / "c.toml").read_text()
    back = sr.load(tmp_path / "c.toml").render()
    assert isinstance(back, sr.Image2D)
    np.testing.assert_array_equal(back.rgb, turbo.rgb)
    with pytest.raises(sr.InvalidParameterError, match="colormap_2d"):
        sr.render_2d(shape, 8, colormap="jet")
    with pytest.raises(sr.InvalidParameterError, match="colormap_2d"):
        sr.render(sr.sphere(1), width=8, height=8, colormap_2d="turbo")


def test_image_masks_are_saved_with_their_file(tmp_path: Path) -> None:
    rows = np.zeros((10, 12))
    rows[3:7, 2:6] = 255
    (tmp_path / "art").mkdir()
    _png(tmp_path / "art" / "m.png", rows)
    shape = sr.image(tmp_path / "art" / "m.png", width=3).translate((0.5, 0, 0))
    scene = sr.Scene(shape)
    scene.save(tmp_path / "s.toml")
    text = (tmp_path / "s.toml").read_text()
    assert 'path = "art/m.png"' in text and "width = 3" in text
    back = sr.load(tmp_path / "s.toml")
    p = np.random.default_rng(3).uniform(-2, 2, (200, 3))
    np.testing.assert_array_equal(back.shape.eval(p), shape.eval(p))
    # Saved again elsewhere, the loaded description names the same file.
    (tmp_path / "out").mkdir()
    back.save(tmp_path / "out" / "t.toml")
    again = sr.load(tmp_path / "out" / "t.toml", allow_paths=[tmp_path / "art"])
    np.testing.assert_array_equal(again.shape.eval(p), shape.eval(p))
    # Pickled and back, the shape still names its file and is saved the same.
    unpickled = pickle.loads(pickle.dumps(shape))
    sr.Scene(unpickled).save(tmp_path / "u.toml")
    assert (tmp_path / "u.toml").read_text() == text
    np.testing.assert_array_equal(sr.load(tmp_path / "u.toml").shape.eval(p), shape.eval(p))
    # A mask made from an array names no file, before and after pickling.
    made = sr.image(rows >= 128, width=3)
    for s in (made, pickle.loads(pickle.dumps(made))):
        with pytest.raises(sr.SceneError, match="made from values"):
            sr.Scene(s).save(tmp_path / "a.toml")
