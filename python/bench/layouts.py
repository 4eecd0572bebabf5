"""Python `Shape.eval` against the Rust batch evaluator for the same point layout.

Usage (after `maturin develop --release` or `pip install .`, and
`cargo build --release -p sdfray-py --example bench_native`):

    python python/bench/layouts.py python/bench/scenes/product.toml

Times, by turns over 8 rounds (best of 7 calls each, 1 thread, 1,000,000
points): the Rust evaluator on three float32 columns (`eval`), on interleaved
float32 and float64 rows (`eval_interleaved`), and Python `Shape.eval` on
C-ordered `(N, 3)` float32 and float64 arrays; prints the best of each.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

os.environ["RAYON_NUM_THREADS"] = "1"  # before the native module starts its pool

import numpy as np  # noqa: E402

import sdfray as sr  # noqa: E402

N = 1_000_000


def best(shape: sr.Shape, points: np.ndarray, out: np.ndarray, k: int = 7) -> float:
    """Best wall time of `k` calls, in milliseconds."""
    times = []
    for _ in range(k):
        start = time.perf_counter()
        shape.eval(points, out=out)
        times.append((time.perf_counter() - start) * 1e3)
    return min(times)


def main() -> None:
    scene = sys.argv[1]
    shape = sr.load(scene).shape
    rng = np.random.default_rng(1)
    p64 = rng.uniform(-2, 2, (N, 3))
    p32 = p64.astype(np.float32)
    out = np.empty(N, np.float32)
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    rows = []
    for _ in range(8):
        native = subprocess.run(
            ["target/release/examples/bench_native", "eval", scene,
             "--points", str(N), "--repeat", "7"],
            capture_output=True, text=True, env=env, check=True,
        )
        r = json.loads(native.stdout)
        rows.append((r["single_best_ms"], r["rows_f32_best_ms"], r["rows_f64_best_ms"],
                     best(shape, p32, out), best(shape, p64, out)))
    b = [min(c) for c in zip(*rows)]
    print(f"{scene}: Rust columns f32 {b[0]:.3} ms, Rust rows f32 {b[1]:.3} ms, "
          f"Rust rows f64 {b[2]:.3} ms, Python C f32 {b[3]:.3} ms, Python C f64 {b[4]:.3} ms")
    print(f"  Python C f32 / Rust rows f32 = {b[3] / b[1]:.3}; "
          f"Python C f64 / Rust rows f64 = {b[4] / b[2]:.3}; "
          f"Rust rows f32 / Rust columns = {b[1] / b[0]:.3}; "
          f"Rust rows f64 / Rust columns = {b[2] / b[0]:.3}")


if __name__ == "__main__":
    main()
