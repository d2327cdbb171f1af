"""Speech to faces (issue 12: speech to FAPs at least 10x real time; viseme boundaries within 40 ms,
median, of the phone timings the synthesiser reports for the same sentence).

espeak-ng speaks each sentence and reports the phones it spoke (its library's phoneme events); the
sound alone and the words go through what ``fap-encode speech.wav --transcript ...`` runs
(``fap.speech.speech_frames``: pocketsphinx's forced alignment, the model's start included, the viseme
table, coarticulation, the frames); every boundary of the synthesiser's viseme stretches is matched to
the nearest change of FAP 1's select1 in the frames. Also timed: the whole passage as one sound, and
the envelope jaw (no transcript).

    python tools/bench_speech.py            # needs espeak-ng and the speech extra
    python tools/bench_speech.py --fps 25
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from fap.speech import espeak, speech_frames  # noqa: E402
from fap.speech.coarticulation import fap1_boundaries  # noqa: E402
from fap.speech.phones import boundaries, viseme_segments  # noqa: E402

SENTENCES = [
    "Hello, this is the synthetic actor speaking to you.",
    "The quick brown fox jumps over the lazy dog.",
    "Please call Stella and ask her to bring these things with her from the store.",
    "Six spoons of fresh snow peas, five thick slabs of blue cheese, and maybe a snack for her brother Bob.",
    "We also need a small plastic snake and a big toy frog for the kids.",
    "She can scoop these things into three red bags, and we will go meet her Wednesday at the train station.",
]


def measure(text: str, fps: float) -> tuple[float, float, float, list[float], float]:
    """(sound seconds, wall seconds, CPU seconds, boundary offsets in seconds, viseme agreement)."""
    sound, spoken = espeak.synthesize(text)
    started, cpu = time.perf_counter(), time.process_time()
    frames, _ = speech_frames(sound, fps, text)
    took, cpu = time.perf_counter() - started, time.process_time() - cpu
    reference = viseme_segments(spoken, sound.seconds)
    ours = fap1_boundaries(frames, fps)
    off = [min(abs(b - x) for x in ours) for b in boundaries(reference)]
    shown = np.array([f.viseme.select1 for f in frames])
    middle = [min(round((s.start + s.end) / 2 * fps), len(shown) - 1) for s in reference]
    agree = float(np.mean([shown[m] == s.viseme for m, s in zip(middle, reference, strict=True)]))
    return sound.seconds, took, cpu, off, agree


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--fps", type=float, default=30.0)
    args = ap.parse_args()
    if not espeak.available():
        print("espeak-ng is not installed (apt-get install espeak-ng): nothing to measure against")
        return 1
    speech_frames(espeak.synthesize("warm up")[0], args.fps, "warm up")  # imports, FFmpeg, caches
    print(
        f"{'sentence':<40} {'sound s':>7} {'wall s':>6} {'x real':>6} {'cpu s':>6} {'x real':>6}"
        f" {'median ms':>9} {'max ms':>6} {'agree':>5}"
    )
    offsets, total_sound, total_took, total_cpu = [], 0.0, 0.0, 0.0
    for text in SENTENCES:
        seconds, took, cpu, off, agree = measure(text, args.fps)
        offsets += off
        total_sound += seconds
        total_took += took
        total_cpu += cpu
        print(
            f"{text[:39]:<40} {seconds:7.2f} {took:6.2f} {seconds / took:6.1f} {cpu:6.2f}"
            f" {seconds / cpu:6.1f} {1000 * np.median(off):9.1f} {1000 * max(off):6.0f} {agree:5.2f}"
        )
    print(
        f"all {len(SENTENCES)} sentences: {len(offsets)} viseme boundaries, median"
        f" {1000 * np.median(offsets):.1f} ms (90th percentile {1000 * np.percentile(offsets, 90):.0f} ms);"
        f" {total_sound / total_took:.1f}x real time (wall), {total_sound / total_cpu:.1f}x (CPU time)"
    )
    passage = " ".join(SENTENCES)
    seconds, took, cpu, off, agree = measure(passage, args.fps)
    print(
        f"the passage as one sound: {seconds:.1f} s in {took:.2f} s = {seconds / took:.1f}x real time"
        f" ({seconds / cpu:.1f}x in CPU time); boundaries median {1000 * np.median(off):.1f} ms;"
        f" visemes agree {agree:.2f}"
    )
    sound, _ = espeak.synthesize(passage)
    started = time.perf_counter()
    speech_frames(sound, args.fps)
    took = time.perf_counter() - started
    print(
        f"the envelope jaw (no transcript): {sound.seconds:.1f} s in {took:.3f} s ="
        f" {sound.seconds / took:.0f}x real time"
    )
    print(f"(load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores while measuring)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
