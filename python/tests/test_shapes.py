"""Shapes: constructors, operators, transforms, and `eval`/`gradient` on numpy
arrays against closed-form distances and the scalar evaluator."""

from __future__ import annotations

import numpy as np
import pytest

import sdfray as sr
from sdfray import _native

RNG = np.random.default_rng(7)
POINTS = RNG.uniform(-2.5, 2.5, size=(5000, 3))


def sphere_distance(p: np.ndarray, r: float) -> np.ndarray:
    return np.linalg.norm(p, axis=1) - r


def box_distance(p: np.ndarray, size: np.ndarray) -> np.ndarray:
    q = np.abs(p) - size / 2
    return np.linalg.norm(np.maximum(q, 0), axis=1) + np.minimum(q.max(axis=1), 0)


def test_sphere_and_box_match_closed_forms() -> None:
    np.testing.assert_allclose(sr.sphere(1.3).eval(POINTS), sphere_distance(POINTS, 1.3), atol=2e-6)
    size = np.array([2.0, 1.0, 0.5])
    np.testing.assert_allclose(sr.box(size).eval(POINTS), box_distance(POINTS, size), atol=2e-6)
    moved = sr.box(size).translate((0.5, -1, 2))
    np.testing.assert_allclose(moved.eval(POINTS), box_distance(POINTS - [0.5, -1, 2], size), atol=2e-6)


def test_every_primitive_is_negative_at_its_centre_and_positive_far_away() -> None:
    shapes = [
        sr.sphere(1),
        sr.box((1, 2, 3)),
        sr.round_box(1, 0.2),
        sr.capsule((-1, 0, 0), (1, 0, 0), 0.3),
        sr.cylinder(0.5, 1),
        sr.cone(1, 0.5, 0.1),
        sr.ellipsoid((1, 0.5, 0.25)),
        sr.octahedron(1),
        sr.hex_prism(0.5, 1),
        sr.tri_prism(0.5, 1),
        sr.plane((0, 1, 0), 0.5),
    ]
    for s in shapes:
        inside, outside = s.eval([[0, 0, 0], [0, 50, 0]])
        assert inside < 0 < outside, s
    assert sr.torus(1, 0.25).eval([[1, 0, 0]])[0] == pytest.approx(-0.25)
    arc = sr.capped_torus(1, 0.3, 90)
    assert arc.eval([[0, 0, 1]])[0] == pytest.approx(-0.3)
    assert arc.eval([[0, 0, -1]])[0] > 0.5


def test_operators_and_named_forms_agree() -> None:
    a, b = sr.sphere(1), sr.box(1.2).translate((0.8, 0, 0))
    for op, fn in ((a | b, sr.union(a, b)), (a & b, sr.intersection(a, b)), (a - b, sr.difference(a, b))):
        np.testing.assert_array_equal(op.eval(POINTS), fn.eval(POINTS))
    np.testing.assert_array_equal((a | b).eval(POINTS), np.minimum(a.eval(POINTS), b.eval(POINTS)))
    np.testing.assert_array_equal((a & b).eval(POINTS), np.maximum(a.eval(POINTS), b.eval(POINTS)))
    np.testing.assert_array_equal((a - b).eval(POINTS), np.maximum(a.eval(POINTS), -b.eval(POINTS)))
    np.testing.assert_array_equal(a.union(b, k=0.2).eval(POINTS), sr.union(a, b, k=0.2).eval(POINTS))


def test_smooth_applies_to_the_last_operator() -> None:
    a, b, c = sr.sphere(1), sr.sphere(1).translate((1.5, 0, 0)), sr.sphere(0.5).translate((0, 1.5, 0))
    for smoothed, named in (
        ((a | b).smooth(0.3), sr.union(a, b, k=0.3)),
        ((a & b).smooth(0.3), sr.intersection(a, b, k=0.3)),
        ((a - b).smooth(0.3), sr.difference(a, b, k=0.3)),
        ((a | b | c).smooth(0.3), sr.union(a, b, c, k=0.3)),
        ((a - b).smooth(0.1), a.difference(b, k=0.1)),
    ):
        np.testing.assert_array_equal(smoothed.eval(POINTS), named.eval(POINTS))
    # A smooth union lies below the sharp one, by at most k/4 for the polynomial min.
    sharp, smooth = (a | b).eval(POINTS), (a | b).smooth(0.4).eval(POINTS)
    assert np.all(smooth <= sharp + 1e-6) and np.all(sharp - smooth <= 0.1 + 1e-6)
    with pytest.raises(sr.ShapeError, match="smooth"):
        a.translate((1, 0, 0)).smooth(0.1)


