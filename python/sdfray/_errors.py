"""The exceptions of sdfray: one class per kind of Rust error, all under
:class:`Error`.

Classes that describe bad values also derive from :class:`ValueError`, and
the file error from :class:`OSError`, so that ``except ValueError`` keeps
working in code that does not know sdfray.

>>> import sdfray as sr
>>> try:
...     sr.sphere(-1)
... except sr.InvalidParameterError as e:
...     print(e.node, e.param, e.value)
sphere radius -1.0
"""

from __future__ import annotations


class Error(Exception):
    """The base class of every error sdfray raises."""


class InvalidParameterError(Error, ValueError):
    """A parameter is out of its domain: a negative radius, a NaN in an input
    array, an unknown tracer name, an image size of zero.

    ``node``, ``param`` and ``value`` name the shape parameter when the error
    comes from a shape constructor (``None`` otherwise).
    """

    node: str | None = None
    param: str | None = None
    value: float | None = None


class ParameterTypeError(InvalidParameterError, TypeError):
    """A parameter of the wrong type: a string or a bool where a number is
    expected, a float where an integer is (``width=1.5``), a number where
    ``True`` or ``False`` is. ``param`` names it. It is also a
    :class:`TypeError`, the error Python itself raises for a wrong type.

    >>> import sdfray as sr
    >>> try:
    ...     sr.sphere("1")
    ... except sr.ParameterTypeError as e:
    ...     print(e.param, isinstance(e, TypeError), isinstance(e, sr.InvalidParameterError))
    radius True True
    """


class ShapeError(Error, ValueError):
    """A shape graph that cannot be built or compiled: an empty union, a twist
    of an unbounded shape, a graph above the size limits, ``smooth`` on a
    shape that is no union, intersection or difference."""

    node: str | None = None


class ParseError(Error, ValueError):
    """Text that could not be parsed (an expression, a ``.vm`` file).

    ``file``, ``line`` and ``column`` (1-based) say where; ``reason`` says what
    was found and what was expected.
    """

    file: str | None = None
    line: int | None = None
    column: int | None = None
    reason: str | None = None


class SceneParseError(ParseError):
    """A scene file that is not valid JSON/TOML or does not fit the schema
    (unknown field, wrong type, missing value), with ``file``, ``line`` and
    ``column``."""


class SceneError(Error, ValueError):
    """A scene that parses but makes no sense (a light without a direction or
    a position, an unknown file extension, a file above the size limit), or a
    scene that cannot be written (a shape with a node that scene files cannot
    hold, such as a voxel grid), or a scene that refers to a file outside its
    folder and every folder allowed (``allow_paths=`` of :func:`load`).
    ``file`` names the scene file, ``node_path`` the entry and ``node`` the
    kind of node, when known; ``path`` the refused file, resolved."""

    file: str | None = None
    node_path: str | None = None
    node: str | None = None
    path: str | None = None


class SdfIOError(Error, OSError):
    """A file that could not be read or written; ``path`` names it."""

    path: str | None = None


class DistributedError(Error):
    """Work that could not be sent to a Dask cluster (:mod:`sdfray.distributed`):
    a scheduler that cannot be reached within the timeout (the message names
    its address), or dask and distributed not installed."""


class DeviceError(Error):
    """A render with ``device="gpu"`` that the GPU cannot do: something it
    does not implement yet (a field without a finite Lipschitz bound with a
    tracer that needs one, grids), a model over
    the device's limits, or a device that failed. ``reason`` is one of
    ``"unsupported"``, ``"limits"``, ``"device"`` or ``"no-adapter"``.
    Refusals are raised before any adapter is looked for."""

    reason: str | None = None


class NoAdapterError(DeviceError):
    """``device="gpu"`` and no GPU adapter (no Vulkan, Metal or DX12 driver;
    Mesa's lavapipe runs anywhere)."""


class NonConservativeWarning(UserWarning):
    """The tracer asked for cannot be conservative on this field: the sphere
    family divides by a Lipschitz bound of 1 where the shape has none (give
    ``lipschitz=`` or use ``method="segment"``). Issued once per call site."""
