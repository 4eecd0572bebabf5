"""Scene files: loading, rendering with their settings, saving JSON/TOML."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import sdfray as sr
import sdfray._scene

POINTS = np.random.default_rng(5).uniform(-2, 2, (2000, 3)).astype(np.float32)


def test_load_gives_shape_camera_settings_lights(data: Path) -> None:
    scene = sr.load(data / "scene.toml")
    assert scene.shape.kind == "union"
    assert scene.camera == sr.Camera(position=(0, 1.5, 5), look_at=(0, 0.25, 0), fov=40)
    assert scene.settings["width"] == 40 and scene.settings["height"] == 30
    assert scene.settings["method"] == "relaxed" and scene.settings["omega"] == 1.5
    assert scene.settings["shadows"] is False and scene.settings["kappa"] is None
    assert len(scene.lights or []) == 1 and scene.lights is not None
    assert scene.lights[0]["intensity"] == 0.9
    assert scene.file is not None and scene.file.endswith("scene.toml")


def test_scene_renders_with_its_settings_or_overrides(data: Path) -> None:
    scene = sr.load(data / "scene.toml")
    img = scene.render()
    assert img.rgb.shape == (30, 40, 3)
    assert img.stats["settings"]["method"] == "relaxed"
    assert img.stats["settings"]["omega"] == 1.5
    assert img.stats["settings"]["max_steps"] == 300
    small = scene.render(width=8, height=6, method="sphere", omega=None)
    assert small.depth.shape == (6, 8) and small.stats["settings"]["method"] == "sphere"
    # The settings are render()'s own keyword arguments.
    direct = sr.render(scene.shape, scene.camera, **scene.settings, lights=scene.lights)
    np.testing.assert_array_equal(direct.depth, img.depth)


def test_round_trip_through_json_and_toml(data: Path, tmp_path: Path) -> None:
    scene = sr.load(data / "scene.toml")
    scene.save(tmp_path / "a.json")
    again = sr.load(tmp_path / "a.json")
    again.save(tmp_path / "b.toml")
    third = sr.load(tmp_path / "b.toml")
    for s in (again, third):
        np.testing.assert_array_equal(s.shape.eval(POINTS), scene.shape.eval(POINTS))
        assert s.camera == scene.camera and s.settings == scene.settings and s.lights == scene.lights


def test_saved_changes(data: Path, tmp_path: Path) -> None:
    scene = sr.load(data / "scene.toml")
    scene.camera.fov = 30
    scene.settings.update(method="segment", omega=None, kappa=1.8, width=64, background=(1, 1, 1))
    scene.lights = [{"position": (0, 5, 0), "color": (1, 0.5, 0.5), "intensity": 2.0}]
    scene.save(tmp_path / "changed.toml")
    back = sr.load(tmp_path / "changed.toml")
    assert back.camera.fov == 30
    assert back.settings["method"] == "segment" and back.settings["omega"] is None
    assert back.settings["kappa"] == 1.8 and back.settings["width"] == 64
    assert back.settings["background"] == (1, 1, 1)
    assert back.lights == [{"position": (0, 5, 0), "color": (1, 0.5, 0.5), "intensity": 2}]


def every_node_shape() -> sr.Shape:
    """A shape built in Python from every kind of node a scene file holds."""
    primitives = [
        sr.sphere(0.6),
        sr.box((0.8, 0.5, 0.6)),
        sr.round_box((1, 0.8, 0.6), 0.1),
        sr.torus(0.9, 0.2),
        sr.capped_torus(0.9, 0.2, 120),
        sr.capsule((-0.5, 0, 0.2), (0.5, 0.7, 0), 0.3),
        sr.cylinder(0.5, 1.5),
        sr.cone(1.5, 0.8, 0.2),
        sr.plane((0.3, 1, -0.2), -1.5),
        sr.ellipsoid((1, 0.5, 0.7)),
        sr.octahedron(0.9),
        sr.hex_prism(0.5, 1),
        sr.tri_prism(0.5, 1),
    ]
    b = sr.box((0.8, 0.5, 0.6))
    s = sr.sphere(0.6)
    shared = (s - b.scale(0.5)).color((0.1, 0.2, 0.3))
    parts = [
        *(p.translate((1.3 * i - 8, 0, 0)) for i, p in enumerate(primitives)),
        (s | b.translate((0.7, 0, 0)) | sr.torus(0.8, 0.1)).smooth(0.2),
        (s & b & sr.cylinder(0.4, 3)).smooth(0.1),
        sr.difference(b, s, sr.cylinder(0.2, 3), k=0.05),
        b.round(0.1).onion(0.05).elongate((0.5, 0, 0.25)),
        b.rotate(35, (1, 2, 0.5)).rotate((10, 200, -30)).rotate_z(90),
        b.scale(1.5).scale((1, 2, 0.5)),
        b.translate((0.6, 0.4, 0)).mirror("xz"),
        sr.sphere(0.3).repeat((1, 0, 1.2)),
        sr.sphere(0.3).repeat(0.9, count=(1, 2, 0)),
        b.twist(40).bend(20).taper(0.3),
        s.displace("0.05*sin(10*x)*cos(7*y)", 0.05),
        s.displace(sr.expr("0.05*sin(10*x)"), 0.04, lipschitz=0.6),
        sr.blobs([[0, 0, 0], [0.8, 0, 0.1]], radius=[1.0, 0.7, 0.8], energy=[1, 1.5, 2], threshold=0.4,
                 segments=[[[0.5, 0.2, 0], [-0.5, 0.6, 0.3]]]),
        sr.blobs([[0, 0, 0], [0.7, 0, 0]], radius=1.2, threshold=0.5, falloff="cauchy"),
        sr.expr("sqrt(x*x + y*y + z*z) - 1 + 0.1*min(sin(5*x), cos(3*z)) - -0.25"),
        b.color((0.8, 0.2, 0.1)).color((0, 1, 0)),
        shared | shared.translate((1.2, 0, 0)) | shared.rotate_z(90),
    ]
    return sr.union(*parts).translate((0.1, -0.2, 0.3))


def test_shapes_built_in_python_save_and_load_back(tmp_path: Path) -> None:
    shape = every_node_shape()
    points = np.random.default_rng(11).uniform(-9, 9, (20000, 3)).astype(np.float32)
    want = shape.eval(points)
    camera = sr.Camera(position=(0, 2, -6), look_at=(0, 0.5, 0), fov=35)
    lights = [{"position": (0.0, 5.0, 0.0), "color": (1.0, 0.5, 0.5), "intensity": 2.0}]
    scene = sr.Scene(shape, camera, {"width": 32, "height": 24, "method": "segment", "kappa": 1.5}, lights)
    for name in ("scene.json", "scene.toml"):
        scene.save(tmp_path / name)
        back = sr.load(tmp_path / name)
        np.testing.assert_allclose(back.shape.eval(points), want, rtol=1e-6, atol=1e-6)
        assert back.shape.exactness == shape.exactness
        assert back.camera == camera
        assert back.lights == lights
        assert (back.settings["width"], back.settings["height"]) == (32, 24)
        assert back.settings["method"] == "segment" and back.settings["kappa"] == 1.5
        # Saving what was loaded gives the same file again.
        back.save(tmp_path / ("again-" + name))
        assert (tmp_path / ("again-" + name)).read_text() == (tmp_path / name).read_text()


def test_a_scene_of_defaults_keeps_its_defaults(tmp_path: Path) -> None:
    sr.Scene(sr.sphere(1)).save(tmp_path / "s.toml")
    back = sr.load(tmp_path / "s.toml")
    assert back.camera == sr.Camera()
    assert back.settings == sr.load(tmp_path / "s.toml").settings
    # No lights given: the file's default key light; an empty list: none.
    assert back.lights is not None and len(back.lights) == 1
    sr.Scene(sr.sphere(1), lights=[]).save(tmp_path / "dark.json")
    assert sr.load(tmp_path / "dark.json").lights == []


def test_a_loaded_scene_with_a_new_shape(data: Path, tmp_path: Path) -> None:
    scene = sr.load(data / "scene.toml")
    scene.shape = (scene.shape | sr.sphere(0.4).translate((0, -1, 0))).rotate_y(30)
    scene.save(tmp_path / "new.json")
    back = sr.load(tmp_path / "new.json")
    np.testing.assert_allclose(back.shape.eval(POINTS), scene.shape.eval(POINTS), rtol=1e-6, atol=1e-6)
    assert back.camera == scene.camera and back.settings == scene.settings and back.lights == scene.lights


def test_nodes_a_scene_cannot_hold_are_named(tmp_path: Path) -> None:
    grid = sr.bake(sr.sphere(1), resolution=8)
    scene = sr.Scene(sr.sphere(1) | sr.box(1) | grid.translate((1, 0, 0)))
    old = tmp_path / "old.toml"
    old.write_text("# kept\n")
    for target in (tmp_path / "new.json", old):
        with pytest.raises(sr.SceneError) as e:
            scene.save(target)
        assert e.value.node == "grid"
        assert e.value.node_path == "shape.children[2].shape"
        assert e.value.file == str(target)
        assert str(e.value).startswith(f"{target}: shape.children[2].shape: grid nodes cannot be written")
    # Nothing was written, and the old file is as it was.
    assert not (tmp_path / "new.json").exists()
    assert old.read_text() == "# kept\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["old.toml"]


def test_expressions_are_written_as_formulas(tmp_path: Path) -> None:
    # A `.vm` model becomes formula text that reads back to the same values.
    lines = ["_x var-x", "_y var-y", "_0 const 0.5"]
    for k in range(1, 40):
        lines.append(f"_{k} sub _y _{k - 1}" if k % 2 else f"_{k} mul _x _{k - 1}")
    (tmp_path / "chain.vm").write_text("\n".join(lines) + "\n")
    shape = sr.load_vm(tmp_path / "chain.vm")
    sr.Scene(shape.translate((0.5, 0, 0))).save(tmp_path / "chain.toml")
    back = sr.load(tmp_path / "chain.toml")
    np.testing.assert_array_equal(back.shape.eval(POINTS), shape.translate((0.5, 0, 0)).eval(POINTS))
    # Nested deeper than the formula parser reads: refused, naming the node.
    deep = ["_x var-x", "_y var-y", "_0 const 0.5"]
    deep += [f"_{k} sub _y _{k - 1}" for k in range(1, 400)]
    (tmp_path / "deep.vm").write_text("\n".join(deep) + "\n")
    with pytest.raises(sr.SceneError) as e:
        sr.Scene(sr.sphere(1) | sr.load_vm(tmp_path / "deep.vm")).save(tmp_path / "deep.json")
    assert e.value.node == "expression" and e.value.node_path == "shape.children[1]"
    assert "cannot be written to a scene file" in str(e.value)
    assert not (tmp_path / "deep.json").exists()


def test_settings_a_scene_cannot_hold_are_named(tmp_path: Path) -> None:
    scene = sr.Scene(sr.sphere(1), settings={"width": 8, "min_stpe": 0.01})
    with pytest.raises(sr.SceneError, match="'min_stpe'"):
        scene.save(tmp_path / "x.toml")
    assert not (tmp_path / "x.toml").exists()
    # Every setting of `render` is one a scene holds, the tracers' own too.
    scene = sr.Scene(sr.sphere(1), settings={"width": 8, "method": "segment", "min_step": 0.01, "packet": 64})
    scene.save(tmp_path / "x.toml")
    back = sr.load(tmp_path / "x.toml").settings
    assert (back["min_step"], back["packet"]) == (0.01, 64)


def test_scene_settings_are_the_render_entries(data: Path) -> None:
    # A loaded scene has every setting a file holds, and save accepts each.
    assert set(sr.load(data / "scene.toml").settings) == set(sdfray._scene._RENDER_KEYS)


def test_vm_leaves_load_relative_to_the_scene(tmp_path: Path, data: Path) -> None:
    (tmp_path / "s.vm").write_text((data / "sphere.vm").read_text())
    (tmp_path / "scene.json").write_text('{"shape": {"type": "vm", "path": "s.vm"}}')
    scene = sr.load(tmp_path / "scene.json")
    assert scene.shape.eval([[0, 0, 2]]).tolist() == [1.0]


def test_saving_a_loaded_scene_elsewhere_keeps_its_vm_files(tmp_path: Path, data: Path) -> None:
    # A `vm` reference is relative to the scene file: saved into another
    # folder, the scene must still name the same .vm file.
    src = tmp_path / "src"
    src.mkdir()
    (src / "s.vm").write_text((data / "sphere.vm").read_text())
    (src / "scene.json").write_text('{"shape": {"type": "vm", "path": "s.vm"}}')
    scene = sr.load(src / "scene.json")
    scene.camera = sr.Camera(position=(0, 0, 7))
    out = tmp_path / "elsewhere" / "deeper"
    out.mkdir(parents=True)
    for name in ("moved.toml", "moved.json"):
        scene.save(out / name)
        # The file now lies outside the scene's folder: allowed explicitly.
        with pytest.raises(sr.SceneError, match="lies outside the scene's folder"):
            sr.load(out / name)
        back = sr.load(out / name, allow_paths=[src])
        assert back.shape.eval([[0, 0, 2]]).tolist() == [1.0]
        assert back.camera.position == (0.0, 0.0, 7.0)
    # Saved next to the original, the reference stays as it was.
    scene.save(src / "again.json")
    assert '"s.vm"' in (src / "again.json").read_text()


def test_files_outside_the_scene_folder_are_refused_unless_allowed(tmp_path: Path, data: Path) -> None:
    scenes, models = tmp_path / "scenes", tmp_path / "models"
    scenes.mkdir()
    models.mkdir()
    (models / "s.vm").write_text((data / "sphere.vm").read_text())
    outside = (models / "s.vm").resolve()
    (scenes / "dir").symlink_to(models)
    for i, ref in enumerate(["../models/s.vm", str(outside), "dir/s.vm"]):
        scene = scenes / f"scene{i}.json"
        scene.write_text(json.dumps({"shape": {"type": "vm", "path": ref}}))
        with pytest.raises(sr.SceneError) as info:
            sr.load(scene)
        assert info.value.file == str(scene)
        assert info.value.node_path == "shape"
        assert info.value.node == "vm"
        assert info.value.path == str(outside)
        assert "allow_paths=" in str(info.value)
        for allowed in ([models], [str(tmp_path)]):
            back = sr.load(scene, allow_paths=allowed)
            assert back.shape.eval([[0, 0, 2]]).tolist() == [1.0]
    # A folder, not a list of them, is a type error, not a list of letters.
    with pytest.raises(sr.ParameterTypeError, match="allow_paths"):
        sr.load(scenes / "scene0.json", allow_paths=str(models))
