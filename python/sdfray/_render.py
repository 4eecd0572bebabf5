"""Cameras, tracing and rendering: :class:`Camera`, :func:`trace` and its
:class:`Hits`, :func:`render` and its :class:`Image`."""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Literal

import numpy as np
import numpy.typing as npt

from . import _native
from ._args import Points, Vector, array3, integer, number, type_error, vec3
from ._errors import InvalidParameterError, NonConservativeWarning
from ._shapes import Shape, _native_of

#: Outcome of a ray that met the surface.
HIT: int = _native.HIT
#: Outcome of a ray that left ``[t_min, t_max]`` or the shape's bounds.
MISS: int = _native.MISS
#: Outcome of a ray that used up ``max_steps`` (or could not refine its crossing).
EXHAUSTED: int = _native.EXHAUSTED
#: Outcome of a ray on which the field is NaN, or changes sign at a pole:
#: no surface can be certified there, and none is reported.
INVALID: int = _native.INVALID

#: The tracer names ``render`` and ``trace`` accept as ``method``.
METHODS: tuple[str, ...] = tuple(_native.METHODS)
#: The refiner names accepted as ``refine``.
REFINERS: tuple[str, ...] = tuple(_native.REFINERS)
#: The normal estimators accepted as ``normals``.
NORMALS: tuple[str, ...] = tuple(_native.NORMALS)


#: The signed coordinate axes by name, as ``up`` takes them.
AXES: dict[str, tuple[float, float, float]] = {
    "x": (1.0, 0.0, 0.0),
    "y": (0.0, 1.0, 0.0),
    "z": (0.0, 0.0, 1.0),
    "-x": (-1.0, 0.0, 0.0),
    "-y": (0.0, -1.0, 0.0),
    "-z": (0.0, 0.0, -1.0),
}


def _axis(up: Vector | str, name: str) -> tuple[float, float, float]:
    if isinstance(up, str):
        axis = AXES.get(up.strip().lower().lstrip("+"))
        if axis is None:
            raise InvalidParameterError(f"{name} must be one of {', '.join(AXES)} or a vector, not {up!r}")
        return axis
    return vec3(up, name, scalar=False)


def _y_up_to(axis: tuple[float, float, float], v: tuple[float, float, float]) -> tuple[float, float, float]:
    """``v`` of a y-up world turned to the world whose up is the unit ``axis``
    (the quarter or half turn that sdfray's renderer uses for the sky and
    the key light)."""
    x, y, z = v
    turns = {
        (0.0, 1.0, 0.0): (x, y, z),
        (0.0, 0.0, 1.0): (x, -z, y),
        (0.0, 0.0, -1.0): (x, z, -y),
        (1.0, 0.0, 0.0): (y, -x, z),
        (-1.0, 0.0, 0.0): (-y, x, z),
        (0.0, -1.0, 0.0): (x, -y, -z),
    }
    return turns[axis]


