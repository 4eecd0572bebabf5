"""numpy arrays at every entry point that takes them: float32 and float64, C
and Fortran order, misaligned (copied, same results), non-contiguous and
reversed (refused, naming the argument). No input may panic: a panic is a
``BaseException`` that ``except Exception`` does not catch."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

import sdfray as sr
from sdfray import _native

RNG = np.random.default_rng(11)
SHAPE = (sr.sphere(1.0) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2)


def misaligned(a: npt.NDArray[Any]) -> npt.NDArray[Any]:
    """A copy of ``a`` (same shape, dtype and order) one byte into a buffer."""
    order = "F" if a.flags.f_contiguous and not a.flags.c_contiguous else "C"
    raw = np.zeros(a.nbytes + 1, np.uint8)[1:]
    shape = a.shape if order == "C" else a.shape[::-1]
    out = raw.view(a.dtype).reshape(shape)
    if order == "F":
        out = out.T
    out[...] = a
    assert not out.flags.aligned
    assert out.flags.c_contiguous if order == "C" else out.flags.f_contiguous
    return out


def layouts(a: npt.NDArray[Any]) -> dict[str, npt.NDArray[Any]]:
    """``a`` in every layout that is read (in place or by a copy)."""
    out: dict[str, npt.NDArray[Any]] = {}
    for dtype in (np.float32, np.float64):
        c = np.ascontiguousarray(a, dtype=dtype)
        f = np.asfortranarray(c)
        name = np.dtype(dtype).name
        out[f"{name}-C"] = c
        out[f"{name}-F"] = f
        out[f"{name}-C-misaligned"] = misaligned(c)
        out[f"{name}-F-misaligned"] = misaligned(f)
    return out


def refused_layouts(a: npt.NDArray[Any]) -> dict[str, npt.NDArray[Any]]:
    """``a`` in layouts that are refused: every other row of a bigger array,
    reversed rows, and the misaligned versions of both."""
    out: dict[str, npt.NDArray[Any]] = {}
    for dtype in (np.float32, np.float64):
        name = np.dtype(dtype).name
        c = np.ascontiguousarray(a, dtype=dtype)
        doubled = np.repeat(c, 2, axis=0)
        out[f"{name}-strided"] = doubled[::2]
        out[f"{name}-reversed"] = c[::-1].copy()[::-1]
        out[f"{name}-strided-misaligned"] = misaligned(doubled)[::2]
        out[f"{name}-reversed-misaligned"] = misaligned(c)[::-1]
    for v in out.values():
        assert not (v.flags.c_contiguous or v.flags.f_contiguous)
    return out


POINTS = RNG.uniform(-2, 2, (301, 3))
ORIGINS = np.tile([0.0, 0.0, -4.0], (301, 1)) + RNG.uniform(-0.5, 0.5, (301, 3)) * [1, 1, 0]
DIRECTIONS = np.tile([0.0, 0.0, 1.0], (301, 1))


@pytest.mark.parametrize(("name", "points"), list(layouts(POINTS).items()))
def test_eval_and_gradient_read_every_layout(name: str, points: npt.NDArray[Any]) -> None:
    reference = SHAPE.eval(np.ascontiguousarray(POINTS, dtype=points.dtype))
    np.testing.assert_array_equal(SHAPE.eval(points), reference, err_msg=name)
    np.testing.assert_array_equal(SHAPE(points), reference, err_msg=name)
    np.testing.assert_array_equal(_native._scalar_eval(SHAPE._native, points), reference, err_msg=name)
    gradient = SHAPE.gradient(np.ascontiguousarray(POINTS, dtype=points.dtype))
    np.testing.assert_array_equal(SHAPE.gradient(points), gradient, err_msg=name)
    # Straight to the native module: the same, without the Python checks.
    np.testing.assert_array_equal(_native.eval(SHAPE._native, points), reference, err_msg=name)
    np.testing.assert_array_equal(_native.gradient(SHAPE._native, points), gradient, err_msg=name)


@pytest.mark.parametrize(("name", "origins"), list(layouts(ORIGINS).items()))
def test_trace_reads_every_layout(name: str, origins: npt.NDArray[Any]) -> None:
    directions = layouts(DIRECTIONS)[name]
    reference = sr.trace(SHAPE, ORIGINS.astype(origins.dtype), DIRECTIONS.astype(origins.dtype))
    assert np.count_nonzero(reference.hit) > 100
    for o, d in ((origins, directions), (origins, DIRECTIONS), (ORIGINS, directions)):
        hits = sr.trace(SHAPE, o, d)
        np.testing.assert_array_equal(hits.t, reference.t, err_msg=name)
        np.testing.assert_array_equal(hits.outcome, reference.outcome, err_msg=name)
    t, *_ = _native.trace(SHAPE._native, origins, directions)
    np.testing.assert_array_equal(t, reference.t, err_msg=name)


@pytest.mark.parametrize(("name", "points"), list(layouts(POINTS[:20]).items()))
def test_blobs_read_every_layout(name: str, points: npt.NDArray[Any]) -> None:
    reference = sr.blobs(POINTS[:20], radius=0.7).eval(POINTS)
    np.testing.assert_array_equal(sr.blobs(points, radius=0.7).eval(POINTS), reference, err_msg=name)
    radius = misaligned(np.full(20, 0.7, points.dtype))
    np.testing.assert_array_equal(sr.blobs(points, radius=radius).eval(POINTS), reference, err_msg=name)
    segments = np.stack([points, points], axis=1)
    np.testing.assert_array_equal(
        sr.blobs(None, radius=0.7, segments=segments).eval(POINTS), reference, err_msg=name
    )
    # The native constructor copies misaligned arrays itself.
    a = misaligned(np.ascontiguousarray(POINTS[:20], dtype=np.float32))
    r = misaligned(np.full(20, 0.7, np.float32))
    e = misaligned(np.ones(20, np.float32))
    native = _native.blobs(a, a, r, e, "cubic", 0.5)
    np.testing.assert_array_equal(sr.Shape(native).eval(POINTS), reference, err_msg=name)


@pytest.mark.parametrize(("name", "points"), list(refused_layouts(POINTS).items()))
def test_non_contiguous_arrays_are_copied_by_the_package(name: str, points: npt.NDArray[Any]) -> None:
    plain = np.ascontiguousarray(points)
    same: list[tuple[Callable[[npt.NDArray[Any]], object], str]] = [
        (lambda p: SHAPE.eval(p), "eval"),
        (lambda p: SHAPE.gradient(p), "gradient"),
        (lambda p: sr.trace(SHAPE, p, DIRECTIONS).t, "trace origins"),
        (lambda p: sr.trace(SHAPE, ORIGINS, p / np.linalg.norm(p, axis=1, keepdims=True)).t, "trace directions"),
        (lambda p: sr.blobs(p[:20], radius=0.7).eval(POINTS), "blobs"),
    ]
    for call, what in same:
        np.testing.assert_array_equal(call(points), call(plain), err_msg=f"{name}: {what}")


@pytest.mark.parametrize(("name", "points"), list(refused_layouts(POINTS).items()))
def test_non_contiguous_arrays_are_refused_by_name_natively(name: str, points: npt.NDArray[Any]) -> None:
    """The native layer reads arrays in place: it names what it cannot read."""
    calls: list[tuple[str, Callable[[], object]]] = [
        ("points", lambda: _native.eval(SHAPE._native, points)),
        ("points", lambda: _native.gradient(SHAPE._native, points)),
        ("points", lambda: _native._scalar_eval(SHAPE._native, points)),
        ("origins", lambda: _native.trace(SHAPE._native, points, DIRECTIONS)),
        ("directions", lambda: _native.trace(SHAPE._native, ORIGINS, points)),
    ]
    for what, call in calls:
        with pytest.raises(sr.InvalidParameterError, match=f"{what} must be contiguous"):
            call()


def test_out_must_be_aligned_contiguous_float32() -> None:
    n = len(POINTS)
    reference = SHAPE.eval(POINTS)
    for bad in (
        misaligned(np.zeros(n, np.float32)),
        np.zeros(2 * n, np.float32)[::2],
        np.zeros(n, np.float32)[::-1],
        np.zeros(n, np.float64),
    ):
        with pytest.raises(sr.InvalidParameterError, match="out must be"):
            SHAPE.eval(POINTS, out=bad)
        if bad.dtype == np.float32:
            with pytest.raises(sr.InvalidParameterError, match="out must be"):
                _native.eval(SHAPE._native, POINTS, bad)
    out = np.empty(n, np.float32)
    assert SHAPE.eval(misaligned(POINTS), out=out) is out
    np.testing.assert_array_equal(out, reference.astype(np.float32))


def test_image_arrays_in_any_layout_are_written(tmp_path: Path) -> None:
    img = sr.render(sr.sphere(1), sr.Camera(), 12, 10)
    depth = img.depth.copy()
    steps = img.evals.copy()
    for variant in ("misaligned", "reversed", "fortran"):
        if variant == "misaligned":
            img.depth, img.evals = misaligned(depth), misaligned(steps)
        elif variant == "reversed":
            img.depth, img.evals = depth[::-1, ::-1].copy()[::-1, ::-1], steps[::-1].copy()[::-1]
        else:
            img.depth, img.evals = np.asfortranarray(depth), np.asfortranarray(steps)
        img.save_depth(tmp_path / f"{variant}.npy")
        np.testing.assert_array_equal(np.load(tmp_path / f"{variant}.npy"), depth)
        img.save_steps_map(tmp_path / f"{variant}.png")
        assert (tmp_path / f"{variant}.png").stat().st_size > 0
    # The native writers copy misaligned arrays themselves.
    _native.write_depth(str(tmp_path / "native.npy"), misaligned(depth))
    np.testing.assert_array_equal(np.load(tmp_path / "native.npy"), depth)
    _native.write_steps_map(str(tmp_path / "native.png"), misaligned(steps), "evals", "viridis")
    assert (tmp_path / "native.png").stat().st_size > 0
    with pytest.raises(sr.InvalidParameterError, match="depth must be"):
        _native.write_depth(str(tmp_path / "strided.npy"), depth[:, ::2])
    with pytest.raises(sr.InvalidParameterError, match="counts must be"):
        _native.write_steps_map(str(tmp_path / "strided.png"), steps[:, ::2], "evals", "viridis")
