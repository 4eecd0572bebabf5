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
