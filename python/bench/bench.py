"""Python package overhead: `sdfray.render` and `Shape.eval` against the same
work done in Rust without Python (crates/sdfray-py/examples/bench_native.rs).

    python python/bench/bench.py                      # all, default sizes
    python python/bench/bench.py --size 256x256 --repeat 3 --points 1000000
    python python/bench/bench.py --cli target/release/sdfray   # also time the CLI
    python python/bench/bench.py --rounds 8                    # evals by turns, for a busy machine

Needs the package installed (``pip install .`` or ``maturin develop --release``)
and builds the Rust example in release mode first. Prints a Markdown table
(the one in docs/benchmarks.md, section "Python") and, with ``--json``, the
raw figures. Renders compare medians of ``--repeat`` runs of the same scene,
size and settings; evals compare 1,000,000 points uniform in [-2, 2]³ on one
thread (``RAYON_NUM_THREADS=1``, a child process) and on all threads.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[2]
SCENES = Path(__file__).resolve().parent / "scenes"
EXAMPLE = REPO / "target" / "release" / "examples" / "bench_native"

#: (scene, render size): the colonnade takes ~400 evaluations per ray.
RENDERS = [("product.toml", None), ("colonnade.toml", (256, 256))]
EVALS = ["product.toml", "colonnade.toml"]


def build_example() -> None:
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "-p", "sdfray-py", "--example", "bench_native"],
        cwd=REPO,
        check=True,
    )


def native(*args: str, env: dict[str, str] | None = None) -> dict[str, Any]:
    out = subprocess.run([str(EXAMPLE), *args], cwd=REPO, check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout)


def timed(fn: Any, repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append((time.perf_counter() - start) * 1e3)
    return min(times), statistics.median(times)


def python_render(scene_path: Path, size: tuple[int, int], repeat: int) -> dict[str, Any]:
    import sdfray as sr

    scene = sr.load(scene_path)
    scene.render(width=8, height=8)  # warm up the thread pool
    best, median = timed(lambda: scene.render(width=size[0], height=size[1]), repeat)
    return {"best_ms": best, "median_ms": median}


def cli_render(cli: str, scene_path: Path, size: tuple[int, int], repeat: int, tmp: Path) -> dict[str, Any]:
    cmd = [cli, "render", str(scene_path), "--size", f"{size[0]}x{size[1]}", "-o", str(tmp / "cli.png")]
    best, median = timed(lambda: subprocess.run(cmd, check=True, capture_output=True), repeat)
    return {"best_ms": best, "median_ms": median, "command": " ".join(cmd)}


def python_eval(scene_path: Path, points: int, repeat: int) -> dict[str, Any]:
    import numpy as np

    import sdfray as sr

    shape = sr.load(scene_path).shape
    p32 = np.random.default_rng(0).uniform(-2, 2, (points, 3)).astype(np.float32)
    layouts = {"c32": p32, "f32": np.asfortranarray(p32), "c64": p32.astype(np.float64)}
    shape.eval(p32[:1000])  # compile the tape, start the pool
    buf = np.zeros(points, np.float32)  # like the Rust side's output buffer
    out: dict[str, Any] = {}
    for name, arr in layouts.items():
        best, median = timed(lambda arr=arr: shape.eval(arr, out=buf), repeat)
        fresh_best, fresh_median = timed(lambda arr=arr: shape.eval(arr), repeat)
        out[name] = {"best_ms": best, "median_ms": median, "new_array_median_ms": fresh_median}
    return out


def eval_child(scene: str, points: int, repeat: int, threads: int | None) -> dict[str, Any]:
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    cmd = [sys.executable, __file__, "--child-eval", scene, "--points", str(points), "--repeat", str(repeat)]
    out = subprocess.run(cmd, check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout)


def merged(runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Rounds of one measurement as one: the best of the bests and the median
    of the medians of every ``*best_ms`` / ``*median_ms`` figure."""
    out: dict[str, Any] = dict(runs[0])
    for key, value in runs[0].items():
        if isinstance(value, dict):
            out[key] = merged([r[key] for r in runs])
        elif key.endswith("best_ms"):
            out[key] = min(r[key] for r in runs)
        elif key.endswith("median_ms"):
            out[key] = statistics.median(r[key] for r in runs)
    return out


