"""Arguments of every public function: numbers must be numbers (no strings,
no bools), integers must be integers (no floats), flags must be bools; file
names and file kinds are checked; the package shows only its API."""

from __future__ import annotations

import json
import os
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sdfray as sr

S = sr.sphere(1)
CAM = sr.Camera()

# (call, the name of the parameter given `bad`), for every numeric parameter.
NUMBER_PARAMS: list[tuple[str, Callable[[Any], object]]] = [
    ("radius", lambda v: sr.sphere(v)),
    ("size", lambda v: sr.box(v)),
    ("radius", lambda v: sr.round_box(4, v)),
    ("major", lambda v: sr.torus(v, 0.2)),
    ("minor", lambda v: sr.torus(2, v)),
    ("angle", lambda v: sr.capped_torus(1, 0.2, v)),
    ("radius", lambda v: sr.capsule((0, 0, 0), (1, 0, 0), v)),
    ("height", lambda v: sr.cylinder(1, v)),
    ("bottom", lambda v: sr.cone(1, v)),
    ("top", lambda v: sr.cone(1, 1, v)),
    ("offset", lambda v: sr.plane((0, 1, 0), v)),
    ("size", lambda v: sr.octahedron(v)),
    ("height", lambda v: sr.hex_prism(1, v)),
    ("radius", lambda v: sr.tri_prism(v, 1)),
    ("threshold", lambda v: sr.blobs([[0, 0, 0]], threshold=v)),
    ("radius", lambda v: sr.blobs([[0, 0, 0]], radius=v)),
    ("energy", lambda v: sr.blobs([[0, 0, 0]], energy=v)),
    ("k", lambda v: sr.union(S, S, k=v)),
    ("k", lambda v: sr.intersection(S, S, k=v)),
    ("k", lambda v: sr.difference(S, S, k=v)),
    ("k", lambda v: S.union(S, k=v)),
    ("k", lambda v: (S | S).smooth(v)),
    ("radius", lambda v: S.round(v)),
    ("thickness", lambda v: S.onion(v)),
    ("amount", lambda v: S.elongate(v)),
    ("angle", lambda v: S.rotate(v, (0, 0, 1))),
    ("angle", lambda v: S.rotate_x(v)),
    ("factor", lambda v: S.scale(v)),
    ("period", lambda v: S.repeat(v)),
    ("rate", lambda v: sr.box(1).twist(v)),
    ("rate", lambda v: sr.box(1).bend(v)),
    ("rate", lambda v: sr.box(1).taper(v)),
    ("amplitude", lambda v: S.displace("x", v)),
    ("lipschitz", lambda v: S.displace("x", 0.1, v)),
    ("rgb", lambda v: S.color(v)),
    ("fov", lambda v: sr.Camera(fov=v)),
    ("band", lambda v: sr.bake(S, 8, band=v)),
    ("padding", lambda v: sr.bake(S, 8, padding=v)),
]

# Parameters that take three numbers (a string is not a sequence of them).
VECTOR_PARAMS: list[tuple[str, Callable[[Any], object]]] = [
    ("size", lambda v: sr.box(v)),
    ("offset", lambda v: S.translate(v)),
    ("axis", lambda v: S.rotate(10, v)),
    ("a", lambda v: sr.capsule(v, (1, 0, 0), 0.5)),
    ("normal", lambda v: sr.plane(v)),
    ("radii", lambda v: sr.ellipsoid(v)),
    ("position", lambda v: sr.Camera(position=v)),
    ("look_at", lambda v: sr.Camera(look_at=v)),
    ("up", lambda v: sr.Camera(up=v)),
]

INTEGER_PARAMS: list[tuple[str, Callable[[Any], object]]] = [
    ("width", lambda v: sr.render(S, CAM, v, 4)),
    ("height", lambda v: sr.render(S, CAM, 4, v)),
    ("width", lambda v: CAM.rays(v, 4)),
    ("height", lambda v: CAM.rays(4, v)),
    ("width", lambda v: sr.Scene(S, CAM, {"width": v, "height": 4}).render()),
    ("max_steps", lambda v: sr.render(S, CAM, 4, 4, max_steps=v)),
    ("cone_tile", lambda v: sr.render(S, CAM, 4, 4, cone_tile=v)),
    ("packet", lambda v: sr.render(S, CAM, 4, 4, packet=v)),
    ("max_steps", lambda v: sr.trace(S, [[0, 0, -3]], [[0, 0, 1]], max_steps=v)),
    ("packet", lambda v: sr.trace(S, [[0, 0, -3]], [[0, 0, 1]], packet=v)),
    ("resolution", lambda v: sr.bake(S, v)),
    ("repeat count", lambda v: S.repeat(1, count=v)),
    ("repeat count", lambda v: S.repeat(1, count=(1, v, 1))),
]


