"""Phones and the visemes they are seen as: the one table ARPAbet phone -> MPEG-4 viseme (FAP 1).

ARPAbet is the alphabet of the CMU pronouncing dictionary, which the aligner (pocketsphinx) speaks; any
other phone set (espeak-ng's, :mod:`fap.speech.espeak`) is first named in ARPAbet, so this table is the only
place a phone becomes a viseme. The visemes are the standard's 14 (:data:`fap.visemes.VISEME_NAMES`), 0 the
neutral mouth of silence. Where a phone is not one of the standard's examples, the choice is the mouth
shape it is made with:

* HH takes the shape of the vowel after it in a real mouth; on its own it is an open, unrounded mouth, the
  k g viseme (5). NG is velar like k g (5).
* W is rounded like U (14); Y is spread like I (12); ER is r-coloured (9).
* AE, AH, AY, AW open the jaw like A: (10); EY is e (11); AO, OW, OY start rounded and open like Q (13).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..visemes import VISEME_NAMES

#: ARPAbet phone (stress digits removed) -> MPEG-4 viseme number (0..14).
ARPABET_VISEMES: dict[str, int] = {
    # silence and the aligner's fillers (breath, noise): the neutral mouth
    "SIL": 0,
    # 1 p b m
    "P": 1,
    "B": 1,
    "M": 1,
    # 2 f v
    "F": 2,
    "V": 2,
    # 3 T D (think, that)
    "TH": 3,
    "DH": 3,
    # 4 t d
    "T": 4,
    "D": 4,
    # 5 k g
    "K": 5,
    "G": 5,
    "NG": 5,
    "HH": 5,
    # 6 tS dZ S (chair, join, she) and its voiced partner (measure)
    "CH": 6,
    "JH": 6,
    "SH": 6,
    "ZH": 6,
    # 7 s z
    "S": 7,
    "Z": 7,
    # 8 n l
    "N": 8,
    "L": 8,
    # 9 r
    "R": 9,
    "ER": 9,
    # 10 A: (car)
    "AA": 10,
    "AE": 10,
    "AH": 10,
    "AY": 10,
    "AW": 10,
    # 11 e (bed)
    "EH": 11,
    "EY": 11,
    # 12 I (tip)
    "IH": 12,
    "IY": 12,
    "Y": 12,
    # 13 Q (top)
    "AO": 13,
    "OW": 13,
    "OY": 13,
    # 14 U (book)
    "UH": 14,
    "UW": 14,
    "W": 14,
}

assert set(ARPABET_VISEMES.values()) == set(range(len(VISEME_NAMES)))  # every viseme has its phones


def viseme_of(phone: str) -> int:
    """The viseme of an ARPAbet phone (``AA1`` and ``aa`` as ``AA``); silence for anything else (the
    aligner's fillers such as ``+NSN+``, pauses)."""
    return ARPABET_VISEMES.get(phone.upper().rstrip("012"), 0)


@dataclass(frozen=True)
class Phone:
    """A phone spoken from ``start`` to ``end`` seconds (ARPAbet ``name``)."""

    name: str
    start: float
    end: float

    @property
    def viseme(self) -> int:
        return viseme_of(self.name)


@dataclass(frozen=True)
class Segment:
    """A stretch of one viseme: consecutive phones seen as the same mouth, merged."""

    viseme: int
    start: float
    end: float


def viseme_segments(phones: list[Phone], duration: float | None = None) -> list[Segment]:
    """The phones as viseme segments covering 0..duration: neighbours with the same viseme merged, gaps
    between phones (and before the first, after the last) filled with silence (viseme 0)."""
    out: list[Segment] = []

    def add(viseme: int, start: float, end: float) -> None:
        if end <= start:
            return
        if out and out[-1].viseme == viseme and abs(out[-1].end - start) < 1e-9:
            out[-1] = Segment(viseme, out[-1].start, end)
        else:
            out.append(Segment(viseme, start, end))

    t = 0.0
    for p in sorted(phones, key=lambda p: p.start):
        start = max(p.start, t)
        add(0, t, start)
        add(p.viseme, start, p.end)
        t = max(t, p.end)
    if duration is not None:
        add(0, t, duration)
    return out


def boundaries(segments: list[Segment]) -> list[float]:
    """The instants where one viseme gives way to another."""
    return [s.start for s in segments[1:]]


__all__ = ["ARPABET_VISEMES", "Phone", "Segment", "boundaries", "viseme_of", "viseme_segments"]
