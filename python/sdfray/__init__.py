"""sdfray: signed distance fields and implicit surfaces, rendered by ray sampling.

Shapes are built from primitives, operators and transforms, evaluated on numpy
arrays, traced and rendered by every tracer of the Rust core::

    >>> import sdfray as sr
    >>> shape = (sr.sphere(1.0) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2)
    >>> shape = shape - sr.cylinder(0.3, 3).rotate_x(90)
    >>> shape.exactness
    'bound'
    >>> cam = sr.Camera(position=(0, 1, -4), look_at=(0, 0, 0), fov=45)
    >>> img = sr.render(shape, cam, width=64, height=48, method="segment")
    >>> img.depth.shape, img.rgb.dtype
    ((48, 64), dtype('uint8'))

Conventions: ``f < 0`` inside; right-handed, y up; sizes are full extents;
angles are degrees; ``depth`` is the ray parameter t (``inf`` on a miss).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from typing import Any, Union

import numpy as np
import numpy.typing as npt

from . import _native
from ._errors import (
    Error,
    InvalidParameterError,
    ParseError,
    SceneError,
    SceneParseError,
    SdfIOError,
    ShapeError,
)

__version__: str = _native.__version__

__all__ = [
    "EXHAUSTED",
    "HIT",
    "METHODS",
    "MISS",
    "NORMALS",
    "ORIGIN",
    "REFINERS",
    "X",
    "Y",
    "Z",
    "Camera",
    "Error",
    "Grid",
    "Hits",
    "Image",
    "InvalidParameterError",
    "ParseError",
    "Scene",
    "SceneError",
    "SceneParseError",
    "SdfIOError",
    "Shape",
    "ShapeError",
    "bake",
    "blobs",
    "box",
    "capped_torus",
    "capsule",
    "cone",
    "cylinder",
    "difference",
    "ellipsoid",
    "expr",
    "hex_prism",
    "intersection",
    "load",
    "load_grid",
    "load_vm",
    "octahedron",
    "plane",
    "render",
    "round_box",
    "sphere",
    "torus",
    "trace",
    "tri_prism",
    "union",
]

#: Outcome of a ray that met the surface.
HIT: int = _native.HIT
#: Outcome of a ray that left ``[t_min, t_max]`` or the shape's bounds.
MISS: int = _native.MISS
#: Outcome of a ray that used up ``max_steps``.
EXHAUSTED: int = _native.EXHAUSTED

#: The tracer names ``render`` and ``trace`` accept as ``method``.
METHODS: tuple[str, ...] = tuple(_native.METHODS)
#: The refiner names accepted as ``refine``.
REFINERS: tuple[str, ...] = tuple(_native.REFINERS)
#: The normal estimators accepted as ``normals``.
NORMALS: tuple[str, ...] = tuple(_native.NORMALS)


def _axis(values: tuple[float, float, float]) -> npt.NDArray[np.float64]:
    a = np.array(values, dtype=np.float64)
    a.flags.writeable = False
    return a


#: The unit vectors and the origin, for ``translate(2 * sr.X)`` and the like.
X = _axis((1.0, 0.0, 0.0))
Y = _axis((0.0, 1.0, 0.0))
Z = _axis((0.0, 0.0, 1.0))
ORIGIN = _axis((0.0, 0.0, 0.0))

Vector = Union[float, Sequence[float], npt.NDArray[Any]]
Points = Union[npt.NDArray[np.float32], npt.NDArray[np.float64], Sequence[Sequence[float]]]

# ---------------------------------------------------------------------------
# Arguments


def _float(value: Any, name: str) -> float:
    if isinstance(value, (bool, np.bool_)):
        raise TypeError(f"{name} must be a number, not {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be a number, not {value!r}") from None


def _vec3(value: Any, name: str, *, scalar: bool = True) -> tuple[float, float, float]:
    """Three floats from a scalar (when ``scalar``), a sequence or an array."""
    if isinstance(value, (int, float, np.number)) and not isinstance(value, (bool, np.bool_)):
        if not scalar:
            raise InvalidParameterError(f"{name} must be three numbers (x, y, z), not {value!r}")
        v = float(value)
        return (v, v, v)
    try:
        items = [float(c) for c in value]
    except (TypeError, ValueError):
        raise InvalidParameterError(
            f"{name} must be {'a number or ' if scalar else ''}three numbers (x, y, z), not {value!r}"
        ) from None
    if len(items) != 3:
        raise InvalidParameterError(f"{name} must have three components (x, y, z), not {len(items)}")
    return (items[0], items[1], items[2])


def _array3(value: Any, name: str) -> np.ndarray:
    """An ``(N, 3)`` float32/float64 array, checked, shared with the caller
    when it already is one (no copy)."""
    if isinstance(value, np.ndarray):
        arr = value
        if arr.dtype.kind == "f" and arr.dtype.itemsize in (4, 8) and not arr.dtype.isnative:
            raise InvalidParameterError(
                f"{name} must be in the machine's byte order (convert with {name}.astype(numpy.float32))"
            )
        if arr.dtype not in (np.float32, np.float64):
            raise InvalidParameterError(
                f"{name} must have dtype float32 or float64, not {arr.dtype} "
                f"(convert with {name}.astype(numpy.float32))"
            )
    else:
        try:
            arr = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            raise InvalidParameterError(f"{name} must be an array of shape (N, 3), not {value!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise InvalidParameterError(
            f"{name} must have shape (N, 3), not {arr.shape}"
            + (" (for one point write [[x, y, z]])" if arr.shape == (3,) else "")
        )
    if not (arr.flags.c_contiguous or arr.flags.f_contiguous):
        raise InvalidParameterError(
            f"{name} must be contiguous: pass numpy.ascontiguousarray({name})"
        )
    return arr


def _native_of(shape: Any, name: str = "shape") -> _native.NativeShape:
    if isinstance(shape, Shape):
        return shape._native
    if isinstance(shape, str):
        return _native.expr(shape)
    raise TypeError(f"{name} must be an sdfray.Shape (or an expression string), not {type(shape).__name__}")


# ---------------------------------------------------------------------------
# Shapes


class Shape:
    """An immutable signed distance field (or general implicit field).

    Shapes combine with operators (``a | b`` union, ``a & b`` intersection,
    ``a - b`` difference) and chain transforms; every call returns a new shape
    and shares the old one. ``f < 0`` inside, ``f > 0`` outside.

    >>> import sdfray as sr
    >>> s = sr.sphere(1).translate((2, 0, 0))
    >>> s.eval([[2, 0, 0], [4, 0, 0]]).tolist()
    [-1.0, 1.0]
    """

    __slots__ = ("_native", "_op")

    def __init__(self, native: _native.NativeShape, op: tuple[str, tuple[Shape, ...]] | None = None) -> None:
        self._native = native
        self._op = op

    # ---- operators ----
    def __or__(self, other: Shape) -> Shape:
        if not isinstance(other, Shape):
            return NotImplemented
        return union(self, other)

    def __and__(self, other: Shape) -> Shape:
        if not isinstance(other, Shape):
            return NotImplemented
        return intersection(self, other)

    def __sub__(self, other: Shape) -> Shape:
        if not isinstance(other, Shape):
            return NotImplemented
        return difference(self, other)

    def union(self, *others: Shape, k: float = 0.0) -> Shape:
        """Union with ``others``, smooth with radius ``k`` when ``k > 0``.

        >>> import sdfray as sr
        >>> s = sr.sphere(1).union(sr.sphere(1).translate((1.5, 0, 0)), k=0.25)
        >>> round(float(s.eval([[0.75, 0.9, 0]])[0]), 4) < 0.2
        True
        """
        return union(self, *others, k=k)

    def intersection(self, other: Shape, k: float = 0.0) -> Shape:
        """Intersection with ``other``, smooth with radius ``k`` when ``k > 0``.

        >>> import sdfray as sr
        >>> lens = sr.sphere(1).translate((0.5, 0, 0)).intersection(sr.sphere(1).translate((-0.5, 0, 0)))
        >>> lens.eval([[0, 0, 0]]).tolist()
        [-0.5]
        """
        return intersection(self, other, k=k)

    def difference(self, other: Shape, k: float = 0.0) -> Shape:
        """This shape minus ``other``, smooth with radius ``k`` when ``k > 0``.

        >>> import sdfray as sr
        >>> hollow = sr.sphere(1).difference(sr.sphere(0.5))
        >>> hollow.eval([[0, 0, 0]]).tolist()
        [0.5]
        """
        return difference(self, other, k=k)

    def smooth(self, k: float) -> Shape:
        """The last union, intersection or difference made smooth with radius ``k``.

        ``(a | b).smooth(0.2)`` is ``union(a, b, k=0.2)``; unions made with ``|``
        are flattened, so ``(a | b | c).smooth(k)`` blends all three.

        >>> import sdfray as sr
        >>> a, b = sr.sphere(1), sr.sphere(1).translate((1.5, 0, 0))
        >>> sharp, smooth = a | b, (a | b).smooth(0.5)
        >>> bool(smooth.eval([[0.75, 0.8, 0]])[0] < sharp.eval([[0.75, 0.8, 0]])[0])
        True
        """
        if self._op is None:
            raise ShapeError(
                f"smooth() applies to a union, intersection or difference, not to a {self.kind} "
                "(write (a | b).smooth(k), or union(a, b, k=k))"
            )
        kind, operands = self._op
        if kind == "union":
            return union(*operands, k=k)
        if kind == "intersection":
            return intersection(operands[0], operands[1], k=k)
        return difference(operands[0], operands[1], k=k)

    # ---- modifiers ----
    def round(self, radius: float) -> Shape:
        """Rounds edges by ``radius`` (the shape grows by ``radius``).

        >>> import sdfray as sr
        >>> sr.box(1).round(0.1).eval([[1.6, 0, 0]]).tolist()
        [1.0]
        """
        return Shape(self._native.round(_float(radius, "radius")))

    def onion(self, thickness: float) -> Shape:
        """A shell of ``thickness`` around the surface (``|f| − thickness``).

        >>> import sdfray as sr
        >>> sr.sphere(1).onion(0.1).eval([[0, 0, 0]]).tolist()
        [0.8999999761581421]
        """
        return Shape(self._native.onion(_float(thickness, "thickness")))

    shell = onion

    def elongate(self, amount: Vector) -> Shape:
        """Stretches the shape by ``amount`` (full extents added per axis).

        >>> import sdfray as sr
        >>> sr.sphere(1).elongate((2, 0, 0)).eval([[2, 0, 0]]).tolist()
        [0.0]
        """
        return Shape(self._native.elongate(_vec3(amount, "amount")))

    # ---- transforms ----
    def translate(self, offset: Vector) -> Shape:
        """Moves the shape by ``offset``.

        >>> import sdfray as sr
        >>> sr.sphere(1).translate((0, 2, 0)).eval([[0, 2, 0]]).tolist()
        [-1.0]
        """
        return Shape(self._native.translate(_vec3(offset, "offset", scalar=False)))

    def rotate(self, angle: float | Vector, axis: Vector | None = None) -> Shape:
        """Rotates by ``angle`` degrees about ``axis`` (default z); with three
        angles and no axis, by Euler angles in degrees applied x, then y, then z.

        >>> import sdfray as sr
        >>> bar = sr.box((2, 0.2, 0.2)).rotate(90, (0, 0, 1))
        >>> print(f"{bar.eval([[0, 3, 0]])[0]:.4f}")
        2.0000
        >>> print(f"{sr.box((2, 0.2, 0.2)).rotate((0, 0, 90)).eval([[0, 3, 0]])[0]:.4f}")
        2.0000
        """
        if axis is None and not isinstance(angle, (int, float, np.number)):
            return Shape(self._native.rotate_euler(_vec3(angle, "angles", scalar=False)))
        axis3 = (0.0, 0.0, 1.0) if axis is None else _vec3(axis, "axis", scalar=False)
        return Shape(self._native.rotate(axis3, _float(angle, "angle")))

    def rotate_x(self, degrees: float) -> Shape:
        """Rotates about the x axis.

        >>> import sdfray as sr
        >>> print(f"{sr.cylinder(0.3, 3).rotate_x(90).eval([[0, 0, 2.5]])[0]:.4f}")
        1.0000
        """
        return self.rotate(degrees, (1.0, 0.0, 0.0))

    def rotate_y(self, degrees: float) -> Shape:
        """Rotates about the y axis.

        >>> import sdfray as sr
        >>> print(f"{sr.box((2, 0.2, 0.2)).rotate_y(90).eval([[0, 0, 3]])[0]:.4f}")
        2.0000
        """
        return self.rotate(degrees, (0.0, 1.0, 0.0))

    def rotate_z(self, degrees: float) -> Shape:
        """Rotates about the z axis.

        >>> import sdfray as sr
        >>> print(f"{sr.box((2, 0.2, 0.2)).rotate_z(90).eval([[0, 3, 0]])[0]:.4f}")
        2.0000
        """
        return self.rotate(degrees, (0.0, 0.0, 1.0))

    def scale(self, factor: Vector) -> Shape:
        """Scales by ``factor``: one number keeps an exact distance, three
        numbers give a bound (the Lipschitz bound is adjusted).

        >>> import sdfray as sr
        >>> sr.sphere(1).scale(2).eval([[0, 0, 0]]).tolist()
        [-2.0]
        >>> sr.sphere(1).scale((2, 1, 1)).exactness
        'bound'
        """
        return Shape(self._native.scale(_vec3(factor, "factor")))

    def mirror(self, axes: str | Iterable[str] = "x") -> Shape:
        """Mirrors across the planes of ``axes`` (``"x"``, ``"xz"``, ...): the
        positive side is reflected onto the negative one.

        >>> import sdfray as sr
        >>> pair = sr.sphere(0.5).translate((1, 0, 0)).mirror("x")
        >>> pair.eval([[-1, 0, 0]]).tolist()
        [-0.5]
        """
        letters = "".join(axes) if not isinstance(axes, str) else axes
        bad = set(letters) - set("xyz")
        if bad or not letters:
            raise InvalidParameterError(f"mirror axes must be letters from 'xyz', not {axes!r}")
        return Shape(self._native.mirror("x" in letters, "y" in letters, "z" in letters))

    def repeat(self, period: Vector, count: int | Sequence[int] | None = None) -> Shape:
        """Repeats the shape every ``period`` (0 leaves an axis alone), forever
        or ``count`` copies on each side of the original.

        >>> import sdfray as sr
        >>> row = sr.sphere(0.25).repeat((1, 0, 0), count=2)
        >>> row.eval([[2, 0, 0], [3, 0, 0]]).tolist()
        [-0.25, 0.75]
        """
        counts: tuple[int, int, int] | None = None
        if count is not None:
            raw = [count] * 3 if isinstance(count, (int, np.integer)) else list(count)
            if len(raw) != 3 or any(int(c) != c or c < 0 for c in raw):
                raise InvalidParameterError(f"repeat count must be a whole number ≥ 0 or three of them, not {count!r}")
            counts = (int(raw[0]), int(raw[1]), int(raw[2]))
        return Shape(self._native.repeat(_vec3(period, "period"), counts))

    # ---- deformations ----
    def twist(self, rate: float) -> Shape:
        """Twists about the y axis by ``rate`` degrees per unit of y.

        >>> import sdfray as sr
        >>> twisted = sr.box((1, 2, 0.2)).twist(45)
        >>> twisted.exactness, twisted.lipschitz() > 1
        ('field', True)
        """
        return Shape(self._native.twist(_float(rate, "rate")))

    def bend(self, rate: float) -> Shape:
        """Bends the xy plane: rotation about z by ``rate`` degrees per unit of x.

        >>> import sdfray as sr
        >>> sr.box((2, 0.2, 0.2)).bend(20).lipschitz() >= 1
        True
        """
        return Shape(self._native.bend(_float(rate, "rate")))

    def taper(self, rate: float) -> Shape:
        """Scales the xz cross-section by ``1 + rate·y``.

        >>> import sdfray as sr
        >>> sr.cylinder(0.5, 1).taper(-0.5).eval([[0, 0, 0]]).tolist()
        [-0.5]
        """
        return Shape(self._native.taper(_float(rate, "rate")))

    def displace(self, by: Shape | str, amplitude: float, lipschitz: float | None = None) -> Shape:
        """Adds ``clamp(by, −amplitude, amplitude)``; ``by`` is a shape or an
        expression string; ``lipschitz`` declares its Lipschitz bound when its
        own is unknown or too loose.

        >>> import sdfray as sr
        >>> bumpy = sr.sphere(1).displace("0.05*sin(20*x)", 0.05)
        >>> bumpy.exactness, bumpy.lipschitz()
        ('field', 2.0)
        """
        lip = None if lipschitz is None else _float(lipschitz, "lipschitz")
        return Shape(self._native.displace(_native_of(by, "by"), _float(amplitude, "amplitude"), lip))

    def color(self, rgb: Vector) -> Shape:
        """Paints the shape with a diffuse colour (linear RGB in [0, 1]).

        >>> import sdfray as sr
        >>> sr.sphere(1).color((0.8, 0.3, 0.2)).kind
        'color'
        """
        return Shape(self._native.color(_vec3(rgb, "rgb")))

    # ---- evaluation ----
    def eval(self, points: Points, out: npt.NDArray[np.float32] | None = None) -> npt.NDArray[np.float32]:
        """The field at each row of ``points`` (``(N, 3)``, float32 or float64):
        an ``(N,)`` float32 array, written into ``out`` when given (C-contiguous
        float32 of length N; saves allocating a result per call). Runs in
        parallel without the GIL; ``points`` is read in place (Fortran-ordered
        float32 is not even split into x, y, z).

        >>> import numpy as np, sdfray as sr
        >>> sr.sphere(1).eval(np.array([[0, 0, 0], [0, 3, 0]], dtype=np.float32)).tolist()
        [-1.0, 2.0]
        >>> buf = np.empty(2, np.float32)
        >>> sr.sphere(2).eval([[0, 0, 0], [0, 3, 0]], out=buf) is buf, buf.tolist()
        (True, [-2.0, 1.0])
        """
        arr = _array3(points, "points")
        if out is not None:
            if not (
                isinstance(out, np.ndarray)
                and out.dtype == np.float32
                and out.shape == (arr.shape[0],)
                and out.flags.c_contiguous
                and out.flags.writeable
            ):
                raise InvalidParameterError(
                    f"out must be a writable, contiguous float32 array of shape ({arr.shape[0]},)"
                )
        return _native.eval(self._native, arr, out)

    __call__ = eval

    def gradient(self, points: Points) -> npt.NDArray[np.float32]:
        """The exact gradient (forward-mode automatic differentiation) at each
        row of ``points``: an ``(N, 3)`` float32 array.

        >>> import sdfray as sr
        >>> sr.sphere(1).gradient([[0, 2, 0]]).tolist()
        [[0.0, 1.0, 0.0]]
        """
        return _native.gradient(self._native, _array3(points, "points"))

    def lipschitz(self) -> float:
        """A global Lipschitz bound of the field (``inf`` when unknown).

        >>> import sdfray as sr
        >>> sr.sphere(1).lipschitz(), sr.expr("x*x").lipschitz()
        (1.0, inf)
        """
        return self._native.lipschitz()

    @property
    def exactness(self) -> str:
        """``"exact"`` (Euclidean distance), ``"bound"`` (a lower bound of it)
        or ``"field"`` (right sign and zero set only).

        >>> import sdfray as sr
        >>> sr.sphere(1).exactness, sr.ellipsoid((1, 2, 3)).exactness, sr.expr("x*x + y*y + z*z - 1").exactness
        ('exact', 'bound', 'field')
        """
        return self._native.exactness

    @property
    def bounds(self) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The bounding box ``((min x, y, z), (max x, y, z))``; infinite
        components for unbounded shapes.

        >>> import sdfray as sr
        >>> sr.box((2, 1, 1)).translate((1, 0, 0)).bounds
        ((0.0, -0.5, -0.5), (2.0, 0.5, 0.5))
        """
        lo, hi = self._native.bounds
        return (tuple(lo), tuple(hi))  # type: ignore[return-value]

    @property
    def kind(self) -> str:
        """The root node's kind (``"sphere"``, ``"union"``, ...).

        >>> import sdfray as sr
        >>> (sr.sphere(1) | sr.box(1)).kind
        'union'
        """
        return self._native.kind

    @property
    def node_count(self) -> int:
        """Distinct nodes of the graph (shared parts counted once).

        >>> import sdfray as sr
        >>> s = sr.sphere(1)
        >>> (s | s.translate((1, 0, 0))).node_count
        3
        """
        return self._native.node_count

    def __repr__(self) -> str:
        return (
            f"<sdfray.Shape {self.kind}: {self.node_count} nodes, {self.exactness}, "
            f"lipschitz {self.lipschitz():g}>"
        )


