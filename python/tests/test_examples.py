"""The ports of fogleman/sdf's examples in ``examples/``: each builds, and a
small render of it agrees with a brute-force look along every ray (the
field sampled densely), hits land on the surface, and the picture is
neither empty nor full."""

from __future__ import annotations

import importlib.util
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import sdfray as sr

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
NAMES = ["blobby", "gearlike", "knurling", "weave", "customizable_box", "pawn", "text", "image"]
SIZE = 28


def load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_example_is_tested() -> None:
    assert sorted(p.stem for p in EXAMPLES.glob("*.py")) == sorted(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_example_renders_what_the_field_holds(name: str) -> None:
    module = load(name)
    shape = module.build()
    assert isinstance(shape, sr.Shape)
    origins, directions = module.CAMERA.rays(SIZE, SIZE)
    hits = sr.trace(shape, origins, directions, method="segment", eps=1e-4, max_steps=4096, t_max=20.0)
    traced = hits.hit
    # Brute force: the field at 1,500 points along each ray; a ray that
    # reaches a clearly negative value hits, one that stays clearly positive
    # misses (grazing rays, within the tolerance, are left out).
    t = np.linspace(0.0, 20.0, 1500)
    points = origins[:, None, :] + directions[:, None, :] * t[None, :, None]
    values = shape.eval(points.reshape(-1, 3)).reshape(len(origins), len(t))
    least = values.min(axis=1)
    inside, outside = least < -2e-3, least > 2e-3
    assert np.all(traced[inside]), f"{name}: {np.sum(~traced[inside])} rays into the shape missed"
    assert not np.any(traced[outside]), f"{name}: {np.sum(traced[outside])} rays past the shape hit"
    assert inside.sum() + outside.sum() >= 0.95 * len(origins)
    share = traced.mean()
    assert 0.05 < share < 0.9, f"{name}: {share:.2f} of the picture is the shape"
    # Hits lie on the surface.
    at = origins[traced] + directions[traced] * hits.t[traced][:, None]
    assert np.abs(shape.eval(at)).max() < 1e-2