class Camera:
    """A camera: ``position``, ``look_at``, ``up``, and either ``fov``, the
    vertical field of view in degrees of a pinhole (``projection=
    "perspective"``, the default), or ``height``, the height in world units
    of an orthographic view (``projection="orthographic"``: parallel rays
    along the view direction from the plane through ``position``). Pixel
    (0, 0) is the top-left one and primary rays pass through pixel centres.

    >>> import sdfray as sr
    >>> cam = sr.Camera(position=(0, 0, 5), fov=30)
    >>> cam
    Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), fov=30.0)
    >>> sr.Camera(position=(0, 0, 5), projection="orthographic", height=2)
    Camera(position=(0.0, 0.0, 5.0), look_at=(0.0, 0.0, 0.0), up=(0.0, 1.0, 0.0), projection='orthographic', height=2.0)

    ``up`` is a vector or an axis name (``"z"`` for z-up models):

    >>> sr.Camera(position=(0, -5, 0), up="z").up
    (0.0, 0.0, 1.0)
    """

    __slots__ = ("fov", "height", "look_at", "position", "projection", "up")

    def __init__(
        self,
        position: Vector = (0.0, 0.0, 4.0),
        look_at: Vector = (0.0, 0.0, 0.0),
        up: Vector | str = (0.0, 1.0, 0.0),
        fov: float = 45.0,
        projection: str = "perspective",
        height: float | None = None,
    ) -> None:
        self.position = vec3(position, "position", scalar=False)
        self.look_at = vec3(look_at, "look_at", scalar=False)
        self.up = _axis(up, "up")
        self.fov = number(fov, "fov")
        if projection not in ("perspective", "orthographic"):
            raise InvalidParameterError(
                f"projection must be 'perspective' or 'orthographic', not {projection!r}"
            )
        if (projection == "orthographic") != (height is not None):
            raise InvalidParameterError(
                "an orthographic camera needs height= (the view's height in world units), "
                "and only an orthographic one takes it"
            )
        self.projection = projection
        self.height = None if height is None else number(height, "height")

    def rays(self, width: int, height: int) -> tuple[npt.NDArray[np.float32], npt.NDArray[np.float32]]:
        """The primary rays of a ``width × height`` image, row by row from the
        top-left pixel: ``(origins, directions)``, each ``(H·W, 3)`` float32,
        directions of unit length.

        >>> import sdfray as sr
        >>> o, d = sr.Camera(position=(0, 0, 4)).rays(3, 3)
        >>> o.shape, d[4].tolist()
        ((9, 3), [0.0, 0.0, -1.0])
        """
        return _native.camera_rays(
            self.position,
            self.look_at,
            self.up,
            self.fov,
            integer(width, "width"),
            integer(height, "height"),
            self.height,
        )

    def _args(
        self,
    ) -> tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float], float, float | None]:
        """Position, look-at point, up, field of view and orthographic height (or None)."""
        return (self.position, self.look_at, self.up, self.fov, self.height)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Camera):
            return NotImplemented
        return self._args() == other._args()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        lens = f"fov={self.fov}" if self.height is None else f"projection='orthographic', height={self.height}"
        return f"Camera(position={self.position}, look_at={self.look_at}, up={self.up}, {lens})"


