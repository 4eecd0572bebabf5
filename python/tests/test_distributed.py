"""sdfray.distributed on a real cluster: a LocalCluster of two worker
processes, started once for the module and stopped at its end. Frames,
tiles and traced rays are compared byte for byte with the same work done in
this process; a worker is killed in the middle of a job; an unreachable
scheduler must fail fast with sdfray's own error."""

from __future__ import annotations

import json
import os
import pickle
import signal
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sdfray as sr

distributed = pytest.importorskip("distributed")
da = pytest.importorskip("dask.array")
sd = pytest.importorskip("sdfray.distributed")


@pytest.fixture(scope="module")
def client() -> Iterator[Any]:
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
    )
    c = distributed.Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def shape() -> sr.Shape:
    """A shape with rotations, a smooth union, colours and an expression:
    the nodes a scene-file description would not keep bit for bit."""
    body = (sr.sphere(1.0) | sr.box(0.8).rotate(37, (1, 2, 3)).translate((1, 0, 0))).smooth(0.2)
    body = body - sr.cylinder(0.3, 3).rotate_x(90)
    bumps = sr.expr("0.02*sin(9*x)*sin(7*y)")
    return body.color((0.8, 0.3, 0.2)).displace(bumps, 0.02) | sr.plane((0, 1, 0), -1).color((0.5, 0.5, 0.5))


CAMERA = sr.Camera(position=(0.5, 1.5, -4.5), look_at=(0.4, 0, 0), fov=40)


def same_pixels(a: sr.Image, b: sr.Image) -> None:
    for name in ("rgb", "depth", "normal", "steps", "evals", "bound_evals", "outcome", "coverage"):
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert x.tobytes() == y.tobytes(), name


def test_shapes_scenes_and_images_pickle_to_the_same_pixels() -> None:
    s = shape()
    back = pickle.loads(pickle.dumps(s))
    assert back.node_count == s.node_count and back.kind == s.kind
    same_pixels(sr.render(back, CAMERA, 48, 32), sr.render(s, CAMERA, 48, 32))
    # The operands of smooth() travel too.
    a, b = sr.sphere(1), sr.sphere(1).translate((1.5, 0, 0))
    smooth = pickle.loads(pickle.dumps(a | b)).smooth(0.5)
    p = [[0.75, 0.8, 0]]
    assert smooth.eval(p).tobytes() == (a | b).smooth(0.5).eval(p).tobytes()
    img = sr.render(s, CAMERA, 16, 16)
    img_back = pickle.loads(pickle.dumps(img))
    same_pixels(img_back, img)
    assert img_back.stats == img.stats
    scene = sr.Scene(s, CAMERA, {"width": 16, "height": 12, "method": "segment"})
    scene_back = pickle.loads(pickle.dumps(scene))
    same_pixels(scene_back.render(), scene.render())


def test_shapes_holding_grids_pickle_bit_for_bit() -> None:
    grid = sr.bake(sr.sphere(1), resolution=12)
    assert pickle.loads(pickle.dumps(grid)).dims == grid.dims  # a whole grid
    shape = (grid.translate((0.3, 0, 0)) | sr.box(0.5)) & grid.scale(1.1)
    back = pickle.loads(pickle.dumps(shape))
    p = np.random.default_rng(4).uniform(-1.5, 1.5, (500, 3))
    assert back.eval(p).tobytes() == shape.eval(p).tobytes()
    assert back.gradient(p).tobytes() == shape.gradient(p).tobytes()
    # Corrupt grid bytes are refused with a message, not misread.
    data = bytearray(pickle.dumps(shape))
    at = data.find(b"SDFGRID")
    data[at + 8] ^= 0xFF  # the .sdfgrid version
    with pytest.raises(sr.ShapeError, match="grid"):
        pickle.loads(bytes(data))


def test_render_frames_equals_local_renders(client: Any) -> None:
    cams = sd.orbit(CAMERA, frames=5)
    frames = sd.render_frames(shape(), cams, client, width=64, height=48, method="segment")
    assert len(frames) == 5
    for cam, frame in zip(cams, frames):
        same_pixels(frame, sr.render(shape(), cam, 64, 48, method="segment"))
    assert frames[0].rgb.tobytes() != frames[1].rgb.tobytes()  # the camera turned


def test_render_frames_of_a_scene_uses_its_settings_and_lights(client: Any, repo: Path) -> None:
    scene = sr.load(repo / "scenes" / "showcase.toml")
    cams = sd.orbit(scene.camera, frames=2)
    frames = sd.render_frames(scene, cams, client, width=48, height=32)
    local = scene.render(width=48, height=32)
    same_pixels(frames[0], local)


