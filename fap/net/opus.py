"""Opus packets of 20 ms at 48 kHz, mono, through PyAV's libopus (the encoder and the decoder that come
in its wheel): the voice of a live session.

Each packet is stamped with the index of the first sample it decodes to, on the frames' clock (sample 0
is frame number 0's instant: sample s sounds at s / 48000 s, frame n shows at n / fps). FFmpeg stamps
an encoded packet ``pts`` = its first input sample minus the encoder's look-ahead (120 samples in the
``lowdelay`` mode used here), and a raw-packet decoder trims nothing, so the stamp is that ``pts`` and
a decoded packet is written where its stamp says: the look-ahead costs latency, never sync.

Concealment is Opus's own: a packet that never came is decoded as a packet of only its table-of-contents
byte, which libopus treats as lost (its packet-loss concealment extends the sound before it for that
frame's duration, then fades).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from ..errors import FapError

#: Opus decodes at 48 kHz whatever it was fed; the voice is sent at that rate.
RATE = 48000
#: Samples per packet: 20 ms.
PACKET = 960
#: The encoder's bit rate (speech at 48 kbit/s is transparent in Opus's CELT mode).
BITRATE = 48000
#: What a session's sound description says (``S`` datagrams): codec, rate, channels, samples per packet.
DESCRIPTION = f"opus {RATE} 1 {PACKET}"


def parse_description(payload: bytes) -> str | None:
    """None if the description is one this receiver plays, else what it is (for the one warning)."""
    text = payload.decode("ascii", "replace").strip()
    return None if text == DESCRIPTION else text


def _codec(name: str, mode: str):
    import av  # FFmpeg's libraries load only for a session with sound

    if name not in av.codecs_available:
        raise FapError(f"this PyAV's FFmpeg has no {name} codec: the voice cannot be encoded or decoded")
    return av.CodecContext.create(name, mode)


class OpusEncoder:
    """Mono float samples in (any block sizes, placed by their first sample's index), packets out."""

    def __init__(self, bitrate: int = BITRATE) -> None:
        self._ctx = _codec("libopus", "w")
        self._ctx.sample_rate = RATE
        self._ctx.layout = "mono"
        self._ctx.format = "flt"
        self._ctx.bit_rate = bitrate
        self._ctx.time_base = Fraction(1, RATE)
        # lowdelay: CELT only, 2.5 ms look-ahead instead of 6.5 ms; 20 ms frames
        self._ctx.options = {"application": "lowdelay", "frame_duration": "20"}
        self._ctx.open()
        self._pending = np.zeros(0, np.float32)
        self._next: int | None = None  # the sample index of self._pending[0]

    def encode(self, first: int, samples: np.ndarray) -> list[tuple[int, bytes]]:
        """(stamp, packet) for every whole 20 ms the samples complete. A block that does not follow on
        from the one before is joined with silence (later) or trimmed (overlapping), so the packets'
        stamps stay on one 20 ms grid."""
        import av

        block = np.asarray(samples, np.float32).reshape(-1)
        if self._next is None:
            self._next = first
        elif first > self._next + len(self._pending):
            block = np.concatenate([np.zeros(first - self._next - len(self._pending), np.float32), block])
        elif first < self._next + len(self._pending):
            block = block[self._next + len(self._pending) - first :]
        self._pending = np.concatenate([self._pending, block])
        out = []
        while len(self._pending) >= PACKET:
            chunk, self._pending = self._pending[:PACKET], self._pending[PACKET:]
            frame = av.AudioFrame.from_ndarray(chunk.reshape(1, -1), format="flt", layout="mono")
            frame.sample_rate, frame.pts, frame.time_base = RATE, self._next, Fraction(1, RATE)
            self._next += PACKET
            out.extend((int(p.pts), bytes(p)) for p in self._ctx.encode(frame))
        return out


class OpusDecoder:
    """One packet (or None for one that never came) in, 960 float samples out."""

    def __init__(self) -> None:
        self._ctx = _codec("libopus", "r")
        self._ctx.sample_rate = RATE
        self._ctx.layout = "mono"
        self._toc: int | None = None  # the last packet's table-of-contents byte, for concealment

    def decode(self, packet: bytes | None) -> np.ndarray:
        import av

        if not packet:
            return self._conceal()
        try:
            frames = self._ctx.decode(av.Packet(packet))
        except av.FFmpegError:  # bytes that are not Opus: concealed as if lost
            return self._conceal()
        self._toc = packet[0]
        return self._pcm(frames)

    def _conceal(self) -> np.ndarray:
        import av

        if self._toc is None:
            return np.zeros(PACKET, np.float32)  # nothing to conceal from yet
        # code 0 (one frame) with no frame data: libopus conceals that frame's duration
        try:
            return self._pcm(self._ctx.decode(av.Packet(bytes([self._toc & 0xFC]))))
        except av.FFmpegError:
            return np.zeros(PACKET, np.float32)

    def _pcm(self, frames) -> np.ndarray:
        pcm = [self._float(f) for f in frames]
        out = np.concatenate(pcm) if pcm else np.zeros(0, np.float32)
        # a packet of another duration is kept on the 20 ms grid all the same
        return np.pad(out[:PACKET], (0, max(PACKET - len(out), 0)))

    @staticmethod
    def _float(frame) -> np.ndarray:
        a = frame.to_ndarray()
        a = a.reshape(-1) if a.shape[0] == 1 else a[0]  # mono: planar or packed, one channel
        if a.dtype == np.int16:
            return a.astype(np.float32) / 32768.0
        return a.astype(np.float32, copy=False)