def union(*shapes: Shape, k: float = 0.0) -> Shape:
    """The union of ``shapes``, smooth with radius ``k`` when ``k > 0``
    (polynomial smooth minimum). ``a | b`` is ``union(a, b)``.

    >>> import sdfray as sr
    >>> s = sr.union(sr.sphere(1), sr.sphere(1).translate((3, 0, 0)), sr.box(0.5), k=0.1)
    >>> s.kind, s.node_count
    ('union', 5)
    """
    if not shapes:
        raise ShapeError("union needs at least one shape")
    children: list[Shape] = []
    for s in shapes:
        if not isinstance(s, Shape):
            raise TypeError(f"union takes sdfray.Shape arguments, not {type(s).__name__}")
        if k == 0 and s._op is not None and s._op[0] == "union" and s._native.kind == "union":
            children.extend(s._op[1])  # a sharp union of sharp unions is one union
        else:
            children.append(s)
    if len(children) == 1:
        return children[0]
    native = children[0]._native.union([c._native for c in children[1:]], _float(k, "k"))
    return Shape(native, None if k else ("union", tuple(children)))


def intersection(*shapes: Shape, k: float = 0.0) -> Shape:
    """The intersection of ``shapes`` (folded left), smooth with radius ``k``.
    ``a & b`` is ``intersection(a, b)``.

    >>> import sdfray as sr
    >>> sr.intersection(sr.box(2), sr.sphere(1.2)).eval([[0, 0, 0]]).tolist()
    [-1.0]
    """
    return _fold("intersection", shapes, k)


