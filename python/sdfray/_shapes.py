"""Shapes: the :class:`Shape` handle, its operators and transforms, the
primitives, expressions, ``.vm`` files and soft objects."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native
from ._args import Points, Vector, array3, integer, is_number, number, numeric_array, type_error, vec3
from ._errors import InvalidParameterError, ParameterTypeError, ShapeError


def _axis(values: tuple[float, float, float]) -> npt.NDArray[np.float64]:
    a = np.array(values, dtype=np.float64)
    a.flags.writeable = False
    return a


#: The unit vectors and the origin, for ``translate(2 * sr.X)`` and the like.
X = _axis((1.0, 0.0, 0.0))
Y = _axis((0.0, 1.0, 0.0))
Z = _axis((0.0, 0.0, 1.0))
ORIGIN = _axis((0.0, 0.0, 0.0))


def _unpickle(data: bytes, links: list[tuple[tuple[str, tuple[int, ...]] | None, float | None]]) -> Shape:
    """The shape that :meth:`Shape.__reduce__` pickled."""
    shapes = [Shape(native) for native in _native.decode_shapes(data)]
    if len(shapes) != len(links):
        raise ShapeError(f"a pickled shape of {len(shapes)} graphs and {len(links)} links")
    for shape, (op, k) in zip(shapes, links):
        if op is not None:
            shape._op = (op[0], tuple(shapes[i] for i in op[1]))
        shape._k = k
    return shapes[0]


def _native_of(shape: Any, name: str = "shape") -> _native.NativeShape:
    if isinstance(shape, Shape):
        return shape._native
    if isinstance(shape, str):
        return _native.expr(shape)
    raise TypeError(f"{name} must be an sdfray.Shape (or an expression string), not {type(shape).__name__}")


def _ease(e: Any) -> str:
    from . import ease

    return "linear" if e is None else ease._name(e)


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

    __slots__ = ("_native", "_op", "_k")

    def __init__(self, native: _native.NativeShape, op: tuple[str, tuple[Shape, ...]] | None = None) -> None:
        self._native = native
        self._op = op
        self._k: float | None = None

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles the shape as the bytes of its graph (every float by its
        bits, each shared node once) with the operands that :meth:`smooth`
        and :meth:`k` need: the shape read back renders the same pixels.
        Voxel grids inside the graph travel as the bytes of their
        ``.sdfgrid`` file.

        >>> import pickle, sdfray as sr
        >>> s = (sr.sphere(1) | sr.box(0.8).rotate_x(30)).translate((0.1, 0, 0))
        >>> back = pickle.loads(pickle.dumps(s))
        >>> bool((back.eval([[0.5, 0.2, 0.1]]) == s.eval([[0.5, 0.2, 0.1]])).all()), back.node_count
        (True, 5)
        """
        # The shape and every operand it keeps, each once, without recursion.
        shapes: list[Shape] = [self]
        index = {id(self): 0}
        at = 0
        while at < len(shapes):
            op = shapes[at]._op
            for operand in op[1] if op is not None else ():
                if id(operand) not in index:
                    index[id(operand)] = len(shapes)
                    shapes.append(operand)
            at += 1
        links = [
            (None if s._op is None else (s._op[0], tuple(index[id(o)] for o in s._op[1])), s._k) for s in shapes
        ]
        return (_unpickle, (_native.encode_shapes([s._native for s in shapes]), links))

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

    def k(self, radius: float) -> Shape:
        """This shape, to be joined smoothly with radius ``radius`` wherever it
        is the right-hand operand of ``|``, ``&`` or ``-`` (or a later argument
        of ``union``, ``intersection``, ``difference`` without ``k=``), as
        fogleman/sdf's ``.k()``. The shape itself is unchanged.

        >>> import sdfray as sr
        >>> a, b = sr.sphere(1), sr.sphere(1).translate((1.5, 0, 0))
        >>> p = [[0.75, 0.8, 0]]
        >>> (a | b.k(0.5)).eval(p).tolist() == sr.union(a, b, k=0.5).eval(p).tolist()
        True
        """
        out = Shape(self._native, self._op)
        out._k = number(radius, "radius")
        if out._k < 0:
            raise InvalidParameterError(f"k radius must be zero or greater, not {out._k}")
        return out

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
        return Shape(self._native.round(number(radius, "radius")))

    def onion(self, thickness: float) -> Shape:
        """A shell of ``thickness`` around the surface (``|f| − thickness``).

        >>> import sdfray as sr
        >>> sr.sphere(1).onion(0.1).eval([[0, 0, 0]]).tolist()
        [0.8999999761581421]
        """
        return Shape(self._native.onion(number(thickness, "thickness")))

    def shell(self, width: float | None = None, *, thickness: float | None = None) -> Shape:
        """A hollow shell around the surface. ``shell(w)`` is ``onion(w)``
        (``|f| − w``: a wall ``2 w`` thick); ``shell(thickness=t)`` is a wall
        ``t`` thick in all (``|f| − t/2``), as fogleman/sdf's ``shell(t)``.

        >>> import sdfray as sr
        >>> round(float(sr.sphere(1).shell(thickness=0.2).eval([[1.2, 0, 0]])[0]), 4)
        0.1
        """
        if (width is None) == (thickness is None):
            raise InvalidParameterError("shell takes a width or thickness= (one of them)")
        if thickness is not None:
            return self.onion(number(thickness, "thickness") / 2)
        return self.onion(number(width, "width"))

    @property
    def planar(self) -> bool:
        """Whether this is a 2D shape (its field does not depend on z): the
        2D primitives and their unions, offsets, moves and turns about z.

        >>> import sdfray as sr
        >>> sr.circle(1).planar, sr.sphere(1).planar
        (True, False)
        """
        return self._native.planar

    def extrude(self, height: float) -> Shape:
        """The cross-section at z = 0 extruded to full ``height`` along z
        (fogleman/sdf's ``extrude``): exact for an exact 2D shape, a bound for
        the section of a 3D one.

        >>> import sdfray as sr
        >>> round(float(sr.rectangle((2, 1)).extrude(0.5).eval([[0, 0, 1]])[0]), 4)
        0.75
        """
        return Shape(self._native.extrude(number(height, "height")))

    def revolve(self, offset: float = 0.0) -> Shape:
        """The cross-section at z = 0 turned about the z axis, its x
        ``offset`` from the axis (fogleman/sdf's ``revolve``): exact for an
        exact 2D shape.

        >>> import sdfray as sr
        >>> ring = sr.circle(0.25).revolve(1)
        >>> round(float(ring.eval([[0, 1, 0]])[0]), 4)
        -0.25
        """
        return Shape(self._native.revolve(number(offset, "offset")))

    def erode(self, radius: float) -> Shape:
        """The shape shrunk by ``radius`` (``f + radius``; a bound).

        >>> import sdfray as sr
        >>> sr.sphere(1).erode(0.25).eval([[0.75, 0, 0]]).tolist()
        [0.0]
        """
        return Shape(self._native.erode(number(radius, "radius")))

    def dilate(self, radius: float) -> Shape:
        """The shape grown by ``radius`` (``f − radius``; the same as :meth:`round`).

        >>> import sdfray as sr
        >>> sr.sphere(1).dilate(0.25).eval([[1.25, 0, 0]]).tolist()
        [0.0]
        """
        return Shape(self._native.dilate(number(radius, "radius")))

    def orient(self, axis: Vector) -> Shape:
        """The shape turned so that its +z axis points along ``axis``
        (fogleman/sdf's ``orient``; ``sr.X``, ``sr.Y``, ``sr.Z`` name the axes).

        >>> import sdfray as sr
        >>> round(float(sr.infinite_cylinder(1).orient(sr.X).eval([[5, 0, 0]])[0]), 4)
        -1.0
        """
        return Shape(self._native.orient(vec3(axis, "axis", scalar=False)))

    def circular_array(self, count: int, offset: float = 0.0) -> Shape:
        """``count`` copies of the shape moved ``offset`` along +x, then turned
        about z by multiples of 360°/``count`` (fogleman/sdf's
        ``circular_array``): their union, reported as a bound.

        >>> import sdfray as sr
        >>> ring = sr.sphere(0.2).circular_array(4, 1)
        >>> [round(float(v), 4) for v in ring.eval([[0, 1, 0], [0, 0, 0]])]
        [-0.2, 0.8]
        """
        return Shape(self._native.circular_array(integer(count, "count"), number(offset, "offset")))

    def elongate(self, amount: Vector) -> Shape:
        """Stretches the shape by ``amount`` (full extents added per axis).

        >>> import sdfray as sr
        >>> sr.sphere(1).elongate((2, 0, 0)).eval([[2, 0, 0]]).tolist()
        [0.0]
        """
        return Shape(self._native.elongate(vec3(amount, "amount")))

    # ---- transforms ----
    def translate(self, offset: Vector) -> Shape:
        """Moves the shape by ``offset``.

        >>> import sdfray as sr
        >>> sr.sphere(1).translate((0, 2, 0)).eval([[0, 2, 0]]).tolist()
        [-1.0]
        """
        return Shape(self._native.translate(vec3(offset, "offset", scalar=False)))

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
        if axis is None and not is_number(angle):
            return Shape(self._native.rotate_euler(vec3(angle, "angles", scalar=False)))
        axis3 = (0.0, 0.0, 1.0) if axis is None else vec3(axis, "axis", scalar=False)
        return Shape(self._native.rotate(axis3, number(angle, "angle")))

    def rotate_to(self, a: Vector, b: Vector) -> Shape:
        """The shape turned so that the direction ``a`` points along ``b``
        (fogleman/sdf's ``rotate_to``; the least turn, about ``a × b``).

        >>> import sdfray as sr
        >>> rod = sr.capsule((0, 0, 0), (0, 0, 1), 0.1).rotate_to(sr.Z, sr.X)
        >>> [round(float(v), 4) for v in rod.eval([[1, 0, 0], [0, 0, 1]])]
        [-0.1, 0.9]
        """
        axis, degrees = _turn(vec3(a, "a", scalar=False), vec3(b, "b", scalar=False))
        return self if degrees == 0.0 else self.rotate(degrees, axis)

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
        return Shape(self._native.scale(vec3(factor, "factor")))

    def mirror(self, axes: str | Iterable[str] = "x") -> Shape:
        """Mirrors across the planes of ``axes`` (``"x"``, ``"xz"``, ...): the
        positive side is reflected onto the negative one.

        >>> import sdfray as sr
        >>> pair = sr.sphere(0.5).translate((1, 0, 0)).mirror("x")
        >>> pair.eval([[-1, 0, 0]]).tolist()
        [-0.5]
        """
        try:
            letters = axes if isinstance(axes, str) else "".join(axes)
        except TypeError:
            raise InvalidParameterError(f"mirror axes must be letters from 'xyz', not {axes!r}") from None
        bad = set(letters) - set("xyz")
        if bad or not letters:
            raise InvalidParameterError(f"mirror axes must be letters from 'xyz', not {axes!r}")
        return Shape(self._native.mirror("x" in letters, "y" in letters, "z" in letters))

    def repeat(self, period: Vector, count: int | Sequence[int] | None = None, padding: int = 0) -> Shape:
        """Repeats the shape every ``period`` (0 leaves an axis alone), forever
        or ``count`` copies on each side of the original. Each point also
        evaluates the copies ``padding`` cells around its own (0 to 3), so a
        shape reaching into neighbouring cells stays whole. The repeat is a
        distance bound when the shape reaches less than ``padding + ½``
        periods from its centre, and a general field without a Lipschitz
        bound otherwise (it steps at the cell faces).

        >>> import sdfray as sr
        >>> row = sr.sphere(0.25).repeat((1, 0, 0), count=2)
        >>> row.eval([[2, 0, 0], [3, 0, 0]]).tolist()
        [-0.25, 0.75]
        """
        counts: tuple[int, int, int] | None = None
        if count is not None:
            raw: list[Any] = [count] * 3
            if isinstance(count, Iterable) and not isinstance(count, (str, bytes)):
                raw = list(count)
                if len(raw) != 3:
                    raise InvalidParameterError(
                        f"repeat count must be an integer ≥ 0 or three of them, not {count!r}"
                    )
            c = [integer(v, "repeat count") for v in raw]
            counts = (c[0], c[1], c[2])
        return Shape(self._native.repeat(vec3(period, "period"), counts, integer(padding, "padding")))

    # ---- deformations ----
    def twist(self, rate: float) -> Shape:
        """Twists about the y axis by ``rate`` degrees per unit of y.

        >>> import sdfray as sr
        >>> twisted = sr.box((1, 2, 0.2)).twist(45)
        >>> twisted.exactness, twisted.lipschitz() > 1
        ('field', True)
        """
        return Shape(self._native.twist(number(rate, "rate")))

    def bend(self, rate: float) -> Shape:
        """Bends the xy plane: rotation about z by ``rate`` degrees per unit of x.

        >>> import sdfray as sr
        >>> sr.box((2, 0.2, 0.2)).bend(20).lipschitz() >= 1
        True
        """
        return Shape(self._native.bend(number(rate, "rate")))

    def taper(self, rate: float) -> Shape:
        """Scales the xz cross-section by ``1 + rate·y``.

        >>> import sdfray as sr
        >>> sr.cylinder(0.5, 1).taper(-0.5).eval([[0, 0, 0]]).tolist()
        [-0.5]
        """
        return Shape(self._native.taper(number(rate, "rate")))

    def bend_linear(self, p0: Vector, p1: Vector, v: Vector, e: Any = None) -> Shape:
        """fogleman/sdf's ``bend_linear``: points along ``p0 → p1`` move by
        ``v·e(t)`` (none before ``p0``, all of ``v`` past ``p1``); ``e`` is an
        :mod:`sdfray.ease` curve (default linear). A field whose Lipschitz
        bound comes from the map's Jacobian (``docs/modelling.md``).

        >>> import sdfray as sr
        >>> bar = sr.box((4, 0.4, 0.4)).bend_linear(-sr.X, sr.X, (0, 1, 0), sr.ease.in_out_quad)
        >>> bar.eval([[2, 1, 0], [-2, 0, 0]]).round(4).tolist()
        [0.0, 0.0]
        >>> bar.exactness, round(bar.lipschitz(), 3)
        ('field', 1.618)
        """
        return Shape(
            self._native.bend_linear(vec3(p0, "p0", scalar=False), vec3(p1, "p1", scalar=False), vec3(v, "v", scalar=False), _ease(e))
        )

    def bend_radial(self, r0: float, r1: float, dz: float, e: Any = None) -> Shape:
        """fogleman/sdf's ``bend_radial``: points at distance ``ρ`` from the z
        axis rise by ``dz·e(t)``, ``t`` going from 0 at ``r0`` to 1 at ``r1``.

        >>> import sdfray as sr
        >>> dish = sr.box((4, 4, 0.2)).bend_radial(0.5, 1.5, 0.5)
        >>> dish.eval([[0, 0, 0.1], [1.5, 0, 0.6]]).round(4).tolist()
        [0.0, 0.0]
        """
        return Shape(self._native.bend_radial(number(r0, "r0"), number(r1, "r1"), number(dz, "dz"), _ease(e)))

    def wrap_around(self, x0: float, x1: float, r: float | None = None, e: Any = None) -> Shape:
        """fogleman/sdf's ``wrap_around``: the band ``x0 ≤ x ≤ x1`` rolled once
        around the z axis at radius ``r`` (default ``|x1 − x0|/2π``, where
        lengths along the band are kept), its ``−y`` side outward. A general
        field with no Lipschitz bound: it jumps where the band's ends meet
        unless the shape matches there, and its slope grows towards the axis
        (``docs/modelling.md`` gives the bound away from both).

        >>> import sdfray as sr
        >>> import math
        >>> ring = sr.box((2 * math.pi, 0.2, 0.5)).wrap_around(-math.pi, math.pi)
        >>> ring.eval([[1.1, 0, 0]]).round(4).tolist(), ring.lipschitz()
        ([0.0], inf)
        """
        radius = None if r is None else number(r, "r")
        return Shape(self._native.wrap_around(number(x0, "x0"), number(x1, "x1"), radius, _ease(e)))

    def transition_linear(self, other: Shape, p0: Vector = (0.0, 0.0, -1.0), p1: Vector = (0.0, 0.0, 1.0), e: Any = None) -> Shape:
        """fogleman/sdf's ``transition_linear``: this shape before ``p0``,
        ``other`` past ``p1``, ``(1 − e)·self + e·other`` between. A field; its
        Lipschitz bound is finite when both are exact with finite boxes (or
        sharp unions of such).

        >>> import sdfray as sr
        >>> t = sr.sphere(1).transition_linear(sr.box(1.5), e=sr.ease.in_out_sine)
        >>> t.eval([[0, 0, -2], [0, 0, 2]]).round(4).tolist()
        [1.0, 1.25]
        """
        return Shape(
            self._native.transition_linear(
                _native_of(other, "other"), vec3(p0, "p0", scalar=False), vec3(p1, "p1", scalar=False), _ease(e)
            )
        )

    def transition_radial(self, other: Shape, r0: float = 0.0, r1: float = 1.0, e: Any = None) -> Shape:
        """fogleman/sdf's ``transition_radial``: this shape within ``r0`` of
        the z axis, ``other`` beyond ``r1``, blended by ``e`` between.

        >>> import sdfray as sr
        >>> t = sr.sphere(1).transition_radial(sr.box(1.6), 0.2, 1.2)
        >>> t.eval([[0, 0, 2]]).round(4).tolist()
        [1.0]
        """
        return Shape(self._native.transition_radial(_native_of(other, "other"), number(r0, "r0"), number(r1, "r1"), _ease(e)))

    def extrude_to(self, other: Shape, height: float, e: Any = None) -> Shape:
        """fogleman/sdf's ``extrude_to``: a solid of full ``height`` along z
        whose section turns from this 2D shape at the bottom into ``other`` at
        the top (a transition along z cut by the slab ``|z| ≤ height/2``;
        where fogleman/sdf rounds the distance past the rims, this takes the
        larger of the two, so it is a bound or field like the transition).

        >>> import sdfray as sr
        >>> s = sr.circle(1).extrude_to(sr.rectangle(1), 2)
        >>> s.eval([[0, 0, -1], [0.5, 0, 0.5]]).round(3).tolist()
        [0.0, -0.125]
        """
        h = number(height, "height")
        if not h > 0:
            raise InvalidParameterError(f"extrude_to height must be > 0, not {h}")
        t = self.transition_linear(other, (0.0, 0.0, -h / 2), (0.0, 0.0, h / 2), e)
        return t & slab(z0=-h / 2, z1=h / 2)

    def displace(self, by: Shape | str, amplitude: float, lipschitz: float | None = None) -> Shape:
        """Adds ``clamp(by, −amplitude, amplitude)``; ``by`` is a shape or an
        expression string; ``lipschitz`` declares its Lipschitz bound when its
        own is unknown or too loose.

        >>> import sdfray as sr
        >>> bumpy = sr.sphere(1).displace("0.05*sin(20*x)", 0.05)
        >>> bumpy.exactness, bumpy.lipschitz()
        ('field', 2.0)
        """
        lip = None if lipschitz is None else number(lipschitz, "lipschitz")
        return Shape(self._native.displace(_native_of(by, "by"), number(amplitude, "amplitude"), lip))

    def color(self, rgb: Vector) -> Shape:
        """Paints the shape with a diffuse colour (linear RGB in [0, 1]).

        >>> import sdfray as sr
        >>> sr.sphere(1).color((0.8, 0.3, 0.2)).kind
        'color'
        """
        return Shape(self._native.color(vec3(rgb, "rgb")))

    # ---- evaluation ----
    def eval(self, points: Points, out: npt.NDArray[np.float32] | None = None) -> npt.NDArray[np.float32]:
        """The field at each row of ``points`` (``(N, 3)``, float32 or float64):
        an ``(N,)`` float32 array, written into ``out`` when given (C-contiguous
        float32 of length N; saves allocating a result per call). Runs in
        parallel without the GIL; ``points`` is read in place (Fortran-ordered
        float32 is not even split into x, y, z), except an array numpy keeps
        at a misaligned address (a view at a byte offset into a buffer),
        which is copied first. Other arrays of numbers (strided views such as
        ``a[::2]``, integers, float16, the other byte order) are converted
        first; NaN rows are refused, naming the first.

        >>> import numpy as np, sdfray as sr
        >>> sr.sphere(1).eval(np.array([[0, 0, 0], [0, 3, 0]], dtype=np.float32)).tolist()
        [-1.0, 2.0]
        >>> buf = np.empty(2, np.float32)
        >>> sr.sphere(2).eval([[0, 0, 0], [0, 3, 0]], out=buf) is buf, buf.tolist()
        (True, [-2.0, 1.0])
        """
        arr = array3(points, "points")
        if out is not None:
            if not (
                isinstance(out, np.ndarray)
                and out.dtype == np.float32
                and out.shape == (arr.shape[0],)
                and out.flags.c_contiguous
                and out.flags.aligned
                and out.flags.writeable
            ):
                raise InvalidParameterError(
                    f"out must be a writable, contiguous, aligned float32 array of shape ({arr.shape[0]},)"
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
        return _native.gradient(self._native, array3(points, "points"))

    def save(
        self,
        path: str | os.PathLike[str],
        resolution: int = 128,
        *,
        region: tuple[Vector, Vector] | None = None,
        ascii: bool = False,
        algorithm: str = "dc",
    ) -> None:
        """Writes the shape as a triangle mesh (fogleman/sdf's ``f.save``):
        binary STL, OBJ, binary PLY, glTF binary (``.glb``) or 3MF by the
        extension of ``path`` (ASCII STL with ``ascii=True``), atomically.
        ``resolution`` cells along the longest side of ``region`` (``(low
        corner, high corner)``; the shape's bounds grown by three cells when
        absent: unbounded shapes need it). Closed and oriented outwards;
        ``algorithm`` as for :func:`mesh`.

        >>> import os, tempfile, sdfray as sr
        >>> path = os.path.join(tempfile.mkdtemp(), "ball.stl")
        >>> sr.sphere(1).save(path, resolution=16)
        >>> _, t = sr.mesh(sr.sphere(1), resolution=16)
        >>> os.path.getsize(path) == 84 + 50 * len(t)
        True
        """
        _native.save_mesh(
            self._native,
            os.fspath(path),
            integer(resolution, "resolution"),
            _region(region),
            bool(ascii),
            4,
            str(algorithm),
        )

    def to_vm(self) -> str:
        """The field as ``.vm`` text (Matt Keeter's clause format, one
        ``_id opcode args`` a line, which :func:`load_vm` and scene files'
        ``vm`` nodes read back): every node written out as the arithmetic
        the evaluators run. Soft objects, grids and image masks have no
        clause form and raise :class:`ShapeError`.

        >>> import sdfray as sr
        >>> s = sr.sphere(1) | sr.box(1).translate((1, 0, 0))
        >>> text = s.to_vm()
        >>> text.splitlines()[1]
        '_0 var-x'
        >>> import os, tempfile
        >>> path = os.path.join(tempfile.mkdtemp(), "m.vm")
        >>> _ = open(path, "w").write(text)
        >>> p = [[0.3, 0.2, 0.1], [2, 0, 0]]
        >>> bool(abs(sr.load_vm(path).eval(p) - s.eval(p)).max() < 1e-6)
        True
        """
        return self._native.to_vm()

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


def _region(region: tuple[Vector, Vector] | None) -> tuple[tuple[float, float, float], tuple[float, float, float]] | None:
    if region is None:
        return None
    try:
        lo, hi = region
    except (TypeError, ValueError):
        raise InvalidParameterError(f"region must be (low corner, high corner), not {region!r}") from None
    return (vec3(lo, "region", scalar=False), vec3(hi, "region", scalar=False))


def mesh(
    shape: Shape,
    resolution: int = 128,
    *,
    region: tuple[Vector, Vector] | None = None,
    algorithm: str = "dc",
) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.uint32]]:
    """A triangle mesh of ``shape``: ``(vertices (V, 3) float32, triangles
    (T, 3) uint32)``, counter-clockwise seen from outside, over
    ``resolution`` cells along the longest side of ``region`` (the shape's
    bounds grown by three cells when absent). ``algorithm="dc"`` (dual
    contouring, the default) places one vertex per piece of surface in a
    cell from the exact gradients, keeping edges and corners sharp: closed,
    oriented and manifold (every edge in two triangles, every vertex one
    closed fan). ``"mc"`` (marching cubes) and ``"mt"``
    (marching tetrahedra) put vertices on grid edges (within 10⁻⁴ cell of a
    distance field's surface), always watertight and manifold, smooth;
    marching cubes with about the triangles of dual contouring, marching
    tetrahedra with about three times as many. Runs
    without the GIL; Ctrl-C stops it.

    >>> import sdfray as sr
    >>> v, t = sr.mesh(sr.box(1), resolution=8)
    >>> v.shape[1], t.dtype.name, bool(abs(v).max() <= 0.5 + 1e-4)
    (3, 'uint32', True)
    """
    if not isinstance(shape, Shape):
        raise TypeError(f"mesh takes an sdfray.Shape, not {type(shape).__name__}")
    return _native.mesh(shape._native, integer(resolution, "resolution"), _region(region), 4, str(algorithm))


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
    if not k and any(isinstance(s, Shape) and s._k for s in shapes[1:]):
        # Radii given with .k(): joined one at a time, each with its own.
        acc = shapes[0]
        for s in shapes[1:]:
            if not isinstance(s, Shape):
                raise TypeError(f"union takes sdfray.Shape arguments, not {type(s).__name__}")
            acc = union(acc, Shape(s._native, s._op), k=s._k or 0.0)
        return acc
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
    native = children[0]._native.union([c._native for c in children[1:]], number(k, "k"))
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


