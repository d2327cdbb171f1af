"""Benchmark of the avatar-app bridges (issue 13's numbers):

1. Live Link CSV round trip: a take read and written back (``fap-convert take.csv out.csv --format
   livelink``): the largest change of any value. On a generated take with the app's header, and on every
   real take given on the command line (or in ../shared/corpus/livelink/). For information, the same take
   through the FAPs alone (the weights solved again from the semantic map's FAPs, as when a take has been
   through a .fap file): that route is lossy, its error is printed too.
2. FAPs -> ARKit -> FAPs on a tracked performance: the astronaut warped by a scripted performance unlike
   the fit's (tools/arkit_video.py), tracked by the markerless tracker; its FAPs to 52 weights (bounded least
   squares) and back, for the semantic and the fitted map: RMS over the displacement FAPs in FAPU, and over
   the eyeballs in degrees; the solver's time per frame.

    python tools/bench_bridges.py [TAKE.csv ...]      (about 2 minutes; needs the test extra)
"""

from __future__ import annotations

import csv
import io
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from arkit_video import EXPRESSION_FAPS, Actor, performance  # noqa: E402

import fap  # noqa: E402
from fap.arkit import LIVELINK_CSV_NAMES, LIVELINK_ROTATIONS, get_map  # noqa: E402
from fap.formats.livelink import read_livelink, write_livelink  # noqa: E402
from fap.table import fap as spec  # noqa: E402

CORPUS = Path(__file__).resolve().parent.parent.parent / "shared" / "corpus" / "livelink"


def generated_take(rows: int = 600) -> str:
    rng = np.random.default_rng(0)
    header = ["Timecode", "BlendShapeCount", *LIVELINK_CSV_NAMES, *LIVELINK_ROTATIONS]
    lines = [",".join(header)]
    for k in range(rows):
        w = rng.uniform(0, 1, 52) * (rng.uniform(0, 1, 52) < 0.4)
        r = rng.uniform(-0.4, 0.4, 9)
        code = f"10:{k // 3600:02d}:{k // 60 % 60:02d}:{k % 60:02d}.{k % 1000:03d}"
        lines.append(",".join([code, "61", *(f"{v:.10f}" for v in np.r_[w, r])]))
    return "\n".join(lines) + "\n"


def max_change(a_text: str, b_text: str) -> float:
    a, b = list(csv.DictReader(io.StringIO(a_text))), list(csv.DictReader(io.StringIO(b_text)))
    assert len(a) == len(b)
    low = {k.lower(): k for k in b[0]}
    worst = 0.0
    for ra, rb in zip(a, b, strict=True):
        for k, v in ra.items():
            if k in ("Timecode", "BlendShapeCount"):
                assert k == "BlendShapeCount" or v == rb[low[k.lower()]], (v, rb[low[k.lower()]])
                continue
            worst = max(worst, abs(float(v) - float(rb[low[k.lower()]])))
    return worst


def csv_round_trips(paths: list[Path]) -> None:
    print("1. Live Link CSV round trip (read, write back): largest change of any value")
    takes = [("generated (600 rows, the app's header)", generated_take())]
    takes += [(p.name, p.read_text(encoding="utf-8-sig")) for p in paths]
    for name, text in takes:
        seq = read_livelink(text)
        lossless = max_change(text, write_livelink(seq))
        seq.arkit = None  # as if through a .fap: the weights solved again from the FAPs
        t = time.perf_counter()
        lossy = write_livelink(seq)
        took = (time.perf_counter() - t) / len(seq) * 1e3
        shapes = _shape_rms(text, lossy)
        print(
            f"   {name}: {len(seq)} rows at {seq.fps:g} fps: max change {lossless:.2e};"
            f" through the FAPs only: weights RMS {shapes:.3f} ({took:.2f} ms per row)"
        )


def _shape_rms(a_text: str, b_text: str) -> float:
    a, b = list(csv.DictReader(io.StringIO(a_text))), list(csv.DictReader(io.StringIO(b_text)))
    low = {k.lower(): k for k in b[0]}
    names = [k for k in a[0] if k.lower() in {n.lower() for n in LIVELINK_CSV_NAMES}]
    d = [float(ra[n]) - float(rb[low[n.lower()]]) for ra, rb in zip(a, b, strict=True) for n in names]
    return float(np.sqrt(np.mean(np.square(d))))


def fap_round_trip() -> None:
    print("2. FAPs -> ARKit -> FAPs on a tracked performance (the astronaut warped, markerless tracker)")
    t = time.perf_counter()
    actor = Actor()
    tracked = [r[0] for v in performance() if (r := actor.track(v)) is not None]
    faps = np.array(tracked)
    print(f"   {len(faps)} frames tracked in {time.perf_counter() - t:.0f} s")
    rows = [f - 1 for f in EXPRESSION_FAPS]
    au = np.array([spec(f).fapu == "AU" for f in EXPRESSION_FAPS])
    mask = np.zeros_like(faps, bool)
    mask[:, rows] = True
    spread = faps[:, rows] - faps[:, rows].mean(0)
    print(
        f"   the performance's own spread: {np.sqrt((spread[:, ~au] ** 2).mean()):.1f} FAPU RMS,"
        f" eyeballs {np.degrees(np.sqrt((spread[:, au] ** 2).mean()) * 1e-5):.2f} degrees"
    )
    for name in ("semantic", "fitted"):
        m = get_map(name)
        t = time.perf_counter()
        w = m.to_weights(faps, mask)
        took = (time.perf_counter() - t) / len(faps) * 1e3
        err = (m.to_faps(w) - faps)[:, rows]
        covered = [k for k, f in enumerate(EXPRESSION_FAPS) if f in m.faps]
        disp = np.sqrt((err[:, ~au] ** 2).mean())
        eyes = np.degrees(np.sqrt((err[:, au] ** 2).mean()) * 1e-5)
        print(
            f"   {name}: RMS {disp:.1f} FAPU over {int((~au).sum())} displacement FAPs"
            f" (max {np.abs(err[:, ~au]).max():.0f}), eyeballs {eyes:.2f} degrees;"
            f" {len(covered)} of {len(EXPRESSION_FAPS)} tracked FAPs moved by the map;"
            f" solver {took:.2f} ms per frame"
        )


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or (sorted(CORPUS.glob("*.csv")) if CORPUS.is_dir() else [])
    for p in paths:
        if fap.read(p).info.format != "livelink":
            raise SystemExit(f"{p}: not a Live Link Face take")
    csv_round_trips(paths)
    fap_round_trip()
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
