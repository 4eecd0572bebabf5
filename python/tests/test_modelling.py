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
    # A hexagon of inradius 1: 1 from the centre to the middle of each side.
    hexa = sr.hexagon(1)
    sides = np.array([[np.cos(a), np.sin(a), 0] for a in np.pi / 6 + np.arange(6) * np.pi / 3])
    np.testing.assert_allclose(hexa.eval(sides), 0, atol=1e-5)
    np.testing.assert_allclose(hexa.eval(2 * sides), 1, atol=1e-5)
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
