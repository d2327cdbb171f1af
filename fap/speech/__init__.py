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

from ..audio import Sound
from ..frame import Frame
from .coarticulation import viseme_frames
from .envelope import envelope_frames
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


__all__ = ["Phone", "frame_count", "phones_to_frames", "speech_frames"]