def test_transforms() -> None:
    s = sr.box((2, 0.5, 0.5))
    p = np.array([[0.0, 1.0, 0.0], [0, 0, 1.0]])
    np.testing.assert_allclose(s.rotate_z(90).eval(p)[0], 0.0, atol=1e-6)
    np.testing.assert_allclose(s.rotate_y(90).eval(p)[1], 0.0, atol=1e-6)
    np.testing.assert_allclose(s.rotate(90, (0, 0, 1)).eval(p), s.rotate_z(90).eval(p), atol=1e-6)
    np.testing.assert_allclose(s.rotate((0, 0, 90)).eval(p), s.rotate_z(90).eval(p), atol=1e-6)
    np.testing.assert_allclose(s.rotate(90, np.array([0, 0, 2.0])).eval(p), s.rotate_z(90).eval(p), atol=1e-6)
    chained = sr.cylinder(0.3, 3).translate((1, 0, 0)).rotate(45, (0, 1, 0)).rotate_x(90).scale(2)
    assert chained.node_count == 5
    assert sr.sphere(1).scale(2).eval([[0, 3, 0]]).tolist() == [1.0]
    assert sr.sphere(1).scale((1, 1, 1)).exactness == "exact"
    assert sr.sphere(1).scale([2, 1, 1]).exactness == "bound"
    assert sr.sphere(0.5).translate(2 * sr.X).mirror("x").eval([[-2, 0, 0]]).tolist() == [-0.5]
    assert sr.sphere(0.5).translate((1, 1, 0)).mirror(["x", "y"]).eval([[-1, -1, 0]]).tolist() == [-0.5]
    row = sr.sphere(0.25).repeat(1.0)
    assert row.eval([[7, -3, 12]]).tolist() == [-0.25]
    limited = sr.sphere(0.25).repeat((1, 0, 0), count=(1, 0, 0))
    assert limited.eval([[1, 0, 0], [3, 0, 0]]).tolist() == [-0.25, 1.75]


def test_modifiers_and_deformations() -> None:
    s = sr.box(1)
    assert s.round(0.1).eval([[0.6, 0, 0]])[0] == pytest.approx(0.0, abs=1e-6)
    assert sr.sphere(1).onion(0.1).eval([[1, 0, 0]])[0] == pytest.approx(-0.1)
    assert sr.sphere(1).shell(0.1).eval([[1, 0, 0]])[0] == pytest.approx(-0.1)
    assert sr.sphere(1).elongate((2, 0, 0)).eval([[1.5, 0, 0]]).tolist() == [-0.5]
    for deformed in (s.twist(30), s.bend(10), s.taper(0.2)):
        assert deformed.eval([[0, 0, 0]])[0] < 0 < deformed.eval([[5, 5, 5]])[0]
        assert np.isfinite(deformed.lipschitz())
    bumpy = sr.sphere(1).displace(sr.expr("sin(10*x)"), 0.05)
    np.testing.assert_allclose(bumpy.eval(POINTS), sphere_distance(POINTS, 1) + np.clip(np.sin(10 * POINTS[:, 0]), -0.05, 0.05), atol=1e-5)
    declared = sr.sphere(1).displace("0.05*sin(10*x)", 0.05, lipschitz=0.5)
    assert declared.lipschitz() == pytest.approx(1.5)
    coloured = sr.sphere(1).color((0.8, 0.3, 0.2))
    np.testing.assert_array_equal(coloured.eval(POINTS), sr.sphere(1).eval(POINTS))


def test_properties() -> None:
    assert sr.sphere(1).exactness == "exact"
    assert sr.ellipsoid((1, 2, 3)).exactness == "bound"
    assert sr.expr("x*x + y*y + z*z - 1").exactness == "field"
    assert sr.box((2, 1, 1)).bounds == ((-1.0, -0.5, -0.5), (1.0, 0.5, 0.5))
    lo, hi = sr.plane().bounds
    assert np.isinf(lo[0]) and np.isinf(hi[0])
    assert sr.sphere(1).lipschitz() == 1.0
    assert "sphere" in repr(sr.sphere(1))


