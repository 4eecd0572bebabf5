"""`render(..., device="gpu")`: the GPU's image against the CPU's (Mesa's
lavapipe in CI), its refusals, and the GIL released while it runs.

Without a GPU adapter the comparisons skip, unless ``SDFRAY_REQUIRE_GPU=1``
is set: then they fail. The refusals need no adapter and always run."""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sdfray as sr

REQUIRE_GPU = os.environ.get("SDFRAY_REQUIRE_GPU") == "1"


def on_gpu(render: Any, *args: Any, **kwargs: Any) -> sr.Image:
    """``render(*args, device="gpu", **kwargs)``, skipping (or failing, with
    ``SDFRAY_REQUIRE_GPU=1``) when there is no adapter."""
    try:
        image: sr.Image = render(*args, device="gpu", **kwargs)
    except sr.NoAdapterError as e:
        if REQUIRE_GPU:
            pytest.fail(f"SDFRAY_REQUIRE_GPU=1, but: {e}")
        pytest.skip(str(e))
    return image


def hits(image: sr.Image) -> np.ndarray[Any, np.dtype[np.bool_]]:
    mask: np.ndarray[Any, np.dtype[np.bool_]] = image.outcome == sr.HIT
    return mask


@pytest.mark.parametrize("scene", ["primitives", "grazing-plane", "twisted-bent"])
@pytest.mark.parametrize("method", ["sphere", "auto-relaxed"])
def test_the_gpu_image_has_the_cpu_hit_mask(repo: Path, scene: str, method: str) -> None:
    s = sr.load(repo / "scenes" / "suite" / f"{scene}.toml")
    params = dict(width=64, height=64, method=method, shadows=False, ao=False)
    # The GPU traces every ray with the full tape: the CPU without pruning
    # runs the same algorithm (pruned, rays start elsewhere).
    cpu = s.render(prune=False, **params)
    gpu = on_gpu(s.render, **params)
    assert gpu.stats["device"].startswith("gpu: ")
    assert cpu.stats["device"] == "cpu"
    agree = float((hits(cpu) == hits(gpu)).mean())
    assert agree >= 0.999, agree
    both = hits(cpu) & hits(gpu)
    assert both.sum() > 100
    # Depths within the hit tolerance ε(t) = eps + eps_rel·t of the CPU's
    # (f32 on both sides; 4ε for the pixel-cone ε of a 64² image).
    used = cpu.stats["settings"]
    eps = used["eps"] + used["eps_rel"] * cpu.depth[both]
    assert (np.abs(cpu.depth[both] - gpu.depth[both]) <= 4 * eps).all()
    # Normals from the GPU's dual-number gradients, shading on the CPU.
    dots = (cpu.normal[both] * gpu.normal[both]).sum(axis=-1)
    assert np.quantile(dots, 0.01) > 0.99


def test_a_sphere_on_the_gpu_has_its_analytic_depth() -> None:
    cam = sr.Camera(position=(0, 0, 4))
    img = on_gpu(sr.render, sr.sphere(1), cam, 33, 33, method="sphere", eps=1e-5)
    assert abs(float(img.depth[16, 16]) - 3.0) < 1e-3
    assert img.stats["settings"]["method"] == "sphere"


def test_segment_tracing_on_the_gpu_renders_a_vm_model(repo: Path) -> None:
    """A field without a finite Lipschitz bound: only segment tracing takes
    it on the GPU, and its hits are the CPU's."""
    s = sr.load(repo / "bench" / "fidget" / "tanglecube.toml")
    params = dict(width=40, height=40, method="segment", shadows=False, ao=False)
    cpu = s.render(prune=False, **params)
    gpu = on_gpu(s.render, **params)
    assert float((hits(cpu) == hits(gpu)).mean()) >= 0.999
    assert hits(gpu).sum() > 50
    assert gpu.stats["invalid"] == cpu.stats["invalid"]
    assert abs(gpu.stats["uncertified"] - cpu.stats["uncertified"]) <= 0.001 * cpu.stats["samples"]
    assert gpu.stats["bound_evals"]["mean"] > 0


