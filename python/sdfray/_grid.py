"""Sampled distance grids: :class:`Grid`, :func:`bake` and :func:`load_grid`."""

from __future__ import annotations

import os
import tempfile
from typing import Any

import numpy as np

from . import _native
from ._args import Vector, flag, integer, number, type_error
from ._errors import InvalidParameterError
from ._shapes import Shape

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

    def __reduce__(self) -> tuple[Any, ...]:
        """Pickles the grid as the bytes of its ``.sdfgrid`` file (every
        level, as :meth:`save` writes them).

        >>> import pickle, sdfray as sr
        >>> g = sr.bake(sr.sphere(1), resolution=16)
        >>> back = pickle.loads(pickle.dumps(g))
        >>> back.dims, bool((back.eval([[0.3, 0, 0]]) == g.eval([[0.3, 0, 0]])).all())
        ((17, 17, 17), True)
        """
        with tempfile.TemporaryDirectory() as folder:
            path = os.path.join(folder, "grid.sdfgrid")
            self._grid.save(path)
            with open(path, "rb") as f:
                data = f.read()
        return (_unpickle_grid, (data,))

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

    def save(
        self,
        path: str | os.PathLike[str],
        resolution: int = 128,
        *,
        region: tuple[Vector, Vector] | None = None,
        ascii: bool = False,
        algorithm: str = "dc",
    ) -> None:
        """Writes ``.sdfgrid`` (every level, checked header) or ``.npy`` (the
        finest level as float32), by the extension; ``.stl``, ``.obj``,
        ``.ply``, ``.glb`` and ``.3mf`` write the grid's surface as a mesh,
        as :meth:`Shape.save` does. Any other extension raises
        :class:`InvalidParameterError` and writes nothing.

        >>> import sdfray as sr, tempfile, os
        >>> g = sr.bake(sr.sphere(1), resolution=16)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     g.save(os.path.join(d, "s.sdfgrid"))
        ...     sr.load_grid(os.path.join(d, "s.sdfgrid")).dims
        (17, 17, 17)
        """
        if os.fspath(path).lower().endswith((".stl", ".obj", ".ply", ".glb", ".3mf")):
            super().save(path, resolution, region=region, ascii=ascii, algorithm=algorithm)
        else:
            self._grid.save(os.fspath(path))


def _unpickle_grid(data: bytes) -> Grid:
    """The grid that :meth:`Grid.__reduce__` pickled."""
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "grid.sdfgrid")
        with open(path, "wb") as f:
            f.write(data)
        return load_grid(path)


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
    res = integer(resolution, "resolution")
    if not isinstance(storage, str):
        raise type_error("storage", "a string", storage)
    band_ = number(band, "band")
    mips_ = flag(mips, "mips")
    if isinstance(source, Shape):
        lo, hi = (np.array(v, dtype=np.float64) for v in source.bounds)
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise InvalidParameterError("bake: the shape has infinite bounds; intersect it with a box first")
        grow = (hi - lo) * number(padding, "padding")
        a, b = lo - grow, hi + grow
        lo3 = (float(a[0]), float(a[1]), float(a[2]))
        hi3 = (float(b[0]), float(b[1]), float(b[2]))
        native = _native.bake_shape_grid(source._native, lo3, hi3, res, storage, band_, mips_)
    else:
        native = _native.bake_mesh(os.fspath(source), res, storage, band_, mips_)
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