@pytest.mark.parametrize(("param", "call"), NUMBER_PARAMS, ids=[f"{i}-{p}" for i, (p, _) in enumerate(NUMBER_PARAMS)])
@pytest.mark.parametrize("bad", ["1", True, np.True_, b"1", 1j])
def test_numbers_must_be_numbers(param: str, call: Callable[[Any], object], bad: object) -> None:
    with pytest.raises(sr.InvalidParameterError) as e:
        call(bad)
    assert param in str(e.value), str(e.value)
    assert isinstance(e.value, sr.Error)


@pytest.mark.parametrize(("param", "call"), NUMBER_PARAMS, ids=[f"{i}-{p}" for i, (p, _) in enumerate(NUMBER_PARAMS)])
def test_numbers_of_any_numeric_type_are_taken(param: str, call: Callable[[Any], object]) -> None:
    values = [call(v) for v in (1, 1.0, np.float32(1), np.int64(1), np.array(1.0))]
    assert all(v is not None for v in values), param


def test_wrong_types_are_parameter_type_errors() -> None:
    with pytest.raises(sr.ParameterTypeError) as e:
        sr.sphere("1")  # type: ignore[arg-type]
    assert e.value.param == "radius" and isinstance(e.value, TypeError)
    assert "radius must be a number, not '1'" in str(e.value)
    with pytest.raises(sr.ParameterTypeError, match="radius must be a number, not True"):
        sr.sphere(True)
    with pytest.raises(sr.ParameterTypeError, match="mips must be True or False, not 1"):
        sr.bake(S, 8, mips=1)  # type: ignore[arg-type]
    with pytest.raises(sr.ParameterTypeError, match="storage must be a string"):
        sr.bake(S, 8, storage=8)  # type: ignore[arg-type]
    with pytest.raises(sr.ParameterTypeError, match="falloff must be a string"):
        sr.blobs([[0, 0, 0]], falloff=3)  # type: ignore[arg-type]
    with pytest.raises(sr.ParameterTypeError, match="text must be a string"):
        sr.expr(3)  # type: ignore[arg-type]
    with pytest.raises(sr.InvalidParameterError, match="mirror axes"):
        S.mirror(3)  # type: ignore[arg-type]
    with pytest.raises(sr.ParameterTypeError, match="colormap must be a string"):
        sr.render(S, CAM, 4, 4).save_steps_map("never-written.png", colormap=1)  # type: ignore[arg-type]


@pytest.mark.parametrize(("param", "call"), VECTOR_PARAMS, ids=[f"{i}-{p}" for i, (p, _) in enumerate(VECTOR_PARAMS)])
@pytest.mark.parametrize("bad", ["123", ("1", "2", "3"), (1, True, 0), [1, None, 0]])
def test_vectors_must_be_numbers(param: str, call: Callable[[Any], object], bad: object) -> None:
    with pytest.raises(sr.InvalidParameterError) as e:
        call(bad)
    assert param in str(e.value), str(e.value)


@pytest.mark.parametrize(("param", "call"), INTEGER_PARAMS, ids=[f"{i}-{p}" for i, (p, _) in enumerate(INTEGER_PARAMS)])
@pytest.mark.parametrize("bad", [1.5, 2.0, "4", True, -1, 2**40])
def test_integers_must_be_integers(param: str, call: Callable[[Any], object], bad: object) -> None:
    with pytest.raises(sr.InvalidParameterError) as e:
        call(bad)
    assert param in str(e.value), str(e.value)
    if not isinstance(bad, int) or isinstance(bad, bool):
        assert isinstance(e.value, sr.ParameterTypeError) and e.value.param == param


def test_integers_of_numpy_types_are_taken() -> None:
    assert sr.render(S, CAM, np.int32(5), np.uint16(3)).rgb.shape == (3, 5, 3)
    assert sr.render(S, CAM, 4, 4, max_steps=np.int64(64)).stats["settings"]["max_steps"] == 64
    assert CAM.rays(np.int64(2), 2)[0].shape == (4, 3)
    assert sr.bake(S, np.int16(8)).dims == (9, 9, 9)


@pytest.mark.parametrize(
    ("key", "bad"),
    [("width", 1.5), ("height", "4"), ("max_steps", 2.0), ("cone_tile", True), ("ao", 1), ("shadows", "no"),
     ("pixel_eps", 0), ("eps", "1e-4"), ("kappa", True), ("method", 3), ("refine", 1.0)],
)
def test_scene_settings_of_the_wrong_type_are_refused_by_name(tmp_path: Path, key: str, bad: object) -> None:
    scene = sr.Scene(S, CAM, {key: bad})
    with pytest.raises(sr.ParameterTypeError) as e:
        scene.save(tmp_path / "s.toml")
    assert e.value.param == key and key in str(e.value)
    assert os.listdir(tmp_path) == []


