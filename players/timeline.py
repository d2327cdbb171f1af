"""Frames at a chosen rate: the stream's frames resampled, interpolated between for a higher rate or
across skipped frames (the seed's "frames may be interpolated")."""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from fap.frame import FapSequence, Frame


def resample(seq: FapSequence, fps: float | None = None) -> Iterator[tuple[float, Frame]]:
    """(time, frame) at ``fps`` (default: the stream's), from the first frame's time to the last's.
    Low-level values are interpolated linearly between the two frames around each time where both set
    them; otherwise, and for visemes and expressions, the nearer frame's are taken."""
    frames = list(seq)
    if not frames:
        return
    rate = fps or seq.fps
    times = np.array([seq.frame_time(f) for f in frames])
    t, end = times[0], times[-1]
    step = 1.0 / rate
    k = 0
    n = 0
    while t <= end + 1e-9:
        while k + 1 < len(frames) - 1 and times[k + 1] <= t:
            k += 1
        a = frames[k]
        b = frames[min(k + 1, len(frames) - 1)]
        ta, tb = times[k], times[min(k + 1, len(frames) - 1)]
        u = 0.0 if tb <= ta else min(max((t - ta) / (tb - ta), 0.0), 1.0)
        if u == 0.0 or b is a:
            out = a
        elif u == 1.0:
            out = b
        else:
            both = a.mask & b.mask
            near = a if u < 0.5 else b
            values = np.where(both, (1 - u) * a.values + u * b.values, near.values)
            out = Frame(
                values, near.mask, viseme=near.viseme, expression=near.expression, index=near.index, time=t
            )
        yield float(t), out
        n += 1
        t = times[0] + n * step