@pytest.mark.parametrize(
    "settings",
    [{}, {"cone_tile": 16, "method": "sphere"}, {"prune": False, "shadows": True}, {"spp": 4}],
    ids=["pruned", "cone", "plain", "spp"],
)
def test_render_tiles_is_the_single_process_image(client: Any, settings: dict[str, Any]) -> None:
    width, height = 200, 150
    whole = sr.render(shape(), CAMERA, width, height, **settings)
    tiled = sd.render_tiles(shape(), CAMERA, client, width=width, height=height, tile=64, **settings)
    same_pixels(tiled, whole)
    assert tiled.stats["tiles"] == 12
    # Counts over the pixels are those of the whole image.
    for key in ("hits", "misses", "pixels", "samples", "shadow_evals", "normal_evals"):
        assert tiled.stats[key] == whole.stats[key], key
    for key in ("iterations", "evals", "bound_evals"):
        assert tiled.stats[key] == whole.stats[key], key
    if whole.stats["prune"] is not None:
        for key in ("tiles", "tiles_empty", "slabs", "chunks", "traced_tiles"):
            assert tiled.stats["prune"][key] == whole.stats["prune"][key], key


def test_render_tiles_refuses_tiles_off_the_tracers_tiles(client: Any) -> None:
    with pytest.raises(sr.InvalidParameterError, match="not aligned to the tracer's 64-pixel tiles"):
        sd.render_tiles(shape(), CAMERA, client, width=100, height=100, tile=50)
    # Without pruning any tile size is exact.
    whole = sr.render(shape(), CAMERA, 70, 50, prune=False)
    same_pixels(sd.render_tiles(shape(), CAMERA, client, width=70, height=50, tile=25, prune=False), whole)


def test_trace_rays_equals_local_trace(client: Any) -> None:
    o, d = CAMERA.rays(96, 64)
    local = sr.trace(shape(), o, d, method="relaxed", omega=1.4)
    # Dask arrays in (unequal chunks), dask arrays out.
    od = da.from_array(o, chunks=(1000, 3))
    dd = da.from_array(d, chunks=(2000, 3))
    hits = sd.trace_rays(shape(), od, dd, client, method="relaxed", omega=1.4)
    assert isinstance(hits.t, da.Array) and hits.t.npartitions == 7
    got = hits.compute()
    for name in ("t", "iterations", "evals", "bound_evals", "outcome", "certified"):
        assert getattr(got, name).tobytes() == getattr(local, name).tobytes(), name
    # Each array on its own, computed with dask.
    t, outcome = client.compute([hits.t, hits.outcome], sync=True)
    assert t.tobytes() == local.t.tobytes() and outcome.tobytes() == local.outcome.tobytes()


def test_bake_many_writes_one_grid_per_mesh(client: Any, tmp_path: Path) -> None:
    meshes = []
    for name, s in (("ball", sr.sphere(1)), ("ring", sr.torus(1, 0.3))):
        meshes.append(tmp_path / f"{name}.stl")
        s.save(meshes[-1], resolution=24)
    out = tmp_path / "grids"
    out.mkdir()
    written = sd.bake_many(meshes, client, resolution=20, out_dir=out, storage="f32")
    assert [Path(p).name for p in written] == ["ball.sdfgrid", "ring.sdfgrid"]
    assert sorted(os.listdir(out)) == ["ball.sdfgrid", "ring.sdfgrid"]  # no temporary left
    for mesh, path in zip(meshes, written):
        local = sr.bake(str(mesh), resolution=20, storage="f32")
        p = np.array([[0.2, 0.1, 0.3], [1.0, 0.0, 0.0]], dtype=np.float32)
        assert sr.load_grid(path).eval(p).tobytes() == local.eval(p).tobytes()


def test_bake_tasks_carry_the_mesh_not_its_path(tmp_path: Path) -> None:
    """What a worker runs needs only the bytes: the mesh file is gone before
    it bakes, as on a worker that does not share this file system."""
    mesh = tmp_path / "ball.stl"
    sr.sphere(1).save(mesh, resolution=20)
    data = mesh.read_bytes()
    expected = tmp_path / "expected.sdfgrid"
    sr.bake(str(mesh), resolution=16).save(expected)
    mesh.unlink()
    assert sd._bake_one("ball.stl", data, {"resolution": 16}) == expected.read_bytes()


