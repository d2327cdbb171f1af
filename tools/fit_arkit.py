"""Fit the measured ARKit map (fap/data/arkit-fitted.json): FAPs = B w + c by ridge least squares on tracked
video where both the 52 blendshape scores and the FAPs of every frame are known.

The video: scikit-image's astronaut warped by a script of FAP vectors (each shape of the semantic table
ramped alone, then random mixtures; tools/arkit_video.py), each frame tracked by the markerless tracker
with the blendshape network (MediaPipe's Blendshape V2, run by OpenCV). w: its 52 scores as ARKit weights
(tongueOut has no score: its column is the semantic table's); FAPs: the tracker's own measurements of the
same frames. A fifth of the frames, drawn at random, is held out and the fit's error on them printed.

    python tools/fit_arkit.py [--alpha 1e-3] [--out fap/data/arkit-fitted.json]   (about 4 minutes)
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from arkit_video import EXPRESSION_FAPS, Actor  # noqa: E402

from fap.arkit import ARKIT_NAMES, ArkitMap, map_to_json, semantic_map  # noqa: E402
from fap.table import NUM_FAPS, fap  # noqa: E402

OUT = Path(__file__).resolve().parent.parent / "fap" / "data" / "arkit-fitted.json"


def tracked(actor: Actor, script: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    faps, scores = [], []
    for values in script:
        r = actor.track(values)
        if r is not None:
            faps.append(r[0])
            scores.append(r[1])
    return np.array(faps), np.array(scores)


def fit(faps: np.ndarray, scores: np.ndarray, alpha: float) -> np.ndarray:
    """(B | c) rows for the expression FAPs: ridge on B (alpha x frames), none on the offset c."""
    x = np.hstack([scores, np.ones((len(scores), 1))])
    y = faps[:, [f - 1 for f in EXPRESSION_FAPS]]
    ridge = alpha * len(x) * np.diag(np.r_[np.ones(scores.shape[1]), 0.0])
    return np.linalg.solve(x.T @ x + ridge, x.T @ y)


def as_map(coef: np.ndarray, provenance: str) -> ArkitMap:
    basis, offset = np.zeros((NUM_FAPS, len(ARKIT_NAMES))), np.zeros(NUM_FAPS)
    rows = [f - 1 for f in EXPRESSION_FAPS]
    basis[rows] = coef[:-1].T
    offset[rows] = coef[-1]
    tongue = ARKIT_NAMES.index("tongueOut")  # never scored by the network: the readable table's column
    basis[:, tongue] = semantic_map().basis[:, tongue]
    return ArkitMap("fitted", basis, offset, provenance)


def rms_by_unit(err: np.ndarray) -> tuple[float, float]:
    """RMS over the displacement FAPs (FAPU) and over the eyeballs (degrees)."""
    au = np.array([fap(f).fapu == "AU" for f in EXPRESSION_FAPS])
    return float(np.sqrt((err[:, ~au] ** 2).mean())), float(
        np.degrees(np.sqrt((err[:, au] ** 2).mean()) * 1e-5)
    )


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--alpha", type=float, default=1e-3, help="ridge on B, per frame (default 1e-3)")
    p.add_argument("--out", type=Path, default=OUT)
    args = p.parse_args(argv)
    t0 = time.perf_counter()
    actor = Actor()
    script = actor.script()
    faps, scores = tracked(actor, script)
    took = time.perf_counter() - t0
    print(f"tracked {len(faps)} of {len(script)} scripted frames in {took:.0f} s")
    order = np.random.default_rng(0).permutation(len(faps))
    held, train = order[: len(faps) // 5], order[len(faps) // 5 :]
    coef = fit(faps[train], scores[train], args.alpha)
    x = np.hstack([scores[held], np.ones((len(held), 1))])
    y = faps[held][:, [f - 1 for f in EXPRESSION_FAPS]]
    pred, spread = rms_by_unit(x @ coef - y), rms_by_unit(y - y.mean(0))
    print(
        f"held-out frames ({len(held)}): scores -> FAPs RMS {pred[0]:.1f} FAPU (spread {spread[0]:.1f}),"
        f" eyeballs {pred[1]:.2f} degrees (spread {spread[1]:.2f})"
    )
    coef = fit(faps, scores, args.alpha)  # the map kept: every frame
    ranges = scores.max(0) - scores.min(0)
    quiet = [ARKIT_NAMES[k] for k in range(len(ARKIT_NAMES)) if ranges[k] < 0.05]
    provenance = (
        "tools/fit_arkit.py: scikit-image's astronaut photograph warped by "
        f"{len(script)} scripted FAP vectors (each semantic shape ramped alone, then mixtures), tracked by "
        "tracker.markerless.LandmarkTracker with the blendshape network; ridge least squares FAPs = B w + c "
        f"(alpha {args.alpha:g}) on {len(faps)} frames. Held-out fifth: {pred[0]:.1f} FAPU RMS "
        f"(spread {spread[0]:.1f}), eyeballs {pred[1]:.2f} degrees. "
        "tongueOut: the semantic column (no score). "
        f"Shapes whose score moved by under 0.05 (columns poorly determined): {', '.join(quiet) or 'none'}."
    )
    m = as_map(coef, provenance)
    args.out.write_text(map_to_json(m, frames=len(faps), alpha=args.alpha))
    print(f"wrote {args.out}")
    print(provenance)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
