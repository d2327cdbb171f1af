"""The page's wire: one binary WebSocket message per frame (little-endian, every section 4-byte aligned
so that the page reads it with typed arrays, no copies).

=======  ====  ==============================================================================
offset   size  field
=======  ====  ==============================================================================
0        4     ``FAPW``
4        1     version (1)
5        1     sections: bit 0 the cartoon's, bit 1 the Waters head's
6        2     n, the performer's name in UTF-8 bytes (a page shows one face per name)
8        4     sequence number (uint32: the server's count of this performer's frames; a gap = dropped)
12       4     frame number (uint32: the stream's own)
16       8     the frame's time on the stream's clock, seconds (float64)
24       8     when the Python side had the frame (received, or due from a file): ms since the Unix
               epoch (float64); the page compares it with ``performance.timeOrigin + performance.now()``
32       12    head pitch, yaw, roll (float32, radians; FAPs 48-50)
44       272   FAPs 1..68 (float32; NaN = not set; after visemes and expressions became low-level FAPs)
316      n+p   the name, zero-padded to a multiple of 4
=======  ====  ==============================================================================

Then each section present, in bit order, as a uint32 count k and k float32:

* cartoon: the shapes' numbers in drawing order (:func:`players.cartoon.shape_values`): each shape's
  points, x y in pixels, then an ellipse's or a circle's two radii. Kinds, colours, widths and point
  counts are in ``cartoon.json`` (:meth:`players.cartoon.CartoonPlayer.program`).
* waters: per part in ``waters.json``'s order, its 4 x 4 matrix (column-major, as WebGL takes it), then,
  for a part that moves, its vertices (x y z, model units), then, if it is smooth, its vertex normals.

From the page to the server, text messages: ``ack`` after each frame drawn (the server sends a viewer
no frame while one is unacknowledged, and drops the frames in between for it), ``face=cartoon``,
``face=waters`` or ``face=both`` to change what it is sent.
"""

from __future__ import annotations

import struct

import numpy as np

from fap.frame import Frame
from fap.high_level import low_level

MAGIC = b"FAPW"
VERSION = 1
CARTOON, WATERS = 1, 2
HEADER = struct.Struct("<4sBBHIIdd3f")  # up to the FAPs
FAPS_AT = HEADER.size  # 44
NAME_AT = FAPS_AT + 68 * 4  # 316


def header(
    name: str, seq: int, frame: Frame, time: float, sent_ms: float, pose: tuple, sections: int
) -> bytes:
    """The message's fixed part and name."""
    raw = name.encode()[:65535]
    low = low_level(frame)
    faps = np.where(low.mask, low.values, np.nan).astype("<f4")
    pad = b"\0" * (-len(raw) % 4)
    fixed = HEADER.pack(
        MAGIC, VERSION, sections, len(raw), seq & 0xFFFFFFFF, frame.index & 0xFFFFFFFF, time, sent_ms, *pose
    )
    return fixed + faps.tobytes() + raw + pad


def section(values: np.ndarray) -> bytes:
    v = np.ascontiguousarray(values, "<f4").ravel()
    return struct.pack("<I", len(v)) + v.tobytes()


def waters_values(parts, posed, normals, cache: dict | None = None) -> np.ndarray:
    """A Waters frame's numbers: per part its matrix (column-major), its vertices and normals if it moves.
    ``cache`` (part name -> (vertices, normals)) keeps the normals of a part whose vertices are the same
    array as the frame before's (a still lid)."""
    cache = {} if cache is None else cache
    out = []
    for part, (pts, matrix) in zip(parts, posed, strict=True):
        out.append(np.asarray(matrix, float).T.ravel())
        if part.moves:
            out.append(pts.ravel())
            if part.smooth:
                before = cache.get(part.name)
                if before is None or before[0] is not pts:
                    before = cache[part.name] = (pts, normals(pts, part.faces))
                out.append(before[1].ravel())
    return np.concatenate(out)


def parse(message: bytes) -> dict:
    """A message read back (tests, tools): the header's fields and each section's numbers."""
    magic, version, sections, n, seq, number, time, sent, *pose = HEADER.unpack_from(message)
    if magic != MAGIC or version != VERSION:
        raise ValueError(f"not a face frame message (magic {magic!r}, version {version})")
    faps = np.frombuffer(message, "<f4", 68, FAPS_AT)
    name = message[NAME_AT : NAME_AT + n].decode()
    at = NAME_AT + n + (-n % 4)
    out = {"sections": sections, "name": name, "seq": seq, "frame": number, "time": time, "sent": sent}
    out |= {"pose": tuple(pose), "faps": faps}
    for bit, key in ((CARTOON, "cartoon"), (WATERS, "waters")):
        if sections & bit:
            (k,) = struct.unpack_from("<I", message, at)
            out[key] = np.frombuffer(message, "<f4", k, at + 4)
            at += 4 + 4 * k
    return out
