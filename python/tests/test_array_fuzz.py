"""Generated numpy arrays of every dtype, byte order, shape, layout and
alignment, passed to every call that takes points or rays.

The rule: every ``(N, 3)`` array of numbers gives the same answer as a plain
C-ordered float copy of it; anything else raises a subclass of
``sdfray.Error`` (never another exception, a crash or a silently different
answer). NaN rows are refused, naming the first one."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
from hypothesis import given
from hypothesis import strategies as st

import sdfray as sr

SHAPE = (sr.sphere(0.8) | sr.box((0.5, 1.2, 0.4)).translate((0.6, 0, 0))).round(0.05)

DTYPES = [
    "<f4", ">f4", "<f8", ">f8", "<f2", "<i1", "<i2", "<i4", "<i8", ">i4", "<u1", "<u4", "<u8",
    "?", "<c8", "<c16", "O", "<U4", "<M8[s]",
]  # fmt: skip


@dataclass
class Case:
    array: Any
    what: str


def _values(rng: np.random.Generator, n: int, cols: int, special: str) -> npt.NDArray[np.float64]:
    v = rng.uniform(-2, 2, (n, cols))
    if n and special != "none":
        row = int(rng.integers(n))
        v[row, int(rng.integers(cols))] = {"nan": np.nan, "inf": np.inf, "big": 1e38, "tiny": 1e-40}[special]
    return v


@st.composite
def arrays(draw: st.DrawFn, unit: bool = False) -> Case:
    """An array as users pass them; with ``unit``, rows of unit length (ray
    directions) before the cast to its dtype."""
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    n = draw(st.sampled_from([0, 1, 2, 7, 64, 1000, 4099]))
    dims = draw(st.sampled_from(["n3", "n3", "n3", "n3", "3", "n4", "n31", "3n", "scalar"]))
    dtype = np.dtype(draw(st.sampled_from(DTYPES)))
    layout = draw(st.sampled_from(["C", "F", "rows::2", "rows::-1", "cols::2", "broadcast", "offset", "readonly"]))
    special = draw(st.sampled_from(["none", "none", "none", "nan", "inf", "big", "tiny"]))
    cols = {"n3": 3, "3": 3, "n4": 4, "n31": 3, "3n": n, "scalar": 1}[dims]
    v = _values(rng, max(n, 1) if dims in ("3", "scalar") else n, cols, special)
    if unit:
        with np.errstate(invalid="ignore"):
            v /= np.linalg.norm(v, axis=1, keepdims=True)
    try:
        with np.errstate(invalid="ignore", over="ignore"):
            a: Any = v.astype(dtype)
    except (TypeError, ValueError):
        a = v.astype(object)
    if layout == "F":
        a = np.asfortranarray(a)
    elif layout == "rows::2":
        a = np.repeat(a, 2, axis=0)[::2]
    elif layout == "rows::-1":
        a = a[::-1]
    elif layout == "cols::2" and a.ndim == 2:
        a = np.repeat(a, 2, axis=1)[:, ::2]
    elif layout == "broadcast" and len(a):
        a = np.broadcast_to(a[:1], a.shape)
    elif layout == "offset" and a.dtype.kind in "fiu" and a.dtype.itemsize > 1:
        buf = np.zeros(a.nbytes + 1, np.uint8)
        view = buf[1:].view(a.dtype).reshape(a.shape)
        view[...] = a
        a = view
    elif layout == "readonly":
        a = a.copy()
        a.flags.writeable = False
    if dims == "3":
        a = a[0]
    elif dims == "n31":
        a = a.reshape(n, 3, 1)
    elif dims == "3n":
        a = a.reshape(3, n) if a.size == 3 * n else a
    elif dims == "scalar":
        a = a.reshape(-1)[:1].reshape(())
    as_list = draw(st.booleans()) and a.size < 2000 and a.dtype.kind in "fiub"
    return Case(a.tolist() if as_list else a, f"{dims} {dtype} {layout} {special} list={as_list}")


def _plain(a: Any) -> npt.NDArray[Any] | None:
    """The C-ordered, aligned, native float copy a call must agree with, or
    None where no answer but an error is right: integers and float16 become
    float32 when that is exact, else float64."""
    arr = np.asarray(a)
    if arr.dtype.kind not in "fiu" or arr.ndim != 2 or arr.shape[1] != 3:
        return None
    exact32 = arr.dtype.itemsize <= 2 or arr.dtype.kind == "f" and arr.dtype.itemsize == 4
    return np.ascontiguousarray(arr, dtype=np.float32 if exact32 else np.float64)


def _agrees(call: Any, case: Case, reference: Any) -> None:
    """``call(case.array)`` equals ``reference(plain copy)`` or raises an
    ``sdfray.Error``; NaN rows are always refused."""
    plain = _plain(case.array)
    try:
        got = call(case.array)
    except sr.Error as e:
        # Every (N, 3) array of numbers is taken unless it holds NaN (the
        # first such row is named) or, as rays, infinities.
        if plain is not None:
            assert not np.isfinite(plain).all() or "unit length" in str(e), (case.what, str(e))
            if np.isnan(plain).any():
                first = int(np.flatnonzero(np.isnan(plain).any(axis=1))[0])
                assert f"[{first}]" in str(e) or f"ray {first}:" in str(e), (case.what, str(e))
        return
    except Exception as e:  # pragma: no cover - the failure being looked for
        pytest.fail(f"{case.what}: {type(e).__name__} {e}")
    assert plain is not None, f"{case.what}: accepted what is no (N, 3) array of numbers"
    assert not np.isnan(plain).any(), f"{case.what}: a NaN row was accepted"
    want = reference(plain)
    for g, w in zip(got if isinstance(got, tuple) else (got,), want if isinstance(want, tuple) else (want,)):
        np.testing.assert_array_equal(np.asarray(g), np.asarray(w), err_msg=case.what)


@given(arrays())
def test_eval_takes_any_array_or_refuses_it(case: Case) -> None:
    _agrees(SHAPE.eval, case, SHAPE.eval)


@given(arrays())
def test_gradient_takes_any_array_or_refuses_it(case: Case) -> None:
    _agrees(SHAPE.gradient, case, SHAPE.gradient)


def _hits(h: Any) -> tuple[Any, ...]:
    return (h.t, h.outcome, h.iterations, h.evals)


@given(st.booleans().flatmap(lambda o: st.tuples(arrays(unit=not o), st.just(o))))
def test_trace_takes_any_rays_or_refuses_them(drawn: tuple[Case, bool]) -> None:
    case, as_origins = drawn
    dims = np.shape(case.array)
    n = dims[0] if dims else 0
    rng = np.random.default_rng(n)
    other = rng.normal(size=(n, 3))
    other /= np.linalg.norm(other, axis=1, keepdims=True)
    if as_origins:
        other = other.astype(np.float32)

        def call(a: Any) -> Any:
            return _hits(sr.trace(SHAPE, a, other))
    else:
        other = (other * 4).astype(np.float32)

        def call(a: Any) -> Any:
            return _hits(sr.trace(SHAPE, other, a))

    _agrees(call, case, call)


@given(arrays())
def test_eval_into_any_out_or_refuses_it(case: Case) -> None:
    points = np.zeros((7, 3), np.float32)
    want = SHAPE.eval(points)
    out = case.array
    try:
        got = SHAPE.eval(points, out=out)
    except sr.Error:
        return
    assert got is out, case.what
    np.testing.assert_array_equal(got, want, err_msg=case.what)