def difference(*shapes: Shape, k: float = 0.0) -> Shape:
    """The first shape minus each of the others (folded left), smooth with
    radius ``k``. ``a - b`` is ``difference(a, b)``.

    >>> import sdfray as sr
    >>> ring = sr.difference(sr.cylinder(1, 0.2), sr.cylinder(0.8, 1))
    >>> round(float(ring.eval([[0.9, 0, 0]])[0]), 5)
    -0.1
    """
    return _fold("difference", shapes, k)


def _fold(kind: str, shapes: Sequence[Shape], k: float) -> Shape:
    if len(shapes) < 2:
        raise ShapeError(f"{kind} needs at least two shapes")
    for s in shapes:
        if not isinstance(s, Shape):
            raise TypeError(f"{kind} takes sdfray.Shape arguments, not {type(s).__name__}")
    kk = _float(k, "k")
    acc = shapes[0]
    for s in shapes[1:]:
        op = getattr(acc._native, kind)
        acc = Shape(op(s._native, kk), (kind, (acc, s)))
    return acc


# ---- primitives ----


def sphere(radius: float = 1.0) -> Shape:
    """A sphere of ``radius`` at the origin (exact).

    >>> import sdfray as sr
    >>> sr.sphere(2).eval([[3, 0, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.sphere(_float(radius, "radius")))


def box(size: Vector = 1.0) -> Shape:
    """A box of full extents ``size`` (one number: a cube), exact.

    >>> import sdfray as sr
    >>> sr.box((2, 1, 1)).eval([[2, 0, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.box(_vec3(size, "size")))


def round_box(size: Vector, radius: float) -> Shape:
    """A box of full extents ``size`` with edges rounded by ``radius`` (exact).

    >>> import sdfray as sr
    >>> sr.round_box(1, 0.1).eval([[1, 0, 0]]).tolist()
    [0.5]
    """
    return Shape(_native.round_box(_vec3(size, "size"), _float(radius, "radius")))


def torus(major: float, minor: float) -> Shape:
    """A ring of radius ``major`` in the xz plane around y, tube radius ``minor``.

    >>> import sdfray as sr
    >>> sr.torus(1, 0.25).eval([[1, 0, 0]]).tolist()
    [-0.25]
    """
    return Shape(_native.torus(_float(major, "major"), _float(minor, "minor")))


def capped_torus(major: float, minor: float, angle: float) -> Shape:
    """An arc of a torus of ``angle`` degrees (full opening), centred on +z.

    >>> import sdfray as sr
    >>> sr.capped_torus(1, 0.2, 90).eval([[0, 0, 1]]).tolist()
    [-0.20000000298023224]
    """
    return Shape(_native.capped_torus(_float(major, "major"), _float(minor, "minor"), _float(angle, "angle")))


def capsule(a: Vector, b: Vector, radius: float) -> Shape:
    """The points within ``radius`` of the segment from ``a`` to ``b``.

    >>> import sdfray as sr
    >>> sr.capsule((0, 0, 0), (2, 0, 0), 0.5).eval([[1, 1, 0]]).tolist()
    [0.5]
    """
    return Shape(_native.capsule(_vec3(a, "a", scalar=False), _vec3(b, "b", scalar=False), _float(radius, "radius")))


def cylinder(radius: float, height: float) -> Shape:
    """A capped cylinder along y of ``radius`` and full ``height``.

    >>> import sdfray as sr
    >>> sr.cylinder(0.5, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.cylinder(_float(radius, "radius"), _float(height, "height")))


def cone(height: float, bottom: float, top: float = 0.0) -> Shape:
    """A capped cone along y: radius ``bottom`` at ``y = −height/2``, ``top`` at ``+height/2``.

    >>> import sdfray as sr
    >>> sr.cone(2, 1).eval([[0, -2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.cone(_float(height, "height"), _float(bottom, "bottom"), _float(top, "top")))


def plane(normal: Vector = (0.0, 1.0, 0.0), offset: float = 0.0) -> Shape:
    """The half-space ``n·p − offset ≤ 0`` (``normal`` is normalized).

    >>> import sdfray as sr
    >>> sr.plane((0, 2, 0), 1).eval([[5, 3, 5]]).tolist()
    [2.0]
    """
    return Shape(_native.plane(_vec3(normal, "normal", scalar=False), _float(offset, "offset")))


def ellipsoid(radii: Vector) -> Shape:
    """An ellipsoid with semi-axes ``radii`` (a distance bound, not exact).

    >>> import sdfray as sr
    >>> sr.ellipsoid((2, 1, 1)).eval([[2, 0, 0]]).tolist()
    [0.0]
    """
    return Shape(_native.ellipsoid(_vec3(radii, "radii")))


def octahedron(size: float = 1.0) -> Shape:
    """A regular octahedron with vertices at distance ``size`` from the centre.

    >>> import sdfray as sr
    >>> round(float(sr.octahedron(1).eval([[1, 0, 0]])[0]), 6)
    0.0
    """
    return Shape(_native.octahedron(_float(size, "size")))


def hex_prism(radius: float, height: float) -> Shape:
    """A hexagonal prism along y: inradius ``radius`` in xz, full ``height``.

    >>> import sdfray as sr
    >>> sr.hex_prism(1, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.hex_prism(_float(radius, "radius"), _float(height, "height")))


def tri_prism(radius: float, height: float) -> Shape:
    """A triangular prism along y: equilateral triangle of inradius ``radius`` in xz.

    >>> import sdfray as sr
    >>> sr.tri_prism(1, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.tri_prism(_float(radius, "radius"), _float(height, "height")))


def expr(text: str) -> Shape:
    """An implicit surface from a formula in ``x``, ``y``, ``z``: ``+ - * / ^ %``,
    comparisons, ``pi`` and the functions ``min max abs sqrt square exp ln sin
    cos tan asin acos atan atan2 pow mod floor``. Errors raise
    :class:`ParseError` with the column.

    >>> import sdfray as sr
    >>> s = sr.expr("sqrt(x*x + y*y + z*z) - 1")
    >>> s.eval([[0, 0, 2]]).tolist()
    [1.0]
    """
    if not isinstance(text, str):
        raise TypeError(f"expr takes a string, not {type(text).__name__}")
    return Shape(_native.expr(text))


def load_vm(path: str | os.PathLike[str]) -> Shape:
    """A shape from Matt Keeter's ``.vm`` text format (one clause a line:
    ``_id opcode args``, ``#`` comments), as used by the Fidget/MPR models.

    >>> import sdfray as sr, tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "sphere.vm")
    ...     _ = open(p, "w").write("_0 var-x\\n_1 square _0\\n_2 var-y\\n_3 square _2\\n"
    ...                            "_4 add _1 _3\\n_5 sqrt _4\\n_6 const 1\\n_7 sub _5 _6\\n")
    ...     sr.load_vm(p).eval([[3, 0, 0]]).tolist()
    [2.0]
    """
    return Shape(_native.load_vm(os.fspath(path)))


def blobs(
    points: Points | None,
    radius: float | Sequence[float] | npt.NDArray[Any] = 2.25,
    energy: float | Sequence[float] | npt.NDArray[Any] = 1.0,
    threshold: float = 0.5,
    falloff: str = "cubic",
    segments: npt.ArrayLike | None = None,
) -> Shape:
    """Soft objects: the surface ``Σ g_i(d_i) = threshold`` of point skeletons
    (``points``, ``(N, 3)``) and segment skeletons (``segments``, ``(M, 2, 3)``),
    as the field ``threshold − Σ g_i`` (negative inside). ``radius`` and
    ``energy`` are one number or one per skeleton (points first); ``falloff`` is
    ``"cubic"``, ``"quartic"`` (Wyvill) or ``"cauchy"``.

    >>> import sdfray as sr
    >>> b = sr.blobs([[0, 0, 0], [1, 0, 0]], radius=1.0, threshold=0.3)
    >>> bool(b.eval([[0.5, 0, 0]])[0] < 0), b.exactness
    (True, 'field')
    """
    a_parts: list[np.ndarray] = []
    b_parts: list[np.ndarray] = []
    if points is not None:
        pts = np.asarray(_array3(points, "points"), dtype=np.float32)
        a_parts.append(pts)
        b_parts.append(pts)
    if segments is not None:
        seg = np.asarray(segments, dtype=np.float32)
        if seg.ndim != 3 or seg.shape[1:] != (2, 3):
            raise InvalidParameterError(f"segments must have shape (M, 2, 3), not {seg.shape}")
        a_parts.append(seg[:, 0, :])
        b_parts.append(seg[:, 1, :])
    if not a_parts:
        raise ShapeError("blobs needs points or segments")
    a = np.ascontiguousarray(np.concatenate(a_parts), dtype=np.float32)
    b = np.ascontiguousarray(np.concatenate(b_parts), dtype=np.float32)
    n = a.shape[0]

    def per_skeleton(value: Any, name: str) -> np.ndarray:
        arr = np.asarray(value, dtype=np.float32)
        if arr.ndim == 0:
            return np.full(n, float(arr), dtype=np.float32)
        if arr.shape != (n,):
            raise InvalidParameterError(f"{name} must be one number or {n} numbers (one per skeleton), not shape {arr.shape}")
        return np.ascontiguousarray(arr)

    return Shape(
        _native.blobs(
            a, b, per_skeleton(radius, "radius"), per_skeleton(energy, "energy"), str(falloff), _float(threshold, "threshold")
        )
    )


# ---------------------------------------------------------------------------
# Cameras, tracing, rendering


class Camera:
    """A pinhole camera: ``position``, ``look_at``, ``up`` and ``fov``, the
    vertical field of view in degrees. Pixel (0, 0) is the top-left one and
    primary rays pass through pixel centres.

    >>> import sdfray as sr
    >>> cam = sr.Camera(position=(0, 0, 5), fov=30)
    >>> cam
    Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=30.0)
    """

    __slots__ = ("fov", "look_at", "position", "up")

    def __init__(
        self,
        position: Vector = (0.0, 0.0, 4.0),
        look_at: Vector = (0.0, 0.0, 0.0),
        up: Vector = (0.0, 1.0, 0.0),
        fov: float = 45.0,
    ) -> None:
        self.position = _vec3(position, "position", scalar=False)
        self.look_at = _vec3(look_at, "look_at", scalar=False)
        self.up = _vec3(up, "up", scalar=False)
        self.fov = _float(fov, "fov")

    def rays(self, width: int, height: int) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """The primary rays of a ``width × height`` image, row by row from the
        top-left pixel: ``(origins, directions)``, each ``(H·W, 3)`` float32,
        directions of unit length.

        >>> import sdfray as sr
        >>> o, d = sr.Camera(position=(0, 0, 4)).rays(3, 3)
        >>> o.shape, d[4].tolist()
        ((9, 3), [0.0, 0.0, -1.0])
        """
        return _native.camera_rays(self.position, self.look_at, self.up, self.fov, int(width), int(height))

    def _args(self) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float], float]:
        return (self.position, self.look_at, self.up, self.fov)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Camera):
            return NotImplemented
        return self._args() == other._args()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Camera(position={self.position}, look_at={self.look_at}, up={self.up}, fov={self.fov})"


class Hits:
    """What :func:`trace` found for each ray: ``(N,)`` arrays ``t`` (float32,
    ``inf`` unless the ray hit), ``iterations``, ``evals`` (field evaluations,
    wasted ones included), ``bound_evals`` (uint32) and ``outcome`` (uint8:
    :data:`HIT`, :data:`MISS`, :data:`EXHAUSTED`).

    >>> import sdfray as sr
    >>> hits = sr.trace(sr.sphere(1), [[0, 0, -3]], [[0, 0, 1]])
    >>> hits.hit.tolist(), len(hits)
    ([True], 1)
    """

    __slots__ = ("bound_evals", "evals", "iterations", "outcome", "t")

    def __init__(
        self,
        t: npt.NDArray[np.float32],
        iterations: npt.NDArray[np.uint32],
        evals: npt.NDArray[np.uint32],
        bound_evals: npt.NDArray[np.uint32],
        outcome: npt.NDArray[np.uint8],
    ) -> None:
        self.t = t
        self.iterations = iterations
        self.evals = evals
        self.bound_evals = bound_evals
        self.outcome = outcome

    @property
    def hit(self) -> npt.NDArray[np.bool_]:
        """A boolean mask of the rays that hit."""
        return self.outcome == HIT

    @property
    def stats(self) -> dict[str, Any]:
        """Counts of outcomes and the sum, mean and maximum of each per-ray count.

        >>> import sdfray as sr
        >>> sr.trace(sr.sphere(1), [[0, 0, -3]] * 2, [[0, 0, 1], [0, 1, 0]]).stats["hits"]
        1
        """
        n = len(self)
        out: dict[str, Any] = {
            "rays": n,
            "hits": int(np.count_nonzero(self.outcome == HIT)),
            "misses": int(np.count_nonzero(self.outcome == MISS)),
            "exhausted": int(np.count_nonzero(self.outcome == EXHAUSTED)),
        }
        for name in ("iterations", "evals", "bound_evals"):
            a = getattr(self, name)
            total = int(a.sum(dtype=np.uint64))
            out[name] = {"sum": total, "mean": total / max(n, 1), "max": int(a.max()) if n else 0}
        return out

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __repr__(self) -> str:
        return f"<sdfray.Hits {len(self)} rays, {int(np.count_nonzero(self.hit))} hits>"


class Image:
    """A rendered image: per-pixel numpy arrays (row-major, pixel (0, 0)
    top-left) and statistics.

    - ``rgb``: ``(H, W, 3)`` uint8, sRGB, the shaded picture
    - ``depth``: ``(H, W)`` float32, the ray parameter t of the hit, ``inf`` on a miss
    - ``normal``: ``(H, W, 3)`` float32 unit normals, zero on a miss
    - ``steps`` (tracer iterations), ``evals``, ``bound_evals``: ``(H, W)`` uint32
    - ``outcome``: ``(H, W)`` uint8 (:data:`HIT`, :data:`MISS`, :data:`EXHAUSTED`)
    - ``stats``: a dict of sums, means, maxima (``stats["evals"]["mean"]``, with
      the shortcuts ``mean_iterations``, ``mean_evals``, ``mean_bound_evals``),
      times (``time_ms``, ``trace_ms``, ``shade_ms``) and the settings used

    In Jupyter an image shows itself (``_repr_png_``).

    >>> import sdfray as sr
    >>> img = sr.render(sr.sphere(1), sr.Camera(), 32, 24)
    >>> img.width, img.height, img.normal.shape, img.steps.dtype
    (32, 24, (24, 32, 3), dtype('uint32'))
    """

    __slots__ = ("bound_evals", "depth", "evals", "normal", "outcome", "rgb", "stats", "steps")

    def __init__(self, arrays: dict[str, Any]) -> None:
        self.rgb: npt.NDArray[np.uint8] = arrays["rgb"]
        self.depth: npt.NDArray[np.float32] = arrays["depth"]
        self.normal: npt.NDArray[np.float32] = arrays["normal"]
        self.steps: npt.NDArray[np.uint32] = arrays["iterations"]
        self.evals: npt.NDArray[np.uint32] = arrays["evals"]
        self.bound_evals: npt.NDArray[np.uint32] = arrays["bound_evals"]
        self.outcome: npt.NDArray[np.uint8] = arrays["outcome"]
        self.stats: dict[str, Any] = json.loads(arrays["stats"])
        for name in ("iterations", "evals", "bound_evals"):
            self.stats[f"mean_{name}"] = self.stats[name]["mean"]

    @property
    def width(self) -> int:
        """Width in pixels."""
        return int(self.depth.shape[1])

    @property
    def height(self) -> int:
        """Height in pixels."""
        return int(self.depth.shape[0])

    @property
    def normal_map(self) -> npt.NDArray[np.uint8]:
        """The normals as colours, ``(n + 1) / 2`` per component, black on a miss.

        >>> import sdfray as sr
        >>> img = sr.render(sr.sphere(1), sr.Camera(), 8, 8)
        >>> img.normal_map[0, 0].tolist(), img.normal_map.dtype
        ([0, 0, 0], dtype('uint8'))
        """
        n = np.clip(self.normal, -1.0, 1.0)
        out = ((n + 1.0) * 0.5 * 255.0 + 0.5).astype(np.uint8)
        out[~np.any(self.normal != 0.0, axis=2)] = 0
        return out

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the shaded picture as PNG (8-bit sRGB), atomically.

        >>> import sdfray as sr, tempfile, os
        >>> img = sr.render(sr.sphere(1), sr.Camera(), 16, 16)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     img.save(os.path.join(d, "out.png"))
        ...     sorted(os.listdir(d))
        ['out.png']
        """
        _native.write_png(os.fspath(path), self.rgb)

    def save_depth(self, path: str | os.PathLike[str]) -> None:
        """Writes the depth as ``.npy`` (float32, ``(H, W)``) or ``.exr`` (channel ``Z``).

        >>> import sdfray as sr, numpy as np, tempfile, os
        >>> img = sr.render(sr.sphere(1), sr.Camera(), 8, 8)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     img.save_depth(os.path.join(d, "depth.npy"))
        ...     np.load(os.path.join(d, "depth.npy")).shape
        (8, 8)
        """
        _native.write_depth(os.fspath(path), np.ascontiguousarray(self.depth))

    def save_normal_map(self, path: str | os.PathLike[str]) -> None:
        """Writes :attr:`normal_map` as PNG.

        >>> import sdfray as sr, tempfile, os
        >>> with tempfile.TemporaryDirectory() as d:
        ...     sr.render(sr.sphere(1), sr.Camera(), 8, 8).save_normal_map(os.path.join(d, "n.png"))
        """
        _native.write_png(os.fspath(path), self.normal_map)

    def save_steps_map(
        self, path: str | os.PathLike[str], quantity: str = "evals", colormap: str = "viridis"
    ) -> None:
        """Writes a heatmap of ``quantity`` (``"iterations"``, ``"evals"`` or
        ``"bound-evals"``) in a perceptual ``colormap`` (``"viridis"`` or
        ``"turbo"``) with a labelled colour bar, as PNG.

        >>> import sdfray as sr, tempfile, os
        >>> with tempfile.TemporaryDirectory() as d:
        ...     sr.render(sr.sphere(1), sr.Camera(), 64, 64).save_steps_map(os.path.join(d, "s.png"))
        """
        counts = {"iterations": self.steps, "evals": self.evals, "bound-evals": self.bound_evals}.get(quantity)
        if counts is None:
            raise InvalidParameterError(
                f"unknown quantity {quantity!r}: expected one of iterations, evals, bound-evals"
            )
        _native.write_steps_map(os.fspath(path), np.ascontiguousarray(counts), quantity, colormap)

    def save_stats(self, path: str | os.PathLike[str]) -> None:
        """Writes :attr:`stats` as pretty JSON.

        >>> import sdfray as sr, json, tempfile, os
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = os.path.join(d, "stats.json")
        ...     sr.render(sr.sphere(1), sr.Camera(), 8, 8).save_stats(p)
        ...     json.load(open(p))["pixels"]
        64
        """
        try:
            with open(path, "w", encoding="utf-8") as f:
                json.dump(self.stats, f, indent=2)
                f.write("\n")
        except OSError as e:
            err = SdfIOError(f"{os.fspath(path)}: {e.strerror or e}")
            err.path = os.fspath(path)
            raise err from e

    def _repr_png_(self) -> bytes:
        return _native.encode_png(self.rgb)

    def __repr__(self) -> str:
        s = self.stats
        return (
            f"<sdfray.Image {self.width}x{self.height}, {s['hits']} hits, "
            f"{s['evals']['mean']:.1f} evals/ray, {s['time_ms']:.1f} ms>"
        )


def _camera_args(camera: Camera | None) -> tuple[Any, ...]:
    if camera is None:
        camera = Camera()
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be an sdfray.Camera, not {type(camera).__name__}")
    return camera._args()


def render(
    shape: Shape,
    camera: Camera | None = None,
    width: int = 512,
    height: int = 512,
    *,
    method: str = "auto-relaxed",
    cone_tile: int | None = None,
    refine: str | None = None,
    normals: str = "dual",
    eps: float = 1e-4,
    max_steps: int = 256,
    **params: Any,
) -> Image:
    """Renders ``shape`` seen by ``camera`` (default :class:`Camera`) into a
    ``width × height`` :class:`Image`, with the GIL released.

    ``method`` is one of :data:`METHODS`; ``cone_tile`` puts the cone pre-pass
    (tiles of that many pixels) in front of it; ``refine`` (one of
    :data:`REFINERS`) polishes hits; ``normals`` is one of :data:`NORMALS`.
    Other keyword parameters: ``pixel_eps``, ``t_min``, ``t_max``,
    ``lipschitz``, ``packet``, the method's own (``omega``, ``keep_omega``,
    ``force_hit`` for relaxed; ``beta`` for accelerated and auto-relaxed;
    ``kappa``, ``min_step`` for segment; ``march_step`` for march-bisect) and
    shading: ``shadows``, ``ao``, ``background`` (``"sky"`` or linear RGB),
    ``lights`` (dicts with ``direction`` or ``position``, ``color``,
    ``intensity``), ``ambient``, ``specular``.

    >>> import sdfray as sr
    >>> img = sr.render(sr.sphere(1), sr.Camera(position=(0, 0, 4)), 33, 33, method="sphere",
    ...                 cone_tile=8, refine="itp", normals="dual")
    >>> round(float(img.depth[16, 16]), 3), img.stats["settings"]["method"]
    (3.0, 'sphere')
    """
    native = _native_of(shape)
    pos, look, up, fov = _camera_args(camera)
    kwargs = dict(params)
    kwargs.update(method=method, cone_tile=cone_tile, refine=refine, normals=normals, eps=eps, max_steps=max_steps)
    return Image(_native.render(native, pos, look, up, fov, int(width), int(height), **kwargs))


def trace(
    shape: Shape,
    origins: Points,
    directions: Points,
    method: str = "relaxed",
    **params: Any,
) -> Hits:
    """Traces rays with origins and unit ``directions`` (``(N, 3)`` each,
    float32 or float64; C-ordered float32 is read in place) by ``method`` (one
    of :data:`METHODS`), with the GIL released. Parameters as for
    :func:`render` (tracer ones only): ``eps``, ``max_steps``, ``t_min``,
    ``t_max``, ``refine``, ``omega``, ``beta``, ``kappa``, ``min_step``, ...

    >>> import sdfray as sr
    >>> hits = sr.trace(sr.sphere(1), [[0, 0, -3]], [[0, 0, 1]], method="segment", kappa=1.5,
    ...                 min_step=1e-3, eps=1e-4, max_steps=512)
    >>> round(float(hits.t[0]), 3), int(hits.outcome[0]) == sr.HIT
    (2.0, True)
    """
    native = _native_of(shape)
    o = _array3(origins, "origins")
    d = _array3(directions, "directions")
    return Hits(*_native.trace(native, o, d, method=method, **params))


# ---------------------------------------------------------------------------
# Scenes


_CAMERA_KEYS = ("position", "look_at", "up", "fov")
#: The settings a scene file holds (its ``render`` entry), by the names
#: :func:`render` takes.
_RENDER_KEYS = (
    "width", "height", "method", "eps", "pixel_eps", "max_steps", "normals", "cone_tile", "refine",
    "t_min", "t_max", "omega", "beta", "kappa", "background", "shadows", "ao",
)


class Scene:
    """A shape with its camera, render settings and lights, as read from a
    scene file (:func:`load`) or made here.

    ``settings`` holds the render parameters by the names :func:`render`
    takes (``width``, ``height``, ``method``, ``eps``, ...); ``lights`` is a
    list of dicts (``direction`` or ``position``, ``color``, ``intensity``).
    Change them, then :meth:`render` or :meth:`save`.

    >>> import sdfray as sr
    >>> scene = sr.Scene(sr.sphere(1), sr.Camera(position=(0, 0, 3)), {"width": 16, "height": 8})
    >>> scene.render().rgb.shape
    (8, 16, 3)
    """

    __slots__ = ("_loaded", "camera", "file", "lights", "settings", "shape")

    def __init__(
        self,
        shape: Shape,
        camera: Camera | None = None,
        settings: dict[str, Any] | None = None,
        lights: list[dict[str, Any]] | None = None,
    ) -> None:
        self.shape = shape
        self.camera = camera if camera is not None else Camera()
        self.settings: dict[str, Any] = dict(settings or {})
        self.lights: list[dict[str, Any]] | None = lights
        self.file: str | None = None
        # (description JSON, shape, camera, settings, lights) as loaded.
        self._loaded: tuple[str, Shape, Camera, dict[str, Any], list[dict[str, Any]] | None] | None = None

    def render(self, **overrides: Any) -> Image:
        """Renders with the scene's camera, settings and lights; keyword
        arguments override settings (``width=``, ``method=``, ...).

        >>> import sdfray as sr
        >>> sr.Scene(sr.sphere(1)).render(width=8, height=8).depth.shape
        (8, 8)
        """
        params: dict[str, Any] = {**self.settings, **overrides}
        width = params.pop("width", 512)
        height = params.pop("height", 512)
        if self.lights is not None and "lights" not in params:
            params["lights"] = [dict(light) for light in self.lights]
        return render(self.shape, self.camera, width, height, **params)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the scene as JSON or TOML (by the extension), atomically: a
        temporary file renamed into place, so an error leaves no file or the
        old one. Shapes built in Python are written as their tree of nodes
        (a part shared by several parents once per use; expressions as
        formula text); a shape read by :func:`load` and not replaced keeps
        its own description (``vm`` file references included). Camera,
        settings and lights are written as they are now.

        Raises :class:`SceneError`, naming the node (``node``, ``node_path``),
        for shapes a scene file cannot hold, such as voxel grids.

        >>> import sdfray as sr, tempfile, os
        >>> shape = (sr.sphere(1) | sr.box(0.8).translate((1, 0, 0))).smooth(0.2)
        >>> scene = sr.Scene(shape, sr.Camera(position=(0, 1, -4)), {"method": "segment"})
        >>> with tempfile.TemporaryDirectory() as d:
        ...     scene.save(os.path.join(d, "a.toml"))
        ...     back = sr.load(os.path.join(d, "a.toml"))
        >>> back.settings["method"], back.camera.position, back.shape.kind
        ('segment', (0.0, 1.0, -4.0), 'union')
        >>> bool(back.shape.eval([[0.5, 0.3, 0.1]]) == shape.eval([[0.5, 0.3, 0.1]]))
        True

        A scene read from a file is written with its changes:

        >>> with tempfile.TemporaryDirectory() as d:
        ...     src = os.path.join(d, "a.toml")
        ...     _ = open(src, "w").write('[shape]\\ntype = "sphere"\\nradius = 1\\n')
        ...     scene = sr.load(src)
        ...     scene.camera = sr.Camera(position=(0, 0, 6))
        ...     scene.save(os.path.join(d, "b.json"))
        ...     sr.load(os.path.join(d, "b.json")).camera.position
        (0.0, 0.0, 6.0)
        """
        target = os.fspath(path)
        unknown = sorted(set(self.settings) - set(_RENDER_KEYS))
        if unknown:
            raise SceneError(
                f"{target}: settings {', '.join(map(repr, unknown))} cannot be written to a scene "
                f"file, which holds {', '.join(_RENDER_KEYS)}"
            )
        # What the file says now, and the values it says them for.
        desc: dict[str, Any] = {}
        shape: Shape | None = None
        camera: Camera | None = None
        settings: dict[str, Any] = {}
        lights: list[dict[str, Any]] | None = None
        if self._loaded is not None:
            text, shape, camera, settings, lights = self._loaded
            desc = json.loads(text)
        if shape is None or not self.shape._native.same(shape._native):
            desc["shape"] = json.loads(_native.describe_shape(self.shape._native, target))
        elif self.file is not None and "shape" in desc:
            # The loaded description's file references are relative to the
            # file it came from: make them point to the same files from here.
            _rebase_files(
                desc["shape"],
                os.path.dirname(os.path.abspath(self.file)),
                os.path.dirname(os.path.abspath(target)),
            )
        if self.camera != camera:
            desc["camera"] = {k: list(v) if isinstance(v, tuple) else v for k, v in
                              zip(_CAMERA_KEYS, self.camera._args())}
        render_desc = desc.setdefault("render", {})
        for key in set(settings) | set(self.settings):
            new = self.settings.get(key)
            if new == settings.get(key):
                continue
            if new is None:
                render_desc.pop(key, None)
            else:
                render_desc[key] = list(new) if isinstance(new, (tuple, np.ndarray)) else new
        if not render_desc:
            desc.pop("render")
        if self.lights != lights or self._loaded is None:
            if self.lights is None:
                desc.pop("lights", None)
            else:
                desc["lights"] = [
                    {k: list(v) if isinstance(v, (tuple, np.ndarray)) else v for k, v in light.items()}
                    for light in self.lights
                ]
        _native.write_scene(json.dumps(desc), target)

    def __repr__(self) -> str:
        where = f" from {self.file}" if self.file else ""
        return f"<sdfray.Scene{where}: {self.shape!r}, {self.camera!r}>"