def ratio(python_ms: float, rust_ms: float) -> str:
    return f"{python_ms / rust_ms:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--size", default="512x512", help="render size of scenes without their own (WxH)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--points", type=int, default=1_000_000)
    parser.add_argument("--cli", help="path of the sdfray command, to time `sdfray render` too")
    parser.add_argument("--json", action="store_true", help="print the raw figures as JSON")
    parser.add_argument(
        "--rounds",
        type=int,
        default=1,
        help="evals: time the Rust and Python sides by turns this many times, keeping the best of "
        "the bests and the median of the medians (both sides then see the same load on a shared machine)",
    )
    parser.add_argument("--child-eval", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child_eval:
        print(json.dumps(python_eval(SCENES / args.child_eval, args.points, args.repeat)))
        return

    build_example()
    w, h = (int(v) for v in args.size.split("x"))
    rows = []
    raw: dict[str, Any] = {"renders": [], "evals": []}
    tmp = Path(os.environ.get("TMPDIR", "/tmp"))
    for scene, own in RENDERS:
        size = own or (w, h)
        path = SCENES / scene
        rust = native("render", str(path), "--size", f"{size[0]}x{size[1]}", "--repeat", str(args.repeat))
        py = python_render(path, size, args.repeat)
        entry = {"scene": scene, "size": size, "rust": rust, "python": py}
        line = (
            f"| render {scene} {size[0]}x{size[1]} | {rust['best_ms']:.1f} / {rust['median_ms']:.1f} ms "
            f"| {py['best_ms']:.1f} / {py['median_ms']:.1f} ms | {ratio(py['best_ms'], rust['best_ms'])} "
            f"| {ratio(py['median_ms'], rust['median_ms'])} |"
        )
        if args.cli:
            cli = cli_render(args.cli, path, size, args.repeat, tmp)
            entry["cli"] = cli
            line += f" CLI {cli['median_ms']:.1f} ms (process, PNG included) |"
        rows.append(line)
        raw["renders"].append(entry)
    for scene in EVALS:
        path = SCENES / scene
        rust_runs, one_runs, all_runs = [], [], []
        for _ in range(max(1, args.rounds)):
            rust_runs.append(native("eval", str(path), "--points", str(args.points), "--repeat", str(args.repeat)))
            one_runs.append(eval_child(scene, args.points, args.repeat, 1))
            all_runs.append(eval_child(scene, args.points, args.repeat, None))
        rust, one, all_threads = merged(rust_runs), merged(one_runs), merged(all_runs)
        raw["evals"].append({"scene": scene, "rust": rust, "python_1_thread": one, "python": all_threads})
        n = f"{args.points:,}"
        for label, py, kind in (("1 thread", one, "single"), (f"{rust['threads']} threads", all_threads, "parallel")):
            rb, rm = rust[f"{kind}_best_ms"], rust[f"{kind}_median_ms"]
            for layout, desc in (("c32", "float32 C"), ("f32", "float32 F"), ("c64", "float64 C")):
                pb, pm = py[layout]["best_ms"], py[layout]["median_ms"]
                rows.append(
                    f"| eval {scene} {n} pts, {label}, {desc} | {rb:.2f} / {rm:.2f} ms | {pb:.2f} / {pm:.2f} ms "
                    f"| {ratio(pb, rb)} | {ratio(pm, rm)} |"
                )
    print("| work | Rust best / median | Python best / median | Python / Rust (best) | (median) |")
    print("|---|---:|---:|---:|---:|")
    for r in rows:
        print(r)
    if args.json:
        print(json.dumps(raw, indent=2))


if __name__ == "__main__":
    main()
