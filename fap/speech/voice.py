"""A generated voice-like signal for a timeline of phones, for machines without espeak-ng: a glottal
source (harmonics of a gently falling pitch) shaped by two formants per vowel, quieter for nasals and
liquids, hiss for fricatives, silence and a burst for stops. It is not intelligible speech, but it
starts, stops and swells with the phones, so a face driven by the same phones is visibly in sync with it.
"""

from __future__ import annotations

import numpy as np

from ..audio import Sound
from ..visemes import VISEMES
from .phones import Phone, viseme_of

RATE = 22050
#: ARPAbet -> (F1, F2 in Hz, voiced amplitude, noise amplitude). Unlisted: silence.
SOUNDS: dict[str, tuple[float, float, float, float]] = {
    "AA": (730, 1090, 1.0, 0), "AE": (660, 1720, 1.0, 0), "AH": (640, 1190, 0.9, 0),
    "AO": (570, 840, 1.0, 0), "AW": (700, 1100, 1.0, 0), "AY": (700, 1300, 1.0, 0),
    "EH": (530, 1840, 0.9, 0), "ER": (490, 1350, 0.8, 0), "EY": (450, 2000, 0.9, 0),
    "IH": (390, 1990, 0.8, 0), "IY": (270, 2290, 0.8, 0), "OW": (500, 900, 1.0, 0),
    "OY": (550, 900, 1.0, 0), "UH": (440, 1020, 0.8, 0), "UW": (300, 870, 0.8, 0),
    "M": (280, 1300, 0.35, 0), "N": (280, 1600, 0.35, 0), "NG": (280, 2000, 0.35, 0),
    "L": (360, 1300, 0.5, 0), "R": (420, 1300, 0.5, 0), "W": (300, 700, 0.45, 0), "Y": (270, 2200, 0.5, 0),
    "B": (300, 1000, 0.25, 0.03), "D": (300, 1700, 0.25, 0.04), "G": (300, 2000, 0.25, 0.04),
    "V": (300, 1200, 0.25, 0.08), "DH": (300, 1500, 0.25, 0.06), "Z": (300, 1700, 0.2, 0.2),
    "ZH": (300, 1800, 0.2, 0.2), "JH": (300, 1800, 0.2, 0.2),
    "F": (0, 0, 0, 0.1), "TH": (0, 0, 0, 0.08), "S": (0, 0, 0, 0.3), "SH": (0, 0, 0, 0.3),
    "CH": (0, 0, 0, 0.25), "HH": (0, 0, 0, 0.12), "P": (0, 0, 0, 0), "T": (0, 0, 0, 0), "K": (0, 0, 0, 0),
}  # fmt: skip
_STOPS = {"P", "T", "K", "B", "D", "G", "CH", "JH"}
_HARMONICS = 40


def _smooth(x: np.ndarray, seconds: float) -> np.ndarray:
    k = max(3, int(seconds * RATE) | 1)
    w = np.hanning(k)
    return np.convolve(x, w / w.sum(), mode="same")


def generated_voice(phones: list[Phone], duration: float, seed: int = 0) -> Sound:
    """``duration`` seconds of a voice-like signal following ``phones`` (seconds, ARPAbet)."""
    n = int(round(duration * RATE))
    t = np.arange(n) / RATE
    f1, f2 = np.full(n, 500.0), np.full(n, 1500.0)
    voiced, noisy, burst = np.zeros(n), np.zeros(n), np.zeros(n)
    for p in phones:
        lo, hi = int(p.start * RATE), min(int(p.end * RATE), n)
        if hi <= lo:
            continue
        a, b, v, s = SOUNDS.get(p.name.rstrip("012"), (0, 0, 0, 0))
        if v >= 0.8:  # a vowel: louder the more open the mouth (A: loudest, I and U quieter), as in speech
            v *= 0.4 + 0.6 * VISEMES[viseme_of(p.name)].get(3, 0) / 300
        if v:
            f1[lo:hi], f2[lo:hi] = a, b
        voiced[lo:hi], noisy[lo:hi] = v, s
        if p.name in _STOPS:  # the release: a short burst at the end of the closure
            burst[max(lo, hi - int(0.012 * RATE)) : hi] = 0.4
    voiced, noisy = _smooth(voiced, 0.02), _smooth(noisy, 0.015)
    f1, f2 = _smooth(f1, 0.04), _smooth(f2, 0.04)
    f0 = 125.0 * (1 - 0.12 * t / max(duration, 1e-9)) * (1 + 0.04 * np.sin(2 * np.pi * 0.7 * t))
    phase = 2 * np.pi * np.cumsum(f0) / RATE
    out = np.zeros(n)
    for k in range(1, _HARMONICS + 1):
        fk = k * f0
        gain = 1 / (1 + ((fk - f1) / 90) ** 2) + 0.6 / (1 + ((fk - f2) / 120) ** 2) + 0.02
        out += gain * np.sin(k * phase) / np.sqrt(k)
    out *= voiced / 2.5
    rng = np.random.default_rng(seed)
    hiss = np.diff(rng.standard_normal(n + 1))  # white noise tilted up: a fricative's hiss
    out += hiss * (noisy + burst) * 0.12  # consonants 10-20 dB under the vowels, as in speech
    peak = float(np.abs(out).max()) if n else 0.0
    if peak > 0:
        out *= 0.7 / peak
    return Sound(out.astype(np.float32)[:, None], RATE)


__all__ = ["RATE", "SOUNDS", "generated_voice"]
