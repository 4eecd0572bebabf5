"""One set of defaults: a scene file with nothing but a camera and a shape,
``sr.load(...).render()`` and ``sr.render(shape, camera)`` give the same
settings record, for a shape with a Lipschitz bound and one without (where
the default method is ``segment``)."""

from __future__ import annotations

from pathlib import Path

import pytest

import sdfray as sr

SCENE = """
[camera]
position = [0, 0.5, 4]
look_at = [0, 0, 0]
fov = 40

[render]
width = 8
height = 8

[shape]
type = "expr"
expr = "{text}"
"""


@pytest.mark.parametrize(
    ("text", "method"),
    [("abs(x) - 1", "auto-relaxed"), ("(x*x + y*y + z*z - 1) / (3 + x)", "segment")],
)
def test_scene_files_and_python_agree_on_every_default(tmp_path: Path, text: str, method: str) -> None:
    path = tmp_path / "bare.toml"
    path.write_text(SCENE.format(text=text))
    from_file = sr.load(path).render().stats["settings"]
    camera = sr.Camera(position=(0, 0.5, 4), look_at=(0, 0, 0), fov=40)
    direct = sr.render(sr.expr(text), camera, 8, 8).stats["settings"]
    assert from_file["method"] == method
    assert from_file == direct
    hits = sr.trace(sr.expr(text), [[0, 0.5, 4]], [[0, 0, -1]])
    assert hits.stats["rays"] == 1


def test_invalid_rays_are_counted_not_hit() -> None:
    # NaN outside the ball r² > 0.5: every ray from outside meets it first.
    shape = sr.expr("0.3 - sqrt(0.5 - x*x - y*y - z*z)")
    hits = sr.trace(shape, [[0, 0, 3], [0.1, 0, 3]], [[0, 0, -1], [0, 0, -1]])
    assert hits.outcome.tolist() == [sr.INVALID, sr.INVALID]
    assert hits.stats["invalid"] == 2 and hits.stats["hits"] == 0
    assert hits.certified.tolist() == [True, True]
    img = sr.render(shape, sr.Camera(position=(0, 0, 3)), 8, 8)
    assert img.stats["invalid"] == 64 and img.stats["hits"] == 0


def test_the_sphere_family_warns_on_fields_without_a_bound() -> None:
    unbounded = sr.expr("(x*x + y*y + z*z - 1) / (3 + x)")
    o, d = [[0, 0, 4]], [[0, 0, -1]]
    with pytest.warns(sr.NonConservativeWarning, match="no known Lipschitz bound"):
        sr.trace(unbounded, o, d, method="sphere")
    with pytest.warns(sr.NonConservativeWarning, match="auto-relaxed"):
        sr.render(unbounded, sr.Camera(position=(0, 0, 4)), 4, 4, method="auto-relaxed")
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # The default method, a given bound, a bounded shape: no warning.
        sr.trace(unbounded, o, d)
        sr.trace(unbounded, o, d, method="sphere", lipschitz=4.0)
        sr.trace(sr.sphere(1), o, d, method="sphere")


EVERY = {
    "method": "segment", "eps": 0.0005, "pixel_eps": False, "max_steps": 300, "t_min": 0.5, "t_max": 50.0,
    "lipschitz": 1.5, "kappa": 1.3, "min_step": 0.002, "packet": 128, "normals": "central", "prune": True,
    "prune_tiles": [32, 8], "spp": 4, "shadows": False, "ao": True, "background": [0.1, 0.2, 0.3],
    "ambient": 0.5, "specular": 0.1,
}


def test_a_scene_file_and_keywords_give_the_same_image_for_every_setting(tmp_path: Path) -> None:
    """Every setting a scene file can hold, given as keys and as keywords:
    the same settings record and the same pixels."""
    import json

    path = tmp_path / "every.json"
    path.write_text(json.dumps({
        "camera": {"position": [0, 0.5, 4], "look_at": [0, 0, 0], "fov": 40},
        "render": {"width": 12, "height": 10, **EVERY},
        "shape": {"type": "torus", "major": 1, "minor": 0.3},
    }))
    scene = sr.load(path)
    from_file = scene.render()
    camera = sr.Camera(position=(0, 0.5, 4), look_at=(0, 0, 0), fov=40)
    direct = sr.render(sr.torus(1, 0.3), camera, 12, 10, **EVERY)  # type: ignore[arg-type]
    assert from_file.stats["settings"] == direct.stats["settings"]
    assert from_file.stats["settings"]["min_step"] == pytest.approx(0.002)
    assert from_file.rgb.tobytes() == direct.rgb.tobytes()
    # The scene's settings read back by name, every one a setting.
    for key, value in EVERY.items():
        got = scene.settings[key]
        got = list(got) if isinstance(got, (tuple, list)) else got
        assert got == value or got == pytest.approx(value), key
    # A setting of another method is refused by name, as everywhere.
    with pytest.raises(sr.InvalidParameterError, match="`min_step` is a parameter of method segment"):
        sr.render(sr.torus(1, 0.3), camera, 8, 8, method="sphere", min_step=0.01)
