#!/usr/bin/env python3
"""Meshes the same shapes with sdfray (``sr.mesh``) and with fogleman/sdf
(``f.generate``, marching cubes from scikit-image) on the same grid, and
prints the median wall time of each, their ratio and both triangle counts,
and the median CPU time of each call (this process's, all threads), which a
loaded machine disturbs less than the wall time.
The two sides' runs alternate (one of each, then again), so that changes in
the machine's load fall on both.

Usage: run.py [--runs N] [--workers W] [--peer DIR] [--steps 0.02,0.01] [--algorithm dc|mc|mt]

Both sides mesh in memory (no file is written) over the same region and the
same grid nodes: fogleman/sdf samples ``arange(lo, hi, step)``, so its upper
bound is moved half a step out to take the node at ``hi`` too, and sdfray
gets ``resolution = longest side / step``. fogleman/sdf runs with its
defaults otherwise (``sparse=True``, batches of 32³ samples) and ``workers``
threads; sdfray runs on ``RAYON_NUM_THREADS = workers`` threads.

sdfray uses dual contouring by default (``--algorithm dc``, about the
triangles of marching cubes on the same grid), marching cubes (``--algorithm
mc``) or marching tetrahedra (``--algorithm mt``, about three times as many). The enclosed volume of both meshes is
printed as a check that they describe the same solid.

Not part of the test suite: it reads the peer's code from ``--peer``
(default ``../shared/peers/fogleman-sdf`` next to the checkout).
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PEER = ROOT.parent / "shared" / "peers" / "fogleman-sdf"

# (name, region low corner, region high corner); shapes are built below.
GYROID = "abs(sin(8*x)*cos(8*y) + sin(8*y)*cos(8*z) + sin(8*z)*cos(8*x)) / 8 - 0.03"
CASES: list[tuple[str, float, float]] = [
    ("readme", -1.0, 1.0),
    ("gyroid", -1.2, 1.2),
]


def parse() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=5, help="runs per case and side (default 5)")
    p.add_argument("--workers", type=int, default=2, help="threads on both sides (default 2)")
    p.add_argument("--peer", type=Path, default=Path(os.environ.get("FOGLEMAN_SDF", DEFAULT_PEER)))
    p.add_argument("--steps", default="0.02,0.01", help="grid steps, comma-separated")
    p.add_argument("--algorithm", default="dc", help="sdfray's algorithm: dc (default), mc or mt")
    return p.parse_args()


def load_peer(peer: Path) -> Any:
    missing = []
    for module in ("numpy", "scipy", "skimage", "meshio"):
        try:
            __import__(module)
        except ImportError:
            missing.append(module)
    if missing:
        names = " ".join("scikit-image" if m == "skimage" else m for m in missing)
        sys.exit(f"fogleman/sdf needs {', '.join(missing)}, missing here: pip install {names}")
    if not (peer / "sdf" / "__init__.py").is_file():
        sys.exit(f"fogleman/sdf not found at {peer} (give --peer DIR or FOGLEMAN_SDF=DIR)")
    sys.path.insert(0, str(peer))
    try:
        import sdf  # type: ignore[import-not-found]
    except ImportError as e:
        sys.exit(f"fogleman/sdf at {peer} does not import: {e}")
    return sdf


def peer_shape(sdf: Any, name: str) -> Any:
    import numpy as np

    if name == "readme":
        f = sdf.sphere(1) & sdf.box(1.5)
        c = sdf.cylinder(0.5)
        f -= c.orient(sdf.X) | c.orient(sdf.Y) | c.orient(sdf.Z)
        return f

    @sdf.sdf3
    def gyroid() -> Callable[[Any], Any]:
        def f(p: Any) -> Any:
            x, y, z = 8 * p[:, 0], 8 * p[:, 1], 8 * p[:, 2]
            g = np.sin(x) * np.cos(y) + np.sin(y) * np.cos(z) + np.sin(z) * np.cos(x)
            return np.abs(g) / 8 - 0.03

        return f

    return gyroid() & sdf.sphere(1)


def our_shape(sr: Any, name: str) -> Any:
    if name == "readme":
        f = sr.sphere(1) & sr.box(1.5)
        c = sr.infinite_cylinder(0.5)
        return f - (c.orient(sr.X) | c.orient(sr.Y) | c.orient(sr.Z))
    return sr.expr(GYROID) & sr.sphere(1)


def volume(tris: Any) -> float:
    """|Signed volume| of a triangle soup of shape (T, 3, 3)."""
    import numpy as np

    a, b, c = tris[:, 0].astype(np.float64), tris[:, 1].astype(np.float64), tris[:, 2].astype(np.float64)
    return abs(float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum()) / 6)


def timed(sides: list[Callable[[], Any]], runs: int) -> list[tuple[list[float], list[float], Any]]:
    """Times each side `runs` times, alternating between the sides (run 1 of
    each, then run 2 of each, ...), so that a change in the machine's load
    falls on both; returns each side's wall times, its CPU times (of this
    process, all threads: both sides run here) and its last result."""
    times: list[list[float]] = [[] for _ in sides]
    cpu: list[list[float]] = [[] for _ in sides]
    outs: list[Any] = [None for _ in sides]
    for _ in range(runs):
        for i, f in enumerate(sides):
            t, c = time.perf_counter(), time.process_time()
            outs[i] = f()
            times[i].append(time.perf_counter() - t)
            cpu[i].append(time.process_time() - c)
    return [(w, c, o) for w, c, o in zip(times, cpu, outs)]


def main() -> None:
    args = parse()
    os.environ["RAYON_NUM_THREADS"] = str(args.workers)  # before sdfray starts its pool
    sdf = load_peer(args.peer)
    import numpy as np

    try:
        import sdfray as sr
    except ImportError as e:
        sys.exit(f"sdfray does not import ({e}): pip install . from the checkout first")

    steps = [float(s) for s in args.steps.split(",")]
    print(f"{args.runs} runs per case and side, {args.workers} threads each; times are medians (min–max)")
    rows = []
    for name, lo, hi in CASES:
        theirs, ours = peer_shape(sdf, name), our_shape(sr, name)
        for step in steps:
            resolution = round((hi - lo) / step)
            region = ((lo,) * 3, (hi,) * 3)
            bounds = ((lo,) * 3, (hi + step / 2,) * 3)
            (ft, fc, points), (st, sc, (v, t)) = timed(
                [
                    lambda: theirs.generate(step=step, bounds=bounds, workers=args.workers, verbose=False),
                    lambda: sr.mesh(ours, resolution, region=region, algorithm=args.algorithm),
                ],
                args.runs,
            )
            fm, sm = statistics.median(ft), statistics.median(st)
            fcm, scm = statistics.median(fc), statistics.median(sc)
            ftris = np.asarray(points).reshape(-1, 3, 3)
            rows.append((name, step, resolution, fm, sm, fcm, scm, len(ftris), len(t)))
            print(
                f"{name} step {step:g} ({resolution}³ cells): "
                f"fogleman/sdf {fm:.3f} s ({min(ft):.3f}–{max(ft):.3f}), "
                f"sdfray {sm:.3f} s ({min(st):.3f}–{max(st):.3f}), ratio {fm / sm:.1f}×; "
                f"CPU time {fcm:.3f} / {scm:.3f} s, ratio {fcm / scm:.1f}×; "
                f"triangles {len(ftris):,} / {len(t):,}; "
                f"volume {volume(ftris):.4f} / {volume(v[t]):.4f}",
                flush=True,
            )
    print()
    print(
        "| shape | step | cells | fogleman/sdf (s) | sdfray (s) | ratio | CPU fogleman/sdf (s) | CPU sdfray (s) "
        "| CPU ratio | triangles fogleman/sdf | triangles sdfray |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, step, resolution, fm, sm, fcm, scm, fn, sn in rows:
        print(
            f"| {name} | {step:g} | {resolution}³ | {fm:.3f} | {sm:.3f} | {fm / sm:.1f}× "
            f"| {fcm:.3f} | {scm:.3f} | {fcm / scm:.1f}× | {fn:,} | {sn:,} |"
        )


if __name__ == "__main__":
    main()
