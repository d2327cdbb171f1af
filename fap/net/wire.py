"""The framing of FBA planes and of the voice on the wire (see the package's docstring)."""

from __future__ import annotations

import struct

MAGIC = b"FBA1"
PLANES, CONFORMATION = b"P", b"F"
#: The voice: one Opus packet (``AUDIO``; the frame field holds its first sample's index) and the
#: session's sound description (``SOUND``, sent before every I-plane). Both have a sequence of their own,
#: so that a receiver that knows only ``P`` and ``F`` drops them and sees no gap in the planes' sequence.
AUDIO, SOUND = b"A", b"S"
HEADER = struct.Struct(">4sIcI")  # magic, sequence number, kind, frame number of the first plane
#: The largest datagram a receiver accepts; bigger ones are dropped and counted.
MAX_DATAGRAM = 16384
#: The largest FDP preamble a TCP receiver accepts.
MAX_PREAMBLE = 65536

#: TCP with a voice: the sender's FDP preamble carries ``OFFER`` as a comment line (a visage FDP reader
#: skips comments); a receiver that wants the voice answers ``DATAGRAMS``, and the sender then writes
#: ``DATAGRAMS`` and the session as datagrams, each after its 16-bit length (``RECORD``). A receiver that
#: does not answer gets the FBA stream as it always did.
OFFER = "# FBA1 datagrams: answer 'FBA1 datagrams' for the session as datagrams, with its voice"
DATAGRAMS = b"FBA1 datagrams\n"
RECORD = struct.Struct(">H")


def datagram(seq: int, kind: bytes, payload: bytes, frame: int = 0) -> bytes:
    return HEADER.pack(MAGIC, seq & 0xFFFFFFFF, kind, frame & 0xFFFFFFFF) + payload


def parse_datagram(data: bytes) -> tuple[int, bytes, int, bytes] | None:
    """(sequence, kind, frame number, payload), or None for anything that is not one of ours."""
    if len(data) < HEADER.size:
        return None
    magic, seq, kind, frame = HEADER.unpack_from(data)
    if magic != MAGIC or kind not in (PLANES, CONFORMATION, AUDIO, SOUND):
        return None
    return seq, kind, frame, data[HEADER.size :]


def record(data: bytes) -> bytes:
    """A datagram as a TCP record: its length, then itself."""
    return RECORD.pack(len(data)) + data


def preamble(fdp_text: str, offer: bool = False) -> bytes:
    body = ((OFFER + "\n") if offer else "") + fdp_text
    data = body.encode("utf-8")
    return b"FDP %d\n" % len(data) + data


def unwrap(raw: int, near: int | None) -> int:
    """A 32-bit sample index (sent modulo 2**32) as the full index nearest ``near``; the first one
    (``near`` None) is read as signed (a voice may start a few samples before frame 0)."""
    if near is None:
        return raw - (1 << 32) if raw >= 1 << 31 else raw
    return near + ((raw - near + (1 << 31)) % (1 << 32)) - (1 << 31)
