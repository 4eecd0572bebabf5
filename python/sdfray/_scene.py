"""Scene files: :class:`Scene` and :func:`load`."""

from __future__ import annotations

import json
import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _native
from ._args import flag, integer, number, type_error
from ._errors import SceneError
from ._render import Camera, Image, Image2D, _draws_2d, render, render_2d
from ._shapes import Shape

#: The camera keys of a scene file, in the order of ``Camera._args()``
#: (``projection`` is written when ``height`` is).
_CAMERA_KEYS = ("position", "look_at", "up", "fov", "height")
#: The settings a scene file holds (its ``render`` entry), by the names
#: :func:`render` takes, and what each holds: one list for scene files, the
#: command line and Python (``sdfray_scene::SETTINGS``).
_SETTINGS = _native.settings()
_RENDER_KEYS = tuple(name for name, _, _ in _SETTINGS)
_KINDS = {name: kind for name, kind, _ in _SETTINGS}


def _check_settings(settings: dict[str, Any]) -> None:
    """Refuses a setting of the wrong type by its name (``width=1.5``,
    ``ao="yes"``), before it reaches the file."""
    for key, value in settings.items():
        if value is None:
            continue
        kind = _KINDS.get(key)
        if kind == "count":
            integer(value, key)
        elif kind == "flag":
            flag(value, key)
        elif kind == "number":
            number(value, key)
        elif kind == "text" and not isinstance(value, str):
            raise type_error(key, "a string", value)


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

    def render(self, **overrides: Any) -> Image | Image2D:
        """Renders with the scene's camera, settings and lights; keyword
        arguments override settings (``width=``, ``method=``, ...). Where
        the ``view`` setting asks for a 2D image (``"2d"``, or ``"auto"``
        for a 2D shape, as ``sdfray render`` does), the result is
        :func:`render_2d`'s :class:`Image2D` of the ``bounds_2d`` and
        ``colormap_2d`` settings.

        >>> import sdfray as sr
        >>> sr.Scene(sr.sphere(1)).render(width=8, height=8).depth.shape
        (8, 8)
        >>> flat = sr.Scene(sr.circle(1), settings={"view": "2d", "bounds_2d": [-2, -1, 2, 1]})
        >>> flat.render(width=8, height=4).view
        (-2.0, -1.0, 2.0, 1.0)
        """
        params: dict[str, Any] = {**self.settings, **overrides}
        width = params.pop("width", 512)
        height = params.pop("height", 512)
        if _draws_2d(self.shape, params.get("view")):
            bounds = params.get("bounds_2d")
            return render_2d(
                self.shape, width, height, None if bounds is None else tuple(bounds), params.get("colormap_2d")
            )
        if self.lights is not None and "lights" not in params:
            params["lights"] = [dict(light) for light in self.lights]
        return render(self.shape, self.camera, width, height, **params)

    def save(self, path: str | os.PathLike[str]) -> None:
        """Writes the scene as JSON or TOML (by the extension), atomically: a
        temporary file renamed into place, so an error leaves no file or the
        old one. Shapes built in Python are written as their tree of nodes
        (a part shared by several parents once per use; expressions as
        formula text); a shape read by :func:`load` and not replaced keeps
        its own description (``vm`` file references included, rewritten to
        name the same files from the new folder: saved elsewhere, they may lie
        outside it, and :func:`load` then needs their folder in
        ``allow_paths``). Image masks read from PNG files are written as
        ``image`` nodes naming the file from the new folder; masks made from
        arrays name no file and are refused. Camera, settings and lights are
        written as they are now.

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
        _check_settings(self.settings)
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
            # Image masks read from files are described by their absolute
            # paths: name them from the new file's folder.
            _rebase_files(desc["shape"], "", os.path.dirname(os.path.abspath(target)))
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
                              zip(_CAMERA_KEYS, self.camera._args()) if v is not None}
            if self.camera.height is not None:
                desc["camera"]["projection"] = "orthographic"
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
    """Rewrites the ``path`` of every ``vm`` and ``image`` node under
    ``node`` (a relative one read from ``src_dir``) to name the same file
    relative to ``dst_dir``; absolute paths are left alone for ``vm`` nodes
    (as written) and made relative for ``image`` nodes (as described)."""
    if isinstance(node, list):
        for child in node:
            _rebase_files(child, src_dir, dst_dir)
        return
    if not isinstance(node, dict):
        return
    kind = node.get("type")
    if kind in ("vm", "image") and isinstance(node.get("path"), str):
        p = node["path"]
        if not os.path.isabs(p) or kind == "image":
            full = os.path.normpath(os.path.join(src_dir, p))
            try:
                node["path"] = os.path.relpath(full, dst_dir)
            except ValueError:  # another drive (Windows): keep it absolute
                node["path"] = full
    for value in node.values():
        if isinstance(value, (dict, list)):
            _rebase_files(value, src_dir, dst_dir)


def load(
    path: str | os.PathLike[str],
    *,
    allow_paths: Sequence[str | os.PathLike[str]] = (),
) -> Scene:
    """Reads a ``.toml`` or ``.json`` scene file: a :class:`Scene` with the
    built shape, camera, settings and lights. Errors name the file, line and
    column (:class:`SceneParseError`) or the node (:class:`InvalidParameterError`).

    The files the scene refers to (``vm`` nodes) must lie under its folder,
    once ``..`` and symbolic links are resolved; ``allow_paths`` is a list of
    further folders they may lie under. Any other is refused before it is
    opened, with a :class:`SceneError` naming the scene, the node and the file.

    >>> import sdfray as sr, tempfile, os
    >>> with tempfile.TemporaryDirectory() as d:
    ...     p = os.path.join(d, "scene.toml")
    ...     _ = open(p, "w").write('[render]\\nmethod = "segment"\\n[shape]\\ntype = "sphere"\\nradius = 1\\n')
    ...     scene = sr.load(p)
    >>> scene.shape.kind, scene.settings["method"], scene.camera.fov
    ('sphere', 'segment', 45.0)
    """
    if isinstance(allow_paths, (str, bytes, os.PathLike)):
        raise type_error("allow_paths", "a list of folders", allow_paths)
    allowed: list[str] = []
    for folder in allow_paths:
        if not isinstance(folder, (str, os.PathLike)):
            raise type_error("allow_paths", "a list of folders", allow_paths)
        allowed.append(os.fspath(folder))
    raw = _native.load_scene(os.fspath(path), allowed)
    cam = raw["camera"]
    scene = Scene(
        Shape(raw["shape"]),
        Camera(
            cam["position"],
            cam["look_at"],
            cam["up"],
            cam["fov"],
            "perspective" if cam["height"] is None else "orthographic",
            cam["height"],
        ),
        raw["settings"],
        raw["lights"],
    )
    scene.file = raw["file"]
    scene._loaded = (
        raw["description"],
        scene.shape,
        Camera(
            *scene.camera._args()[:4], scene.camera.projection, scene.camera.height
        ),
        dict(scene.settings),
        [dict(light) for light in raw["lights"]],
    )
    return scene


