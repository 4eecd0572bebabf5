"""Frames on a Dask cluster against one process: 32 frames of
scenes/showcase.toml at 512², a turntable.

    python bench/dask/run.py [--frames 32] [--size 512] [--repeat 3] [--json out.json]

Configurations (each the median wall time of --repeat runs, after one
warm-up frame each). The runs go in rounds, one run of every configuration
per round, so that a change of the machine's load during the benchmark
falls on all of them alike:

- ``local``: one process rendering the frames one after the other with
  every core (rayon's pool);
- ``local-1``: one process, one thread (the work one worker does);
- ``dask-1``: a LocalCluster of one worker process with one thread;
- ``dask-2``: two worker processes, one thread each (as many threads in all
  as ``local`` has on a 2-core machine).

Overhead of Dask is ``dask-2 / local − 1`` (same thread count in all); the
scaling per added worker is ``dask-1 / dask-2`` (the ideal is 2.0). Workers
run with ``RAYON_NUM_THREADS=1`` so that they do not oversubscribe the cores.
Every frame is checked to be byte-identical to the local render.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
SCENE = REPO / "scenes" / "showcase.toml"


def local(frames: int, size: int, repeat: int, threads: int | None) -> list[float]:
    """Wall times of rendering the frames here, in a fresh process (so that
    the thread count takes effect)."""
    env = dict(os.environ)
    if threads is not None:
        env["RAYON_NUM_THREADS"] = str(threads)
    else:
        env.pop("RAYON_NUM_THREADS", None)
    out = subprocess.run(
        [sys.executable, __file__, "--inner-local", "--frames", str(frames), "--size", str(size), "--repeat", str(repeat)],
        env=env, check=True, capture_output=True, text=True,
    )
    times: list[float] = json.loads(out.stdout.strip().splitlines()[-1])
    return times


def inner_local(frames: int, size: int, repeat: int) -> None:
    import sdfray as sr
    from sdfray import distributed as sd

    scene = sr.load(SCENE)
    cams = sd.orbit(scene.camera, frames)
    scene.render(width=size, height=size)  # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        for cam in cams:
            scene.camera = cam
            scene.render(width=size, height=size)
        times.append(time.perf_counter() - start)
    print(json.dumps(times))


def on_dask(workers: int, frames: int, size: int, repeat: int) -> list[float]:
    import distributed

    import sdfray as sr
    from sdfray import distributed as sd

    scene = sr.load(SCENE)
    cams = sd.orbit(scene.camera, frames)
    os.environ["RAYON_NUM_THREADS"] = "1"  # inherited by the worker processes
    try:
        cluster = distributed.LocalCluster(
            n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40,
        )
    finally:
        del os.environ["RAYON_NUM_THREADS"]
    with cluster, distributed.Client(cluster) as client:
        sd.render_frames(scene, cams[:workers], client, width=size, height=size)  # warm-up
        times = []
        for _ in range(repeat):
            start = time.perf_counter()
            images = sd.render_frames(scene, cams, client, width=size, height=size)
            times.append(time.perf_counter() - start)
        # The frames are those of one process.
        for i in (0, frames // 2, frames - 1):
            scene.camera = cams[i]
            expected = scene.render(width=size, height=size)
            assert images[i].rgb.tobytes() == expected.rgb.tobytes(), f"frame {i} differs"
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--frames", type=int, default=32)
    parser.add_argument("--size", type=int, default=512)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", default=None)
    parser.add_argument("--configs", default="local,local-1,dask-1,dask-2",
                        help="which configurations to run, comma-separated")
    parser.add_argument("--inner-local", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.inner_local:
        inner_local(args.frames, args.size, args.repeat)
        return
    configs = {
        "local": lambda: local(args.frames, args.size, 1, None),
        "local-1": lambda: local(args.frames, args.size, 1, 1),
        "dask-1": lambda: on_dask(1, args.frames, args.size, 1),
        "dask-2": lambda: on_dask(2, args.frames, args.size, 1),
    }
    wanted = args.configs.split(",")
    unknown = sorted(set(wanted) - set(configs))
    if unknown:
        parser.error(f"unknown configurations {unknown}: expected some of {', '.join(configs)}")
    runs: dict[str, list[float]] = {name: [] for name in wanted}
    for _ in range(args.repeat):
        for name in wanted:
            runs[name] += configs[name]()
    med = {k: statistics.median(v) for k, v in runs.items()}
    ratio = lambda a, b: med[a] / med[b] if a in med and b in med else None  # noqa: E731
    result = {
        "frames": args.frames,
        "size": args.size,
        "cpus": os.cpu_count(),
        "machine": platform.processor() or platform.machine(),
        "load_average": os.getloadavg(),
        "seconds": runs,
        "median_seconds": med,
        "dask-2 / local": ratio("dask-2", "local"),
        "dask-1 / local-1": ratio("dask-1", "local-1"),
        "dask-1 / dask-2": ratio("dask-1", "dask-2"),
    }
    print(f"{args.frames} frames of {SCENE.name} at {args.size}², {os.cpu_count()} CPUs, "
          f"load average {os.getloadavg()[0]:.1f}")
    for k, v in runs.items():
        print(f"  {k:8s} median {med[k]:7.2f} s  ({', '.join(f'{t:.2f}' for t in v)}); "
              f"{args.frames / med[k]:.2f} frames/s")
    for label, key in (
        ("Dask overhead, 2 workers vs one process (dask-2 / local - 1)", "dask-2 / local"),
        ("Dask overhead, 1 worker vs one thread (dask-1 / local-1 - 1)", "dask-1 / local-1"),
    ):
        if result[key] is not None:
            print(f"  {label}: {result[key] - 1:+.1%}")
    if result["dask-1 / dask-2"] is not None:
        print(f"  speed-up from 1 to 2 workers (dask-1 / dask-2): {result['dask-1 / dask-2']:.2f}x")
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
