"""Benchmark of the players: frames per second at 640x480, off-screen, deformation and rendering
included, over a tracked synthetic session.

    python tools/bench_players.py                 # OpenCV on one thread
    LP_NUM_THREADS=1 python tools/bench_players.py   # Mesa's software OpenGL on one thread too
"""

from __future__ import annotations

import os
import statistics
import time

import cv2

from players import available, make
from tracker.session import Session
from tracker.sources import open_source

cv2.setNumThreads(1)


def main() -> int:
    frames = list(Session(open_source("synthetic:turn15")))
    threads = os.environ.get("LP_NUM_THREADS", "default")
    print(f"{len(frames)} tracked frames (synthetic:turn15); LP_NUM_THREADS={threads}")
    for name, (ok, why) in available().items():
        if not ok:
            print(f"{name:<8} skipped: {why}")
            continue
        player = make(name)
        player.render(frames[0])  # the first frame builds the scene
        rates = []
        for _ in range(3):
            t = time.perf_counter()
            for f in frames:
                player.render(f)
            rates.append(len(frames) / (time.perf_counter() - t))
        player.close()
        print(f"{name:<8} {max(rates):7,.0f} frames/s best, {statistics.median(rates):7,.0f} median")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