def transition_linear(a: Shape, b: Shape, p0: Vector = (0.0, 0.0, -1.0), p1: Vector = (0.0, 0.0, 1.0), e: Any = None) -> Shape:
    """``a`` before ``p0``, ``b`` past ``p1``, blended by the curve ``e``
    between (see :meth:`Shape.transition_linear`).

    >>> import sdfray as sr
    >>> sr.transition_linear(sr.sphere(1), sr.box(2)).eval([[0, 0, 3]]).tolist()
    [2.0]
    """
    return _shape(a, "a").transition_linear(b, p0, p1, e)


def transition_radial(a: Shape, b: Shape, r0: float = 0.0, r1: float = 1.0, e: Any = None) -> Shape:
    """``a`` within ``r0`` of the z axis, ``b`` beyond ``r1`` (see
    :meth:`Shape.transition_radial`).

    >>> import sdfray as sr
    >>> sr.transition_radial(sr.sphere(1), sr.box(2), 0, 1).eval([[0, 0, 3]]).tolist()
    [2.0]
    """
    return _shape(a, "a").transition_radial(b, r0, r1, e)


def _shape(s: Any, name: str) -> Shape:
    if not isinstance(s, Shape):
        raise type_error(name, "an sdfray.Shape", s)
    return s


def _fold(kind: str, shapes: Sequence[Shape], k: float) -> Shape:
    if len(shapes) < 2:
        raise ShapeError(f"{kind} needs at least two shapes")
    for s in shapes:
        if not isinstance(s, Shape):
            raise TypeError(f"{kind} takes sdfray.Shape arguments, not {type(s).__name__}")
    kk = number(k, "k")
    acc = shapes[0]
    for s in shapes[1:]:
        op = getattr(acc._native, kind)
        acc = Shape(op(s._native, kk or (s._k or 0.0)), (kind, (acc, s)))
    return acc


