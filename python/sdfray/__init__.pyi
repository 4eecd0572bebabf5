"""Type stubs of sdfray: signed distance fields rendered by ray sampling."""

import os
from collections.abc import Iterable, Sequence
from typing import Any, ClassVar, TypeAlias

import numpy as np
import numpy.typing as npt

from . import _native
from ._errors import (
    Error as Error,
    InvalidParameterError as InvalidParameterError,
    ParseError as ParseError,
    SceneError as SceneError,
    SceneParseError as SceneParseError,
    SdfIOError as SdfIOError,
    ShapeError as ShapeError,
)

__version__: str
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

HIT: int
MISS: int
EXHAUSTED: int
METHODS: tuple[str, ...]
REFINERS: tuple[str, ...]
NORMALS: tuple[str, ...]

X: npt.NDArray[np.float64]
Y: npt.NDArray[np.float64]
Z: npt.NDArray[np.float64]
ORIGIN: npt.NDArray[np.float64]

#: Three numbers (x, y, z), or one number where a size or factor is meant.
Vector: TypeAlias = float | Sequence[float] | npt.NDArray[Any]
#: An ``(N, 3)`` array of points (float32 or float64), or nested sequences.
Points: TypeAlias = npt.NDArray[np.float32] | npt.NDArray[np.float64] | Sequence[Sequence[float]]
_Vec3: TypeAlias = tuple[float, float, float]
_PathLike: TypeAlias = str | os.PathLike[str]

class Shape:
    def __init__(
        self, native: _native.NativeShape, op: tuple[str, tuple[Shape, ...]] | None = None
    ) -> None: ...
    def __or__(self, other: Shape) -> Shape: ...
    def __and__(self, other: Shape) -> Shape: ...
    def __sub__(self, other: Shape) -> Shape: ...
    def union(self, *others: Shape, k: float = 0.0) -> Shape: ...
    def intersection(self, other: Shape, k: float = 0.0) -> Shape: ...
    def difference(self, other: Shape, k: float = 0.0) -> Shape: ...
    def smooth(self, k: float) -> Shape: ...
    def round(self, radius: float) -> Shape: ...
    def onion(self, thickness: float) -> Shape: ...
    def shell(self, thickness: float) -> Shape: ...
    def elongate(self, amount: Vector) -> Shape: ...
    def translate(self, offset: Vector) -> Shape: ...
    def rotate(self, angle: float | Vector, axis: Vector | None = None) -> Shape: ...
    def rotate_x(self, degrees: float) -> Shape: ...
    def rotate_y(self, degrees: float) -> Shape: ...
    def rotate_z(self, degrees: float) -> Shape: ...
    def scale(self, factor: Vector) -> Shape: ...
    def mirror(self, axes: str | Iterable[str] = "x") -> Shape: ...
    def repeat(self, period: Vector, count: int | Sequence[int] | None = None) -> Shape: ...
    def twist(self, rate: float) -> Shape: ...
    def bend(self, rate: float) -> Shape: ...
    def taper(self, rate: float) -> Shape: ...
    def displace(self, by: Shape | str, amplitude: float, lipschitz: float | None = None) -> Shape: ...
    def color(self, rgb: Vector) -> Shape: ...
    def eval(
        self, points: Points, out: npt.NDArray[np.float32] | None = None
    ) -> npt.NDArray[np.float32]: ...
    def __call__(
        self, points: Points, out: npt.NDArray[np.float32] | None = None
    ) -> npt.NDArray[np.float32]: ...
    def gradient(self, points: Points) -> npt.NDArray[np.float32]: ...
    def lipschitz(self) -> float: ...
    @property
    def exactness(self) -> str: ...
    @property
    def bounds(self) -> tuple[_Vec3, _Vec3]: ...
    @property
    def kind(self) -> str: ...
    @property
    def node_count(self) -> int: ...

