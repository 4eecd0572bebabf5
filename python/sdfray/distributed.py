"""Rendering, tracing and baking on a Dask cluster (``dask.distributed``):
many frames, one large image in tiles, millions of rays, many meshes.

Install the extra (``pip install "sdfray[dask]"``, or ``pip install ".[dask]"``
from a checkout); every worker needs the same sdfray. The shape goes to the
workers once (scattered to all of them), then each task names it; frames
and tiles come back as :class:`~sdfray.Image` and are byte for byte what a
render on one machine gives. Dask reruns the tasks of a worker that dies, so
a job survives the loss of workers while one is left.

>>> import sdfray as sr
>>> from sdfray import distributed as sd
>>> from distributed import Client
>>> client = Client(processes=False, n_workers=1, threads_per_worker=2, dashboard_address=None)
>>> shape = sr.sphere(1) | sr.box(0.8).translate((1, 0, 0))
>>> cameras = sd.orbit(sr.Camera(position=(0, 1, 4)), frames=4)
>>> frames = sd.render_frames(shape, cameras, client, width=32, height=24)
>>> [f.rgb.shape for f in frames] == [(24, 32, 3)] * 4
True
>>> big = sd.render_tiles(shape, cameras[0], client, width=96, height=80, tile=64)
>>> bool((big.rgb == sr.render(shape, cameras[0], 96, 80).rgb).all())
True
>>> client.close()

Also here: :func:`trace_rays` (dask arrays of rays in, dask arrays of hits
out), :func:`bake_many` (one ``.sdfgrid`` per mesh, written by the workers)
and :func:`connect` (a client for a scheduler's address, with a timeout and
a :class:`~sdfray.DistributedError` when it cannot be reached). The command
line's ``sdfray render --dask ADDRESS`` runs ``python3 -m sdfray.distributed``
(see :func:`main`).

Not done yet: shapes holding voxel grids other than a whole :class:`Grid`
cannot be pickled (save the grid where the workers can read it and load it
there); :func:`bake_many` needs a file system that the workers share.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile
import time
from collections.abc import Iterable, Sequence
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import numpy.typing as npt

from . import _native
from ._args import integer, number
from ._errors import DistributedError, InvalidParameterError, SdfIOError
from ._grid import bake
from ._render import Camera, Hits, Image, render, trace
from ._scene import Scene, load
from ._shapes import Shape, _native_of

if TYPE_CHECKING:  # pragma: no cover - types only
    import dask.array
    from distributed import Client

__all__ = [
    "DistributedHits",
    "bake_many",
    "connect",
    "main",
    "orbit",
    "render_frames",
    "render_tiles",
    "save_frames",
    "trace_rays",
]

#: Seconds :func:`connect` waits for a scheduler by default.
CONNECT_TIMEOUT = 10.0


def _dask() -> Any:
    """The ``distributed`` module, or a :class:`DistributedError` saying how
    to install it."""
    try:
        import dask.array  # noqa: F401
        import distributed
    except ImportError as e:
        raise DistributedError(
            f"sdfray.distributed needs dask and distributed ({e}): pip install \"sdfray[dask]\""
        ) from e
    return distributed


def connect(address: str, timeout: float = CONNECT_TIMEOUT) -> Client:
    """A :class:`distributed.Client` of the scheduler at ``address``
    (``"tcp://host:8786"``), or a :class:`~sdfray.DistributedError` naming
    the address once ``timeout`` seconds have passed without reaching it.

    >>> import sdfray as sr
    >>> from sdfray import distributed as sd
    >>> try:
    ...     sd.connect("tcp://127.0.0.1:9", timeout=1)
    ... except sr.DistributedError as e:
    ...     print(str(e)[:52])
    cannot reach the Dask scheduler at tcp://127.0.0.1:9
    """
    distributed = _dask()
    if not isinstance(address, str) or not address:
        raise InvalidParameterError(f"address must be a scheduler address such as 'tcp://host:8786', not {address!r}")
    seconds = number(timeout, "timeout")
    if not seconds > 0:
        raise InvalidParameterError(f"timeout must be a number of seconds above zero, not {timeout!r}")
    try:
        client = cast("Client", distributed.Client(address, timeout=seconds, set_as_default=False))
    except (OSError, TimeoutError, ValueError) as e:
        raise DistributedError(
            f"cannot reach the Dask scheduler at {address} within {seconds:g} s ({type(e).__name__}: {e}); "
            "is it running (dask scheduler), and is the address right?"
        ) from e
    return client


def _client(client: Any) -> Any:
    """``client`` itself, or a client connected to it when it is an address
    (dask's API is untyped: the client is ``Any`` inside this module)."""
    distributed = _dask()
    if isinstance(client, str):
        return connect(client)
    if not isinstance(client, distributed.Client):
        raise TypeError(f"client must be a distributed.Client or a scheduler address, not {type(client).__name__}")
    return client


def _scene_parts(scene_or_shape: Scene | Shape, settings: dict[str, Any]) -> tuple[Shape, dict[str, Any]]:
    """The shape and the render settings (the scene's, then ``settings``)."""
    if isinstance(scene_or_shape, Scene):
        params: dict[str, Any] = {**scene_or_shape.settings, **settings}
        if scene_or_shape.lights is not None and "lights" not in params:
            params["lights"] = [dict(light) for light in scene_or_shape.lights]
        return scene_or_shape.shape, params
    if isinstance(scene_or_shape, Shape):
        return scene_or_shape, dict(settings)
    raise TypeError(f"scene_or_shape must be an sdfray.Scene or sdfray.Shape, not {type(scene_or_shape).__name__}")


def _size(params: dict[str, Any]) -> tuple[int, int]:
    width = integer(params.pop("width", 512), "width")
    height = integer(params.pop("height", 512), "height")
    if width < 1 or height < 1:
        raise InvalidParameterError(f"width and height must be at least 1 pixel, not {width}x{height}")
    return width, height


def _scatter(client: Any, shape: Shape) -> Any:
    """The shape, sent once to every worker (so that losing one keeps it)."""
    return client.scatter(shape, broadcast=True, hash=False)


def _results(futures: list[Any]) -> list[Any]:
    """The futures' results in their order, each fetched as soon as its task
    ends (so that the transfers overlap the work still running; ``gather``
    would fetch them all after the last task)."""
    distributed = _dask()
    where = {f.key: i for i, f in enumerate(futures)}
    out: list[Any] = [None] * len(futures)
    for future, result in distributed.as_completed(futures, with_results=True):
        out[where[future.key]] = result
    return out


def _render_frame(shape: Shape, camera: Camera, width: int, height: int, params: dict[str, Any]) -> Image:
    return render(shape, camera, width, height, **params)


def render_frames(
    scene_or_shape: Scene | Shape,
    cameras: Sequence[Camera],
    client: Client | str,
    **settings: Any,
) -> list[Image]:
    """Renders one :class:`~sdfray.Image` per camera on the workers of
    ``client`` (a :class:`distributed.Client` or a scheduler's address), in
    the order of ``cameras``. ``settings`` are :func:`~sdfray.render`'s
    (``width``, ``height``, ``method``, ...); for a :class:`~sdfray.Scene`
    they override its own, and its lights are used. Each frame is what
    :func:`~sdfray.render` gives on one machine, byte for byte.

    >>> import sdfray as sr
    >>> from sdfray import distributed as sd
    >>> from distributed import Client
    >>> with Client(processes=False, n_workers=1, dashboard_address=None) as client:
    ...     cams = [sr.Camera(position=(x, 0, 4)) for x in (-1, 0, 1)]
    ...     frames = sd.render_frames(sr.sphere(1), cams, client, width=16, height=16)
    >>> len(frames), frames[1].rgb.shape
    (3, (16, 16, 3))
    """
    c = _client(client)
    shape, params = _scene_parts(scene_or_shape, settings)
    width, height = _size(params)
    cams = list(cameras)
    for i, cam in enumerate(cams):
        if not isinstance(cam, Camera):
            raise TypeError(f"cameras[{i}] must be an sdfray.Camera, not {type(cam).__name__}")
    if not cams:
        return []
    remote = _scatter(c, shape)
    futures = [c.submit(_render_frame, remote, cam, width, height, params, pure=False) for cam in cams]
    images: list[Image] = _results(futures)
    return images


def _render_window(
    shape: Shape, camera: Camera, width: int, height: int, window: tuple[int, int, int, int], params: dict[str, Any]
) -> Image:
    return render(shape, camera, width, height, window=window, **params)


def render_tiles(
    scene_or_shape: Scene | Shape,
    camera: Camera | None,
    client: Client | str,
    *,
    tile: int = 512,
    **settings: Any,
) -> Image:
    """Renders one ``width × height`` image (from ``settings``, or the
    scene's) in tiles of ``tile × tile`` pixels on the workers and joins
    them: the pixels are those of :func:`~sdfray.render` on one machine, byte
    for byte, and the statistics their sums (``stats["tiles"]`` counts the
    tiles; ``time_ms`` is the wall time of the whole job). ``camera`` is the
    scene's when ``None``.

    ``tile`` must be a multiple of the tracer's tiles: the coarsest
    spatial-pruning tile (``prune_tiles[0]``, 64 by default) or
    ``cone_tile``; any size works with ``prune=False``. Other sizes raise
    :class:`~sdfray.InvalidParameterError` before any work is sent.

    >>> import sdfray as sr
    >>> from sdfray import distributed as sd
    >>> from distributed import Client
    >>> with Client(processes=False, n_workers=1, dashboard_address=None) as client:
    ...     img = sd.render_tiles(sr.torus(1, 0.3), sr.Camera(position=(0, 2, 3)), client,
    ...                           width=100, height=70, tile=64)
    >>> img.rgb.shape, img.stats["tiles"]
    ((70, 100, 3), 4)
    """
    c = _client(client)
    shape, params = _scene_parts(scene_or_shape, settings)
    if camera is None:
        camera = scene_or_shape.camera if isinstance(scene_or_shape, Scene) else Camera()
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be an sdfray.Camera, not {type(camera).__name__}")
    width, height = _size(params)
    side = integer(tile, "tile")
    if side < 1:
        raise InvalidParameterError(f"tile must be at least 1 pixel, not {side}")
    windows = [
        (x, y, min(side, width - x), min(side, height - y))
        for y in range(0, height, side)
        for x in range(0, width, side)
    ]
    # Every tile checked here: a size the tracer's tiles do not divide
    # fails before anything is sent, with the renderer's own reason.
    native = _native_of(shape)
    for w in windows:
        _native.check_window(native, width, height, w, **params)
    start = time.perf_counter()
    remote = _scatter(c, shape)
    futures = [
        c.submit(_render_window, remote, camera, width, height, w, params, pure=False) for w in windows
    ]
    parts: list[Image] = _results(futures)
    return _join(parts, windows, width, height, time.perf_counter() - start)


#: The per-pixel arrays of an :class:`Image`: the name ``Image`` is built
#: from, and the attribute it keeps the array in.
_IMAGE_ARRAYS = (
    ("rgb", "rgb"),
    ("depth", "depth"),
    ("normal", "normal"),
    ("iterations", "steps"),
    ("evals", "evals"),
    ("bound_evals", "bound_evals"),
    ("outcome", "outcome"),
    ("coverage", "coverage"),
)


def _join(parts: list[Image], windows: list[tuple[int, int, int, int]], width: int, height: int, seconds: float) -> Image:
    """The image of ``width × height`` whose ``windows`` are ``parts``."""
    first = parts[0]
    arrays: dict[str, Any] = {}
    for name, attr in _IMAGE_ARRAYS:
        a = getattr(first, attr)
        arrays[name] = np.empty((height, width) + a.shape[2:], dtype=a.dtype)
    for (x, y, w, h), part in zip(windows, parts):
        for name, attr in _IMAGE_ARRAYS:
            arrays[name][y : y + h, x : x + w] = getattr(part, attr)
    arrays["stats"] = json.dumps(_join_stats([p.stats for p in parts], width, height, seconds))
    return Image(arrays)


#: Statistics every tile has alike (not summed).
_SAME_STATS = ("color_parts", "color_parts_dropped", "tape_len", "tape_registers", "threads", "settings")


def _join_stats(stats: list[dict[str, Any]], width: int, height: int, seconds: float) -> dict[str, Any]:
    """The statistics of the whole image from its tiles': counts summed,
    maxima and means over every pixel, times summed (``time_ms`` is the
    job's wall time)."""
    out: dict[str, Any] = {k: stats[0][k] for k in _SAME_STATS if k in stats[0]}
    pixels = sum(int(s["pixels"]) for s in stats)
    # Means are per ray: several per pixel with samples per pixel.
    rays = sum(int(s.get("samples", s["pixels"])) for s in stats)
    for key, value in stats[0].items():
        if key in out or key.startswith("mean_") or key in ("width", "height", "prune"):
            continue
        if isinstance(value, dict) and "sum" in value:
            total = sum(int(s[key]["sum"]) for s in stats)
            out[key] = {"sum": total, "mean": total / max(rays, 1), "max": max(int(s[key]["max"]) for s in stats)}
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = sum(s[key] for s in stats)
    out.update(width=width, height=height, pixels=pixels, time_ms=seconds * 1e3, tiles=len(stats))
    prunes = [s.get("prune") for s in stats]
    if all(p is not None for p in prunes):
        out["prune"] = _join_prune([p for p in prunes if p is not None])
    else:
        out["prune"] = None
    return out


def _join_prune(reports: list[dict[str, Any]]) -> dict[str, Any]:
    """Spatial pruning's report of the whole image from its tiles'."""
    first = reports[0]
    out: dict[str, Any] = {}
    for key in ("tiles", "tiles_empty"):
        out[key] = [sum(r[key][i] for r in reports) for i in range(len(first[key]))]
    for key in (
        "slabs",
        "slabs_empty",
        "interval_evals",
        "gradient_evals",
        "chunks",
        "chunks_empty",
        "traced_tiles",
    ):
        out[key] = sum(int(r[key]) for r in reports)
    out["tiles_empty_fraction"] = sum(out["tiles_empty"]) / max(sum(out["tiles"]), 1)
    out["slabs_empty_fraction"] = out["slabs_empty"] / max(out["slabs"], 1)
    traced = [r for r in reports if r["traced_tiles"]]
    out["tile_tape_len_mean"] = sum(r["tile_tape_len_mean"] * r["traced_tiles"] for r in traced) / max(
        out["traced_tiles"], 1
    )
    out["tile_tape_len_min"] = min((r["tile_tape_len_min"] for r in traced), default=0)
    out["tile_tape_len_max"] = max((r["tile_tape_len_max"] for r in traced), default=0)
    return out


#: The fields of a traced block, one record per ray.
_HIT_DTYPE = np.dtype(
    [
        ("t", np.float32),
        ("iterations", np.uint32),
        ("evals", np.uint32),
        ("bound_evals", np.uint32),
        ("outcome", np.uint8),
        ("certified", np.bool_),
    ]
)


def _trace_block(
    origins: npt.NDArray[Any], directions: npt.NDArray[Any], shape: Shape, params: dict[str, Any]
) -> npt.NDArray[Any]:
    """One chunk of rays traced: a record array (``_HIT_DTYPE``) per ray."""
    hits = trace(shape, origins, directions, **params)
    out = np.empty(len(hits), dtype=_HIT_DTYPE)
    for name in _HIT_DTYPE.names or ():
        out[name] = getattr(hits, name)
    return out


class DistributedHits:
    """What :func:`trace_rays` returns: lazy dask arrays ``t``,
    ``iterations``, ``evals``, ``bound_evals``, ``outcome`` and
    ``certified``, each ``(N,)`` and chunked like the rays, computed
    together (each chunk traced once) by :meth:`compute`, which gathers them
    into a :class:`~sdfray.Hits`."""

    __slots__ = ("_client", "_records", "bound_evals", "certified", "evals", "iterations", "outcome", "t")

    def __init__(self, records: dask.array.Array, client: Any) -> None:
        self._records = records
        self._client = client
        self.t: dask.array.Array = records["t"]
        self.iterations: dask.array.Array = records["iterations"]
        self.evals: dask.array.Array = records["evals"]
        self.bound_evals: dask.array.Array = records["bound_evals"]
        self.outcome: dask.array.Array = records["outcome"]
        self.certified: dask.array.Array = records["certified"]

    def compute(self) -> Hits:
        """Traces every chunk on the workers and returns the :class:`~sdfray.Hits`."""
        records: npt.NDArray[Any] = self._client.compute(self._records).result()
        return Hits(
            np.ascontiguousarray(records["t"]),
            np.ascontiguousarray(records["iterations"]),
            np.ascontiguousarray(records["evals"]),
            np.ascontiguousarray(records["bound_evals"]),
            np.ascontiguousarray(records["outcome"]),
            np.ascontiguousarray(records["certified"]),
        )

    def __len__(self) -> int:
        return int(self._records.shape[0])

    def __repr__(self) -> str:
        return f"<sdfray.distributed.DistributedHits {len(self)} rays in {self._records.npartitions} chunks>"


def trace_rays(
    shape: Shape,
    origins: Any,
    directions: Any,
    client: Client | str,
    *,
    chunk: int = 262_144,
    method: str | None = None,
    **params: Any,
) -> DistributedHits:
    """Traces rays on the workers: ``origins`` and ``directions`` are ``(N,
    3)`` numpy or dask arrays (dask ones keep their row chunks, numpy ones
    are cut into chunks of ``chunk`` rays), ``method`` and ``params`` are
    :func:`~sdfray.trace`'s. Returns :class:`DistributedHits`, lazy dask
    arrays built with ``map_blocks``: nothing is traced until they are
    computed, and then each value equals what :func:`~sdfray.trace` gives on
    one machine.

    >>> import sdfray as sr
    >>> from sdfray import distributed as sd
    >>> from distributed import Client
    >>> o, d = sr.Camera().rays(64, 64)
    >>> with Client(processes=False, n_workers=1, dashboard_address=None) as client:
    ...     hits = sd.trace_rays(sr.sphere(1), o, d, client, chunk=1000)
    ...     t = hits.t.compute()
    >>> bool((t == sr.trace(sr.sphere(1), o, d).t).all()), hits.t.npartitions
    (True, 5)
    """
    import dask.array

    da: Any = dask.array
    c = _client(client)
    if not isinstance(shape, Shape):
        raise TypeError(f"shape must be an sdfray.Shape, not {type(shape).__name__}")
    rows = integer(chunk, "chunk")
    if rows < 1:
        raise InvalidParameterError(f"chunk must be at least 1 ray, not {rows}")
    o = origins if isinstance(origins, da.Array) else da.from_array(np.asarray(origins), chunks=(rows, 3))
    d = directions if isinstance(directions, da.Array) else da.from_array(np.asarray(directions), chunks=(rows, 3))
    for name, a in (("origins", o), ("directions", d)):
        if a.ndim != 2 or a.shape[1] != 3:
            raise InvalidParameterError(f"{name} must be an (N, 3) array, not of shape {a.shape}")
    if o.shape[0] != d.shape[0]:
        raise InvalidParameterError(f"origins and directions must have as many rows ({o.shape[0]} vs {d.shape[0]})")
    o = o.rechunk({1: 3})
    d = d.rechunk({0: o.chunks[0], 1: 3})
    remote = _scatter(c, shape)
    kwargs = dict(params, method=method)
    records = da.map_blocks(
        _trace_block, o, d, remote, kwargs, dtype=_HIT_DTYPE, drop_axis=1, chunks=(o.chunks[0],),
        meta=np.empty((0,), dtype=_HIT_DTYPE),
    )
    return DistributedHits(records, c)


def _bake_one(name: str, mesh: bytes, params: dict[str, Any]) -> bytes:
    """On a worker: the ``.sdfgrid`` bytes of the mesh file ``mesh`` (named
    ``name``, whose extension says its format), baked with ``params``."""
    with tempfile.TemporaryDirectory(prefix="sdfray-bake-") as folder:
        source = os.path.join(folder, name)
        with open(source, "wb") as f:
            f.write(mesh)
        target = os.path.join(folder, "grid.sdfgrid")
        bake(source, **params).save(target)
        with open(target, "rb") as f:
            return f.read()


def _write_atomic(path: str, data: bytes) -> None:
    """Writes ``data`` to ``path`` through a temporary file beside it."""
    fd, tmp = tempfile.mkstemp(prefix=".sdfray-", suffix=".sdfgrid", dir=os.path.dirname(path))
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def bake_many(
    paths: Iterable[str | os.PathLike[str]],
    client: Client | str,
    *,
    resolution: int = 128,
    out_dir: str | os.PathLike[str] | None = None,
    **params: Any,
) -> list[str]:
    """Bakes each mesh of ``paths`` (OBJ, STL, PLY, OFF) on the workers
    into a ``.sdfgrid`` named after it (``bunny.obj`` → ``bunny.sdfgrid``)
    beside it, or in ``out_dir``; returns the written paths, in order.
    ``params`` are :func:`~sdfray.bake`'s (``storage``, ``band``, ``mips``).

    The meshes are read here and sent to the workers, which send the grids
    back: the workers need no access to these files (no shared file system).
    Each grid is written here atomically (a temporary file renamed into
    place) once it arrives, so a worker lost half way leaves no partial grid.

    >>> import sdfray as sr, tempfile, os
    >>> from sdfray import distributed as sd
    >>> from distributed import Client
    >>> with tempfile.TemporaryDirectory() as d, Client(processes=False, n_workers=1, dashboard_address=None) as client:
    ...     sr.sphere(1).save(os.path.join(d, "ball.stl"), resolution=16)
    ...     written = sd.bake_many([os.path.join(d, "ball.stl")], client, resolution=16)
    ...     [os.path.basename(p) for p in written], sr.load_grid(written[0]).dims[0] > 1
    (['ball.sdfgrid'], True)
    """
    c = _client(client)
    res = integer(resolution, "resolution")
    sources = [os.path.abspath(os.fspath(p)) for p in paths]
    targets = []
    for s in sources:
        if not os.path.isfile(s):
            raise InvalidParameterError(f"bake_many: {s} is not a file")
        folder = os.path.abspath(os.fspath(out_dir)) if out_dir is not None else os.path.dirname(s)
        if not os.path.isdir(folder):
            raise SdfIOError(f"bake_many: {folder} is not a folder")
        targets.append(os.path.join(folder, os.path.splitext(os.path.basename(s))[0] + ".sdfgrid"))
    if len(set(targets)) != len(targets):
        raise InvalidParameterError("bake_many: two meshes would write the same .sdfgrid (same name, same folder)")
    options = dict(params, resolution=res)
    futures = []
    for s in sources:
        with open(s, "rb") as f:
            data = f.read()
        futures.append(c.submit(_bake_one, os.path.basename(s), data, options, pure=False))
    for future, target in zip(futures, targets):
        _write_atomic(target, future.result())
    return targets


def orbit(
    camera: Camera,
    frames: int,
    *,
    degrees: float = 360.0,
    axis: tuple[float, float, float] | None = None,
) -> list[Camera]:
    """``frames`` cameras turning ``camera`` about its ``look_at`` point by
    ``degrees`` in all (a turntable: ``360`` ends one step short of the
    start, so the frames loop), about ``axis`` (default the camera's ``up``).
    The first camera is ``camera`` itself.

    >>> import sdfray as sr
    >>> from sdfray import distributed as sd
    >>> cams = sd.orbit(sr.Camera(position=(0, 0, 4)), frames=4)
    >>> [tuple(round(v, 3) + 0.0 for v in c.position) for c in cams]
    [(0.0, 0.0, 4.0), (4.0, 0.0, 0.0), (0.0, 0.0, -4.0), (-4.0, 0.0, 0.0)]
    """
    if not isinstance(camera, Camera):
        raise TypeError(f"camera must be an sdfray.Camera, not {type(camera).__name__}")
    n = integer(frames, "frames")
    if n < 1:
        raise InvalidParameterError(f"frames must be at least 1, not {n}")
    total = number(degrees, "degrees")
    k = np.array(axis if axis is not None else camera.up, dtype=np.float64)
    norm = float(np.linalg.norm(k))
    if not (math.isfinite(norm) and norm > 0):
        raise InvalidParameterError(f"axis must be a non-zero vector, not {tuple(k)}")
    k /= norm
    centre = np.array(camera.look_at, dtype=np.float64)
    arm = np.array(camera.position, dtype=np.float64) - centre
    step = total / n if abs(total) == 360.0 else (total / (n - 1) if n > 1 else 0.0)
    out = []
    for i in range(n):
        a = math.radians(step * i)
        # Rodrigues' rotation of the arm about k.
        r = arm * math.cos(a) + np.cross(k, arm) * math.sin(a) + k * float(np.dot(k, arm)) * (1 - math.cos(a))
        pos = camera.position if i == 0 else (float(centre[0] + r[0]), float(centre[1] + r[1]), float(centre[2] + r[2]))
        out.append(
            Camera(
                position=pos,
                look_at=camera.look_at,
                up=camera.up,
                fov=camera.fov,
                projection=camera.projection,
                height=camera.height,
            )
        )
    return out


def frame_paths(output: str | os.PathLike[str], frames: int) -> list[str]:
    """The file of each of ``frames`` frames for the output ``output``:
    ``turn.png`` → ``turn_0000.png``, ``turn_0001.png``, ... (four digits at
    least, more when there are more frames).

    >>> from sdfray import distributed as sd
    >>> sd.frame_paths("out/turn.png", 2)
    ['out/turn_0000.png', 'out/turn_0001.png']
    """
    stem, ext = os.path.splitext(os.fspath(output))
    digits = max(4, len(str(frames - 1)))
    return [f"{stem}_{i:0{digits}d}{ext}" for i in range(frames)]


def save_frames(images: Sequence[Image], paths: Sequence[str | os.PathLike[str]]) -> None:
    """Writes ``images[i]`` as PNG to ``paths[i]``, all or nothing: each goes
    to a temporary file beside its target first, and all are renamed into
    place once the last is written, so an error leaves none of them.

    >>> import sdfray as sr, tempfile, os
    >>> from sdfray import distributed as sd
    >>> img = sr.render(sr.sphere(1), sr.Camera(), 8, 8)
    >>> with tempfile.TemporaryDirectory() as d:
    ...     sd.save_frames([img, img], sd.frame_paths(os.path.join(d, "f.png"), 2))
    ...     sorted(os.listdir(d))
    ['f_0000.png', 'f_0001.png']
    """
    if len(images) != len(paths):
        raise InvalidParameterError(f"save_frames: {len(images)} images for {len(paths)} paths")
    for path in paths:
        if os.path.isdir(path):
            raise SdfIOError(f"{os.fspath(path)}: is a directory")
    staged: list[tuple[str, str]] = []
    try:
        for image, path in zip(images, paths):
            target = os.fspath(path)
            folder = os.path.dirname(os.path.abspath(target))
            fd, tmp = tempfile.mkstemp(prefix=".sdfray-", suffix=".png", dir=folder)
            os.close(fd)
            staged.append((tmp, target))
            image.save(tmp)
        for tmp, target in staged:
            os.replace(tmp, target)
        staged = []
    finally:
        for tmp, _ in staged:
            if os.path.exists(tmp):
                os.remove(tmp)


def _json_object(parser: argparse.ArgumentParser, flag: str, text: str | None) -> dict[str, Any]:
    """The JSON object ``text`` of ``flag`` (empty when not given)."""
    if text is None:
        return {}
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        parser.error(f"{flag} is not JSON: {e}")
    if not isinstance(value, dict):
        parser.error(f"{flag} must be a JSON object, not {text!r}")
    return cast(dict[str, Any], value)


def main(argv: Sequence[str] | None = None) -> int:
    """``python3 -m sdfray.distributed SCENE --dask ADDRESS --frames N -o
    OUT.png [...]``: renders a turntable of the scene on the scheduler's
    workers and writes ``OUT_0000.png``, ... all or nothing. The command
    line's ``sdfray render --frames N --dask ADDRESS`` runs this. Exit codes:
    0 done, 1 an sdfray error (printed), 2 bad arguments.

    >>> from sdfray import distributed as sd
    >>> sd.main(["missing.toml", "--dask", "tcp://127.0.0.1:9", "--frames", "2", "--timeout", "1"])
    1
    """
    parser = argparse.ArgumentParser(
        prog="python3 -m sdfray.distributed",
        description="Render a turntable of a scene on a Dask cluster.",
    )
    parser.add_argument("scene", help="scene file (.toml or .json)")
    parser.add_argument("--dask", required=True, metavar="ADDRESS", help="the scheduler, tcp://host:8786")
    parser.add_argument("--frames", type=int, required=True, metavar="N", help="frames of the turntable")
    parser.add_argument("--orbit", type=float, default=360.0, metavar="DEGREES", help="turn in all (default 360)")
    parser.add_argument("-o", "--output", default=None, metavar="FILE",
                        help="PNG; frames are FILE_0000.png, ... (default: the scene's name)")
    parser.add_argument("--size", default=None, metavar="WxH", help="image size (default: the scene's)")
    parser.add_argument("--method", default=None, metavar="NAME", help="tracer (default: the scene's)")
    parser.add_argument("--settings", default=None, metavar="JSON",
                        help="render settings over the scene's, as a JSON object of Scene.render's keywords")
    parser.add_argument("--camera", default=None, metavar="JSON",
                        help="camera fields over the scene's, as a JSON object of sdfray.Camera's keywords")
    parser.add_argument("--allow-path", action="append", default=[], metavar="DIR",
                        help="a further folder the scene may read files from (repeatable)")
    parser.add_argument("--timeout", type=float, default=CONNECT_TIMEOUT, metavar="SECONDS",
                        help=f"how long to wait for the scheduler (default {CONNECT_TIMEOUT:g})")
    args = parser.parse_args(argv)
    from ._errors import Error

    try:
        scene = load(args.scene, allow_paths=args.allow_path)
        overrides: dict[str, Any] = {}
        if args.size:
            try:
                w, h = (int(v) for v in args.size.lower().split("x"))
            except ValueError:
                parser.error(f"--size must be WIDTHxHEIGHT, not {args.size!r}")
            overrides.update(width=w, height=h)
        if args.method:
            overrides["method"] = args.method
        overrides.update(_json_object(parser, "--settings", args.settings))
        camera_fields = _json_object(parser, "--camera", args.camera)
        if camera_fields:
            c = scene.camera
            fields: dict[str, Any] = {
                "position": c.position, "look_at": c.look_at, "up": c.up, "fov": c.fov,
                "projection": c.projection, "height": c.height,
            }
            unknown = sorted(set(camera_fields) - set(fields))
            if unknown:
                parser.error(f"--camera: unknown fields {unknown}; expected some of {sorted(fields)}")
            scene.camera = Camera(**{**fields, **camera_fields})
        output = args.output or os.path.splitext(os.path.basename(args.scene))[0] + ".png"
        paths = frame_paths(output, args.frames)
        cameras = orbit(scene.camera, args.frames, degrees=args.orbit)
        client: Any = connect(args.dask, timeout=args.timeout)
        try:
            start = time.perf_counter()
            images = render_frames(scene, cameras, client, **overrides)
            save_frames(images, paths)
        finally:
            client.close()
    except Error as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    seconds = time.perf_counter() - start
    print(f"{paths[0]} .. {paths[-1]}: {len(paths)} frames on {args.dask} in {seconds:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
