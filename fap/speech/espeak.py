"""espeak-ng's voice and the phones it reports, through its own library (libespeak-ng, Debian's
``espeak-ng`` package), loaded with ctypes.

One synthesis gives both the samples and the phone timings: the library is started with phoneme events
(``espeakINITIALIZE_PHONEME_EVENTS``) in synchronous mode, and each ``espeakEVENT_PHONEME`` carries the
phoneme's mnemonic and the sample at which it starts. The command-line ``--pho`` output needs an mbrola
voice, which Debian's main archive does not have; ``-X`` traces the translation without timings.

espeak-ng's mnemonics are named in ARPAbet here (:data:`ESPEAK_ARPABET`), so that
:data:`fap.speech.phones.ARPABET_VISEMES` stays the one table from phones to visemes.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import threading
from functools import lru_cache

import numpy as np

from ..audio import Sound
from ..errors import FapError
from .phones import Phone

#: espeak-ng mnemonic (en / en-us voices) -> ARPAbet. Pauses (``_``, ``_:``, ``_!``...) are silence.
ESPEAK_ARPABET: dict[str, str] = {
    "p": "P", "b": "B", "t": "T", "d": "D", "k": "K", "g": "G", "f": "F", "v": "V", "T": "TH", "D": "DH",
    "s": "S", "z": "Z", "S": "SH", "Z": "ZH", "tS": "CH", "dZ": "JH", "h": "HH", "m": "M", "n": "N",
    "N": "NG", "l": "L", "r": "R", "w": "W", "j": "Y", "t#": "T", "d#": "D", "?": "T", "x": "K", "C": "K",
    "hw": "W", "a": "AE", "a#": "AE", "A:": "AA", "A@": "AA", "A": "AA", "0": "AA", "aI": "AY", "aU": "AW",
    "@": "AH", "@2": "AH", "@5": "AH", "V": "AH", "3": "ER", "3:": "ER", "@L": "L", "E": "EH",
    "e@": "EH", "eI": "EY", "i": "IY", "i:": "IY", "I": "IH", "I2": "IH", "I#": "IH", "i@": "IY",
    "i@3": "IY", "O:": "AO", "O": "AO", "O@": "AO", "o@": "AO", "OI": "OY", "oU": "OW", "U": "UH",
    "U@": "UH", "u:": "UW", "aI@": "AY", "aI3": "AY", "aU@": "AW", "e": "EH",
}  # fmt: skip

_INITIALIZE_PHONEME_EVENTS = 0x0001
_AUDIO_OUTPUT_SYNCHRONOUS = 2
_POS_CHARACTER = 1
_EVENT_LIST_TERMINATED, _EVENT_PHONEME = 0, 7
_lock = threading.Lock()  # the library has one global state


class _Id(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    # espeak_EVENT (speak_lib.h)
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", _Id),
    ]


_CALLBACK = ctypes.CFUNCTYPE(
    ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_Event)
)


@lru_cache(maxsize=1)
def _library() -> tuple[ctypes.CDLL, int] | None:
    name = ctypes.util.find_library("espeak-ng") or "libespeak-ng.so.1"
    try:
        lib = ctypes.CDLL(name)
    except OSError:
        return None
    rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, None, _INITIALIZE_PHONEME_EVENTS)
    return (lib, rate) if rate > 0 else None


def available() -> bool:
    """Whether espeak-ng's library is installed (and starts)."""
    return _library() is not None


def arpabet(mnemonic: str) -> str:
    """An espeak-ng phoneme mnemonic named in ARPAbet (``SIL`` for pauses and unknown ones)."""
    if mnemonic.startswith("_") or not mnemonic:
        return "SIL"
    for key in (mnemonic, mnemonic.rstrip("0123456789#-;"), mnemonic[:2], mnemonic[:1]):
        if key in ESPEAK_ARPABET:
            return ESPEAK_ARPABET[key]
    return "SIL"


def pronounce(word: str, voice: str = "en-us") -> list[str]:
    """How espeak-ng would say ``word`` (its letter-to-sound rules), in ARPAbet: what the aligner is given
    for a word its dictionary lacks. Empty where espeak-ng is not installed or says nothing."""
    found = _library()
    if found is None:
        return []
    lib, _ = found
    lib.espeak_TextToPhonemes.restype = ctypes.c_char_p
    text = ctypes.c_char_p(word.encode("utf-8"))
    with _lock:
        if lib.espeak_SetVoiceByName(voice.encode()) != 0:
            return []
        # phonememode: ASCII mnemonics, "|" between phonemes (bits 8-23 hold the separator)
        out = lib.espeak_TextToPhonemes(ctypes.byref(text), 0, ord("|") << 8) or b""
    names = [arpabet(m.strip("'\",%=")) for m in out.decode("ascii", "replace").replace(" ", "|").split("|")]
    return [n for n in names if n != "SIL"]


def synthesize(text: str, voice: str = "en-us", words_per_minute: int = 160) -> tuple[Sound, list[Phone]]:
    """``text`` spoken by espeak-ng: the sound (at the library's rate, 22050 Hz) and the phones it says it
    spoke (ARPAbet names; each ends where the next starts, the last at the end of the sound)."""
    found = _library()
    if found is None:
        raise FapError("espeak-ng is not installed (Debian: apt-get install espeak-ng)")
    lib, rate = found
    chunks: list[np.ndarray] = []
    starts: list[tuple[int, str]] = []

    def collect(wav, count, events) -> int:
        if count > 0:
            chunks.append(np.ctypeslib.as_array(wav, (count,)).copy())
        i = 0
        while events[i].type != _EVENT_LIST_TERMINATED:
            if events[i].type == _EVENT_PHONEME:
                starts.append((events[i].sample, events[i].id.string.decode("ascii", "replace")))
            i += 1
        return 0

    callback = _CALLBACK(collect)
    data = text.encode("utf-8")
    with _lock:
        lib.espeak_SetSynthCallback(callback)
        if lib.espeak_SetVoiceByName(voice.encode()) != 0:
            raise FapError(f"espeak-ng has no voice {voice!r}")
        lib.espeak_SetParameter(1, words_per_minute, 0)  # espeakRATE
        if lib.espeak_Synth(data, len(data) + 1, 0, _POS_CHARACTER, 0, 0, None, None) != 0:
            raise FapError("espeak-ng could not speak the text")
        lib.espeak_Synchronize()
    samples = np.concatenate(chunks) if chunks else np.zeros(0, np.int16)
    sound = Sound((samples.astype(np.float32) / 32768.0)[:, None], rate)
    phones = []
    for k, (sample, name) in enumerate(starts):
        end = starts[k + 1][0] if k + 1 < len(starts) else len(samples)
        if end > sample:
            phones.append(Phone(arpabet(name), sample / rate, end / rate))
    return sound, phones


__all__ = ["ESPEAK_ARPABET", "arpabet", "available", "pronounce", "synthesize"]
