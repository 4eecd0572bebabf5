"""Easing curves for the bends and transitions, by fogleman/sdf's names.

Each is an :class:`Ease`: pass it as ``e=`` to :meth:`Shape.bend_linear`,
:meth:`Shape.bend_radial`, :meth:`Shape.wrap_around`,
:meth:`Shape.transition_linear`, :meth:`Shape.transition_radial` or
:meth:`Shape.extrude_to`, or call it on numbers in ``[0, 1]``:

>>> import sdfray as sr
>>> sr.ease.in_out_quad([0, 0.25, 0.5, 1]).tolist()
[0.0, 0.125, 0.5, 1.0]
>>> sr.ease.out_back.slopes
(-0.357..., 4.70...)

``slopes`` is the range of the curve's slope over ``[0, 1]`` (infinite for
the ``circ`` and ``square`` curves, whose slopes are unbounded): the
Lipschitz bounds of the nodes using a curve are built from it. sdfray's
``expo`` curves are continuous: fogleman/sdf pins ``in_expo(0)`` to 0 and
``out_expo(1)`` to 1, a jump of 2⁻¹⁰.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from . import _native
from ._args import numeric_array


class Ease:
    """One easing curve ``e(t)`` on ``[0, 1]`` (``t`` outside is clamped)."""

    __slots__ = ("name",)

    def __init__(self, name: str) -> None:
        if name not in _native.ease_names():
            raise ValueError(f"unknown ease {name!r}")
        self.name = name

    def __call__(self, t: Any) -> npt.NDArray[np.float64]:
        a = numeric_array(t, "t").astype(np.float64)
        return np.array(_native.ease_eval(self.name, a.ravel().tolist()), dtype=np.float64).reshape(a.shape)

    @property
    def slopes(self) -> tuple[float, float]:
        """The least and greatest slope ``e′`` over ``[0, 1]``."""
        lo, hi, _, _ = _native.ease_ranges(self.name)
        return (lo, hi)

    @property
    def values(self) -> tuple[float, float]:
        """The least and greatest ``e`` over ``[0, 1]`` (beyond ``[0, 1]`` for
        the overshooting ``back`` and ``elastic`` curves)."""
        _, _, lo, hi = _native.ease_ranges(self.name)
        return (lo, hi)

    def __repr__(self) -> str:
        return f"sdfray.ease.{self.name}"

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Ease) and other.name == self.name

    def __hash__(self) -> int:
        return hash(self.name)


linear = Ease("linear")
in_quad = Ease("in_quad")
out_quad = Ease("out_quad")
in_out_quad = Ease("in_out_quad")
in_cubic = Ease("in_cubic")
out_cubic = Ease("out_cubic")
in_out_cubic = Ease("in_out_cubic")
in_quart = Ease("in_quart")
out_quart = Ease("out_quart")
in_out_quart = Ease("in_out_quart")
in_quint = Ease("in_quint")
out_quint = Ease("out_quint")
in_out_quint = Ease("in_out_quint")
in_sine = Ease("in_sine")
out_sine = Ease("out_sine")
in_out_sine = Ease("in_out_sine")
in_expo = Ease("in_expo")
out_expo = Ease("out_expo")
in_out_expo = Ease("in_out_expo")
in_circ = Ease("in_circ")
out_circ = Ease("out_circ")
in_out_circ = Ease("in_out_circ")
in_elastic = Ease("in_elastic")
out_elastic = Ease("out_elastic")
in_out_elastic = Ease("in_out_elastic")
in_back = Ease("in_back")
out_back = Ease("out_back")
in_out_back = Ease("in_out_back")
in_bounce = Ease("in_bounce")
out_bounce = Ease("out_bounce")
in_out_bounce = Ease("in_out_bounce")
in_square = Ease("in_square")
out_square = Ease("out_square")
in_out_square = Ease("in_out_square")

#: Every curve, in fogleman/sdf's order.
ALL: tuple[Ease, ...] = tuple(Ease(n) for n in _native.ease_names())


def _name(e: object) -> str:
    """The native name of an ``e=`` argument: an :class:`Ease` or its name."""
    if isinstance(e, Ease):
        return e.name
    if isinstance(e, str):
        return e
    from ._args import type_error

    raise type_error("e", "an sdfray.ease curve (sr.ease.linear, ...) or its name", e)
