"""The framing of FBA planes on the wire (see the package's docstring)."""

from __future__ import annotations

import struct

MAGIC = b"FBA1"
PLANES, CONFORMATION = b"P", b"F"
HEADER = struct.Struct(">4sIcI")  # magic, sequence number, kind, frame number of the first plane
#: The largest datagram a receiver accepts; bigger ones are dropped and counted.
MAX_DATAGRAM = 16384
#: The largest FDP preamble a TCP receiver accepts.
MAX_PREAMBLE = 65536


def datagram(seq: int, kind: bytes, payload: bytes, frame: int = 0) -> bytes:
    return HEADER.pack(MAGIC, seq & 0xFFFFFFFF, kind, frame & 0xFFFFFFFF) + payload


def parse_datagram(data: bytes) -> tuple[int, bytes, int, bytes] | None:
    """(sequence, kind, frame number, payload), or None for anything that is not one of ours."""
    if len(data) < HEADER.size:
        return None
    magic, seq, kind, frame = HEADER.unpack_from(data)
    if magic != MAGIC or kind not in (PLANES, CONFORMATION):
        return None
    return seq, kind, frame, data[HEADER.size :]


def preamble(fdp_text: str) -> bytes:
    body = fdp_text.encode("utf-8")
    return b"FDP %d\n" % len(body) + body
