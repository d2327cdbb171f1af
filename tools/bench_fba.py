"""Benchmark of the FBA codec: decode and encode speed on one core, re-encoding size, bit rates.

python tools/bench_fba.py            (reads ../shared/corpus/fba/ beside the repository)
"""

from __future__ import annotations

import statistics
import sys
import time
from pathlib import Path

import numpy as np

from fap import Frame
from fap.fba.decoder import decode_bytes
from fap.fba.encoder import encode_sequence

CORPUS = Path(__file__).resolve().parents[2] / "shared" / "corpus" / "fba"
#: The FAPs a 14-marker face tracker yields (jaw, lips, corners, brows, cheeks) plus head pose.
TRACKED = (3, 4, 5, 6, 7, 12, 13, 19, 20, 31, 32, 33, 34, 35, 36, 48, 49, 50)


def timed(fn, repeat: int = 7) -> tuple[float, float]:
    """(best, median) seconds of ``repeat`` runs: this machine's speed varies by +-20 % from run to run."""
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times), statistics.median(times)


def rate(n: int, times: tuple[float, float]) -> str:
    return f"{n / times[0]:,.0f} frames/s best, {n / times[1]:,.0f} median"


def tracked_like(seconds: float = 60.0, fps: int = 30) -> list[Frame]:
    """Smooth, noisy curves for the 18 tracked FAPs (a stand-in until the tracker lands)."""
    rng = np.random.default_rng(0)
    t = np.arange(int(seconds * fps)) / fps
    frames = []
    curves = {}
    for k, n in enumerate(TRACKED):
        amp = 8000 if n >= 48 else 250
        phase = rng.uniform(0, 2 * np.pi)
        curves[n] = amp * np.sin(2 * np.pi * (0.2 + 0.13 * k) * t + phase) + rng.normal(0, amp * 0.02, t.size)
    for i in range(t.size):
        frames.append(Frame.from_faps({n: float(np.rint(c[i])) for n, c in curves.items()}, index=i))
    return frames


def main() -> int:
    path = CORPUS / "headmotion_long.fba"
    if not path.is_file():
        print(f"{path} is absent: the benchmark needs the shared corpus", file=sys.stderr)
        return 1
    data = path.read_bytes()
    planes, dec = decode_bytes(data)
    n = len(planes)
    print(f"decode headmotion_long.fba (68 FAPs, {n} frames): {rate(n, timed(lambda: decode_bytes(data)))}")
    frames = [p.frame for p in planes]
    q = planes[0].fap_quant
    out = encode_sequence(frames, fap_quant=q, frame_rate=dec.frame_rate)
    again, _ = decode_bytes(out)
    exact = all(np.array_equal(a.values, b.frame.values) for a, b in zip(frames, again, strict=True))
    print(
        f"re-encode at fap_quant {q}: {len(out):,} bytes = {len(out) / len(data):.3f} x the original "
        f"{len(data):,}; exact reconstruction: {exact}"
    )
    dt = timed(lambda: encode_sequence(frames, fap_quant=q, frame_rate=dec.frame_rate), 3)
    print(f"encode headmotion (two passes, look-ahead ranges): {rate(n, dt)}")
    track = tracked_like()
    for quant in (1, 2, 4):
        stream = encode_sequence(track, fap_quant=quant, frame_rate=30)
        seconds = len(track) / 30
        print(
            f"18-FAP tracked-like sequence, 30 fps, fap_quant {quant}: {len(stream) * 8 / seconds:,.0f} bit/s"
        )
    stream = encode_sequence(track, fap_quant=1, frame_rate=30)
    print(f"decode the 18-FAP stream: {rate(len(track), timed(lambda: decode_bytes(stream)))}")
    dt = timed(lambda: encode_sequence(track, fap_quant=1, frame_rate=30), 3)
    print(f"encode the 18-FAP stream: {rate(len(track), dt)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
