"""Grids from Python: baking shapes and meshes, saving, loading, errors."""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

import sdfray as sr

CUBE_OBJ = """v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 3 2
f 1 4 3
f 5 6 7
f 5 7 8
f 1 2 6
f 1 6 5
f 4 7 3
f 4 8 7
f 1 5 8
f 1 8 4
f 2 3 7
f 2 7 6
"""


def test_baked_sphere_matches_the_analytic_distance_within_a_voxel() -> None:
    grid = sr.bake(sr.sphere(1.0), resolution=40, storage="f32")
    rng = np.random.default_rng(3)
    points = rng.uniform(-1.0, 1.0, size=(500, 3)).astype(np.float32)
    exact = np.linalg.norm(points, axis=1) - 1.0
    assert np.max(np.abs(grid.eval(points) - exact)) < grid.voxel


def test_a_grid_is_a_shape() -> None:
    grid = sr.bake(sr.sphere(1.0), resolution=24, storage="f32")
    moved = (grid.translate((3, 0, 0)) | sr.sphere(0.5)).eval([[3, 0, 0], [0, 0, 0]])
    assert moved[0] < -0.9 and moved[1] < -0.4
    hits = sr.trace(grid, [[0, 0, 4]], [[0, 0, -1]], method="sphere")
    assert hits.outcome[0] == sr.HIT and abs(float(hits.t[0]) - 3.0) < grid.voxel


def test_mesh_bake_signs_and_file_round_trip(tmp_path: pathlib.Path) -> None:
    mesh = tmp_path / "cube.obj"
    mesh.write_text(CUBE_OBJ)
    grid = sr.bake(mesh, resolution=24, storage="f32")
    values = grid.eval([[0, 0, 0], [0.5, 0.2, -0.3], [1.5, 0, 0]])
    assert values[0] < 0 and values[1] < 0 and values[2] > 0
    path = tmp_path / "cube.sdfgrid"
    grid.save(path)
    again = sr.load_grid(path)
    assert again.dims == grid.dims and again.levels == grid.levels
    points = np.array([[0.1, 0.2, 0.3], [1.2, -0.4, 0.0]], dtype=np.float32)
    assert np.array_equal(again.eval(points), grid.eval(points))


def test_grid_errors_have_their_classes(tmp_path: pathlib.Path) -> None:
    with pytest.raises(sr.SdfIOError):
        sr.load_grid(tmp_path / "missing.sdfgrid")
    corrupt = tmp_path / "corrupt.sdfgrid"
    corrupt.write_bytes(b"not a grid at all")
    with pytest.raises(sr.SdfIOError):
        sr.load_grid(corrupt)
    with pytest.raises(sr.InvalidParameterError):
        sr.bake(sr.sphere(1.0), resolution=16, storage="u12")
    with pytest.raises(sr.InvalidParameterError):
        sr.bake(sr.plane((0, 1, 0), 0.0), resolution=16)
    with pytest.raises(sr.Error):
        sr.bake(tmp_path / "missing.obj", resolution=16)