def _rebase_files(node: Any, src_dir: str, dst_dir: str) -> None:
    """Rewrites the relative ``path`` of every ``vm`` node under ``node``
    (read relative to ``src_dir``) to name the same file from ``dst_dir``."""
    if isinstance(node, list):
        for child in node:
            _rebase_files(child, src_dir, dst_dir)
        return
    if not isinstance(node, dict):
        return
    if node.get("type") == "vm" and isinstance(node.get("path"), str):
        p = node["path"]
        if not os.path.isabs(p):
            full = os.path.normpath(os.path.join(src_dir, p))
            try:
                node["path"] = os.path.relpath(full, dst_dir)
            except ValueError:  # another drive (Windows): keep it absolute
                node["path"] = full
    for value in node.values():
        if isinstance(value, (dict, list)):
            _rebase_files(value, src_dir, dst_dir)


def load(path: str | os.PathLike[str]) -> Scene:
    """Reads a ``.toml`` or ``.json`` scene file: a :class:`Scene` with the
    built shape, camera, settings and lights. Errors name the file, line and
    column (:class:`SceneParseError`) or the node (:class:`InvalidParameterError`).

    >>> import sdfray as sr, tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "scene.toml")
    ...     _ = open(p, "w").write('[render]\\nmethod = "segment"\\n[shape]\\ntype = "sphere"\\nradius = 1\\n')
    ...     scene = sr.load(p)
    >>> scene.shape.kind, scene.settings["method"], scene.camera.fov
    ('sphere', 'segment', 45.0)
    """
    raw = _native.load_scene(os.fspath(path))
    cam = raw["camera"]
    scene = Scene(
        Shape(raw["shape"]),
        Camera(cam["position"], cam["look_at"], cam["up"], cam["fov"]),
        raw["settings"],
        raw["lights"],
    )
    scene.file = raw["file"]
    scene._loaded = (
        raw["description"],
        scene.shape,
        Camera(*scene.camera._args()),
        dict(scene.settings),
        [dict(light) for light in raw["lights"]],
    )
    return scene


