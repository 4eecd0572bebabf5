"""Meshes from Python: `sr.mesh` arrays and `Shape.save` files, checked for
closure and orientation here and read back by numpy from the STL bytes."""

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
    v, t = sr.mesh(sr.sphere(1), resolution=48)
    assert v.dtype == np.float32 and t.dtype == np.uint32 and v.shape[1] == t.shape[1] == 3
    volume = _closed_and_outward(v, t)
    assert abs(volume - 4 / 3 * np.pi) / (4 / 3 * np.pi) < 0.02
    assert np.abs(np.linalg.norm(v, axis=1) - 1).max() < 1e-3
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