def test_a_worker_killed_mid_job_loses_no_frame(client: Any, tmp_path: Path) -> None:
    """One worker process is killed while it renders; Dask reruns its
    frames on the other (and on the worker its nanny restarts), and every
    frame comes back identical. Files are written only once all are there."""
    cams = sd.orbit(CAMERA, frames=8)
    settings = {"width": 160, "height": 120, "shadows": True, "ao": True}
    killed: list[int] = []

    def kill_a_busy_worker() -> None:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not killed:
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.005)

    before = set(client.run(os.getpid).values())
    killer = threading.Thread(target=kill_a_busy_worker)
    killer.start()
    frames = sd.render_frames(shape(), cams, client, **settings)
    killer.join()
    assert killed and killed[0] in before
    assert len(frames) == 8
    for cam, frame in zip(cams, frames):
        same_pixels(frame, sr.render(shape(), cam, **settings))
    paths = sd.frame_paths(tmp_path / "turn.png", len(frames))
    sd.save_frames(frames, paths)
    assert sorted(os.listdir(tmp_path)) == [f"turn_{i:04d}.png" for i in range(8)]
    client.wait_for_workers(2, timeout=60)  # the nanny brings the worker back


def test_the_command_line_applies_settings_and_camera_over_the_scene(client: Any, repo: Path, tmp_path: Path) -> None:
    """``python -m sdfray.distributed`` (what ``sdfray render --dask`` runs)
    renders the frames a local render with the same overrides gives."""
    scene_path = repo / "scenes" / "showcase.toml"
    settings = {"width": 48, "height": 32, "method": "segment", "spp": 4, "shadows": False, "background": [0.1, 0.2, 0.3]}
    camera = {"position": [0.0, 2.0, -6.0], "projection": "orthographic", "height": 4.0}
    out = tmp_path / "turn.png"
    code = sd.main([
        str(scene_path), "--dask", client.scheduler.address, "--frames", "2", "--orbit", "90",
        "-o", str(out), "--settings", json.dumps(settings), "--camera", json.dumps(camera),
    ])
    assert code == 0
    scene = sr.load(scene_path)
    scene.camera = sr.Camera(position=(0, 2, -6), look_at=scene.camera.look_at, up=scene.camera.up,
                             projection="orthographic", height=4)
    for i, cam in enumerate(sd.orbit(scene.camera, 2, degrees=90)):
        scene.camera = cam
        expected = scene.render(**settings)
        path = tmp_path / f"turn_{i:04d}.png"
        expected_path = tmp_path / f"expected_{i}.png"
        expected.save(expected_path)
        assert path.read_bytes() == expected_path.read_bytes(), i
    # A field the camera does not have is refused with exit code 2.
    with pytest.raises(SystemExit) as e:
        sd.main([str(scene_path), "--dask", client.scheduler.address, "--frames", "1", "--camera", '{"zoom": 2}'])
    assert e.value.code == 2


def test_save_frames_writes_all_or_nothing(tmp_path: Path) -> None:
    img = sr.render(sr.sphere(1), sr.Camera(), 8, 8)
    paths = [tmp_path / "a.png", tmp_path / "no-such-folder" / "b.png"]
    with pytest.raises(OSError):
        sd.save_frames([img, img], paths)
    assert os.listdir(tmp_path) == []  # neither the first frame nor a temporary


def test_an_unreachable_scheduler_fails_within_the_timeout() -> None:
    start = time.monotonic()
    with pytest.raises(sr.DistributedError, match="tcp://127.0.0.1:9") as info:
        sd.render_frames(sr.sphere(1), [CAMERA], sd.connect("tcp://127.0.0.1:9", timeout=2))
    assert time.monotonic() - start < 10
    assert isinstance(info.value, sr.Error)
    with pytest.raises(sr.InvalidParameterError, match="timeout"):
        sd.connect("tcp://127.0.0.1:9", timeout=0)


def test_bad_input_names_the_argument(client: Any) -> None:
    with pytest.raises(TypeError, match=r"cameras\[1\]"):
        sd.render_frames(sr.sphere(1), [CAMERA, "front"], client)
    with pytest.raises(sr.InvalidParameterError, match="origins and directions"):
        sd.trace_rays(sr.sphere(1), np.zeros((4, 3)), np.zeros((5, 3)), client)
    with pytest.raises(sr.InvalidParameterError, match="frames"):
        sd.orbit(CAMERA, frames=0)
    with pytest.raises(TypeError, match="client"):
        sd.render_frames(sr.sphere(1), [CAMERA], object())  # type: ignore[arg-type]
