"""Spatial pruning from Python: on by default, reported in the statistics,
configurable, refused with a clear error when the tiles make no hierarchy,
and kept through scene files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sdfray as sr

CAMERA = sr.Camera(position=(0.5, 1.0, 4.0), look_at=(0, 0, 0), fov=40)
SHAPE = (sr.sphere(0.8) | sr.box((0.6, 0.6, 0.6)).translate((1.2, 0, 0))) - sr.sphere(0.3).translate((0, 0, 0.8))


def test_pruning_is_on_by_default_and_reported() -> None:
    img = sr.render(SHAPE, CAMERA, 64, 48)
    prune = img.stats["prune"]
    assert img.stats["settings"]["prune_tiles"] == [64, 16, 8]
    assert len(prune["tiles"]) == 3 and prune["tiles"][0] == 1
    assert 0 < prune["slabs_empty"] <= prune["slabs"]
    assert prune["tile_tape_len_min"] <= prune["tile_tape_len_mean"] <= prune["tile_tape_len_max"]
    assert prune["tile_tape_len_max"] <= img.stats["tape_len"]


def test_the_image_is_the_same_without_pruning() -> None:
    a = sr.render(SHAPE, CAMERA, 64, 48, method="sphere")
    b = sr.render(SHAPE, CAMERA, 64, 48, method="sphere", prune=False)
    assert b.stats["prune"] is None and b.stats["settings"]["prune_tiles"] == []
    hit_a, hit_b = np.isfinite(a.depth), np.isfinite(b.depth)
    assert (hit_a == hit_b).all()
    assert np.abs(a.depth[hit_a] - b.depth[hit_b]).max() < 1e-3
    # Pruned rays start closer: fewer evaluations for the same image.
    assert a.stats["evals"]["sum"] < b.stats["evals"]["sum"]


def test_tiles_are_configurable_and_checked() -> None:
    img = sr.render(SHAPE, CAMERA, 32, 32, prune_tiles=(16, 4))
    assert img.stats["settings"]["prune_tiles"] == [16, 4]
    assert len(img.stats["prune"]["tiles"]) == 2
    with pytest.raises(sr.InvalidParameterError, match="shrink"):
        sr.render(SHAPE, CAMERA, 8, 8, prune_tiles=(4, 16))
    with pytest.raises(sr.InvalidParameterError, match="prune_tiles"):
        sr.render(SHAPE, CAMERA, 8, 8, prune_tiles="64")
    with pytest.raises(sr.InvalidParameterError, match="prune"):
        sr.render(SHAPE, CAMERA, 8, 8, prune="no")


def test_scene_files_keep_the_pruning_settings(tmp_path: Path) -> None:
    path = tmp_path / "scene.toml"
    sr.Scene(SHAPE, CAMERA, {"width": 16, "height": 16, "prune": False}).save(path)
    loaded = sr.load(path)
    assert loaded.settings["prune"] is False
    assert loaded.render().stats["prune"] is None
    path.write_text(path.read_text().replace("prune = false", "prune_tiles = [8, 2]"))
    img = sr.load(path).render()
    assert img.stats["settings"]["prune_tiles"] == [8, 2]
