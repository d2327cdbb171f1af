"""Speech to faces: a voice (and, optionally, its transcript) -> FAP frames, no camera needed.

* With a transcript: the phones of a forced alignment (:mod:`.align`, pocketsphinx), seen as the
  standard's visemes (:mod:`.phones`, the one ARPAbet -> viseme table), coarticulated
  (:mod:`.coarticulation`) into FAP 1 and the matching jaw and lip FAPs.
* Without: the jaw follows the speech envelope (:mod:`.envelope`).
* Voices for the synthetic actor: espeak-ng's with the phones it reports (:mod:`.espeak`), else a
  generated voice-like signal (:mod:`.voice`).

Frame i is at i / fps seconds on the sound's clock (sample 0 is frame 0), as :mod:`fap.audio` keeps it.
"""

from __future__ import annotations

import math

import numpy as np

from ..audio import Sound
from ..frame import Frame
from .coarticulation import viseme_frames
from .envelope import envelope_frames, envelope_jaw
from .phones import Phone, viseme_segments


def frame_count(sound: Sound, fps: float) -> int:
    """Frames that cover the sound (the last one may run past its end)."""
    return max(1, math.ceil(sound.seconds * fps - 1e-9))


def phones_to_frames(phones: list[Phone], n_frames: int, fps: float) -> list[Frame]:
    """Timed phones -> FAP frames (FAP 1 and the jaw and lips), frames 0..n_frames-1."""
    return viseme_frames(viseme_segments(phones, n_frames / fps), n_frames, fps)


def speech_frames(
    sound: Sound, fps: float, transcript: str | None = None, where: str = "the speech"
) -> tuple[list[Frame], list[Phone] | None]:
    """The face that speaks ``sound``: visemes from the aligned ``transcript``, else the envelope's jaw;
    and the aligned phones (None without a transcript)."""
    n = frame_count(sound, fps)
    if transcript is None:
        return envelope_frames(sound, n, fps), None
    from .align import align

    phones = align(sound, transcript, where)
    return phones_to_frames(phones, n, fps), phones


def unspoken_share(sound: Sound, phones: list[Phone], fps: float = 100.0) -> float:
    """How much of the voice (the instants where the envelope jaw would open) the aligned phones leave
    as silence: near 0 for a transcript of this recording, large for one that says less than the voice
    (pocketsphinx then aligns the few words somewhere and calls the rest a pause)."""
    n = frame_count(sound, fps)
    voiced = envelope_jaw(sound, n, fps) > 0.25 * envelope_jaw(sound, n, fps).max(initial=0.0)
    if not voiced.any():
        return 0.0
    spoken = np.zeros(n, bool)
    for p in phones:
        if p.viseme != 0:
            spoken[int(p.start * fps) : int(np.ceil(p.end * fps))] = True
    return float(np.mean(~spoken[voiced]))


__all__ = ["Phone", "frame_count", "phones_to_frames", "speech_frames", "unspoken_share"]
