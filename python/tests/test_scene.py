"""Scene files: loading, rendering with their settings, saving JSON/TOML."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import sdfray as sr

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


def test_scene_made_in_python(tmp_path: Path) -> None:
    scene = sr.Scene(sr.sphere(1), settings={"width": 8, "height": 8, "method": "sphere"})
    assert scene.render().stats["settings"]["method"] == "sphere"
    try:
        scene.save(tmp_path / "x.json")
    except sr.ShapeError as e:
        assert "not supported yet" in str(e)
    else:
        raise AssertionError("expected ShapeError")


def test_vm_leaves_load_relative_to_the_scene(tmp_path: Path, data: Path) -> None:
    (tmp_path / "s.vm").write_text((data / "sphere.vm").read_text())
    (tmp_path / "scene.json").write_text('{"shape": {"type": "vm", "path": "s.vm"}}')
    scene = sr.load(tmp_path / "scene.json")
    assert scene.shape.eval([[0, 0, 2]]).tolist() == [1.0]