class Grid(Shape):
    """A sampled distance grid with its mip levels. It is a shape like any other:
    it combines with operators and transforms, and ``eval``/``render`` sample it
    trilinearly. Made by :func:`bake` or read by :func:`load_grid`.

    >>> import sdfray as sr
    >>> g = sr.bake(sr.sphere(1), resolution=24, storage="f32")
    >>> g.dims, g.levels >= 1
    ((25, 25, 25), True)
    >>> abs(float(g.eval([[0.5, 0, 0]])[0]) + 0.5) < 0.05
    True
    """

    __slots__ = ("_grid",)

    def __init__(self, grid: _native.NativeGrid) -> None:
        super().__init__(grid.shape())
        self._grid = grid

    @property
    def dims(self) -> tuple[int, int, int]:
        """Nodes per axis of the finest level (`resolution` cells along the longest side).

        >>> import sdfray as sr
        >>> sr.bake(sr.sphere(1), resolution=16).dims
        (17, 17, 17)
        """
        x, y, z = self._grid.dims()
        return (x, y, z)

    @property
    def voxel(self) -> float:
        """Spacing of the finest level's nodes.

        >>> import sdfray as sr
        >>> round(sr.bake(sr.box(2), resolution=11, padding=0.0).voxel, 3) > 0
        True
        """
        return self._grid.voxel()

    @property
    def levels(self) -> int:
        """Number of stored levels (1 without mips).

        >>> import sdfray as sr
        >>> sr.bake(sr.sphere(1), resolution=16, mips=False).levels
        1
        """
        return self._grid.levels()

    @property
    def memory_bytes(self) -> int:
        """Bytes held by every level.

        >>> import sdfray as sr
        >>> sr.bake(sr.sphere(1), resolution=16, mips=False, storage="f32").memory_bytes >= 16 ** 3 * 4
        True
        """
        return self._grid.memory_bytes()

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes ``.sdfgrid`` (every level, checked header) or ``.npy`` (the
        finest level as float32).

        >>> import sdfray as sr, tempfile, os
        >>> g = sr.bake(sr.sphere(1), resolution=16)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     g.save(os.path.join(d, "s.sdfgrid"))
        ...     sr.load_grid(os.path.join(d, "s.sdfgrid")).dims
        (17, 17, 17)
        """
        self._grid.save(os.fspath(path))


def bake(
    source: Shape | str | os.PathLike[str],
    resolution: int = 128,
    *,
    storage: str = "u8",
    band: float = 4.0,
    mips: bool = True,
    padding: float = 0.1,
) -> Grid:
    """Bakes a triangle mesh file (OBJ, STL, PLY, OFF; sign by generalized
    winding number) or any finite shape into a :class:`Grid` of ``resolution``
    nodes along its longest side. ``storage`` is ``"u8"``, ``"u16"`` (quantized,
    clamped to a band of voxels), ``"f16"`` or ``"f32"``. For shapes, the grid
    covers the shape's bounds grown by ``padding`` of their size.

    >>> import sdfray as sr
    >>> g = sr.bake(sr.torus(1, 0.3), resolution=32, storage="f32")
    >>> abs(float(g.eval([[1.0, 0, 0]])[0]) + 0.3) < 0.05
    True
    """
    if not isinstance(resolution, int) or isinstance(resolution, bool):
        raise TypeError(f"resolution must be an int, not {type(resolution).__name__}")
    if isinstance(source, Shape):
        lo, hi = (np.array(v, dtype=np.float64) for v in source.bounds)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise InvalidParameterError("bake: the shape has infinite bounds; intersect it with a box first")
        grow = (hi - lo) * float(padding)
        lo3 = tuple(float(v) for v in lo - grow)
        hi3 = tuple(float(v) for v in hi + grow)
        native = _native.bake_shape_grid(source._native, lo3, hi3, resolution, storage, float(band), bool(mips))
    else:
        native = _native.bake_mesh(os.fspath(source), resolution, storage, float(band), bool(mips))
    return Grid(native)


def load_grid(path: str | os.PathLike[str]) -> Grid:
    """Reads a ``.sdfgrid`` file written by :meth:`Grid.save` or ``sdfray bake``.

    >>> import sdfray as sr
    >>> try:
    ...     sr.load_grid("/no/such.sdfgrid")
    ... except sr.SdfIOError as e:
    ...     print("SdfIOError")
    SdfIOError
    """
    return Grid(_native.load_grid(os.fspath(path)))
