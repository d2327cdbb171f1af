"""Benchmark of the tracker: speed on one core at 640x480, accuracy against the synthetic actor's
ground truth (both head-motion corrections side by side), robustness to occlusion, and the cameras it
was not tuned on: focal length 0.5-1.4 x the width (never given to the tracker), both head shapes,
320x240 and 640x480.

    python tools/bench_tracker.py              # everything
    python tools/bench_tracker.py --cameras    # only the camera table
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")  # one core, numpy's BLAS too (before numpy loads)

import statistics
import sys
import time

import cv2

from tracker.evaluate import EXPRESSION_FAPS, evaluate, evaluate_video
from tracker.synthetic import actor
from tracker.tracker import Tracker

cv2.setNumThreads(1)  # one core, as the issue measures

GROUPS = {
    "translation, rotation < 1 deg": ("translate", "neutral", "speech", "joy", "surprise"),
    "rotation up to 15 deg": ("turn15", "nod", "shake", "tilt"),
    "rotation up to 30 deg": ("turn30",),
    "hard (light, noise, blur, fast turn, occlusions)": ("hard",),
}


def speed(name: str = "turn15", repeat: int = 5) -> tuple[float, float]:
    """Tracker frames/s after initialisation (frames rendered beforehand: no video decoding)."""
    a = actor(f"synthetic:{name}")
    frames = [a.render(i)[0] for i in range(a.frames)]
    rates = []
    for _ in range(repeat):
        tracker = Tracker(fps=a.fps)
        start = round(3 * a.fps)
        for i in range(start):
            tracker.track(frames[i], i)
        t = time.perf_counter()
        for i in range(start, a.frames):
            tracker.track(frames[i], i)
        rates.append((a.frames - start) / (time.perf_counter() - t))
    return max(rates), statistics.median(rates)


FOCALS = (0.5, 0.8, 1.1, 1.4)
SIZES = ((320, 240), (640, 480))


def cameras(heads: tuple[str, ...] = ("a", "b")) -> None:
    """Default settings (no --focal): per head, size and true focal length, the expression RMS of a
    15-degree nod and shake, the focal length estimated, and the largest rotation reported while the
    head slides 4-5 cm without turning."""
    print("cameras: expression RMS in FAPU (worst FAP in brackets), default settings, focal length estimated")
    print("  head  size     focal  nod +-15         shake +-15       estimated focal   slide: max rotation")
    worst_rms, worst_rotation = 0.0, 0.0
    for shape in heads:
        for width, height in SIZES:
            for focal in FOCALS:
                cells, estimates = [], []
                for name in ("nod", "shake"):
                    a = actor(f"synthetic:{name}", shape=shape, focal=focal, width=width, height=height)
                    ev = evaluate(name, "3d", a)
                    worst = max(ev.rms.values())
                    cells.append(f"{ev.overall:5.1f} ({worst:5.1f})")
                    estimates.append(ev.focal / width)
                    worst_rms = max(worst_rms, ev.overall)
                a = actor("synthetic:slide", shape=shape, focal=focal, width=width, height=height)
                ev = evaluate("slide", "3d", a)
                worst_rotation = max(worst_rotation, ev.max_pose_error)
                est = "/".join(f"{v:.2f}" for v in estimates)
                pose = "/".join(f"{v:.2f}" for v in ev.pose_rms)
                print(
                    f"  {shape:<5} {width}x{height:<4} {focal:4.1f}   {cells[0]:<16} {cells[1]:<16} {est:<17}"
                    f" {ev.max_pose_error:4.2f} deg (pitch/yaw/roll RMS {pose})",
                    flush=True,
                )
    print(
        f"  worst overall RMS {worst_rms:.1f} FAPU; largest rotation reported without rotation"
        f" {worst_rotation:.2f} deg"
    )
    if heads == ("a", "b") or "a" in heads:
        small()


def small() -> None:
    """Markers 2 px across (about 3 px of area) on a face about 70 px wide at 320x240."""
    for shape in ("a", "b"):
        for name in ("speech", "shake"):
            a = actor(f"synthetic:{name}", shape=shape, width=320, height=240, marker_cm=0.2, distance=85)
            ev = evaluate(name, "3d", a)
            print(
                f"  small markers (2 px across, face 70 px, 320x240), head {shape}, {name}: {ev.overall:.1f}"
                f" (worst FAP {max(ev.rms.values()):.1f}), lost frames {ev.lost_frames}, wrong markers"
                f" {ev.wrong_markers}, focal {ev.focal / 320:.2f} x width (true 1.10)",
                flush=True,
            )


def main() -> int:
    if "--cameras" in sys.argv[1:]:  # --cameras [a|b]: only the camera table (one head's half)
        cameras(tuple(sys.argv[sys.argv.index("--cameras") + 1 :]) or ("a", "b"))
        return 0
    best, median = speed()
    print(f"speed, 640x480, one core: {best:,.0f} frames/s best, {median:,.0f} median (turn15)")
    best, median = speed("hard", 3)
    print(f"speed on 'hard' (noise, blur): {best:,.0f} frames/s best, {median:,.0f} median")
    print()
    print("accuracy: RMS in FAPU over the expression FAPs (worst FAP in brackets); pose RMS p/y/r, deg")
    for label, names in GROUPS.items():
        print(f"  {label}:")
        for name in names:
            for method in ("3d", "homography"):
                ev = evaluate(name, method)
                worst = max(ev.rms, key=ev.rms.get)
                pose = "/".join(f"{v:.2f}" for v in ev.pose_rms)
                extra = f", reacquired within {max(ev.reacquire)} frames" if ev.reacquire else ""
                print(
                    f"    {name:<10} {method:<10} {ev.overall:7.1f}  (FAP {worst} {ev.rms[worst]:6.1f})"
                    f"  pose {pose}  max rotation {ev.max_rotation:4.1f}  frames {ev.frames}"
                    f"  wrong markers {ev.wrong_markers}{extra}"
                )
    overall, worst = evaluate_video("turn15", ".mp4")
    print(f"  turn15 through an mp4v video (lossy), 3d: {overall:.1f} (worst FAP {worst:.1f})")
    print(f"\n(expression FAPs: {', '.join(map(str, EXPRESSION_FAPS))})")
    print()
    cameras()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
