"""Meshes from Python: `sr.mesh` arrays and `Shape.save` files, checked for
closure and orientation here, read back by numpy from the STL bytes and by
trimesh (an independent reader) from every format, and baked back into a
field that agrees with the shape."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def _closed_and_outward(v: np.ndarray, t: np.ndarray) -> float:
    """Asserts every edge is used once in each direction; returns the volume."""
    edges = np.concatenate([t[:, [0, 1]], t[:, [1, 2]], t[:, [2, 0]]])
    forward = {tuple(e) for e in edges.tolist()}
    assert len(forward) == len(edges), "an edge is used twice in one direction"
    assert all((b, a) in forward for a, b in forward), "an edge has no opposite"
    a, b, c = v[t[:, 0]].astype(np.float64), v[t[:, 1]].astype(np.float64), v[t[:, 2]].astype(np.float64)
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def test_mesh_arrays_are_closed_oriented_and_on_the_surface() -> None:
    for algorithm, tolerance in [("mt", 1e-3), ("dc", 5e-3), ("mc", 1e-3)]:
        v, t = sr.mesh(sr.sphere(1), resolution=48, algorithm=algorithm)
        assert v.dtype == np.float32 and t.dtype == np.uint32 and v.shape[1] == t.shape[1] == 3
        volume = _closed_and_outward(v, t)
        assert abs(volume - 4 / 3 * np.pi) / (4 / 3 * np.pi) < 0.02
        assert np.abs(np.linalg.norm(v, axis=1) - 1).max() < tolerance
    ring = sr.torus(1, 0.3) - sr.box((3, 0.2, 0.2))
    v, t = sr.mesh(ring, resolution=40)
    assert _closed_and_outward(v, t) > 0


def test_save_writes_stl_that_numpy_reads_back(tmp_path: Path) -> None:
    path = tmp_path / "part.stl"
    shape = sr.box((1, 2, 0.5)).round(0.1)
    shape.save(path, resolution=24)
    v, t = sr.mesh(shape, resolution=24)
    nt = len(t)
    data = path.read_bytes()
    assert int(np.frombuffer(data[80:84], "<u4")[0]) == nt and len(data) == 84 + 50 * nt
    records = np.frombuffer(data[84:], dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")]))
    corners = records["v"].reshape(-1, 3)
    np.testing.assert_array_equal(corners, v[t].reshape(-1, 3))
    # A grid is a shape too: its surface as a mesh, or the grid itself.
    grid = sr.bake(shape, resolution=32)
    grid.save(tmp_path / "grid.stl", resolution=16)
    grid.save(tmp_path / "grid.sdfgrid")
    assert sr.load_grid(tmp_path / "grid.sdfgrid").dims == grid.dims
    shape.save(tmp_path / "part.obj", resolution=8)
    assert (tmp_path / "part.obj").read_text().startswith(("#", "v "))
    shape.save(tmp_path / "ascii.stl", resolution=8, ascii=True)
    assert (tmp_path / "ascii.stl").read_text().startswith("solid")


def test_bad_mesh_requests_are_refused_before_any_file(tmp_path: Path) -> None:
    with pytest.raises(sr.SdfIOError, match="unknown mesh format"):
        sr.sphere(1).save(tmp_path / "x.png")
    with pytest.raises(sr.ShapeError, match="unbounded"):
        sr.plane((0, 1, 0)).save(tmp_path / "p.stl")
    with pytest.raises(sr.InvalidParameterError):
        sr.sphere(1).save(tmp_path / "y.obj", ascii=True)
    with pytest.raises(sr.InvalidParameterError, match="more than the limit"):
        sr.mesh(sr.sphere(1), resolution=100_000)
    v, t = sr.mesh(sr.plane((0, 1, 0)), resolution=8, region=((-1, -1, -1), (1, 1, 1)))
    assert _closed_and_outward(v, t) > 0
    assert list(tmp_path.iterdir()) == []


def test_dual_contouring_keeps_corners_with_fewer_triangles_than_tetrahedra() -> None:
    box = sr.box((1.0, 0.6, 0.8)).translate((0.013, -0.007, 0.004))
    v, t = sr.mesh(box, resolution=32)
    _closed_and_outward(v, t)
    corners = np.array([[x, y, z] for x in (-0.5, 0.5) for y in (-0.3, 0.3) for z in (-0.4, 0.4)])
    corners += (0.013, -0.007, 0.004)
    nearest = np.linalg.norm(v[None, :, :] - corners[:, None, :], axis=2).min(axis=1)
    cell = (1.0 + 6 * 1.0 / 26) / 32
    assert nearest.max() < 1e-3 * cell
    _, t_mt = sr.mesh(box, resolution=32, algorithm="mt")
    assert len(t) < len(t_mt)
    with pytest.raises(sr.InvalidParameterError, match="algorithm"):
        sr.mesh(box, resolution=8, algorithm="marching squares")


@pytest.mark.parametrize("ext", ["stl", "obj", "ply", "glb", "3mf"])
def test_trimesh_reads_every_format_back_closed_with_the_volume(tmp_path: Path, ext: str) -> None:
    trimesh = pytest.importorskip("trimesh")
    shape = sr.torus(0.8, 0.3).rotate(25, (1, 0.3, 0)).translate((0.011, 0.017, -0.005))
    v, t = sr.mesh(shape, resolution=32)
    volume = _closed_and_outward(v, t)
    path = tmp_path / f"torus.{ext}"
    shape.save(path, resolution=32)
    read = trimesh.load(path, force="mesh")
    assert len(read.faces) == len(t)
    assert len(read.vertices) == len(v)
    assert read.is_watertight and read.is_winding_consistent
    assert abs(read.volume - volume) < 1e-5 * volume
    assert read.euler_number == 0


def test_glb_past_65535_vertices_has_32_bit_indices_that_trimesh_reads(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    path = tmp_path / "ball.glb"
    sr.sphere(1).save(path, resolution=128)
    v, t = sr.mesh(sr.sphere(1), resolution=128)
    assert len(v) > 65_535
    read = trimesh.load(path, force="mesh")
    assert len(read.vertices) == len(v) and len(read.faces) == len(t)
    np.testing.assert_array_equal(np.asarray(read.faces), t.astype(np.int64))
    assert read.is_watertight


def test_a_mesh_baked_back_agrees_with_the_shape_within_a_voxel(tmp_path: Path) -> None:
    shape = sr.box((1.2, 0.8, 0.6)) | sr.sphere(0.5).translate((0.6, 0, 0))
    path = tmp_path / "part.stl"
    shape.save(path, resolution=64)
    grid = sr.bake(path, resolution=64, storage="f32")
    voxel = grid.voxel
    rng = np.random.default_rng(7)
    points = rng.uniform(-1.0, 1.0, size=(4000, 3)).astype(np.float32)
    truth = shape.eval(points)
    near = np.abs(truth) < 4 * voxel
    baked = grid.eval(points[near])
    assert near.sum() > 100
    assert np.abs(baked - truth[near]).max() < voxel


def test_marching_cubes_reads_back_watertight_with_the_volume(tmp_path: Path) -> None:
    trimesh = pytest.importorskip("trimesh")
    torus = sr.torus(0.8, 0.3).rotate(25, (1, 0.3, 0)).translate((0.011, 0.017, -0.005))
    v, t = sr.mesh(torus, resolution=64, algorithm="mc")
    volume = _closed_and_outward(v, t)
    exact = 2 * np.pi**2 * 0.8 * 0.3**2
    assert abs(volume - exact) / exact < 0.01
    path = tmp_path / "torus.ply"
    torus.save(path, resolution=64, algorithm="mc")
    read = trimesh.load(path, force="mesh")
    assert len(read.faces) == len(t)
    assert read.is_watertight and read.is_winding_consistent
    assert abs(read.volume - exact) / exact < 0.01
    assert read.euler_number == 0
