"""Errors: one class per Rust error kind, with useful messages and attributes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def test_the_hierarchy() -> None:
    for cls in (sr.InvalidParameterError, sr.ShapeError, sr.ParseError, sr.SceneError):
        assert issubclass(cls, sr.Error) and issubclass(cls, ValueError)
    assert issubclass(sr.SceneParseError, sr.ParseError)
    assert issubclass(sr.SdfIOError, sr.Error) and issubclass(sr.SdfIOError, OSError)


def test_negative_radius() -> None:
    with pytest.raises(sr.InvalidParameterError) as e:
        sr.sphere(-1)
    assert (e.value.node, e.value.param, e.value.value) == ("sphere", "radius", -1.0)
    assert "radius" in str(e.value) and "greater than zero" in str(e.value)
    with pytest.raises(ValueError):
        sr.box((1, -1, 1))
    with pytest.raises(sr.InvalidParameterError, match="round_box"):
        sr.round_box(1, 0.8)
    with pytest.raises(sr.InvalidParameterError, match="NaN|finite"):
        sr.sphere(1).translate((float("nan"), 0, 0))


def test_bad_vectors_and_numbers() -> None:
    with pytest.raises(sr.InvalidParameterError, match="three components"):
        sr.box((1, 2))
    with pytest.raises(sr.InvalidParameterError, match=r"offset must be three numbers"):
        sr.sphere(1).translate(1.0)
    with pytest.raises(TypeError, match="radius must be a number"):
        sr.sphere("big")  # type: ignore[arg-type]
    with pytest.raises(sr.InvalidParameterError, match="mirror axes"):
        sr.sphere(1).mirror("w")
    with pytest.raises(sr.InvalidParameterError, match="repeat count"):
        sr.sphere(1).repeat(1, count=-1)


def test_shape_errors() -> None:
    with pytest.raises(sr.ShapeError, match="finite bounds"):
        sr.plane().twist(10)
    with pytest.raises(sr.ShapeError, match="smooth"):
        sr.sphere(1).smooth(0.1)
    with pytest.raises(sr.ShapeError):
        sr.union()
    with pytest.raises(TypeError):
        sr.sphere(1) | 3  # type: ignore[operator]


def test_parse_errors_have_a_location() -> None:
    with pytest.raises(sr.ParseError) as e:
        sr.expr("sqrt(x*x + ) - 1")
    assert (e.value.file, e.value.line) == ("<expression>", 1)
    assert e.value.column == 12
    assert "1:12" in str(e.value)


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.zeros((4, 2), np.float32), r"shape \(N, 3\), not \(4, 2\)"),
        (np.zeros(3, np.float32), r"for one point write \[\[x, y, z\]\]"),
        (np.zeros((4, 3), np.bool_), r"numbers \(integers or floats\), not bool"),
        (np.zeros((4, 3), np.complex64), "not complex64"),
        (np.zeros((4, 3), object), "not object"),
        ("not points", r"shape \(N, 3\)"),
    ],
)
def test_bad_arrays(points: object, message: str) -> None:
    with pytest.raises(sr.InvalidParameterError, match=message):
        sr.sphere(1).eval(points)  # type: ignore[arg-type]


def test_nan_rows_are_named() -> None:
    points = np.zeros((50_000, 3), np.float32)
    # The first NaN is named, whatever comes after it in its chunk, its job or later jobs.
    points[40_123, 2] = np.nan
    points[40_124, 0] = np.nan
    points[40_300, 1] = np.nan
    points[49_999, 0] = np.nan
    wide = points.astype(np.float64)
    for p in (points, np.asfortranarray(points), wide, np.asfortranarray(wide)):
        with pytest.raises(sr.InvalidParameterError, match=r"points\[40123\] contains NaN"):
            sr.sphere(1).eval(p)
        with pytest.raises(ValueError, match=r"points\[40123\]"):
            sr.sphere(1).gradient(p)


def test_trace_argument_errors() -> None:
    o, d = sr.Camera().rays(4, 4)
    with pytest.raises(sr.InvalidParameterError, match="unknown method `fast`: expected one of sphere"):
        sr.trace(sr.sphere(1), o, d, method="fast")
    with pytest.raises(sr.InvalidParameterError, match="unknown parameter `omgea`"):
        sr.trace(sr.sphere(1), o, d, omgea=1.5)
    with pytest.raises(sr.InvalidParameterError, match="`kappa` is a parameter of method segment, not of `relaxed`"):
        sr.trace(sr.sphere(1), o, d, method="relaxed", kappa=2)
    with pytest.raises(sr.InvalidParameterError, match="omega"):
        sr.trace(sr.sphere(1), o, d, omega=2.5)
    with pytest.raises(sr.InvalidParameterError, match="must be a number"):
        sr.trace(sr.sphere(1), o, d, eps="small")
    with pytest.raises(sr.InvalidParameterError, match="unit length"):
        sr.trace(sr.sphere(1), o, d * 2)
    with pytest.raises(sr.InvalidParameterError, match="16 rows but directions has 3"):
        sr.trace(sr.sphere(1), o, d[:3])
    with pytest.raises(sr.InvalidParameterError, match="unknown refiner"):
        sr.trace(sr.sphere(1), o, d, refine="golden")


def test_render_argument_errors() -> None:
    cam = sr.Camera()
    with pytest.raises(sr.InvalidParameterError, match="0x10"):
        sr.render(sr.sphere(1), cam, 0, 10)
    with pytest.raises(sr.InvalidParameterError, match="cone tile"):
        sr.render(sr.sphere(1), cam, 8, 8, cone_tile=0)
    with pytest.raises(sr.InvalidParameterError, match="unknown normals"):
        sr.render(sr.sphere(1), cam, 8, 8, normals="magic")
    with pytest.raises(sr.InvalidParameterError, match="background"):
        sr.render(sr.sphere(1), cam, 8, 8, background="night")
    with pytest.raises(sr.InvalidParameterError, match=r"lights\[0\]"):
        sr.render(sr.sphere(1), cam, 8, 8, lights=[{"direction": (0, -1, 0), "position": (0, 1, 0)}])
    with pytest.raises(sr.InvalidParameterError, match="fov"):
        sr.render(sr.sphere(1), sr.Camera(fov=0), 8, 8)
    with pytest.raises(TypeError, match="camera"):
        sr.render(sr.sphere(1), "camera", 8, 8)  # type: ignore[arg-type]


def test_bad_scene_files(data: Path) -> None:
    with pytest.raises(sr.SceneParseError) as e:
        sr.load(data / "bad_syntax.toml")
    assert e.value.file is not None and e.value.file.endswith("bad_syntax.toml")
    assert (e.value.line, e.value.column) == (3, 10)
    assert f"{e.value.file}:3:10" in str(e.value)
    with pytest.raises(sr.SceneParseError) as e:
        sr.load(data / "bad_field.json")
    assert e.value.line == 5 and "radiuss" in str(e.value)
    with pytest.raises(sr.InvalidParameterError) as e:
        sr.load(data / "bad_radius.toml")
    assert "shape.children[1]" in str(e.value) and e.value.param == "radius"


def test_missing_files(tmp_path: Path) -> None:
    with pytest.raises(sr.SdfIOError) as e:
        sr.load(tmp_path / "nope.toml")
    assert isinstance(e.value, OSError) and e.value.path is not None and "nope.toml" in e.value.path
    with pytest.raises(OSError, match="nope.vm"):
        sr.load_vm(tmp_path / "nope.vm")
    with pytest.raises(sr.SceneError, match="scene format"):
        sr.load(tmp_path / "scene.yaml")
    img = sr.render(sr.sphere(1), sr.Camera(), 4, 4)
    with pytest.raises(sr.SdfIOError):
        img.save(tmp_path / "no" / "such" / "dir.png")