def test_lights_keys_must_be_strings() -> None:
    with pytest.raises(sr.InvalidParameterError, match=r"`lights\[0\]` has a key that is not a string: 1"):
        sr.render(S, CAM, 4, 4, lights=[{1: 2}])


def test_one_pixel_wide_is_not_what_width_1_5_renders() -> None:
    # The issue: width=1.5 rendered one pixel instead of being refused.
    with pytest.raises(sr.ParameterTypeError, match="width must be an integer, not 1.5"):
        sr.render(S, CAM, width=1.5, height=8)  # type: ignore[arg-type]


def test_point_arrays_must_hold_numbers() -> None:
    for bad in ([["1", "2", "3"]], [[True, False, True]], [[None, 0, 0]], "points"):
        with pytest.raises(sr.InvalidParameterError, match=r"points must be an array of shape \(N, 3\)"):
            S.eval(bad)  # type: ignore[arg-type]
    with pytest.raises(sr.InvalidParameterError, match="origins"):
        sr.trace(S, [["0", "0", "-3"]], [[0, 0, 1]])  # type: ignore[list-item]
    with pytest.raises(sr.InvalidParameterError, match="segments must hold numbers"):
        sr.blobs(None, segments=[[["0", "0", "0"], ["1", "0", "0"]]])
    with pytest.raises(sr.InvalidParameterError, match="radius must hold numbers"):
        sr.blobs([[0, 0, 0], [1, 0, 0]], radius=["1", "2"])


def test_grid_save_takes_only_its_formats(tmp_path: Path) -> None:
    grid = sr.bake(S, 8)
    for name in ("g.png", "g.json", "g", "g.sdfgrid.tmp"):
        with pytest.raises(sr.InvalidParameterError, match=r"unknown grid format: expected a `\.sdfgrid` file") as e:
            grid.save(tmp_path / name)
        assert name in str(e.value) and e.value.param == "path"
    assert os.listdir(tmp_path) == []
    grid.save(tmp_path / "g.SDFGRID")
    grid.save(tmp_path / "g.npy")
    assert sr.load_grid(tmp_path / "g.SDFGRID").dims == grid.dims
    assert np.load(tmp_path / "g.npy").shape == grid.dims


def test_save_stats_writes_atomically(tmp_path: Path) -> None:
    img = sr.render(S, CAM, 8, 8)
    path = tmp_path / "stats.json"
    path.write_text("old")
    before = os.stat(path).st_ino
    img.save_stats(path)
    assert json.loads(path.read_text()) == img.stats
    assert path.read_text().endswith("}\n")
    # A new file renamed over the old one (writing in place keeps the inode).
    assert os.stat(path).st_ino != before
    # Nothing but the result is left in the folder (no temporary file).
    assert os.listdir(tmp_path) == ["stats.json"]


def test_save_stats_errors_name_the_file(tmp_path: Path) -> None:
    img = sr.render(S, CAM, 4, 4)
    for bad in (tmp_path / "no" / "such" / "stats.json", tmp_path):
        with pytest.raises(sr.SdfIOError) as e:
            img.save_stats(bad)
        assert e.value.path == str(bad) and str(bad) in str(e.value)
    assert os.listdir(tmp_path) == []


SPHERE_VM = "_0 var-x\n_1 square _0\n_2 var-y\n_3 square _2\n_4 add _1 _3\n_5 sqrt _4\n_6 const 1\n_7 sub _5 _6\n"


