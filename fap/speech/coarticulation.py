"""Timed visemes -> FAP frames, with coarticulation so that the mouth never snaps from shape to shape.

Each viseme segment has a dominance function in the manner of Cohen and Massaro (1993): full (its
``alpha``) while it is spoken, then falling exponentially with the time from the segment, faster after it
(carry-over, ``CARRYOVER_S``) than before it (anticipation, ``ANTICIPATION_S``: lips round for a "u"
before it is heard). A frame shows every viseme in proportion to its dominance there; the low-level FAPs
are that blend of the viseme targets (:data:`fap.high_level.VISEME_TARGETS`). The lip closures (p b m)
and the lip-teeth contact (f v) dominate strongly, since a real mouth always reaches them; the tongue
consonants (t d, k g, n l, T D) weakly: the lips and jaw take their neighbours' shape.

FAP 1 carries the same blend in the standard's two-viseme form: ``select1`` is the viseme being spoken
(the aligned segment that holds the frame's instant, so its changes are the alignment's boundaries),
``select2`` the strongest other viseme there, ``blend`` their proportion. At a boundary the two sides
show the same mix (``A`` then ``B`` with blends ``a`` and ``b`` of 63 = the same shape), so FAP 1 alone
moves smoothly too.
"""

from __future__ import annotations

import numpy as np

from ..frame import Frame, Viseme
from ..high_level import VISEME_TARGETS
from ..table import NUM_FAPS
from .phones import Segment

#: Seconds for a dominance to fall by e before / after its segment.
ANTICIPATION_S = 0.045
CARRYOVER_S = 0.030
#: How strongly each viseme holds its shape against its neighbours (1 for the rest).
ALPHA: dict[int, float] = {0: 1.0, 1: 2.5, 2: 2.0, 3: 0.6, 4: 0.5, 5: 0.5, 8: 0.5}
#: The low-level FAPs speech sends: the jaw and the lips (the visemes' targets less the tongue, which FAP
#: 1 leaves to the face model).
SPEECH_FAPS: tuple[int, ...] = (3, 16, 17, 18, 51, 52, 53, 54, 55, 56, 57, 58, 59, 60)
#: Beyond this many seconds from a segment its dominance is taken as 0 (exp(-10) of the anticipation).
_REACH_S = 10 * ANTICIPATION_S


def viseme_weights(segments: list[Segment], times: np.ndarray) -> np.ndarray:
    """(frames x 15) how much of each viseme each instant shows (rows sum to 1)."""
    n_v = VISEME_TARGETS.shape[0]
    out = np.zeros((len(times), n_v))
    if not segments:
        out[:, 0] = 1.0
        return out
    # silence before the first segment and after the last, however far: the mouth comes to rest there
    # gradually rather than holding a shape and snapping when the last segment is out of reach
    segments = [Segment(0, -np.inf, segments[0].start), *segments, Segment(0, segments[-1].end, np.inf)]
    starts = np.array([s.start for s in segments])
    ends = np.array([s.end for s in segments])
    alpha = np.array([ALPHA.get(s.viseme, 1.0) for s in segments])
    visemes = np.array([s.viseme for s in segments])
    order = np.argsort(times)
    chunk = 512  # frames at a time: only the segments near them are looked at (memory stays small)
    for lo in range(0, len(times), chunk):
        idx = order[lo : lo + chunk]
        t = times[idx][:, None]
        near = np.flatnonzero((ends > t.min() - _REACH_S) & (starts < t.max() + _REACH_S))
        if near.size == 0:
            out[idx, 0] = 1.0
            continue
        before = np.clip(starts[near] - t, 0, None)  # > 0: the segment is still to come
        after = np.clip(t - ends[near], 0, None)  # > 0: the segment is over
        dom = alpha[near] * np.exp(-before / ANTICIPATION_S - after / CARRYOVER_S)
        w = np.zeros((len(idx), n_v))
        for j, v in enumerate(visemes[near]):  # a viseme seen in several nearby segments adds up
            w[:, v] += dom[:, j]
        total = w.sum(axis=1, keepdims=True)
        w[total[:, 0] == 0, 0] = 1.0  # far from every segment: silence
        out[idx] = w / np.maximum(total, 1e-12)
    return out


def current_visemes(segments: list[Segment], times: np.ndarray) -> np.ndarray:
    """The viseme of the segment holding each instant (0 outside them all)."""
    if not segments:
        return np.zeros(len(times), int)
    starts = np.array([s.start for s in segments])
    ends = np.array([s.end for s in segments])
    k = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, None)
    inside = (times >= starts[k]) & (times < ends[k])
    return np.where(inside, np.array([s.viseme for s in segments])[k], 0)


def viseme_frames(segments: list[Segment], n_frames: int, fps: float, first_index: int = 0) -> list[Frame]:
    """``n_frames`` frames at ``fps`` (frame i at i / fps seconds, numbered from ``first_index``): FAP 1
    and the jaw and lip FAPs (:data:`SPEECH_FAPS`) of the coarticulated visemes."""
    times = np.arange(n_frames) / fps
    w = viseme_weights(segments, times)
    now = current_visemes(segments, times)
    cols = np.array(SPEECH_FAPS) - 1
    low = w @ VISEME_TARGETS[:, cols]
    others = w.copy()
    others[np.arange(n_frames), now] = -1.0
    second = others.argmax(axis=1)
    w1 = w[np.arange(n_frames), now]
    w2 = w[np.arange(n_frames), second]
    share = np.where(w1 + w2 > 0, w1 / np.maximum(w1 + w2, 1e-12), 1.0)
    blend = np.rint(63 * share).astype(int)
    second = np.where(w2 > 1e-3, second, now)  # nothing else shows: the viseme alone
    blend = np.where(second == now, 63, blend)
    mask = np.zeros(NUM_FAPS, bool)
    mask[cols] = True
    frames = []
    for i in range(n_frames):
        values = np.zeros(NUM_FAPS)
        values[cols] = np.rint(low[i])
        viseme = Viseme(int(now[i]), int(second[i]), int(blend[i]))
        frames.append(Frame(values, mask, viseme=viseme, index=first_index + i, time=(first_index + i) / fps))
    return frames


def fap1_boundaries(frames: list[Frame], fps: float) -> list[float]:
    """Where FAP 1's ``select1`` changes in a run of frames: midway between the two frames (seconds)."""
    out = []
    for a, b in zip(frames, frames[1:], strict=False):
        if a.viseme is not None and b.viseme is not None and a.viseme.select1 != b.viseme.select1:
            out.append((a.index + b.index) / 2 / fps)
    return out


__all__ = [
    "ALPHA",
    "ANTICIPATION_S",
    "CARRYOVER_S",
    "SPEECH_FAPS",
    "current_visemes",
    "fap1_boundaries",
    "viseme_frames",
    "viseme_weights",
]