class Hits:
    """What :func:`trace` found for each ray: ``(N,)`` arrays ``t`` (float32,
    ``inf`` unless the ray hit), ``iterations``, ``evals`` (field evaluations,
    wasted ones included), ``bound_evals`` (uint32), ``outcome`` (uint8:
    :data:`HIT`, :data:`MISS`, :data:`EXHAUSTED`, :data:`INVALID`) and
    ``certified`` (bool: false where segment tracing had to march without
    any bound, so a thin surface may have been missed).

    >>> import sdfray as sr
    >>> hits = sr.trace(sr.sphere(1), [[0, 0, -3]], [[0, 0, 1]])
    >>> hits.hit.tolist(), len(hits)
    ([True], 1)
    """

    __slots__ = ("bound_evals", "certified", "evals", "iterations", "outcome", "t")

    def __init__(
        self,
        t: npt.NDArray[np.float32],
        iterations: npt.NDArray[np.uint32],
        evals: npt.NDArray[np.uint32],
        bound_evals: npt.NDArray[np.uint32],
        outcome: npt.NDArray[np.uint8],
        certified: npt.NDArray[np.bool_],
    ) -> None:
        self.t = t
        self.iterations = iterations
        self.evals = evals
        self.bound_evals = bound_evals
        self.outcome = outcome
        self.certified = certified

    @property
    def hit(self) -> npt.NDArray[np.bool_]:
        """A boolean mask of the rays that hit."""
        hit: npt.NDArray[np.bool_] = self.outcome == HIT
        return hit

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
            "invalid": int(np.count_nonzero(self.outcome == INVALID)),
            "uncertified": int(np.count_nonzero(~self.certified)),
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
    - ``outcome``: ``(H, W)`` uint8 (:data:`HIT`, :data:`MISS`, :data:`EXHAUSTED`, :data:`INVALID`)
    - ``coverage``: ``(H, W)`` float32, the fraction of the pixel's samples
      that hit (0 or 1 with one sample per pixel): an alpha channel
    - ``stats``: a dict of sums, means, maxima (``stats["evals"]["mean"]``, with
      the shortcuts ``mean_iterations``, ``mean_evals``, ``mean_bound_evals``),
      times (``time_ms``, ``trace_ms``, ``shade_ms``) and the settings used
      (``stats["settings"]``, by the names :func:`render` and scene files
      give them: ``method``, ``max_steps``, ``beta``, ``shadows``, ``ao``, ...)

    With ``spp`` samples per pixel, ``rgb`` is their mean colour, ``depth``
    and ``normal`` those of the nearest hit among them, the counts are summed
    over them, ``outcome`` is a hit where any sample hit, and the counts in
    ``stats`` are per ray (``stats["samples"]`` rays in all).

    In Jupyter an image shows itself (``_repr_png_``).

    >>> import sdfray as sr
    >>> img = sr.render(sr.sphere(1), sr.Camera(), 32, 24)
    >>> img.width, img.height, img.normal.shape, img.steps.dtype
    (32, 24, (24, 32, 3), dtype('uint32'))
    """

    __slots__ = ("bound_evals", "coverage", "depth", "evals", "normal", "outcome", "rgb", "stats", "steps")

    def __init__(self, arrays: dict[str, Any]) -> None:
        self.rgb: npt.NDArray[np.uint8] = arrays["rgb"]
        self.depth: npt.NDArray[np.float32] = arrays["depth"]
        self.normal: npt.NDArray[np.float32] = arrays["normal"]
        self.steps: npt.NDArray[np.uint32] = arrays["iterations"]
        self.evals: npt.NDArray[np.uint32] = arrays["evals"]
        self.bound_evals: npt.NDArray[np.uint32] = arrays["bound_evals"]
        self.outcome: npt.NDArray[np.uint8] = arrays["outcome"]
        self.coverage: npt.NDArray[np.float32] = arrays["coverage"]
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
        _native.write_png(os.fspath(path), np.ascontiguousarray(self.rgb, dtype=np.uint8))

    def save_depth(self, path: str | os.PathLike[str]) -> None:
        """Writes the depth as ``.npy`` (float32, ``(H, W)``) or ``.exr`` (channel ``Z``).

        >>> import sdfray as sr, numpy as np, tempfile, os
        >>> img = sr.render(sr.sphere(1), sr.Camera(), 8, 8)
        >>> with tempfile.TemporaryDirectory() as d:
        ...     img.save_depth(os.path.join(d, "depth.npy"))
        ...     np.load(os.path.join(d, "depth.npy")).shape
        (8, 8)
        """
        _native.write_depth(os.fspath(path), np.ascontiguousarray(self.depth, dtype=np.float32))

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
        if not isinstance(colormap, str):
            raise type_error("colormap", "a string", colormap)
        _native.write_steps_map(os.fspath(path), np.ascontiguousarray(counts, dtype=np.uint32), quantity, colormap)

    def save_stats(self, path: str | os.PathLike[str]) -> None:
        """Writes :attr:`stats` as pretty JSON, atomically (a temporary file
        renamed into place, so an error leaves no file or the old one).

        >>> import sdfray as sr, json, tempfile, os
        >>> with tempfile.TemporaryDirectory() as d:
        ...     p = os.path.join(d, "stats.json")
        ...     sr.render(sr.sphere(1), sr.Camera(), 8, 8).save_stats(p)
        ...     json.load(open(p))["pixels"]
        64
        """
        _native.write_text(os.fspath(path), json.dumps(self.stats, indent=2) + "\n")

    def _repr_png_(self) -> bytes:
        return _native.encode_png(np.ascontiguousarray(self.rgb, dtype=np.uint8))

    def __repr__(self) -> str:
        s = self.stats
        return (
            f"<sdfray.Image {self.width}x{self.height}, {s['hits']} hits, "
            f"{s['evals']['mean']:.1f} evals/ray, {s['time_ms']:.1f} ms>"
        )


#: The tracer and render parameters that take a count (the rest are checked
#: by the native side, which reads every number as a float); the image size
#: is checked as an argument.
_INTEGER_PARAMS = tuple(
    name for name, kind, _ in _native.settings() if kind == "count" and name not in ("width", "height")
)


def _check_integers(params: dict[str, Any]) -> None:
    """Refuses a float, a string or a bool given for an integer parameter."""
    for name in _INTEGER_PARAMS:
        value = params.get(name)
        if value is not None:
            params[name] = integer(value, name)


def _camera_args(camera: Camera | None, up: Any = None) -> tuple[Any, ...]:
    if camera is None:
        if isinstance(up, str) and up.strip().lower().lstrip("+") in AXES:
            # The default camera of that world: turned from y up to it.
            axis = _axis(up, "up")
            camera = Camera(position=_y_up_to(axis, (0.0, 0.0, 4.0)), up=axis)
        else:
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
    method: str | None = None,
    cone_tile: int | None = None,
    refine: str | None = None,
    normals: str = "dual",
    eps: float | None = None,
    max_steps: int | None = None,
    window: tuple[int, int, int, int] | None = None,
    device: Literal["cpu", "gpu"] = "cpu",
    **params: Any,
) -> Image:
    """Renders ``shape`` seen by ``camera`` (default :class:`Camera`) into a
    ``width × height`` :class:`Image`, with the GIL released.

    ``method`` is one of :data:`METHODS` (by default ``auto-relaxed``, or
    ``segment`` where the shape has no known Lipschitz bound and no
    ``lipschitz`` is given); ``eps`` (1e-4) and ``max_steps`` (256) default
    as everywhere else; spatial pruning (interval bounds over a hierarchy of
    screen tiles, ``prune_tiles`` pixels wide, coarsest first; default
    ``(64, 16, 8)``) starts every ray where it proved the space before it
    empty and hands it a simplified tape, unless ``prune=False``;
    ``cone_tile`` puts the cone pre-pass (tiles of that many pixels) in
    front of the tracer instead; ``spp`` (1, 4, 9, …, 64) takes that many
    samples per pixel on an ``n × n`` grid of sub-pixel centres and averages
    them (anti-aliasing; pruning and the cone pass run on the samples);
    ``refine`` (one of
    :data:`REFINERS`) polishes hits; ``normals`` is one of :data:`NORMALS`.
    Other keyword parameters: ``pixel_eps``, ``t_min``, ``t_max``,
    ``lipschitz``, ``packet``, the method's own (``omega``, ``keep_omega``,
    ``force_hit`` for relaxed; ``beta`` for accelerated and auto-relaxed;
    ``kappa``, ``min_step`` for segment; ``march_step`` for march-bisect) and
    shading: ``shadows``, ``ao``, ``background`` (``"sky"`` or linear RGB),
    ``lights`` (dicts with ``direction`` or ``position``, ``color``,
    ``intensity``), ``ambient``, ``specular``; ``up``, the world's up axis
    (``"x"``, ``"y"``, ``"z"``, ``"-x"``, ``"-y"``, ``"-z"``): the sky, the
    ambient term and the default key light follow it, and without a
    ``camera`` the default one is turned to it (``up="z"`` for fogleman/sdf's
    z-up models; default: y up, the sky following the camera's up).

    >>> import sdfray as sr
    >>> z_up = sr.render(sr.sphere(1), None, 16, 16, up="z")
    >>> y_up = sr.render(sr.sphere(1), None, 16, 16)
    >>> bool(abs(z_up.rgb.astype(int) - y_up.rgb.astype(int)).max() <= 1)
    True

    ``window=(x, y, w, h)`` renders only the ``w × h`` pixels of the image
    from pixel ``(x, y)``, exactly as the whole image has them: ``x``, ``y``
    (and ``w``, ``h`` unless they reach the image's edge) must be multiples
    of the tracer's tiles, ``prune_tiles[0]`` (64) or ``cone_tile``
    (:func:`sdfray.distributed.render_tiles` is built on it).

    ``device="gpu"`` traces the rays on a GPU (any wgpu adapter: Vulkan,
    Metal, DX12, or Mesa's lavapipe) and shades them on the CPU, as
    ``sdfray render --device gpu`` does; the statistics' ``device`` names the
    adapter. The refiners and the cone pre-pass run on the GPU too. What the
    GPU does not do yet raises :class:`DeviceError` before any adapter is
    looked for (grids, fields without a finite Lipschitz bound with the
    tracers that need one); no adapter raises :class:`NoAdapterError`.
    Spatial pruning is not done on the GPU.

    >>> import sdfray as sr
    >>> try:
    ...     sr.render(sr.expr("x*x*x + y - z*z*z"), sr.Camera(), 8, 8, device="gpu", method="sphere")
    ... except sr.DeviceError as e:
    ...     e.reason
    'unsupported'
    >>> whole = sr.render(sr.sphere(1), sr.Camera(), 100, 80)
    >>> part = sr.render(sr.sphere(1), sr.Camera(), 100, 80, window=(64, 64, 36, 16))
    >>> bool((part.rgb == whole.rgb[64:, 64:]).all())
    True
    >>> img = sr.render(sr.sphere(1), sr.Camera(position=(0, 0, 4)), 33, 33, method="sphere",
    ...                 cone_tile=8, refine="itp", normals="dual")
    >>> round(float(img.depth[16, 16]), 3), img.stats["settings"]["method"]
    (3.0, 'sphere')
    >>> aa = sr.render(sr.sphere(1), sr.Camera(position=(0, 0, 4)), 33, 33, spp=4)
    >>> aa.stats["samples"], bool(((aa.coverage > 0) & (aa.coverage < 1)).any())
    (4356, True)
    """
    native = _native_of(shape)
    if _draws_2d(shape, params.pop("view", None)):
        raise InvalidParameterError(
            "render traces rays, and view asks for a 2D image: sr.render_2d(shape, width, height, bounds) draws it"
        )
    for key in ("bounds_2d", "colormap_2d"):
        if params.pop(key, None) is not None:
            raise InvalidParameterError(f"{key} is for 2D images, and render traces rays (sr.render_2d draws 2D)")
    pos, look, up, fov, ortho = _camera_args(camera, params.get("up"))
    kwargs = dict(params)
    kwargs.update(method=method, cone_tile=cone_tile, refine=refine, normals=normals, eps=eps, max_steps=max_steps)
    _check_integers(kwargs)
    area = None
    if window is not None:
        if not (isinstance(window, (tuple, list)) and len(window) == 4):
            raise type_error("window", "a tuple (x, y, width, height)", window)
        x, y, w, h = (integer(v, "window") for v in window)
        area = (x, y, w, h)
    if not isinstance(device, str):
        raise type_error("device", "a string", device)
    image = Image(
        _native.render(
            native,
            pos,
            look,
            up,
            fov,
            integer(width, "width"),
            integer(height, "height"),
            ortho,
            area,
            device,
            **kwargs,
        )
    )
    _warn_if_not_conservative(native, method, params.get("lipschitz"))
    return image


def _draws_2d(shape: Shape, view: Any) -> bool:
    """Whether the ``view`` setting (``"auto"``, ``"2d"``, ``"3d"``; None:
    3D) asks for a 2D image of ``shape``."""
    if view is None:
        return False
    if view not in ("auto", "2d", "3d"):
        raise InvalidParameterError(f'view must be "auto", "2d" or "3d", not {view!r}')
    return view == "2d" or (view == "auto" and bool(shape.planar))


def _warn_if_not_conservative(native: Any, method: str | None, lipschitz: Any) -> None:
    """Warns (:class:`NonConservativeWarning`) when ``method`` cannot be
    conservative on the shape's field; the reason comes from the library."""
    note = _native.conservative_warning(native, method, lipschitz)
    if note is not None:
        warnings.warn(note, NonConservativeWarning, stacklevel=3)


def trace(
    shape: Shape,
    origins: Points,
    directions: Points,
    method: str | None = None,
    **params: Any,
) -> Hits:
    """Traces rays with origins and unit ``directions`` (``(N, 3)`` each,
    float32 or float64; C-ordered float32 is read in place) by ``method`` (one
    of :data:`METHODS`; the default is :func:`render`'s), with the GIL released. Parameters as for
    :func:`render` (tracer ones only): ``eps``, ``max_steps``, ``t_min``,
    ``t_max``, ``refine``, ``omega``, ``beta``, ``kappa``, ``min_step``, ...

    >>> import sdfray as sr
    >>> hits = sr.trace(sr.sphere(1), [[0, 0, -3]], [[0, 0, 1]], method="segment", kappa=1.5,
    ...                 min_step=1e-3, eps=1e-4, max_steps=512)
    >>> round(float(hits.t[0]), 3), int(hits.outcome[0]) == sr.HIT
    (2.0, True)
    """
    native = _native_of(shape)
    o = array3(origins, "origins")
    d = array3(directions, "directions")
    _check_integers(params)
    hits = Hits(*_native.trace(native, o, d, method=method, **params))
    _warn_if_not_conservative(native, method, params.get("lipschitz"))
    return hits




class Image2D:
    """A 2D shape's field drawn over the xy plane by :func:`render_2d`:
    ``rgb`` ``(H, W, 3)`` uint8, the signed-distance colour map (warm
    outside, cool inside, darker towards the boundary, a dark line every
    ``band`` units of distance, the zero contour white); ``distance``
    ``(H, W)`` float32, the field at each pixel centre (z = 0); ``view``
    ``(x0, y0, x1, y1)``, the part of the plane shown (row 0 is the top,
    ``y1``). In Jupyter it shows itself.

    >>> import sdfray as sr
    >>> img = sr.render_2d(sr.circle(1), 40, 20)
    >>> img.rgb.shape, img.distance.dtype, img.view
    ((20, 40, 3), dtype('float32'), (-2.4, -1.2, 2.4, 1.2))
    """

    __slots__ = ("band", "distance", "rgb", "view")

    def __init__(self, arrays: dict[str, Any]) -> None:
        self.rgb: npt.NDArray[np.uint8] = arrays["rgb"]
        self.distance: npt.NDArray[np.float32] = arrays["distance"]
        x0, y0, x1, y1 = (round(float(v), 6) for v in arrays["view"])
        self.view: tuple[float, float, float, float] = (x0, y0, x1, y1)
        self.band: float = float(arrays["band"])

    @property
    def width(self) -> int:
        """Width in pixels."""
        return int(self.rgb.shape[1])

    @property
    def height(self) -> int:
        """Height in pixels."""
        return int(self.rgb.shape[0])

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the colour map as PNG (8-bit sRGB), atomically."""
        _native.write_png(os.fspath(path), np.ascontiguousarray(self.rgb, dtype=np.uint8))

    def _repr_png_(self) -> bytes:
        return _native.encode_png(np.ascontiguousarray(self.rgb, dtype=np.uint8))

    def __repr__(self) -> str:
        return f"<sdfray.Image2D {self.width}x{self.height} of {self.view}>"


def render_2d(
    shape: Shape,
    width: int = 512,
    height: int | None = None,
    bounds: tuple[float, float, float, float] | None = None,
    colormap: str | None = None,
) -> Image2D:
    """Draws 2D ``shape`` (:attr:`Shape.planar`: its field does not depend
    on z) over the xy plane as a signed-distance colour map, the way 2D SDFs
    are inspected; a 3D shape raises :class:`InvalidParameterError`
    (:func:`render` traces a 2D shape as a prism endless along z).

    ``bounds=(x0, y0, x1, y1)`` is the part of the plane shown; by default
    the shape's 2D box grown by 10 % of its larger side (a shape without a
    finite box: the square ``(-2, -2, 2, 2)``). Either is widened about its
    centre to the image's aspect, so pixels are square. ``height`` defaults
    to ``width``. The bands are 1, 2 or 5 times a power of ten apart, near a
    twentieth of the view's width (``img.band``). ``colormap`` (the
    ``colormap_2d`` setting) is ``"signed"`` (the default: warm outside,
    cool inside), ``"viridis"`` or ``"turbo"`` (the field from ``-m`` to
    ``m``, ``m`` its largest magnitude in the image, through the map).

    >>> import sdfray as sr
    >>> img = sr.render_2d(sr.rectangle((2, 1)) - sr.circle(0.3), 64)
    >>> float(img.distance[32, 32]) > 0, float(img.distance[32, 8]) < 0   # the hole; the bar
    (True, True)
    >>> sr.render_2d(sr.rectangle((2, 1)), 32, bounds=(0, 0, 1, 1)).view
    (0.0, 0.0, 1.0, 1.0)
    >>> sr.render_2d(sr.circle(1), 16, colormap="turbo").rgb.shape
    (16, 16, 3)
    """
    native = _native_of(shape)
    w = integer(width, "width")
    h = w if height is None else integer(height, "height")
    box: tuple[float, float, float, float] | None = None
    if bounds is not None:
        if not (isinstance(bounds, (tuple, list)) and len(bounds) == 4):
            raise type_error("bounds", "a tuple (x0, y0, x1, y1)", bounds)
        x0, y0, x1, y1 = (number(v, "bounds") for v in bounds)
        box = (x0, y0, x1, y1)
    if colormap is not None and not isinstance(colormap, str):
        raise type_error("colormap", "a name (\"signed\", \"viridis\", \"turbo\")", colormap)
    return Image2D(_native.render_2d(native, w, h, box, colormap))
