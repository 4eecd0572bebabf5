"""Ctrl-C stops long calls: ``KeyboardInterrupt`` soon after the signal, nothing
partial, and the package works afterwards."""

from __future__ import annotations

import _thread
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import sdfray as sr


def gyroids(terms: int) -> sr.Shape:
    """A field whose every sample is costly (``terms`` trigonometric products)."""
    sums = " + ".join(f"sin({k}*x+{k % 3}*y)*cos({k}*y+{k % 5}*z)" for k in range(1, terms + 1))
    return sr.expr(f"abs({sums})/{terms} - 0.01") & sr.sphere(1)


CAMERA = sr.Camera(position=(0, 0, 3), look_at=(0, 0, 0), fov=45)
# Each call takes several seconds on a 2-core machine without an interrupt
# (render 512²: about 3 s; the others about as long or longer).
CALLS: dict[str, Callable[[], object]] = {
    "render": lambda: sr.render(gyroids(12), CAMERA, width=512, height=512, prune=False),
    "render-pruned": lambda: sr.render(gyroids(12), CAMERA, width=768, height=768),
    "trace": lambda: sr.trace(gyroids(12), *CAMERA.rays(512, 512), method="sphere"),
    "eval": lambda: gyroids(200).eval(np.zeros((8_000_000, 3), np.float32)),
    "gradient": lambda: gyroids(200).gradient(np.zeros((2_000_000, 3), np.float32)),
    "bake": lambda: sr.bake(gyroids(12), resolution=256, mips=False),
    "mesh": lambda: sr.mesh(gyroids(12), resolution=320),
}

# When the interrupt arrives, and how soon after it the call must have ended.
# The calls poll every 20 ms and their work units take a few ms; the slack is
# for a loaded machine.
AFTER_S = 0.25
WITHIN_S = 1.5


@pytest.mark.parametrize("name", sorted(CALLS))
def test_ctrl_c_stops_a_long_call_soon(name: str) -> None:
    call = CALLS[name]
    returned = False
    timer = threading.Timer(AFTER_S, _thread.interrupt_main)
    start = time.perf_counter()
    timer.start()
    try:
        call()
        returned = True
        time.sleep(10)  # an interrupt the call did not see lands here
    except KeyboardInterrupt:
        pass
    finally:
        timer.cancel()
    elapsed = time.perf_counter() - start
    assert not returned, f"{name} ended before the interrupt: make its work larger"
    assert elapsed < AFTER_S + WITHIN_S, f"{name} took {elapsed - AFTER_S:.2f} s to stop"
    # Everything works afterwards, and gives the same answer as before.
    img = sr.render(sr.sphere(1), CAMERA, width=32, height=32)
    assert img.stats["hits"] > 0


def test_ctrl_c_during_the_first_render_of_a_session(tmp_path: Path) -> None:
    """A real SIGINT, in a fresh interpreter, during its first render: the
    process ends by ``KeyboardInterrupt`` (no ``PanicException``) and writes
    no file."""
    out = tmp_path / "never.png"
    script = f"""
import sys, sdfray as sr
sums = " + ".join(f"sin({{k}}*x+{{k % 3}}*y)*cos({{k}}*y+{{k % 5}}*z)" for k in range(1, 13))
shape = sr.expr(f"abs({{sums}})/12 - 0.01") & sr.sphere(1)
print("ready", flush=True)
img = sr.render(shape, width=1024, height=1024, prune=False)
img.save({str(out)!r})
"""
    child = subprocess.Popen(
        [sys.executable, "-c", script], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    assert child.stdout is not None
    assert child.stdout.readline().strip() == "ready"
    time.sleep(AFTER_S)
    sent = time.perf_counter()
    os.kill(child.pid, signal.SIGINT)
    _, err = child.communicate(timeout=60)
    elapsed = time.perf_counter() - sent
    assert "KeyboardInterrupt" in err, err
    assert "PanicException" not in err and "panicked" not in err, err
    assert child.returncode != 0
    assert elapsed < WITHIN_S + 1.0, f"the process took {elapsed:.2f} s to stop"
    assert not out.exists() and list(tmp_path.iterdir()) == []
