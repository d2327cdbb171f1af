"""Without a transcript the jaw follows the speech envelope: louder is more open, silence closed.

The level is measured in windows of one frame centred on each frame's instant (RMS, in dB), smoothed
(attack and release of about 30 ms, run forwards and backwards so that the jaw is not late), and mapped
over the ``RANGE_DB`` below the take's loud speech (and above its noise floor): quiet passages close
the mouth whatever the recording level, and a voice at its loudest opens it to ``JAW_OPEN`` (a little
less than the open vowel A:'s 300). Below ``SILENCE_DB`` (dBFS) nothing counts as speech.
"""

from __future__ import annotations

import numpy as np

from ..audio import Sound
from ..frame import Frame
from ..table import NUM_FAPS

#: FAP 3 (open_jaw, MNS) at the take's loud speech.
JAW_OPEN = 260.0
#: dBFS below which a window is silence, whatever the take's floor.
SILENCE_DB = -50.0
#: dB above the take's floor where the jaw starts to open at the latest (breath and room noise stay
#: closed), and the range below the loud speech over which it opens (quiet consonants nearly closed).
OPEN_ABOVE_FLOOR_DB = 6.0
RANGE_DB = 24.0
SMOOTH_S = 0.03


def levels_db(sound: Sound, times: np.ndarray, window_s: float) -> np.ndarray:
    """RMS level (dBFS, mono mix) in a window of ``window_s`` centred on each instant."""
    mono = sound.samples.mean(axis=1) if sound.samples.size else np.zeros(0, np.float32)
    sq = np.concatenate([[0.0], np.cumsum(mono.astype(np.float64) ** 2)])
    half = max(1, round(window_s * sound.rate / 2))
    centre = np.rint(times * sound.rate).astype(int)
    lo = np.clip(centre - half, 0, len(mono))
    hi = np.clip(centre + half, 0, len(mono))
    mean = (sq[hi] - sq[lo]) / (2 * half)  # outside the sound: silence
    return 10 * np.log10(np.maximum(mean, 1e-12))


def _smooth(x: np.ndarray, fps: float) -> np.ndarray:
    """A one-pole low-pass forwards then backwards (zero delay)."""
    if x.size == 0:
        return x
    a = float(np.exp(-1.0 / (SMOOTH_S * fps)))
    y = x.copy()
    for _ in range(2):
        for i in range(1, len(y)):
            y[i] = a * y[i - 1] + (1 - a) * y[i]
        y = y[::-1]
    return y


def envelope_jaw(sound: Sound, n_frames: int, fps: float) -> np.ndarray:
    """FAP 3 (open_jaw) for each frame from the sound's level."""
    times = np.arange(n_frames) / fps
    db = levels_db(sound, times, max(1.0 / fps, 0.02))
    voiced = db > SILENCE_DB
    if not voiced.any():
        return np.zeros(n_frames)
    floor = max(float(np.percentile(db, 10)), SILENCE_DB)
    loud = float(np.percentile(db[voiced], 95))
    start = max(floor + OPEN_ABOVE_FLOOR_DB, loud - RANGE_DB)
    span = max(loud - start, 6.0)
    opening = np.clip((db - start) / span, 0.0, 1.0)
    return np.clip(_smooth(opening, fps), 0.0, 1.0) * JAW_OPEN


def envelope_frames(sound: Sound, n_frames: int, fps: float) -> list[Frame]:
    """Frames setting FAP 3 (open_jaw) from the speech envelope, frame i at i / fps seconds."""
    jaw = np.rint(envelope_jaw(sound, n_frames, fps))
    mask = np.zeros(NUM_FAPS, bool)
    mask[2] = True
    frames = []
    for i, v in enumerate(jaw):
        values = np.zeros(NUM_FAPS)
        values[2] = v
        frames.append(Frame(values, mask, index=i, time=i / fps))
    return frames


__all__ = ["JAW_OPEN", "SILENCE_DB", "envelope_frames", "envelope_jaw", "levels_db"]