def test_load_vm_refuses_what_is_no_regular_file(tmp_path: Path) -> None:
    if os.path.exists("/dev/zero"):
        with pytest.raises(sr.SdfIOError, match="not a regular file") as e:
            sr.load_vm("/dev/zero")
        assert e.value.path == "/dev/zero"
    if hasattr(os, "mkfifo"):
        fifo = tmp_path / "pipe.vm"
        os.mkfifo(fifo)
        # Refused at once: opening a FIFO would wait for a writer.
        with pytest.raises(sr.SdfIOError, match="not a regular file"):
            sr.load_vm(fifo)
    with pytest.raises(sr.SdfIOError, match="folder"):
        sr.load_vm(tmp_path)
    (tmp_path / "s.vm").write_text(SPHERE_VM)
    assert sr.load_vm(tmp_path / "s.vm").eval([[3, 0, 0]]).tolist() == [2.0]


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="no FIFOs on this system")
@pytest.mark.parametrize(
    ("name", "read"),
    [
        ("pipe.sdfgrid", sr.load_grid),
        ("pipe.toml", sr.load),
        ("pipe.json", sr.load),
        ("pipe.obj", lambda p: sr.bake(p, resolution=16)),
        ("pipe.stl", lambda p: sr.bake(p, resolution=16)),
    ],
)
def test_every_file_reader_refuses_a_fifo_at_once(
    tmp_path: Path, name: str, read: Callable[[Path], object]
) -> None:
    fifo = tmp_path / name
    os.mkfifo(fifo)
    # Nothing writes to the FIFO: opening it for reading would block forever.
    with pytest.raises(sr.Error, match="not a regular file"):
        read(fifo)
    folder = tmp_path / f"folder{fifo.suffix}"
    folder.mkdir()
    with pytest.raises(sr.Error, match="folder"):
        read(folder)


def test_load_vm_applies_the_limits_of_scene_files(tmp_path: Path) -> None:
    big = tmp_path / "big.vm"
    with open(big, "wb") as f:
        f.truncate(256 * 2**20 + 1)  # sparse: no disk space is used
    with pytest.raises(sr.SceneError, match="above the limit of 268435456 bytes") as e:
        sr.load_vm(big)
    assert e.value.file == str(big)
    (tmp_path / "bad.vm").write_text("_0 var-x\n_1 frobnicate _0\n")
    with pytest.raises(sr.ParseError) as p:
        sr.load_vm(tmp_path / "bad.vm")
    assert (p.value.line, p.value.file) == (2, str(tmp_path / "bad.vm"))


def test_unknown_functions_list_the_documented_ones() -> None:
    with pytest.raises(sr.ParseError) as e:
        sr.expr("foo(x)")
    message = str(e.value)
    assert "unknown function `foo`" in message and (e.value.line, e.value.column) == (1, 1)
    listed = message.split("expected one of ")[1].split(", ")
    for name in ("sin", "cos", "sqrt", "abs", "min", "max", "atan2", "pow", "mod", "floor", "ln", "exp"):
        assert name in listed, message
    for internal in ("neg", "not", "add", "sub", "mul", "div", "lt", "gt", "le", "ge", "eq"):
        assert internal not in listed, message
    # Every listed function is one the expression docstring documents.
    doc = " ".join((sr.expr.__doc__ or "").split())
    assert all(name in doc for name in listed), (listed, doc)


def test_dir_shows_only_the_api() -> None:
    assert set(dir(sr)) == set(sr.__all__) | {"__version__"}
    assert len(sr.__all__) == len(set(sr.__all__))
    # Submodules imported on their own (``import sdfray.distributed``) become
    # attributes of the package; they are not part of ``from sdfray import *``.
    public = {
        name
        for name, value in vars(sr).items()
        if not name.startswith("_") and not (isinstance(value, types.ModuleType) and name not in sr.__all__)
    }
    assert public == set(sr.__all__), sorted(public ^ set(sr.__all__))
    for name in ("np", "npt", "json", "os", "Any", "Union", "Sequence", "Iterable", "annotations"):
        assert not hasattr(sr, name), name
    assert all(getattr(sr, name) is not None for name in sr.__all__)


def test_stats_name_settings_as_render_and_scene_files_do(tmp_path: Path) -> None:
    img = sr.render(S, CAM, 8, 8, ao=False, shadows=False, method="segment", cone_tile=4)
    settings = img.stats["settings"]
    assert "ambient_occlusion" not in settings
    scene = sr.Scene(S, CAM, {"width": 8, "height": 8, "ao": False, "shadows": False, "method": "segment"})
    scene.save(tmp_path / "s.json")
    written = json.loads((tmp_path / "s.json").read_text())["render"]
    # Every setting of a scene file that the stats record has the same name and value there.
    for key, value in written.items():
        if key in settings:
            assert settings[key] == value, key
    for key in ("ao", "shadows", "method", "cone_tile", "max_steps", "eps", "normals"):
        assert key in settings, key
    assert settings["ao"] is False and settings["shadows"] is False
    assert sr.render(S, CAM, 8, 8, ao=True).stats["settings"]["ao"] is True
    # One `beta`, as `render` takes it and scene files write it.
    for method in ("accelerated", "auto-relaxed"):
        used = sr.render(S, CAM, 8, 8, method=method, beta=0.7).stats["settings"]
        assert used["beta"] == pytest.approx(0.7) and used["method"] == method
        assert "beta_auto" not in used and "beta_accelerated" not in used