def union(*shapes: Shape, k: float = 0.0) -> Shape: ...
def intersection(*shapes: Shape, k: float = 0.0) -> Shape: ...
def difference(*shapes: Shape, k: float = 0.0) -> Shape: ...
def sphere(radius: float = 1.0) -> Shape: ...
def box(size: Vector = 1.0) -> Shape: ...
def round_box(size: Vector, radius: float) -> Shape: ...
def torus(major: float, minor: float) -> Shape: ...
def capped_torus(major: float, minor: float, angle: float) -> Shape: ...
def capsule(a: Vector, b: Vector, radius: float) -> Shape: ...
def cylinder(radius: float, height: float) -> Shape: ...
def cone(height: float, bottom: float, top: float = 0.0) -> Shape: ...
def plane(normal: Vector = (0.0, 1.0, 0.0), offset: float = 0.0) -> Shape: ...
def ellipsoid(radii: Vector) -> Shape: ...
def octahedron(size: float = 1.0) -> Shape: ...
def hex_prism(radius: float, height: float) -> Shape: ...
def tri_prism(radius: float, height: float) -> Shape: ...
def expr(text: str) -> Shape: ...
def load_vm(path: _PathLike) -> Shape: ...
def blobs(
    points: Points | None,
    radius: float | Sequence[float] | npt.NDArray[Any] = 2.25,
    energy: float | Sequence[float] | npt.NDArray[Any] = 1.0,
    threshold: float = 0.5,
    falloff: str = "cubic",
    segments: npt.ArrayLike | None = None,
) -> Shape: ...

class Camera:
    position: _Vec3
    look_at: _Vec3
    up: _Vec3
    fov: float
    __hash__: ClassVar[None]  # type: ignore[assignment]
    def __init__(
        self,
        position: Vector = (0.0, 0.0, 4.0),
        look_at: Vector = (0.0, 0.0, 0.0),
        up: Vector = (0.0, 1.0, 0.0),
        fov: float = 45.0,
    ) -> None: ...
    def rays(
        self, width: int, height: int
    ) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]: ...
    def __eq__(self, other: object) -> bool: ...

class Hits:
    t: npt.NDArray[np.float32]
    iterations: npt.NDArray[np.uint32]
    evals: npt.NDArray[np.uint32]
    bound_evals: npt.NDArray[np.uint32]
    outcome: npt.NDArray[np.uint8]
    def __init__(
        self,
        t: npt.NDArray[np.float32],
        iterations: npt.NDArray[np.uint32],
        evals: npt.NDArray[np.uint32],
        bound_evals: npt.NDArray[np.uint32],
        outcome: npt.NDArray[np.uint8],
    ) -> None: ...
    @property
    def hit(self) -> npt.NDArray[np.bool_]: ...
    @property
    def stats(self) -> dict[str, Any]: ...
    def __len__(self) -> int: ...

class Image:
    rgb: npt.NDArray[np.uint8]
    depth: npt.NDArray[np.float32]
    normal: npt.NDArray[np.float32]
    steps: npt.NDArray[np.uint32]
    evals: npt.NDArray[np.uint32]
    bound_evals: npt.NDArray[np.uint32]
    outcome: npt.NDArray[np.uint8]
    stats: dict[str, Any]
    def __init__(self, arrays: dict[str, Any]) -> None: ...
    @property
    def width(self) -> int: ...
    @property
    def height(self) -> int: ...
    @property
    def normal_map(self) -> npt.NDArray[np.uint8]: ...
    def save(self, path: _PathLike) -> None: ...
    def save_depth(self, path: _PathLike) -> None: ...
    def save_normal_map(self, path: _PathLike) -> None: ...
    def save_steps_map(
        self, path: _PathLike, quantity: str = "evals", colormap: str = "viridis"
    ) -> None: ...
    def save_stats(self, path: _PathLike) -> None: ...
    def _repr_png_(self) -> bytes: ...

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
) -> Image: ...
def trace(
    shape: Shape,
    origins: Points,
    directions: Points,
    method: str = "relaxed",
    **params: Any,
) -> Hits: ...

class Scene:
    shape: Shape
    camera: Camera
    settings: dict[str, Any]
    lights: list[dict[str, Any]] | None
    file: str | None
    def __init__(
        self,
        shape: Shape,
        camera: Camera | None = None,
        settings: dict[str, Any] | None = None,
        lights: list[dict[str, Any]] | None = None,
    ) -> None: ...
    def render(self, **overrides: Any) -> Image: ...
    def save(self, path: _PathLike) -> None: ...

def load(path: _PathLike) -> Scene: ...

class Grid(Shape):
    def __init__(self, grid: _native.NativeGrid) -> None: ...
    @property
    def dims(self) -> tuple[int, int, int]: ...
    @property
    def voxel(self) -> float: ...
    @property
    def levels(self) -> int: ...
    @property
    def memory_bytes(self) -> int: ...
    def save(self, path: _PathLike) -> None: ...

def bake(
    source: Shape | _PathLike,
    resolution: int = 128,
    *,
    storage: str = "u8",
    band: float = 4.0,
    mips: bool = True,
    padding: float = 0.1,
) -> Grid: ...
def load_grid(path: _PathLike) -> Grid: ...