def test_eval_agrees_with_the_scalar_evaluator() -> None:
    shape = (sr.sphere(1.0) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2) - sr.cylinder(0.3, 3).rotate_x(90)
    shape = shape | sr.torus(1, 0.2).twist(20).translate((0, 1, 0)) | sr.blobs(RNG.uniform(-1, 1, (50, 3)), radius=0.5)
    points = RNG.uniform(-2, 2, (70_000, 3)).astype(np.float32)  # several parallel jobs, a partial one
    batch = shape.eval(points)
    scalar = _native._scalar_eval(shape._native, points)
    np.testing.assert_allclose(batch, scalar, rtol=1e-6, atol=1e-6)


def test_eval_accepts_float32_float64_and_both_orders_without_changing_results() -> None:
    shape = sr.torus(1, 0.3).rotate_x(30)
    p64 = RNG.uniform(-2, 2, (20_001, 3))
    p32 = p64.astype(np.float32)
    reference = shape.eval(p32)
    assert reference.dtype == np.float32 and reference.shape == (20_001,)
    np.testing.assert_array_equal(shape.eval(np.asfortranarray(p32)), reference)
    np.testing.assert_array_equal(shape.eval(p32.astype(np.float64)), reference)
    np.testing.assert_array_equal(shape.eval(np.asfortranarray(p32.astype(np.float64))), reference)
    np.testing.assert_array_equal(shape(p32), reference)
    np.testing.assert_array_equal(shape.eval(p32.tolist()), reference)
    assert shape.eval(np.zeros((0, 3), np.float32)).shape == (0,)
    out = np.full(len(p32), np.nan, np.float32)
    assert shape.eval(p32, out=out) is out
    np.testing.assert_array_equal(out, reference)
    with pytest.raises(sr.InvalidParameterError, match="out must be"):
        shape.eval(p32, out=np.empty(len(p32), np.float64))
    with pytest.raises(sr.InvalidParameterError, match="out must be"):
        shape.eval(p32, out=np.empty(3, np.float32))
    # Read in place: the caller's array is not copied or changed.
    before = p32.copy()
    shape.eval(p32)
    np.testing.assert_array_equal(p32, before)


def test_gradient_of_a_sphere_is_the_unit_radial_vector() -> None:
    p = POINTS[np.linalg.norm(POINTS, axis=1) > 0.1]
    g = sr.sphere(1).gradient(p)
    assert g.dtype == np.float32 and g.shape == p.shape
    np.testing.assert_allclose(g, p / np.linalg.norm(p, axis=1, keepdims=True), atol=1e-5)
    np.testing.assert_array_equal(sr.sphere(1).gradient(np.asfortranarray(p)), g)


def test_blobs_arguments() -> None:
    pts = RNG.uniform(-1, 1, (10, 3))
    per_point = sr.blobs(pts, radius=np.full(10, 0.7), energy=[1.0] * 10)
    np.testing.assert_array_equal(per_point.eval(POINTS), sr.blobs(pts, radius=0.7).eval(POINTS))
    seg = sr.blobs(None, radius=0.5, threshold=0.3, segments=[[[-1, 0, 0], [1, 0, 0]]])
    assert seg.eval([[0.5, 0, 0]])[0] < 0 < seg.eval([[0.5, 2, 0]])[0]
    both = sr.blobs(pts, radius=0.6, falloff="quartic", segments=np.array([[[0, 0, 0], [0, 1, 0]]]))
    assert both.kind == "blobs"
    cauchy = sr.blobs(pts, falloff="cauchy")
    assert np.all(np.isfinite(cauchy.eval(POINTS)))
    with pytest.raises(sr.InvalidParameterError, match="falloff"):
        sr.blobs(pts, falloff="gaussian")
    with pytest.raises(sr.InvalidParameterError, match="one per skeleton"):
        sr.blobs(pts, radius=[1.0, 2.0])


def test_shapes_are_shared_not_copied() -> None:
    s = sr.sphere(1)
    u = s | s.translate((1, 0, 0)) | s.translate((2, 0, 0))
    assert u.node_count == 4  # sphere, two translations, union
    assert u.kind == "union"