@pytest.mark.parametrize(
    ("params", "names"),
    [
        (dict(method="sphere", lipschitz=None), None),
        (dict(method="relaxed", refine="itp"), None),
    ],
)
def test_what_the_gpu_does_not_do_is_refused_before_looking_for_an_adapter(
    params: dict[str, Any], names: str | None
) -> None:
    shape = sr.sphere(1)
    if names is None:
        # No finite global bound: only segment tracing takes the field.
        shape = sr.expr("x*x*x + y - z*z*z")
        names = "--method segment"
    with pytest.raises(sr.DeviceError) as e:
        sr.render(shape, sr.Camera(), 8, 8, device="gpu", **params)
    assert names in str(e.value)
    assert e.value.reason == "unsupported"
    assert not isinstance(e.value, sr.NoAdapterError)


def test_soft_objects_render_on_the_gpu_as_on_the_cpu() -> None:
    shape = sr.blobs([[0, 0, 0], [0.5, 0, 0]], radius=0.6, threshold=0.4)
    cpu = sr.render(shape, sr.Camera(), 32, 32, method="sphere")
    gpu = on_gpu(sr.render, shape, sr.Camera(), 32, 32, method="sphere")
    assert hits(cpu).any()
    assert float((hits(cpu) == hits(gpu)).mean()) >= 0.999


def test_an_unknown_device_is_a_parameter_error() -> None:
    with pytest.raises(sr.InvalidParameterError, match='unknown device "tpu"'):
        sr.render(sr.sphere(1), sr.Camera(), 8, 8, device="tpu")  # type: ignore[arg-type]
    with pytest.raises(sr.ParameterTypeError, match="device must be a string"):
        sr.render(sr.sphere(1), sr.Camera(), 8, 8, device=1)  # type: ignore[arg-type]


def test_a_gpu_render_releases_the_gil() -> None:
    shape = sr.sphere(1) | sr.torus(1.2, 0.2).rotate_x(30)
    span: list[float] = []
    failure: list[BaseException] = []

    def run() -> None:
        span.append(time.perf_counter())
        try:
            sr.render(shape, sr.Camera(), 256, 256, method="sphere", device="gpu", ao=False)
        except BaseException as e:  # noqa: BLE001 - reported below
            failure.append(e)
        span.append(time.perf_counter())

    on_gpu(sr.render, shape, sr.Camera(), 8, 8, method="sphere")  # opens the adapter once
    worker = threading.Thread(target=run)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
    worker.join()
    if failure:
        raise failure[0]
    start, end = span
    inside = [t for t in ticks if start <= t <= end]
    gaps = np.diff([start, *inside, end])
    if end - start < 0.05:
        pytest.skip("too fast on this machine to tell")
    # Holding the GIL would stop this thread for the whole call.
    assert float(gaps.max()) < 0.5 * (end - start), (float(gaps.max()), end - start)


def test_the_refiners_and_the_cone_pre_pass_run_on_the_gpu_as_on_the_cpu() -> None:
    shape = sr.sphere(1) | sr.torus(1.2, 0.2).rotate_x(30)
    camera = sr.Camera(position=(0, 1, 4))
    params: dict[str, Any] = dict(method="relaxed", refine="newton", cone_tile=8)
    cpu = sr.render(shape, camera, 48, 48, **params)
    gpu = on_gpu(sr.render, shape, camera, 48, 48, **params)
    assert float((hits(cpu) == hits(gpu)).mean()) >= 0.999
    both = hits(cpu) & hits(gpu)
    assert both.sum() > 100
    used = cpu.stats["settings"]
    eps = used["eps"] + used["eps_rel"] * cpu.depth[both]
    assert (np.abs(cpu.depth[both] - gpu.depth[both]) <= 4 * eps).all()
    # The cone's evaluations are shared out over its pixels on both sides.
    g, c = gpu.stats["evals"]["sum"], cpu.stats["evals"]["sum"]
    assert abs(g - c) <= 0.01 * c, (g, c)
    assert gpu.stats["refine_evals"] > 0
