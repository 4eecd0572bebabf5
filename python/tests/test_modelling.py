"""fogleman/sdf's modelling vocabulary in sdfray: values against formulas
written from the definitions, and the same constructs from scene files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sdfray as sr

P = np.random.default_rng(7).uniform(-3, 3, (500, 3))


def test_k_on_the_right_operand_smooths_each_operator() -> None:
    a, b = sr.sphere(1), sr.box(1).translate((1, 0, 0))
    for op, fn in [
        (lambda x, y: x | y, sr.union),
        (lambda x, y: x & y, sr.intersection),
        (lambda x, y: x - y, sr.difference),
    ]:
        np.testing.assert_array_equal(op(a, b.k(0.3)).eval(P), fn(a, b, k=0.3).eval(P))
        # An explicit k wins, and .k leaves the shape itself alone.
        np.testing.assert_array_equal(fn(a, b.k(0.3), k=0.1).eval(P), fn(a, b, k=0.1).eval(P))
        np.testing.assert_array_equal(b.k(0.3).eval(P), b.eval(P))
    # Several radii: joined one at a time.
    c = sr.sphere(0.5).translate((0, 1, 0))
    want = sr.union(sr.union(a, b, k=0.3), c, k=0.1).eval(P)
    np.testing.assert_array_equal(sr.union(a, b.k(0.3), c.k(0.1)).eval(P), want)
    with pytest.raises(sr.InvalidParameterError):
        a.k(-1)


def test_slab_shell_erode_dilate_and_the_endless_cylinder() -> None:
    x, y, z = P.T
    s = sr.slab(x0=-1, x1=1, z0=0)
    np.testing.assert_allclose(s.eval(P), np.maximum.reduce([-1 - x, x - 1, -z]), atol=1e-6)
    np.testing.assert_allclose(sr.infinite_cylinder(0.5).eval(P), np.hypot(x, y) - 0.5, atol=1e-6)
    ball = sr.sphere(1)
    r = np.linalg.norm(P, axis=1)
    np.testing.assert_allclose(ball.shell(thickness=0.2).eval(P), np.abs(r - 1) - 0.1, atol=1e-6)
    np.testing.assert_array_equal(ball.shell(0.2).eval(P), ball.onion(0.2).eval(P))
    np.testing.assert_allclose(ball.erode(0.3).eval(P), r - 0.7, atol=1e-6)
    np.testing.assert_allclose(ball.dilate(0.3).eval(P), r - 1.3, atol=1e-6)
    with pytest.raises(sr.InvalidParameterError):
        ball.shell()
    with pytest.raises(sr.InvalidParameterError):
        ball.shell(0.1, thickness=0.2)
    with pytest.raises(sr.Error):
        sr.slab()
    with pytest.raises(sr.Error):
        ball.erode(-0.1)


def test_orient_and_circular_array() -> None:
    rod = sr.infinite_cylinder(0.25).orient(sr.X)
    np.testing.assert_allclose(rod.eval(P), np.hypot(P[:, 1], P[:, 2]) - 0.25, atol=1e-5)
    ring = sr.sphere(0.2).circular_array(5, 1.5)
    angles = 2 * np.pi * np.arange(5) / 5
    centres = np.stack([1.5 * np.cos(angles), 1.5 * np.sin(angles), np.zeros(5)], axis=1)
    want = np.min(np.linalg.norm(P[:, None, :] - centres[None], axis=2), axis=1) - 0.2
    np.testing.assert_allclose(ring.eval(P), want, atol=1e-5)
    with pytest.raises(sr.Error):
        sr.sphere(1).circular_array(0)


def test_the_constructs_in_scene_files(tmp_path: Path) -> None:
    scene = tmp_path / "s.toml"
    scene.write_text(
        """
