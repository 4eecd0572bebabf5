"""Property tests over random shape trees."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

import sdfray as sr
from sdfray import _native


def _bounded(shape: sr.Shape) -> bool:
    """Whether the shape's box is finite."""
    return bool(np.isfinite(np.asarray(shape.bounds)).all())

size = st.floats(0.2, 2.0)
offset = st.floats(-1.5, 1.5)
vec = st.tuples(offset, offset, offset)
sizes = st.tuples(size, size, size)

eases = st.sampled_from([sr.ease.linear, sr.ease.in_out_quad, sr.ease.out_back, sr.ease.in_out_elastic, sr.ease.in_bounce])

primitives = st.one_of(
    st.builds(sr.sphere, size),
    st.builds(sr.box, sizes),
    st.builds(lambda s, f: sr.round_box(s, f * min(s) / 2), sizes, st.floats(0, 1)),
    st.builds(lambda a, b: sr.torus(a + b, b), size, st.floats(0.05, 0.5)),
    st.builds(sr.capped_torus, size, st.floats(0.05, 0.3), st.floats(10, 360)),
    st.builds(sr.capsule, vec, vec, size),
    st.builds(sr.cylinder, size, size),
    st.builds(sr.cone, size, size, st.floats(0, 1)),
    st.builds(sr.ellipsoid, sizes),
    st.builds(sr.octahedron, size),
    st.builds(sr.hex_prism, size, size),
    st.builds(sr.tri_prism, size, size),
)


def extend(children: st.SearchStrategy[sr.Shape]) -> st.SearchStrategy[sr.Shape]:
    k = st.sampled_from([0.0, 0.0, 0.1, 0.3])
    return st.one_of(
        st.builds(lambda a, b, k: sr.union(a, b, k=k), children, children, k),
        st.builds(lambda a, b, k: sr.intersection(a, b, k=k), children, children, k),
        st.builds(lambda a, b, k: sr.difference(a, b, k=k), children, children, k),
        st.builds(lambda a, v: a.translate(v), children, vec),
        st.builds(lambda a, d, v: a.rotate(d, v), children, st.floats(-180, 180), sizes),
        st.builds(lambda a, e: a.rotate(e), children, st.tuples(st.floats(-90, 90), st.floats(-90, 90), st.floats(-90, 90))),
        st.builds(lambda a, s: a.scale(s), children, size),
        st.builds(lambda a, s: a.scale(s), children, sizes),
        st.builds(lambda a, r: a.round(r), children, st.floats(0, 0.3)),
        st.builds(lambda a, t: a.onion(t), children, st.floats(0.02, 0.3)),
        st.builds(lambda a, v: a.elongate(v), children, st.tuples(size, size, size)),
        st.builds(lambda a, m: a.mirror(m), children, st.sampled_from(["x", "y", "z", "xz"])),
        # Twists need finite bounds, which transitions with curves that
        # overshoot [0, 1] do not have.
        st.builds(lambda a, r: a.twist(r) if _bounded(a) else a, children, st.floats(-60, 60)),
        st.builds(lambda a, c: a.color(c), children, st.tuples(st.floats(0, 1), st.floats(0, 1), st.floats(0, 1))),
        # The fogleman/sdf vocabulary.
        st.builds(lambda a, r: a.erode(r), children, st.floats(0, 0.3)),
        st.builds(lambda a, r: a.dilate(r), children, st.floats(0, 0.3)),
        st.builds(lambda a, v: a.orient(v), children, st.sampled_from([sr.X, sr.Y, sr.Z, (1, 1, 0), (0, -1, 2)])),
        st.builds(lambda a, n, o: a.circular_array(n, o), children, st.integers(1, 6), st.floats(0, 2)),
        st.builds(
            lambda a, p, n: a.repeat((p, 0, p), count=1, padding=n), children, st.floats(0.5, 3), st.integers(0, 2)
        ),
        st.builds(lambda a, h: a.extrude(h), children, size),
        st.builds(lambda a, o: a.revolve(o), children, st.floats(0, 1.5)),
        # Bends and transitions with eased curves.
        st.builds(lambda a, p, v, e: a.bend_linear(p, (p[0] + 1.5, p[1], p[2]), v, e), children, vec, vec, eases),
        st.builds(lambda a, r, dz, e: a.bend_radial(r, r + 1, dz, e), children, st.floats(0, 1), offset, eases),
        st.builds(lambda a, b, e: a.transition_linear(b, e=e), children, children, eases),
        st.builds(lambda a, b, r, e: a.transition_radial(b, r, r + 1, e), children, children, st.floats(0, 1), eases),
    )


shapes = st.recursive(primitives, extend, max_leaves=6)
points = st.integers(0, 2**32 - 1).map(lambda seed: np.random.default_rng(seed).uniform(-3, 3, (257, 3)))


@given(shapes, points)
def test_eval_is_finite_and_matches_the_scalar_evaluator(shape: sr.Shape, p: np.ndarray) -> None:
    values = shape.eval(p)
    assert values.shape == (len(p),) and np.all(np.isfinite(values))
    np.testing.assert_allclose(values, _native._scalar_eval(shape._native, p), rtol=1e-6, atol=1e-6)
    assert shape.exactness in ("exact", "bound", "field")
    assert shape.lipschitz() > 0


@given(shapes, points)
def test_gradient_matches_finite_differences_where_smooth(shape: sr.Shape, p: np.ndarray) -> None:
    g = shape.gradient(p)
    assert np.all(np.isfinite(g))

    def central(h: float) -> np.ndarray:
        out = np.empty_like(p)
        for axis in range(3):
            e = np.zeros(3)
            e[axis] = h
            out[:, axis] = (shape.eval(p + e).astype(np.float64) - shape.eval(p - e)) / (2 * h)
        return out

    steps = [central(h) for h in (2e-2, 1e-2, 5e-3)]
    # Where three step sizes agree the field is smooth around the point.
    spread = np.max(np.abs(np.array(steps) - steps[-1]), axis=0)
    smooth = np.all(spread < 2e-3, axis=1)
    assume(smooth.any())
    # A kink just outside every stencil can still fool the smoothness test, so
    # allow a few stragglers (a wrong derivative rule fails nearly everywhere).
    wrong = np.any(np.abs(g[smooth] - steps[-1][smooth]) > 2e-2, axis=1)
    assert wrong.mean() <= 0.02, (wrong.sum(), smooth.sum())


@given(shapes)
def test_exact_and_bound_fields_respect_their_lipschitz_bound(shape: sr.Shape) -> None:
    rng = np.random.default_rng(0)
    a = rng.uniform(-3, 3, (500, 3))
    b = a + rng.normal(0, 0.05, (500, 3))
    fa, fb = shape.eval(a).astype(np.float64), shape.eval(b).astype(np.float64)
    ratio = np.abs(fa - fb) / np.linalg.norm(a - b, axis=1)
    assert np.all(ratio <= shape.lipschitz() * (1 + 1e-3) + 1e-3)