# ---- primitives ----


def sphere(radius: float = 1.0) -> Shape:
    """A sphere of ``radius`` at the origin (exact).

    >>> import sdfray as sr
    >>> sr.sphere(2).eval([[3, 0, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.sphere(number(radius, "radius")))


def box(size: Vector = 1.0) -> Shape:
    """A box of full extents ``size`` (one number: a cube), exact.

    >>> import sdfray as sr
    >>> sr.box((2, 1, 1)).eval([[2, 0, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.box(vec3(size, "size")))


def round_box(size: Vector, radius: float) -> Shape:
    """A box of full extents ``size`` with edges rounded by ``radius`` (exact).

    >>> import sdfray as sr
    >>> sr.round_box(1, 0.1).eval([[1, 0, 0]]).tolist()
    [0.5]
    """
    return Shape(_native.round_box(vec3(size, "size"), number(radius, "radius")))


def torus(major: float, minor: float) -> Shape:
    """A ring of radius ``major`` in the xz plane around y, tube radius ``minor``.

    >>> import sdfray as sr
    >>> sr.torus(1, 0.25).eval([[1, 0, 0]]).tolist()
    [-0.25]
    """
    return Shape(_native.torus(number(major, "major"), number(minor, "minor")))


def capped_torus(major: float, minor: float, angle: float) -> Shape:
    """An arc of a torus of ``angle`` degrees (full opening), centred on +z.

    >>> import sdfray as sr
    >>> sr.capped_torus(1, 0.2, 90).eval([[0, 0, 1]]).tolist()
    [-0.20000000298023224]
    """
    return Shape(_native.capped_torus(number(major, "major"), number(minor, "minor"), number(angle, "angle")))


def capsule(a: Vector, b: Vector, radius: float) -> Shape:
    """The points within ``radius`` of the segment from ``a`` to ``b``.

    >>> import sdfray as sr
    >>> sr.capsule((0, 0, 0), (2, 0, 0), 0.5).eval([[1, 1, 0]]).tolist()
    [0.5]
    """
    return Shape(_native.capsule(vec3(a, "a", scalar=False), vec3(b, "b", scalar=False), number(radius, "radius")))


def infinite_cylinder(radius: float) -> Shape:
    """An endless cylinder of ``radius`` along z (fogleman/sdf's ``cylinder``;
    :func:`cylinder` is capped, along y). Exact.

    >>> import sdfray as sr
    >>> sr.infinite_cylinder(0.5).eval([[0, 2, 100]]).tolist()
    [1.5]
    """
    return Shape(_native.infinite_cylinder(number(radius, "radius")))


def circle(radius: float = 1.0) -> Shape:
    """A circle in the xy plane (a 2D shape: endless along z; the same node
    as :func:`infinite_cylinder`). Exact.

    >>> import sdfray as sr
    >>> sr.circle(1).eval([[2, 0, 5]]).tolist()
    [1.0]
    """
    return infinite_cylinder(radius)


def rectangle(size: float | Sequence[float] = 1.0) -> Shape:
    """A rectangle of full ``size`` (one number: a square) in the xy plane,
    centred (a 2D shape). Exact.

    >>> import sdfray as sr
    >>> sr.rectangle((2, 1)).eval([[0, 1.5, 0]]).tolist()
    [1.0]
    """
    w, h = _size2(size, "size")
    return Shape(_native.rectangle((w, h)))


def rounded_rectangle(size: float | Sequence[float], radius: float | Sequence[float]) -> Shape:
    """A rectangle of full ``size`` with corners rounded by ``radius``: one
    number, or four clockwise from the top right (top right, bottom right,
    bottom left, top left, as fogleman/sdf's ``rounded_rectangle``), each
    at most half the smaller side (a 2D shape; scene files:
    ``rounded_rectangle``). One node, Quilez's ``sdRoundedBox``: exact.

    >>> import sdfray as sr
    >>> r = sr.rounded_rectangle((2, 2), 0.5)
    >>> r.kind, r.exactness, round(float(r.eval([[1, 1, 0]])[0]), 4)
    ('rounded_rectangle', 'exact', 0.2071)
    >>> [round(float(v), 4) for v in sr.rounded_rectangle((2, 1), (0.5, 0, 0, 0)).eval([[1, 0.5, 0], [-1, 0.5, 0]])]
    [0.2071, 0.0]
    """
    w, h = _size2(size, "size")
    if is_number(radius):
        radii = (number(radius, "radius"),) * 4
    else:
        values = np.asarray(numeric_array(radius, "radius"), dtype=np.float64)
        if values.shape != (4,):
            raise InvalidParameterError(
                f"radius must be one number or four (clockwise from the top right), not an array of shape {values.shape}"
            )
        radii = (float(values[0]), float(values[1]), float(values[2]), float(values[3]))
    return Shape(_native.rounded_rectangle((w, h), radii))


def pie(radius: float, angle: float) -> Shape:
    """Quilez's pie: the sector of the disc of ``radius`` about the origin
    that opens ``angle`` degrees in all (less than 360), symmetric about +y
    (a 2D shape; scene files: ``pie``). Exact.

    >>> import sdfray as sr
    >>> p = sr.pie(1, 90)
    >>> p.kind, p.exactness, [round(float(v), 4) for v in p.eval([[0, 0.5, 0], [0, 2, 0]])]
    ('pie', 'exact', [-0.3536, 1.0])
    """
    return Shape(_native.pie(number(radius, "radius"), number(angle, "angle")))


def arc(radius: float, thickness: float, angle: float) -> Shape:
    """Quilez's arc: the points within ``thickness / 2`` of the arc of the
    circle of ``radius`` that spans ``angle`` degrees in all (up to 360),
    symmetric about +y, so with round ends (a 2D shape; scene files:
    ``arc``). The distance to the arc less ``thickness / 2``: exact outside;
    inside too unless the band covers the centre or its round ends overlap,
    where it is a bound (:attr:`Shape.exactness` says which).

    >>> import sdfray as sr
    >>> a = sr.arc(1, 0.2, 180)
    >>> a.kind, a.exactness, [round(float(v), 4) for v in a.eval([[0, 1, 0], [0, -1, 0]])]
    ('arc', 'exact', [-0.1, 1.3142])
    """
    return Shape(_native.arc(number(radius, "radius"), number(thickness, "thickness"), number(angle, "angle")))


def moon(radius: float, cut: float, distance: float) -> Shape:
    """Quilez's moon: the disc of ``radius`` about the origin less the disc
    of ``cut`` about ``(distance, 0)``, the two circles crossing (a 2D
    shape; scene files: ``moon``). Exact.

    >>> import sdfray as sr
    >>> m = sr.moon(1, 0.8, 0.5)
    >>> m.kind, m.exactness, [round(float(v), 4) for v in m.eval([[-0.5, 0, 0], [0.5, 0, 0]])]
    ('moon', 'exact', [-0.2, 0.8])
    """
    return Shape(_native.moon(number(radius, "radius"), number(cut, "cut"), number(distance, "distance")))


def heart(height: float = 1.0) -> Shape:
    """Quilez's heart, ``height`` tall, tip down, centred on its box (a 2D
    shape; scene files: ``heart``). Exact.

    >>> import sdfray as sr
    >>> h = sr.heart(2)
    >>> h.kind, h.exactness, round(float(h.eval([[0, -1, 0]])[0]), 4)  # the tip
    ('heart', 'exact', 0.0)
    """
    return Shape(_native.heart(number(height, "height")))


def egg(bottom: float, top: float) -> Shape:
    """Quilez's egg: a half disc of radius ``bottom`` below the x axis;
    above it, arcs of radius ``2·bottom − top`` up to a cap of radius
    ``top`` about ``(0, √3·(bottom − top))`` (``0 ≤ top < bottom``; a 2D
    shape; scene files: ``egg``). Exact.

    >>> import sdfray as sr
    >>> e = sr.egg(1, 0.25)
    >>> e.kind, e.exactness, [round(float(v), 4) for v in e.eval([[0, -2, 0], [0, 0, 0]])]
    ('egg', 'exact', [1.0, -1.0])
    """
    return Shape(_native.egg(number(bottom, "bottom"), number(top, "top")))


def horseshoe(radius: float, angle: float, length: float, thickness: float) -> Shape:
    """Quilez's horseshoe: a band ``thickness`` wide about the arc of the
    circle of ``radius`` that leaves an opening of ``angle`` degrees in all
    at the top (about +y), and from each end of the arc a straight leg
    ``length`` long on along its tangent, ending flat (a 2D shape; scene
    files: ``horseshoe``). The band may not reach past the centre
    (``thickness/2 ≤ radius``) and the legs may not cross the y axis
    (``length·cos(angle/2) ≤ (radius − thickness/2)·sin(angle/2)``). Exact.

    >>> import sdfray as sr
    >>> h = sr.horseshoe(1, 120, 0.5, 0.2)
    >>> h.kind, h.exactness, [round(float(v), 4) for v in h.eval([[0, -1, 0], [0, -2, 0]])]
    ('horseshoe', 'exact', [-0.1, 0.9])
    """
    return Shape(
        _native.horseshoe(
            number(radius, "radius"), number(angle, "angle"), number(length, "length"), number(thickness, "thickness")
        )
    )


def rounded_cross(width: float, height: float) -> Shape:
    """Quilez's rounded cross: tips at ``(±width/2, 0)`` and ``(0,
    ±height/2)``, each joined to the next by the arc of the circle through
    both about the corner of the box between them, so the sides bow in (a
    2D shape; scene files: ``rounded_cross``). Quilez's unit shape of
    parameter ``h`` is ``rounded_cross(2, 2*h)``. Exact.

    >>> import sdfray as sr
    >>> c = sr.rounded_cross(2, 2)
    >>> c.kind, c.exactness, [round(float(v), 4) for v in c.eval([[1, 0, 0], [0, 0, 0]])]
    ('rounded_cross', 'exact', [0.0, -0.4142])
    """
    return Shape(_native.rounded_cross(number(width, "width"), number(height, "height")))


def hexagram(radius: float) -> Shape:
    """A six-pointed star of two equilateral triangles, its tips ``radius``
    from the centre, one straight up (a 2D shape; scene files:
    ``hexagram``; Quilez's ``sdHexagram(p, r)`` is ``hexagram(2*r)``). A
    polygon: exact.

    >>> import sdfray as sr
    >>> [round(float(v), 4) for v in sr.hexagram(1).eval([[0, 1, 0], [0, 0, 0]])]
    [0.0, -0.5774]
    """
    return Shape(_native.hexagram(number(radius, "radius")))


def quadratic_bezier(
    a: Sequence[float], b: Sequence[float], c: Sequence[float], thickness: float
) -> Shape:
    """Quilez's quadratic Bézier segment from ``a`` to ``c`` (``(x, y)``
    points), pulled towards ``b``, stroked ``thickness`` wide with round
    ends: the distance to the curve less ``thickness/2`` (a 2D shape; scene
    files: ``quadratic_bezier``). The distance comes from the closed-form
    roots of a cubic, so it is exact outside the stroke; inside it is
    reported as a bound (it is exact there too unless the stroke overlaps
    itself or is wider than the curve's turning allows).

    >>> import sdfray as sr
    >>> s = sr.quadratic_bezier((-1, 0), (0, 1), (1, 0), 0.2)
    >>> s.kind, s.exactness, [round(float(v), 4) for v in s.eval([[0, 0.5, 0], [0, 2, 0]])]
    ('quadratic_bezier', 'bound', [-0.1, 1.4])
    """
    return Shape(
        _native.quadratic_bezier(_size2(a, "a"), _size2(b, "b"), _size2(c, "c"), number(thickness, "thickness"))
    )


def cubic_bezier(
    a: Sequence[float], b: Sequence[float], c: Sequence[float], d: Sequence[float], thickness: float
) -> Shape:
    """The cubic Bézier segment from ``a`` to ``d`` (``(x, y)`` points) with
    control points ``b`` and ``c``, stroked ``thickness`` wide with round
    ends: the distance to the curve less ``thickness/2`` (a 2D shape; scene
    files: ``cubic_bezier``). The nearest points are roots of a quintic,
    each found by bisection in an interval where the quintic is monotone
    (bounded by the roots of its derivatives), so the value is exact
    outside the stroke; inside it is reported as a bound (exact there too
    unless the stroke overlaps itself or is wider than the curve's turning
    allows). About 4,000 tape instructions a point.

    >>> import sdfray as sr
    >>> s = sr.cubic_bezier((-1, 0), (-1, 1), (1, 1), (1, 0), 0.2)
    >>> s.kind, s.exactness, [round(float(v), 4) for v in s.eval([[0, 0.75, 0], [0, 2, 0]])]
    ('cubic_bezier', 'bound', [-0.1, 1.15])
    """
    return Shape(
        _native.cubic_bezier(
            _size2(a, "a"), _size2(b, "b"), _size2(c, "c"), _size2(d, "d"), number(thickness, "thickness")
        )
    )


def ellipse(radii: float | Sequence[float]) -> Shape:
    """An ellipse about the origin with semi-axes ``radii = (a, b)`` along x
    and y (one number: a circle), Quilez's ``sdEllipse`` (a 2D shape; scene
    files: ``ellipse``). Exact: the nearest point of the outline in the
    point's quadrant is the single root of a quartic there, found by
    bisection to the last bit.

    >>> import sdfray as sr
    >>> s = sr.ellipse((2, 1))
    >>> s.exactness, [round(float(v), 4) for v in s.eval([[3, 0, 0], [0, 0, 0], [0, 3, 0]])]
    ('exact', [1.0, -1.0, 2.0])
    """
    return Shape(_native.ellipse(_size2(radii, "radii")))


def parabola(k: float) -> Shape:
    """The inside of the parabola ``y = k·x²`` (above it for ``k > 0``,
    below for ``k < 0``; ``k ≠ 0``), Quilez's ``sdParabola(p, k)`` (a 2D
    shape without a finite box; scene files: ``parabola``). Exact: the
    nearest point comes from the closed-form root of a cubic.

    >>> import sdfray as sr
    >>> [round(float(v), 4) for v in sr.parabola(1).eval([[0, -1, 0], [0, 1, 0]])]
    [1.0, -0.866]
    """
    return Shape(_native.parabola(number(k, "k")))


def parabola_segment(width: float, height: float) -> Shape:
    """The region between the chord from ``(-width/2, 0)`` to ``(width/2,
    0)`` and the parabolic arc over it through ``(0, height)`` (a 2D shape;
    scene files: ``parabola_segment``). Quilez's ``sdParabola(p, wi, he)``
    with ``wi = width/2``, ``he = height``, closed by its chord (his sign is
    that of the whole parabola). Exact.

    >>> import sdfray as sr
    >>> s = sr.parabola_segment(2, 1)
    >>> [round(float(v), 4) for v in s.eval([[0, 0.5, 0], [0, -1, 0], [0, 2, 0]])]
    [-0.5, 1.0, 1.0]
    """
    return Shape(_native.parabola_segment(number(width, "width"), number(height, "height")))


def regular_polygon(sides: int, radius: float) -> Shape:
    """A regular polygon of ``sides`` sides and inradius ``radius`` (centre
    to the middle of a side), one side down (a 2D shape; scene files:
    ``regular_polygon``). A polygon: exact.

    >>> import sdfray as sr
    >>> round(float(sr.regular_polygon(5, 1).eval([[0, -2, 0]])[0]), 4)
    1.0
    """
    return Shape(_native.regular_polygon(integer(sides, "sides"), number(radius, "radius")))


def star(points: int, outer: float, inner: float) -> Shape:
    """A star of ``points`` points, their tips ``outer`` from the centre (one
    straight up) and the corners between them ``inner`` from it (a 2D shape;
    scene files: ``star``). A polygon: exact.

    >>> import sdfray as sr
    >>> round(float(sr.star(5, 1, 0.4).eval([[0, 1, 0]])[0]), 4)  # a tip
    0.0
    """
    return Shape(_native.star(integer(points, "points"), number(outer, "outer"), number(inner, "inner")))


def cross(length: float, thickness: float) -> Shape:
    """A plus sign: two bars of full ``length`` along x and y, each
    ``thickness`` wide (a 2D shape; scene files: ``cross``). A polygon:
    exact.

    >>> import sdfray as sr
    >>> [round(float(v), 4) for v in sr.cross(2, 0.5).eval([[0, 0, 0], [1, 1, 0]])]
    [-0.3536, 0.75]
    """
    return Shape(_native.cross(number(length, "length"), number(thickness, "thickness")))


def parallelogram(width: float, height: float, skew: float = 0.0) -> Shape:
    """A parallelogram of full ``width`` and ``height`` centred on the
    origin, its top side moved ``skew`` along +x from its bottom side (a 2D
    shape; scene files: ``parallelogram``). A polygon: exact.

    >>> import sdfray as sr
    >>> [round(float(v), 4) for v in sr.parallelogram(2, 1, 1).eval([[2.5, 0.5, 0], [0, 0, 0]])]
    [1.0, -0.5]
    """
    return Shape(_native.parallelogram(number(width, "width"), number(height, "height"), number(skew, "skew")))


def polygon(points: Sequence[Sequence[float]]) -> Shape:
    """A closed polygon through ``points`` (``[x, y]`` pairs, in order either
    way round) in the xy plane (a 2D shape; inside is where its edges wind
    an odd number of times). Exact.

    >>> import sdfray as sr
    >>> tri = sr.polygon([(0, 0), (2, 0), (0, 2)])
    >>> [round(float(v), 4) for v in tri.eval([[0.5, 0.5, 0], [-1, 0, 0]])]
    [-0.5, 1.0]
    """
    pts = np.asarray(numeric_array(points, "points"), dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidParameterError(f"points must be [x, y] pairs, not an array of shape {pts.shape}")
    return Shape(_native.polygon([(float(x), float(y)) for x, y in pts]))


def outline(loops: Sequence[Sequence[Sequence[float]]]) -> Shape:
    """Closed loops in the xy plane, each its ``[x, y]`` vertices in order
    (a 2D shape): a polygon with holes or several parts, inside where the
    edges wind an odd number of times. Exact: the signed distance to the
    nearest edge.

    >>> import sdfray as sr
    >>> ring = sr.outline([[(-2, -2), (2, -2), (2, 2), (-2, 2)], [(-1, -1), (1, -1), (1, 1), (-1, 1)]])
    >>> [round(float(v), 4) for v in ring.eval([[1.5, 0, 0], [0, 0, 0], [3, 0, 0]])]
    [-0.5, 1.0, 1.0]
    """
    out: list[list[tuple[float, float]]] = []
    for i, points in enumerate(loops):
        pts = np.asarray(numeric_array(points, f"loops[{i}]"), dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise InvalidParameterError(f"loops[{i}] must be [x, y] pairs, not an array of shape {pts.shape}")
        out.append([(float(x), float(y)) for x, y in pts])
    return Shape(_native.outline(out))


def text(
    string: str,
    font: str | os.PathLike[str] | None = None,
    size: float = 1.0,
    tolerance: float | None = None,
) -> Shape:
    """``string`` set in a TrueType or OpenType font (the bundled
    Inconsolata, under the SIL Open Font License, when ``font`` is None), as
    a 2D shape in the xy plane centred on the origin: ``size`` world units
    to the em, glyphs set by their advances (no kerning), ``\\n`` starting a
    new line. The glyphs' curves are cut into chords that stray at most
    ``tolerance`` from them (default ``size / 1000``); the value is the exact
    signed distance to those chords, so within ``tolerance`` of the
    distance to the font's own outlines. Inside is where the contours wind
    an odd number of times (the font's rule where contours do not overlap).

    >>> import sdfray as sr
    >>> t = sr.text("Hi", size=2)
    >>> t.kind, t.exactness, t.planar
    ('outline', 'exact', True)
    >>> b = t.bounds
    >>> bool(abs(b[0][0] + b[1][0]) < 1e-6 and abs(b[0][1] + b[1][1]) < 1e-6)  # centred
    True
    >>> try:
    ...     sr.text("Hi", font="no/such/font.ttf")
    ... except sr.ShapeError as e:
    ...     print(e)
    text: cannot read the font file no/such/font.ttf: ...
    """
    if not isinstance(string, str):
        raise type_error("string", "a str", string)
    path = None if font is None else os.fspath(font)
    tol = None if tolerance is None else number(tolerance, "tolerance")
    return Shape(_native.text(string, path, number(size, "size"), tol))


def _brightness(mask: npt.NDArray[Any]) -> npt.NDArray[np.float32]:
    """A numpy mask as the C-ordered float32 brightness :func:`image` takes:
    bools as 1 and 0, unsigned integers over their largest value, floats
    as they are (0 to 1)."""
    if mask.ndim != 2:
        raise InvalidParameterError(
            f"image: an array mask must be two-dimensional (rows, columns), not of shape {mask.shape}"
            + (" (make a colour picture grey first, e.g. rgb.mean(axis=2))" if mask.ndim == 3 else "")
        )
    if 0 in mask.shape:
        raise InvalidParameterError(f"image: the array mask is empty (shape {mask.shape})")
    kind = mask.dtype.kind
    values: npt.NDArray[Any]
    if kind == "b":
        values = mask.astype(np.float32)
    elif kind == "u":
        values = mask.astype(np.float64) / float(np.iinfo(mask.dtype).max)
    elif kind == "f":
        values = mask
    else:
        raise ParameterTypeError(
            f"image: an array mask must hold bools, unsigned integers or floats (0 to 1), not {mask.dtype}"
        )
    return np.ascontiguousarray(values, dtype=np.float32)


def image(
    path: str | os.PathLike[str] | npt.NDArray[Any],
    width: float | None = None,
    height: float | None = None,
    threshold: float = 0.5,
    invert: bool = False,
) -> Shape:
    """A PNG mask, or a numpy array, as a 2D shape in the xy plane, centred
    on the origin (fogleman/sdf's ``image``): a pixel is inside where its
    brightness (luma times alpha, 0 to 1) is at least ``threshold``, or
    below it with ``invert=True`` (dark ink on white). Give the picture's
    world ``width`` or ``height`` (not both: pixels are square); by default
    its height is 1.

    ``path`` may be a two-dimensional numpy array instead, row 0 the top of
    the picture: bools (``True`` is bright), unsigned integers (over their
    largest value: 255 is white in ``uint8``) or floats from 0 to 1.

    The value at each pixel centre is the exact signed distance to the union
    of the inside pixels (each a closed square), from an exact Euclidean
    distance transform; between centres it is interpolated bilinearly
    (within √2/2 pixel of that distance) and outside the picture it grows
    by the distance to it. Reported as a general field with Lipschitz bound
    √2, which the interpolation never exceeds.

    >>> import sdfray as sr, numpy as np, os, tempfile, zlib, struct
    >>> def png(path, rows):  # a tiny 8-bit greyscale PNG
    ...     raw = b"".join(b"\\x00" + bytes(r) for r in rows)
    ...     chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
    ...     head = struct.pack(">IIBBBBB", len(rows[0]), len(rows), 8, 0, 0, 0, 0)
    ...     with open(path, "wb") as f:
    ...         f.write(b"\\x89PNG\\r\\n\\x1a\\n" + chunk(b"IHDR", head) + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
    >>> with tempfile.TemporaryDirectory() as d:
    ...     png(os.path.join(d, "m.png"), [[0] * 8] * 2 + [[0, 0] + [255] * 4 + [0, 0]] * 4 + [[0] * 8] * 2)
    ...     s = sr.image(os.path.join(d, "m.png"), width=8)
    >>> s.kind, s.exactness, s.planar, round(s.lipschitz(), 4)
    ('image', 'field', True, 1.4142)
    >>> s.eval([[0.5, 0.5, 0], [3.5, 0.5, 0]]).round(3).tolist()  # a centre inside; one outside
    [-1.5, 1.5]
    >>> m = np.zeros((8, 8), dtype=bool)
    >>> m[2:6, 2:6] = True
    >>> a = sr.image(m, width=8)  # the same mask from an array
    >>> a.eval([[0.5, 0.5, 0], [3.5, 0.5, 0]]).round(3).tolist()
    [-1.5, 1.5]
    """
    if not isinstance(invert, bool):
        raise type_error("invert", "True or False", invert)
    w = None if width is None else number(width, "width")
    h = None if height is None else number(height, "height")
    t = number(threshold, "threshold")
    if isinstance(path, np.ndarray):
        return Shape(_native.image_array(_brightness(path), w, h, t, invert))
    if not isinstance(path, (str, os.PathLike)):
        raise type_error("path", "a path to a PNG file or a numpy array", path)
    return Shape(_native.image(os.fspath(path), w, h, t, invert))


def hexagon(radius: float) -> Shape:
    """A regular hexagon with corners ``radius`` from the centre, two of
    them on the x axis, flat sides up and down (fogleman/sdf's ``hexagon``,
    which is Quilez's ``sdHexagon`` of inradius ``radius·√3/2``;
    :func:`regular_polygon` takes the inradius) in the xy plane (a 2D
    shape). Exact.

    >>> import sdfray as sr
    >>> [round(float(v), 4) for v in sr.hexagon(1).eval([[2, 0, 0], [0, 2, 0]])]
    [1.0, 1.134]
    """
    r = number(radius, "radius")
    return polygon([(r * np.cos(a), r * np.sin(a)) for a in np.arange(6) * np.pi / 3])


def equilateral_triangle(radius: float = 1.0) -> Shape:
    """An equilateral triangle of side ``2·radius``, centred on the origin,
    one side down (fogleman/sdf's ``equilateral_triangle`` is ``radius=1``;
    a 2D shape). Exact (a polygon).

    >>> import sdfray as sr
    >>> round(float(sr.equilateral_triangle().eval([[0, 0, 0]])[0]), 4)
    -0.5774
    """
    r = number(radius, "radius")
    if not r > 0:
        raise InvalidParameterError(f"equilateral_triangle radius must be > 0, not {r}")
    k = r / np.sqrt(3.0)
    return polygon([(-r, -k), (r, -k), (0.0, 2 * k)])


def triangle(a: Sequence[float], b: Sequence[float], c: Sequence[float]) -> Shape:
    """The triangle with corners ``a``, ``b``, ``c`` (``[x, y]``; a 2D
    shape). Exact (a polygon).

    >>> import sdfray as sr
    >>> round(float(sr.triangle((0, 0), (2, 0), (0, 2)).eval([[-1, 0, 0]])[0]), 4)
    1.0
    """
    return polygon([a, b, c])


def trapezoid(bottom: float, top: float, height: float) -> Shape:
    """An isosceles trapezoid of full ``height`` centred on the origin,
    ``bottom`` and ``top`` its half-widths at ``y = ∓height/2`` (Quilez's
    ``sdTrapezoid(p, r1, r2, he)`` with ``he = height/2``; a 2D shape).
    Exact (a polygon).

    >>> import sdfray as sr
    >>> round(float(sr.trapezoid(1, 0.5, 1).eval([[0, 1.5, 0]])[0]), 4)
    1.0
    """
    return Shape(_native.trapezoid(number(bottom, "bottom"), number(top, "top"), number(height, "height")))


def rounded_x(width: float, radius: float) -> Shape:
    """fogleman/sdf's (Quilez's) rounded X: the two diagonals of the square
    of full side ``width``, thickened by ``radius`` (a 2D shape; scene files:
    ``rounded_x``). One node, Quilez's formula: the distance to the
    diagonals less ``radius``, exact outside and a bound inside (where the
    bars cross, the nearest edge is up to ``radius·√2`` from the centre).

    >>> import sdfray as sr
    >>> x = sr.rounded_x(2, 0.2)
    >>> x.kind, x.exactness, round(float(x.eval([[0, 0, 0]])[0]), 4)
    ('rounded_x', 'bound', -0.2)
    """
    return Shape(_native.rounded_x(number(width, "width"), number(radius, "radius")))


def vesica(radius: float, distance: float) -> Shape:
    """fogleman/sdf's (Quilez's) vesica: the lens where two circles of
    ``radius`` centred at ``(±distance, 0)`` overlap, its tips on the y axis
    (a 2D shape; scene files: ``vesica``). One node, Quilez's formula: the
    distance to the nearer tip inside the tips' cones, to the far circle
    elsewhere; exact everywhere.

    >>> import sdfray as sr
    >>> v = sr.vesica(1, 0.5)
    >>> v.kind, v.exactness, round(float(v.eval([[0, 0, 0]])[0]), 4)
    ('vesica', 'exact', -0.5)
    """
    return Shape(_native.vesica(number(radius, "radius"), number(distance, "distance")))


def line(normal: float | Sequence[float] = (0.0, 1.0), point: float | Sequence[float] = (0.0, 0.0)) -> Shape:
    """fogleman/sdf's 2D ``line``: the half-plane on the side ``normal``
    (``(x, y)``) points to, from the line through ``point`` (a 2D shape;
    scene files: ``line``). Mind the direction: inside is where
    ``(p − point)·normal > 0``, the other way round from :func:`plane`,
    whose normal points out. Exact.

    >>> import sdfray as sr
    >>> ground = sr.line((0, 1), (0, -1))
    >>> ground.eval([[3, 0, 0], [3, -2, 5]]).tolist(), ground.planar
    ([-1.0, 1.0], True)
    """
    return Shape(_native.line(_size2(normal, "normal"), _size2(point, "point")))


def _turn(a: tuple[float, float, float], b: tuple[float, float, float]) -> tuple[tuple[float, float, float], float]:
    """The least turn taking direction ``a`` to ``b``: ``(axis, degrees)``
    (about an axis across ``a`` when they are opposite)."""
    u, v = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    nu, nv = float(np.linalg.norm(u)), float(np.linalg.norm(v))
    if nu == 0.0 or nv == 0.0:
        raise InvalidParameterError("rotate_to: a and b must not be zero vectors")
    u, v = u / nu, v / nv
    cross = np.cross(u, v)
    sin, cos = float(np.linalg.norm(cross)), float(np.dot(u, v))
    if sin < 1e-12 * max(1.0, abs(cos)):
        if cos > 0:
            return (0.0, 0.0, 1.0), 0.0
        side = np.cross(u, (1.0, 0.0, 0.0) if abs(u[0]) < 0.9 else (0.0, 1.0, 0.0))
        return (float(side[0]), float(side[1]), float(side[2])), 180.0
    axis = cross / sin
    return (float(axis[0]), float(axis[1]), float(axis[2])), float(np.degrees(np.arctan2(sin, cos)))


def capped_cylinder(a: Vector, b: Vector, radius: float) -> Shape:
    """fogleman/sdf's ``capped_cylinder``: the cylinder of ``radius`` whose
    axis runs from ``a`` to ``b`` (flat ends there). sdfray's
    :func:`cylinder` (along y) turned and moved: exact.

    >>> import sdfray as sr
    >>> c = sr.capped_cylinder((0, 0, 0), (0, 0, 2), 0.5)
    >>> [round(float(v), 4) for v in c.eval([[0, 0, 3], [1, 0, 1], [0, 0, 1]])]
    [1.0, 0.5, -0.5]
    """
    pa, pb = np.asarray(vec3(a, "a", scalar=False)), np.asarray(vec3(b, "b", scalar=False))
    length = float(np.linalg.norm(pb - pa))
    if length == 0.0:
        raise InvalidParameterError("capped_cylinder: a and b must differ")
    mid = tuple(float(v) for v in (pa + pb) / 2)
    return cylinder(radius, length).rotate_to(Y, tuple(pb - pa)).translate(mid)


def capped_cone(a: Vector, b: Vector, ra: float, rb: float) -> Shape:
    """fogleman/sdf's ``capped_cone``: the cone whose axis runs from ``a``
    (radius ``ra``) to ``b`` (radius ``rb``). sdfray's :func:`cone` (along
    y) turned and moved: exact.

    >>> import sdfray as sr
    >>> c = sr.capped_cone((0, 0, 0), (0, 0, 2), 1, 0)
    >>> [round(float(v), 4) for v in c.eval([[0, 0, -1], [1.5, 0, 0]])]
    [1.0, 0.5]
    """
    pa, pb = np.asarray(vec3(a, "a", scalar=False)), np.asarray(vec3(b, "b", scalar=False))
    length = float(np.linalg.norm(pb - pa))
    if length == 0.0:
        raise InvalidParameterError("capped_cone: a and b must differ")
    mid = tuple(float(v) for v in (pa + pb) / 2)
    return cone(length, ra, rb).rotate_to(Y, tuple(pb - pa)).translate(mid)


def rounded_cylinder(ra: float, rb: float, h: float) -> Shape:
    """fogleman/sdf's ``rounded_cylinder``: a cylinder along z of radius
    ``ra`` and full height ``h`` whose rims are rounded by ``rb`` (Quilez's
    ``sdRoundedCylinder``): sdfray's :func:`cylinder` of radius ``ra − rb``
    and height ``h − 2rb``, rounded by ``rb``: the same (exact) values,
    reported as a bound as every ``round`` is.

    >>> import sdfray as sr
    >>> c = sr.rounded_cylinder(1, 0.2, 2)
    >>> [round(float(v), 4) for v in c.eval([[0, 0, 2], [2, 0, 0], [0, 0, 0]])]
    [1.0, 1.0, -1.0]
    """
    ra, rb, h = number(ra, "ra"), number(rb, "rb"), number(h, "h")
    if not (0 <= rb and 2 * rb < min(2 * ra, h)):
        raise InvalidParameterError("rounded_cylinder: rb must be at least 0 and less than ra and h/2")
    core = cylinder(ra - rb, h - 2 * rb).rotate_x(90)
    return core.round(rb) if rb > 0 else core


def wireframe_box(size: Vector, thickness: float) -> Shape:
    """fogleman/sdf's ``wireframe_box``: bars ``thickness`` across along the
    twelve edges of the box of full ``size`` (Quilez's ``sdBoxFrame`` with
    ``b = size/2 + thickness/2``, ``e = thickness/2``), as the union of the
    twelve bars: the same values as fogleman/sdf's (exact outside, a bound
    inside where bars meet).

    >>> import sdfray as sr
    >>> f = sr.wireframe_box((2, 2, 2), 0.2)
    >>> [round(float(v), 4) for v in f.eval([[1, 1, 0], [0, 0, 0], [1, 1, 2]])]
    [-0.1, 1.2728, 0.9]
    """
    sx, sy, sz = vec3(size, "size")
    t = number(thickness, "thickness")
    if not (t > 0 and min(sx, sy, sz) > 0):
        raise InvalidParameterError("wireframe_box: size and thickness must be positive")
    half = (sx / 2, sy / 2, sz / 2)
    bars = []
    for axis in range(3):
        extent = [t, t, t]
        extent[axis] = 2 * half[axis] + t
        for s1 in (-1, 1):
            for s2 in (-1, 1):
                at = [0.0, 0.0, 0.0]
                others = [i for i in range(3) if i != axis]
                at[others[0]], at[others[1]] = s1 * half[others[0]], s2 * half[others[1]]
                bars.append(box(tuple(extent)).translate(tuple(at)))
    return union(*bars)


def _planes(normals: Iterable[tuple[float, float, float]], offset: float) -> Shape:
    return intersection(*[plane(n, offset) for n in normals])


def _cyclic(x: float, y: float) -> list[tuple[float, float, float]]:
    """The twelve vectors (±x, ±y, 0) and their cyclic shifts."""
    out = []
    for sx in (x, -x):
        for sy in (y, -y):
            out += [(sx, sy, 0.0), (0.0, sx, sy), (sy, 0.0, sx)]
    return out


def tetrahedron(r: float) -> Shape:
    """fogleman/sdf's ``tetrahedron``: the intersection of the four planes
    of its faces, normals ``(1, 1, −1)``, ``(−1, −1, −1)``, ``(1, −1, 1)``,
    ``(−1, 1, 1)`` over √3, each ``r/√3`` from the centre (the same values
    as fogleman/sdf's: a bound).

    >>> import sdfray as sr
    >>> round(float(sr.tetrahedron(1).eval([[0, 0, 0]])[0]), 4)
    -0.5774
    """
    r = number(r, "r")
    if not r > 0:
        raise InvalidParameterError("tetrahedron: r must be positive")
    return _planes([(1, 1, -1), (-1, -1, -1), (1, -1, 1), (-1, 1, 1)], r / np.sqrt(3))


def dodecahedron(r: float) -> Shape:
    """fogleman/sdf's ``dodecahedron``: the intersection of the twelve face
    planes, the faces ``r·x`` from the centre, ``(x, y, 0)`` the unit
    vector along ``(φ, 1, 0)`` (the same values as fogleman/sdf's: a bound).

    >>> import sdfray as sr
    >>> round(float(sr.dodecahedron(1).eval([[0, 0, 0]])[0]), 4)
    -0.8507
    """
    r = number(r, "r")
    if not r > 0:
        raise InvalidParameterError("dodecahedron: r must be positive")
    n = np.array([(1 + np.sqrt(5)) / 2, 1.0])
    x, y = n / np.linalg.norm(n)
    return _planes(_cyclic(float(x), float(y)), float(x) * r)


def icosahedron(r: float) -> Shape:
    """fogleman/sdf's ``icosahedron``: the intersection of its twenty face
    planes (twelve along the cyclic shifts of ``(±x, ±y, 0)``, ``(x, y)``
    the unit vector along ``((√5 + 3)/2, 1)``, and eight along ``(±1, ±1,
    ±1)/√3``), all ``0.85065·r·x`` from the centre (the same values as
    fogleman/sdf's: a bound).

    >>> import sdfray as sr
    >>> round(float(sr.icosahedron(1).eval([[0, 0, 0]])[0]), 4)
    -0.7947
    """
    r = number(r, "r")
    if not r > 0:
        raise InvalidParameterError("icosahedron: r must be positive")
    r *= 0.8506507174597755
    n = np.array([(np.sqrt(5) + 3) / 2, 1.0])
    x, y = n / np.linalg.norm(n)
    corners = [(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)]
    return _planes(_cyclic(float(x), float(y)) + corners, float(x) * r)


def _size2(size: float | Sequence[float], name: str) -> tuple[float, float]:
    if is_number(size):
        v = number(size, name)
        return (v, v)
    items = list(size)  # type: ignore[arg-type]
    if len(items) != 2:
        raise InvalidParameterError(f"{name} must be a number or two numbers, not {size!r}")
    return (number(items[0], name), number(items[1], name))


def _bound(value: float | None, name: str) -> float | None:
    return None if value is None else number(value, name)


def slab(
    x0: float | None = None,
    y0: float | None = None,
    z0: float | None = None,
    x1: float | None = None,
    y1: float | None = None,
    z1: float | None = None,
    k: float | None = None,
) -> Shape:
    """The region ``x0 < x < x1``, ``y0 < y < y1``, ``z0 < z < z1`` for the
    bounds given (fogleman/sdf's ``slab``), smooth with radius ``k`` where its
    planes meet. Exact across one axis, a bound where several meet.

    >>> import sdfray as sr
    >>> sr.slab(z0=0, z1=1).eval([[5, 5, 0.25]]).tolist()
    [-0.25]
    """
    lo = (_bound(x0, "x0"), _bound(y0, "y0"), _bound(z0, "z0"))
    hi = (_bound(x1, "x1"), _bound(y1, "y1"), _bound(z1, "z1"))
    return Shape(_native.slab(lo, hi, 0.0 if k is None else number(k, "k")))


def cylinder(radius: float, height: float) -> Shape:
    """A capped cylinder along y of ``radius`` and full ``height``.

    >>> import sdfray as sr
    >>> sr.cylinder(0.5, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.cylinder(number(radius, "radius"), number(height, "height")))


def cone(height: float, bottom: float, top: float = 0.0) -> Shape:
    """A capped cone along y: radius ``bottom`` at ``y = −height/2``, ``top`` at ``+height/2``.

    >>> import sdfray as sr
    >>> sr.cone(2, 1).eval([[0, -2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.cone(number(height, "height"), number(bottom, "bottom"), number(top, "top")))


def plane(normal: Vector = (0.0, 1.0, 0.0), offset: float = 0.0) -> Shape:
    """The half-space ``n·p − offset ≤ 0`` (``normal`` is normalized).

    >>> import sdfray as sr
    >>> sr.plane((0, 2, 0), 1).eval([[5, 3, 5]]).tolist()
    [2.0]
    """
    return Shape(_native.plane(vec3(normal, "normal", scalar=False), number(offset, "offset")))


def ellipsoid(radii: Vector) -> Shape:
    """An ellipsoid with semi-axes ``radii`` (a distance bound, not exact).

    >>> import sdfray as sr
    >>> sr.ellipsoid((2, 1, 1)).eval([[2, 0, 0]]).tolist()
    [0.0]
    """
    return Shape(_native.ellipsoid(vec3(radii, "radii")))


def octahedron(size: float = 1.0) -> Shape:
    """A regular octahedron with vertices at distance ``size`` from the centre.

    >>> import sdfray as sr
    >>> round(float(sr.octahedron(1).eval([[1, 0, 0]])[0]), 6)
    0.0
    """
    return Shape(_native.octahedron(number(size, "size")))


def hex_prism(radius: float, height: float) -> Shape:
    """A hexagonal prism along y: inradius ``radius`` in xz, full ``height``.

    >>> import sdfray as sr
    >>> sr.hex_prism(1, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.hex_prism(number(radius, "radius"), number(height, "height")))


def tri_prism(radius: float, height: float) -> Shape:
    """A triangular prism along y: equilateral triangle of inradius ``radius`` in xz.

    >>> import sdfray as sr
    >>> sr.tri_prism(1, 2).eval([[0, 2, 0]]).tolist()
    [1.0]
    """
    return Shape(_native.tri_prism(number(radius, "radius"), number(height, "height")))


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
        raise type_error("text", "a string", text)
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
    a_parts: list[npt.NDArray[np.float32]] = []
    b_parts: list[npt.NDArray[np.float32]] = []
    if points is not None:
        pts = np.asarray(array3(points, "points"), dtype=np.float32)
        a_parts.append(pts)
        b_parts.append(pts)
    if segments is not None:
        seg = numeric_array(segments, "segments").astype(np.float32)
        if seg.ndim != 3 or seg.shape[1:] != (2, 3):
            raise InvalidParameterError(f"segments must have shape (M, 2, 3), not {seg.shape}")
        a_parts.append(seg[:, 0, :])
        b_parts.append(seg[:, 1, :])
    if not a_parts:
        raise ShapeError("blobs needs points or segments")
    a = np.ascontiguousarray(np.concatenate(a_parts), dtype=np.float32)
    b = np.ascontiguousarray(np.concatenate(b_parts), dtype=np.float32)
    n = a.shape[0]

    def per_skeleton(value: Any, name: str) -> npt.NDArray[np.float32]:
        if is_number(value):
            return np.full(n, number(value, name), dtype=np.float32)
        arr = numeric_array(value, name).astype(np.float32)
        if arr.shape != (n,):
            raise InvalidParameterError(f"{name} must be one number or {n} numbers (one per skeleton), not shape {arr.shape}")
        return np.ascontiguousarray(arr)

    if not isinstance(falloff, str):
        raise type_error("falloff", "a string", falloff)
    return Shape(
        _native.blobs(
            a, b, per_skeleton(radius, "radius"), per_skeleton(energy, "energy"), falloff, number(threshold, "threshold")
        )
    )