[shape]
type = "union"
[[shape.children]]
type = "slab"
z0 = -0.1
z1 = 0.1
x0 = -2
x1 = 2
y0 = -2
y1 = 2
[[shape.children]]
type = "circular_array"
count = 6
offset = 1
[shape.children.shape]
type = "erode"
radius = 0.05
[shape.children.shape.shape]
type = "orient"
axis = [1, 0, 0]
[shape.children.shape.shape.shape]
type = "infinite_cylinder"
radius = 0.3
"""
    )
    s = sr.load(scene).shape
    box = sr.slab(z0=-0.1, z1=0.1, x0=-2, x1=2, y0=-2, y1=2)
    rods = sr.infinite_cylinder(0.3).orient(sr.X).erode(0.05).circular_array(6, 1)
    np.testing.assert_array_equal(s.eval(P), (box | rods).eval(P))
    img = sr.render(s, sr.Camera(position=(0, -4, 4), look_at=(0, 0, 0)), width=48, height=48)
    assert img.stats["hits"] > 0


def test_repeat_padding_from_python_and_scene_files(tmp_path: Path) -> None:
    ball = sr.sphere(0.8)
    bare = ball.repeat((1, 0, 0))
    assert bare.exactness == "field" and bare.lipschitz() == float("inf")
    padded = ball.repeat((1, 0, 0), padding=1)
    assert padded.exactness == "bound"
    # The true union of the copies, by brute force.
    centres = np.stack([np.arange(-12, 13), np.zeros(25), np.zeros(25)], axis=1)
    truth = np.min(np.linalg.norm(P[:, None, :] - centres[None], axis=2), axis=1) - 0.8
    got = padded.eval(P)
    assert np.all((got < 0) == (truth < 0)) and np.all(got <= truth + 1e-5)
    scene = tmp_path / "r.toml"
    scene.write_text('[shape]\ntype = "repeat"\nperiod = [1, 0, 0]\npadding = 1\nshape = { type = "sphere", radius = 0.8 }\n')
    np.testing.assert_array_equal(sr.load(scene).shape.eval(P), got)
    with pytest.raises(sr.Error):
        ball.repeat((1, 0, 0), padding=4)


def test_2d_shapes_extrude_and_revolve() -> None:
    x, y, z = P.T
    np.testing.assert_allclose(sr.circle(0.5).eval(P), np.hypot(x, y) - 0.5, atol=1e-6)
    qx, qy = np.abs(x) - 1, np.abs(y) - 0.5
    rect = np.hypot(np.maximum(qx, 0), np.maximum(qy, 0)) + np.minimum(np.maximum(qx, qy), 0)
    np.testing.assert_allclose(sr.rectangle((2, 1)).eval(P), rect, atol=1e-5)
    np.testing.assert_allclose(
        sr.rounded_rectangle((2, 1), 0.2).eval(P),
        sr.rectangle((1.6, 0.6)).eval(P) - 0.2,
        atol=1e-5,
    )
    # fogleman/sdf's hexagon(1): corners 1 from the centre, the middle of
    # each side √3/2 from it.
    hexa = sr.hexagon(1)
    corners = np.array([[np.cos(a), np.sin(a), 0] for a in np.arange(6) * np.pi / 3])
    sides = np.array([[np.cos(a), np.sin(a), 0] for a in np.pi / 6 + np.arange(6) * np.pi / 3])
    np.testing.assert_allclose(hexa.eval(corners), 0, atol=1e-5)
    np.testing.assert_allclose(hexa.eval(2 * sides), 2 - np.sqrt(3) / 2, atol=1e-5)
    assert hexa.planar and hexa.exactness == "exact"
    # Extruded and turned.
    block = sr.rectangle((2, 1)).extrude(0.6)
    np.testing.assert_allclose(block.eval(P), sr.box((2, 1, 0.6)).eval(P), atol=1e-5)
    ring = sr.circle(0.3).revolve(1.2)
    want = np.hypot(np.hypot(x, y) - 1.2, z) - 0.3
    np.testing.assert_allclose(ring.eval(P), want, atol=1e-5)
    assert ring.exactness == "exact" and sr.sphere(1).extrude(1).exactness == "bound"
    with pytest.raises(sr.Error):
        sr.polygon([(0, 0), (1, 1)])
    with pytest.raises(sr.Error):
        sr.rounded_rectangle((1, 1), 0.6)


def test_easing_curves_against_their_formulas() -> None:
    t = np.linspace(0, 1, 101)
    k = 1.70158
    want = {
        "linear": t,
        "in_quad": t * t,
        "out_cubic": (t - 1) ** 3 + 1,
        "in_out_quart": np.where(t < 0.5, 8 * t**4, 1 - 8 * (1 - t) ** 4),
        "out_sine": np.sin(t * np.pi / 2),
        "in_back": t * t * ((k + 1) * t - k),
        "in_out_square": (t >= 0.5).astype(float),
    }
    for name, values in want.items():
        np.testing.assert_allclose(getattr(sr.ease, name)(t), values, atol=1e-12, err_msg=name)
    assert len(sr.ease.ALL) == 34 and sr.ease.ALL[0] is not None
    assert sr.ease.in_circ.slopes == (-np.inf, np.inf)
    lo, hi = sr.ease.in_out_cubic.slopes
    assert lo == 0 and 3 <= hi < 3.001
    assert sr.ease.out_elastic.values[1] > 1.2
    assert repr(sr.ease.in_out_quad) == "sdfray.ease.in_out_quad"


def test_bends_and_transitions_against_their_formulas() -> None:
    x, y, z = P.T
    ball = sr.sphere(0.8)
    # bend_linear: the ball at p − v·e(t), t along p0 → p1.
    bent = ball.bend_linear((-1, 0, 0), (1, 0, 0), (0, 0.5, 0), sr.ease.in_out_quad)
    t = np.clip((x + 1) / 2, 0, 1)
    e = np.where(t < 0.5, 2 * t * t, 1 - 2 * (1 - t) ** 2)
    want = np.sqrt(x**2 + (y - 0.5 * e) ** 2 + z**2) - 0.8
    np.testing.assert_allclose(bent.eval(P), want, atol=1e-5)
    # bend_radial: raised by dz·e(t), t by distance from the z axis.
    dish = ball.bend_radial(0.5, 2.0, 0.4)
    t = np.clip((np.hypot(x, y) - 0.5) / 1.5, 0, 1)
    np.testing.assert_allclose(dish.eval(P), np.sqrt(x**2 + y**2 + (z - 0.4 * t) ** 2) - 0.8, atol=1e-5)
    # Transitions blend the two values.
    cube = sr.box(1.2)
    tr = ball.transition_linear(cube, (0, 0, -1), (0, 0, 1), sr.ease.out_quad)
    t = np.clip((z + 1) / 2, 0, 1)
    e = -t * (t - 2)
    np.testing.assert_allclose(tr.eval(P), (1 - e) * ball.eval(P) + e * cube.eval(P), atol=1e-5)
    assert np.isfinite(tr.lipschitz()) and tr.exactness == "field"
    rad = sr.transition_radial(ball, cube, 0.5, 1.5)
    t = np.clip(np.hypot(x, y) - 0.5, 0, 1)
    np.testing.assert_allclose(rad.eval(P), (1 - t) * ball.eval(P) + t * cube.eval(P), atol=1e-5)
    # wrap_around: angle to x, distance from the circle to −y.
    band = sr.box((6, 0.3, 0.5)).wrap_around(-3, 3)
    r = 6 / (2 * np.pi)
    qx = -3 + 6 * (np.arctan2(y, x) + np.pi) / (2 * np.pi)
    q = np.stack([qx, r - np.hypot(x, y), z], axis=1)
    np.testing.assert_allclose(band.eval(P), sr.box((6, 0.3, 0.5)).eval(q), atol=1e-4)
    assert band.lipschitz() == np.inf
    # extrude_to: the section goes from a circle at the bottom to a square at the top.
    solid = sr.circle(1).extrude_to(sr.rectangle(1.2), 2, sr.ease.linear)
    np.testing.assert_allclose(solid.eval([[1, 0, -1 + 1e-4], [0.6, 0.6, 1 - 1e-4]]), [0, 0], atol=1e-3)


def test_bends_and_transitions_refuse_bad_input() -> None:
    ball = sr.sphere(1)
    with pytest.raises(sr.Error, match="bend_linear"):
        ball.bend_linear((1, 0, 0), (1, 0, 0), (0, 1, 0))
    with pytest.raises(sr.Error, match="unknown ease"):
        ball.bend_radial(0, 1, 0.5, "in_out_nothing")
    with pytest.raises(sr.Error, match="r0"):
        ball.bend_radial(float("nan"), 1, 0.5)
    with pytest.raises(TypeError):
        ball.transition_linear(ball, e=3)
    with pytest.raises(sr.Error, match="wrap_around"):
        ball.wrap_around(0, 1, r=0)
    with pytest.raises(sr.Error, match="height"):
        sr.circle(1).extrude_to(sr.circle(2), 0)


def test_bends_and_transitions_in_scene_files(tmp_path: Path) -> None:
    scene = tmp_path / "s.json"
    scene.write_text(
        """{"shape": {"type": "transition_linear", "ease": "in_out_sine", "p0": [0, 0, -1], "p1": [0, 0, 1],
           "children": [
             {"type": "bend_linear", "p0": [-1, 0, 0], "p1": [1, 0, 0], "v": [0, 0.5, 0], "ease": "out_bounce",
              "shape": {"type": "sphere", "radius": 0.8}},
             {"type": "bend_radial", "r0": 0, "r1": 1, "dz": 0.3, "shape": {"type": "box", "size": 1.2}}]}}"""
    )
    s = sr.load(scene).shape
    a = sr.sphere(0.8).bend_linear((-1, 0, 0), (1, 0, 0), (0, 0.5, 0), sr.ease.out_bounce)
    b = sr.box(1.2).bend_radial(0, 1, 0.3)
    np.testing.assert_array_equal(s.eval(P), a.transition_linear(b, e=sr.ease.in_out_sine).eval(P))


def boundary_distance(points: np.ndarray, boundary: np.ndarray) -> np.ndarray:
    """The distance from each point to the nearest of densely sampled boundary points."""
    chunks = [points[i : i + 50, None, :2] - boundary[None, :, :] for i in range(0, len(points), 50)]
    return np.concatenate([np.sqrt((c * c).sum(axis=2)).min(axis=1) for c in chunks])


def outline(corners: list[tuple[float, float]], n: int = 60000) -> np.ndarray:
    """``n`` points spread along a closed polygon's edges."""
    c = np.array(corners + corners[:1], dtype=np.float64)
    s = np.linspace(0, 1, n // len(corners), endpoint=False)[:, None]
    return np.concatenate([a + s * (b - a) for a, b in zip(c[:-1], c[1:])])


def test_more_2d_shapes_are_exact_against_brute_force() -> None:
    q = np.random.default_rng(3).uniform(-2, 2, (300, 3))
    k = 1 / np.sqrt(3)
    cases = {
        "equilateral_triangle": (sr.equilateral_triangle(1), [(-1, -k), (1, -k), (0, 2 * k)]),
        "triangle": (sr.triangle((0, 0), (1.5, 0.2), (0.3, 1.1)), [(0, 0), (1.5, 0.2), (0.3, 1.1)]),
        "trapezoid": (sr.trapezoid(1, 0.4, 1.2), [(-1, -0.6), (1, -0.6), (0.4, 0.6), (-0.4, 0.6)]),
    }
    for name, (shape, corners) in cases.items():
        assert shape.exactness == "exact" and shape.planar, name
        brute = boundary_distance(q, outline(corners))
        # Samples under 1e-4 apart put the brute force within 5e-5 of the truth.
        np.testing.assert_allclose(np.abs(shape.eval(q)), brute, atol=1e-4, err_msg=name)
    # Quilez's rounded X and vesica formulas (exact), against the unions and
    # intersections sdfray builds them from: equal where those are exact.
    x, y = np.abs(q[:, 0]), np.abs(q[:, 1])
    m = np.minimum(x + y, 2.0) * 0.5
    rx = np.hypot(x - m, y - m) - 0.2
    got = sr.rounded_x(2, 0.2).eval(q)
    out = rx > 0
    np.testing.assert_allclose(got[out], rx[out], atol=1e-5)
    assert np.all(got[~out] >= rx[~out] - 1e-5) and np.all(got[~out] <= 1e-6)
    r, d = 1.0, 0.5
    b = np.sqrt(r * r - d * d)
    tip = (y - b) * d > x * b
    ves = np.where(tip, np.hypot(x, y - b), np.hypot(x + d, y) - r)
    got = sr.vesica(r, d).eval(q)
    inside = ves < 0
    np.testing.assert_allclose(got[inside], ves[inside], atol=1e-5)
    assert np.all(got[~inside] <= ves[~inside] + 1e-5) and np.all(got[~inside] >= -1e-6)
    with pytest.raises(sr.Error):
        sr.vesica(1, 1)
    with pytest.raises(sr.Error):
        sr.trapezoid(0, 0, 1)
    with pytest.raises(sr.Error):
        sr.equilateral_triangle(float("nan"))


def _square_distance(p: np.ndarray, half: float) -> np.ndarray:
    q = np.abs(p[:, :2]) - half
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(np.max(q, axis=1), 0)


def test_outlines_are_polygons_with_holes() -> None:
    ring = sr.outline(
        [
            [(-2, -2), (2, -2), (2, 2), (-2, 2)],
            [(-1, -1), (-1, 1), (1, 1), (1, -1)],  # either way round
        ]
    )
    assert ring.kind == "outline" and ring.exactness == "exact" and ring.planar
    # The square ring: inside the big square and outside the small one.
    want = np.maximum(_square_distance(P, 2.0), -_square_distance(P, 1.0))
    np.testing.assert_allclose(ring.eval(P), want, atol=1e-5)
    with pytest.raises(sr.ShapeError, match="loop 1 has 2 points"):
        sr.outline([[(0, 0), (1, 0), (0, 1)], [(0, 0), (1, 1)]])


def test_text_from_the_bundled_font_and_a_font_file(tmp_path: Path) -> None:
    import pickle

    t = sr.text("sdf\nray", size=0.5)
    assert t.kind == "outline" and t.exactness == "exact" and t.planar
    (x0, y0, _), (x1, y1, _) = t.bounds
    assert abs(x0 + x1) < 1e-6 and abs(y0 + y1) < 1e-6
    # Two lines of three glyphs: taller than one line, wider than tall.
    assert 0.5 < y1 - y0 < 1.5 and x1 - x0 > 0.6
    # Pickled text evaluates the same.
    back = pickle.loads(pickle.dumps(t))
    np.testing.assert_array_equal(back.eval(P * 0.3), t.eval(P * 0.3))
    # A scene's text node builds the same shape.
    (tmp_path / "s.json").write_text('{"shape": {"type": "text", "text": "sdf\\nray", "size": 0.5}}')
    scene = sr.load(tmp_path / "s.json")
    np.testing.assert_array_equal(scene.shape.eval(P * 0.3), t.eval(P * 0.3))
    # Errors name their cause.
    junk = tmp_path / "junk.ttf"
    junk.write_bytes(b"no font")
    with pytest.raises(sr.ShapeError, match="junk.ttf is not a TrueType or OpenType font"):
        sr.text("a", font=junk)
    with pytest.raises(sr.ShapeError, match="cannot read the font file"):
        sr.text("a", font=tmp_path / "none.ttf")
    with pytest.raises(sr.ShapeError, match="U\\+2603"):
        sr.text("\u2603")
    with pytest.raises(sr.InvalidParameterError):
        sr.text("a", size=0)


def test_fogleman_solids_and_capped_shapes_have_its_values() -> None:
    """fogleman/sdf's platonic solids, wireframe box, rounded cylinder and
    capped cylinder / cone against its formulas, written out here from
    their definitions (Quilez's for the capped ones), and rotate_to."""
    p = np.random.default_rng(5).uniform(-2, 2, (500, 3))
    x, y, z = p[:, 0], p[:, 1], p[:, 2]
    tet = (np.maximum(np.abs(x + y) - z, np.abs(x - y) + z) - 1.2) / np.sqrt(3)
    np.testing.assert_allclose(sr.tetrahedron(1.2).eval(p), tet, atol=1e-5)

    def folded(q: np.ndarray, v: tuple[float, float, float]) -> np.ndarray:
        a, b, c = v
        return np.maximum(np.maximum(q @ (a, b, c), q @ (c, a, b)), q @ (b, c, a))

    r = 1.3
    u = np.array([(1 + np.sqrt(5)) / 2, 1.0, 0.0])
    u /= np.linalg.norm(u)
    dodeca = (folded(np.abs(p / r), tuple(u)) - u[0]) * r
    np.testing.assert_allclose(sr.dodecahedron(r).eval(p), dodeca, atol=1e-5)
    ri = r * 0.8506507174597755
    u = np.array([(np.sqrt(5) + 3) / 2, 1.0, 0.0])
    u /= np.linalg.norm(u)
    q = np.abs(p / ri)
    icosa = np.maximum(folded(q, tuple(u)) - u[0], q.sum(axis=1) / np.sqrt(3) - u[0]) * ri
    np.testing.assert_allclose(sr.icosahedron(r).eval(p), icosa, atol=1e-5)

    size, t = np.array([1.6, 1.0, 1.2]), 0.15
    w = np.abs(p) - size / 2 - t / 2
    v = np.abs(w + t / 2) - t / 2

    def g(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        m = np.stack([a, b, c], axis=1)
        return np.linalg.norm(np.maximum(m, 0), axis=1) + np.minimum(m.max(axis=1), 0)

    frame = np.minimum(np.minimum(g(w[:, 0], v[:, 1], v[:, 2]), g(v[:, 0], w[:, 1], v[:, 2])),
                       g(v[:, 0], v[:, 1], w[:, 2]))
    np.testing.assert_allclose(sr.wireframe_box(size, t).eval(p), frame, atol=1e-5)

    ra, rb, h = 0.9, 0.25, 1.4
    d = np.stack([np.hypot(x, y) - ra + rb, np.abs(z) - h / 2 + rb], axis=1)
    rounded = np.minimum(d.max(axis=1), 0) + np.linalg.norm(np.maximum(d, 0), axis=1) - rb
    shape = sr.rounded_cylinder(ra, rb, h)
    np.testing.assert_allclose(shape.eval(p), rounded, atol=1e-5)
    assert shape.exactness == "bound"  # as every round, though these values are exact

    a, b = np.array([0.2, -0.5, 0.1]), np.array([-0.4, 0.9, 0.6])
    ba, pa = b - a, p - a
    axial = pa @ ba / (ba @ ba)
    radial = np.linalg.norm(pa - axial[:, None] * ba, axis=1)
    length = np.linalg.norm(ba)
    # The cylinder: the distance to a rectangle in (radial, axial) coordinates.
    e = np.stack([radial - 0.4, np.abs(axial - 0.5) * length - length / 2], axis=1)
    cyl = np.minimum(e.max(axis=1), 0) + np.linalg.norm(np.maximum(e, 0), axis=1)
    np.testing.assert_allclose(sr.capped_cylinder(a, b, 0.4).eval(p), cyl, atol=1e-5)
    # The cone: the distance to the trapezoid (0, 0)-(ra, 0)-(rb, L)-(0, L)
    # in (radial, axial·L) coordinates, sampled densely.
    ra, rb = 0.7, 0.2
    s = np.linspace(0, 1, 4001)[:, None]
    outline = np.vstack([np.hstack([s * ra, 0 * s]), np.hstack([ra + (rb - ra) * s, s * length]),
                         np.hstack([s * rb, 0 * s + length])])
    pts = np.stack([radial, axial * length], axis=1)
    near = np.sqrt(((pts[:, None, :] - outline[None]) ** 2).sum(axis=2)).min(axis=1)
    inside = (pts[:, 1] > 0) & (pts[:, 1] < length) & (pts[:, 0] < ra + (rb - ra) * pts[:, 1] / length)
    np.testing.assert_allclose(sr.capped_cone(a, b, ra, rb).eval(p), np.where(inside, -near, near), atol=2e-4)

    # rotate_to: a direction taken onto another, opposite ones included.
    rod = sr.capsule((0, 0, 0), (1, 0, 0), 0.05)
    for to in ((0, 1, 0), (0.3, -0.4, 0.5), (-1, 0, 0), (1, 0, 0)):
        end = np.asarray(to) / np.linalg.norm(to)
        assert rod.rotate_to((1, 0, 0), to).eval([end])[0] == pytest.approx(-0.05, abs=1e-5)
    with pytest.raises(sr.Error, match="rotate_to"):
        rod.rotate_to((0, 0, 0), (1, 0, 0))


def test_foglemans_readme_example_as_typed_in_sdfray() -> None:
    """fogleman/sdf's README model, ``sphere(1) & box(1.5)`` less three
    endless cylinders along the axes, in sdfray's words, against its
    formula written out."""
    f = sr.sphere(1) & sr.box(1.5)
    c = sr.infinite_cylinder(0.5)
    f -= c.orient(sr.X) | c.orient(sr.Y) | c.orient(sr.Z)
    x, y, z = P[:, 0] / 2, P[:, 1] / 2, P[:, 2] / 2
    p = P / 2
    q = np.abs(p) - 0.75
    cube = np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)
    body = np.maximum(np.linalg.norm(p, axis=1) - 1, cube)
    holes = np.minimum(np.minimum(np.hypot(y, z), np.hypot(x, z)), np.hypot(x, y)) - 0.5
    np.testing.assert_allclose(f.eval(p), np.maximum(body, -holes), atol=1e-5)
