"""Encoding FAP frames as an FBA bitstream, frame by frame (predictive mode, closed loop).

P-planes code the difference to the previous *reconstructed* value, so quantisation errors do not
accumulate. Ranges are fitted to the data: an I-plane sends, per FAP, the smallest range that holds its
levels (rounded up to 60). A level outside the current alphabet triggers an I-plane with new ranges; the
encoder never clips. ``encode_sequence`` looks ahead and fits the P ranges of each run of P-planes
exactly; the frame-by-frame encoder fits them to what it saw in the previous run, with a margin.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

from ..bits import BitWriter
from ..errors import FapValueError
from ..frame import Frame
from ..table import FAPS, NUM_FAPS
from .arith import ArithEncoder, InterModel
from .arith import model_for as _model
from .tables import (
    DEFAULT_P_RANGE,
    END_CODE,
    LOW_LEVEL_GROUPS,
    OBJECT_START_CODE,
    PLANE_START_CODE,
    QUANT_STEPS,
)

MAX_M = 31  # 5-bit range field: at most 31 x 60 levels


def quantise(value: float, step: int) -> int:
    """The standard's quantiser: 0 within half a step, else rounded half away from zero."""
    if step == 0:
        return int(round(value))
    v = abs(value)
    if v <= step // 2:
        return 0
    level = int((v + step // 2) // step)
    return level if value > 0 else -level


def _m_for(levels: int, scale: int) -> int:
    """The smallest range field m (>= 1) whose range m*60 // scale holds ``levels``."""
    return max(1, math.ceil(levels * scale / 60))


def rate_code(fps: float) -> tuple[int, int, int]:
    """(frame_rate, seconds, frequency_offset) for a frame rate: integer part, sixteenths, x1000/1001."""
    for offset, base in ((0, fps), (1, fps * 1001 / 1000)):
        sixteenths = round(base * 16)
        if abs(sixteenths - base * 16) < 1e-6 and 0 < sixteenths < 256 * 16:
            return sixteenths // 16, sixteenths % 16, offset
    raise FapValueError(
        f"a frame rate must be a multiple of 1/16 fps below 256 (or that x 1000/1001), got {fps}"
    )


def representable_rate(fps: float) -> float:
    """``fps`` if the bitstream can carry it, else the nearest 1/16 fps (a camera's 29.85, say)."""
    try:
        rate_code(fps)
        return fps
    except FapValueError:
        return round(fps * 16) / 16


class FbaEncoder:
    """Frame-by-frame encoder. ``encode(frame)`` returns the whole bytes ready so far; ``flush()`` makes
    everything written decodable (stuffing + plane start code); ``close()`` ends the stream.

    ``intra_interval``: an I-plane at least every this many frames (random access, late joiners).
    ``start_codes``: "none", "intra" (a plane start code before every I-plane) or "all" (before every
    plane: independently locatable planes for packet transports).
    ``time_codes``: every I-plane carries a time code, the frame's time in whole seconds (a decoder
    takes the I-plane's time from it).
    """

    def __init__(
        self,
        *,
        fap_quant: int = 1,
        frame_rate: float = 25.0,
        intra_interval: int | None = None,
        start_codes: str = "none",
        time_codes: bool = False,
    ) -> None:
        if not (isinstance(fap_quant, int) and 0 <= fap_quant <= 31):
            raise FapValueError(f"fap_quant must be an integer in 0..31, got {fap_quant!r}")
        if start_codes not in ("none", "intra", "all"):
            raise FapValueError(f"start_codes must be 'none', 'intra' or 'all', got {start_codes!r}")
        if intra_interval is not None and intra_interval < 1:
            raise FapValueError(f"intra_interval must be at least 1 frame, got {intra_interval!r}")
        self.q = fap_quant
        self.rate = rate_code(frame_rate)
        self.intra_interval = intra_interval
        self.start_codes = start_codes
        self.time_codes = time_codes
        self.fps = frame_rate
        self.w = BitWriter()
        self.w.write(OBJECT_START_CODE, 32)
        self._mask: list[bool] | None = None
        self._rec = [0] * NUM_FAPS  # reconstructed values
        self._vis = [0, 0, 0]
        self._expr = [0, 0, 0, 0]
        self._ranges: list[list[int]] = []  # [imin, imax, pmin, pmax] (alphabet bounds) per FAP
        self._models: dict[int, InterModel] = {}
        self._since_intra = 0
        self._seen_d = [0, 0] * NUM_FAPS  # most negative and most positive P level seen, per FAP
        self._planned: list[dict[int, tuple[int, int]]] | None = None
        self._after_flush = False
        self._last_index: int | None = None
        self.frames = 0
        self.intra_planes = 0
        self._closed = False

    # ------------------------------------------------------------------------------------------ API

    def encode(self, frame: Frame, *, intra: bool = False) -> bytes:
        if self._closed:
            raise FapValueError("the encoder is closed")
        levels = self._levels(frame)
        mask = list(frame.mask)
        new_mask = self._mask is None or mask != self._mask
        due = self.intra_interval is not None and self._since_intra >= self.intra_interval
        diffs = None if new_mask else self._p_diffs(levels, mask)
        # An I-plane codes absolute levels within +-1860 (x 60 // fap_quant); P-planes may go beyond it.
        too_big = self._beyond_intra_range(levels, mask)
        if diffs is None or ((intra or due) and too_big is None):
            if too_big is not None:
                spec, value, limit = too_big
                why = "its mask changed" if new_mask else "a change is too large for a P-plane"
                raise FapValueError(
                    f"{spec.label} must be in -{limit}..{limit} in an I-plane (needed: {why}), got {value:g}"
                )
            intra = True
        else:
            intra = False
        # Skipped frames keep frame numbers: a first frame numbered 5 is sent as 5 skipped, then a plane.
        previous = -1 if self._last_index is None else self._last_index
        skip = max(0, frame.index - previous - 1)
        self._last_index = frame.index
        if intra:
            self._intra_plane(frame, levels, mask, skip)
        else:
            self._p_plane(frame, diffs, mask, skip)
        self.frames += 1
        return self.w.take()

    def flush(self) -> bytes:
        """Stuff to a byte boundary and write a plane start code: every plane so far becomes decodable at
        once (the decoder's look-ahead has real bits to read); the next plane follows the start code."""
        if not self._after_flush:
            self.w.stuff_to_byte()
            self.w.write(PLANE_START_CODE, 32)
            self._after_flush = True
        return self.w.take()

    def close(self) -> bytes:
        """End the stream with the end code; returns the last bytes."""
        if not self._closed:
            if not self._after_flush:
                self.w.stuff_to_byte()
            self.w.write(END_CODE, 32)
            self._closed = True
        return self.w.getvalue() if not self.w.aligned else self.w.take()

    # ------------------------------------------------------------------------------------- internals

    def _step(self, i: int) -> int:
        return QUANT_STEPS[i] * self.q

    def _levels(self, frame: Frame) -> list[int]:
        levels = [0] * NUM_FAPS
        values = frame.values
        for i in range(2, NUM_FAPS):
            if frame.mask[i]:
                levels[i] = quantise(float(values[i]), self._step(i))
        return levels

    def _beyond_intra_range(self, levels: list[int], mask: list[bool]):
        """(spec, value, limit) of the first masked FAP an I-plane cannot hold, else None."""
        bound = MAX_M * 60 // (self.q or 1)
        for i in range(2, NUM_FAPS):
            if mask[i] and abs(levels[i]) > bound:
                step = self._step(i) or 1
                return FAPS[i], levels[i] * step, bound * step
        return None

    def _p_diffs(self, levels: list[int], mask: list[bool]) -> list[int] | None:
        """P levels (closed loop) for every masked FAP, or None if one falls outside its alphabet."""
        diffs = [0] * NUM_FAPS
        for i in range(2, NUM_FAPS):
            if not mask[i]:
                continue
            step = self._step(i)
            target = levels[i] * step if step else levels[i]
            d = quantise(target - self._rec[i], step)
            lo, hi = self._ranges[i][2], self._ranges[i][3]
            if not lo <= d <= hi:
                return None
            diffs[i] = d
        return diffs

    def _bmax(self) -> int:
        scale = self.q or 1
        return (63 + scale // 2) // scale

    def _header(self, intra: bool, skip: int, frame: Frame) -> None:
        w = self.w
        if not self._after_flush and (self.start_codes == "all" or (self.start_codes == "intra" and intra)):
            w.stuff_to_byte()
            w.write(PLANE_START_CODE, 32)
        self._after_flush = False
        w.bit(intra)
        w.write(1, 2)  # FAPs only
        if intra:
            w.bit(1)
            fr, sec, off = self.rate
            w.write(fr, 8)
            w.write(sec, 4)
            w.bit(off)
            w.bit(self.time_codes)
            if self.time_codes:
                time = frame.time if frame.time is not None else frame.index / self.fps
                seconds = int(time)
                if not 0 <= seconds < 32 * 3600:
                    raise FapValueError(f"a time code holds 0..31:59:59, got {time:g} s")
                w.write(seconds // 3600, 5)
                w.write(seconds // 60 % 60, 6)
                w.bit(1)  # marker
                w.write(seconds % 60, 6)
        if skip:
            w.bit(1)
            while True:
                part = min(skip, 15)
                w.write(part, 4)
                skip -= part
                if part != 15:
                    break
        else:
            w.bit(0)

    def _intra_plane(self, frame: Frame, levels: list[int], mask: list[bool], skip: int) -> None:
        w, q = self.w, self.q
        scale = q or 1
        self._header(True, skip, frame)
        w.write(q, 5)
        for numbers in ((1, 2),) + LOW_LEVEL_GROUPS:
            w.bit(1)  # marker
            bits = [mask[n - 1] for n in numbers]
            if not any(bits):
                w.write(0, 2)
            elif all(bits):
                w.write(3, 2)
            else:
                w.write(2, 2)  # per-FAP bits; visage writes type 2 and reads 1 and 2 alike
                for b in bits:
                    w.bit(b)
        w.bit(0)  # gender
        w.bit(0)  # predictive coding
        w.write(0b1111, 4)  # new I max, I min, P max, P min
        plan = self._planned.pop(0) if self._planned else None
        m_fields: list[list[int]] = [[0, 0, 0, 0] for _ in range(NUM_FAPS)]  # i_max, i_min, p_max, p_min
        ranges = []
        for i in range(NUM_FAPS):
            if i >= 2 and mask[i]:
                if plan is not None and i in plan:
                    p_lo, p_hi = plan[i]
                elif self.intra_planes == 0:
                    p_lo, p_hi = -(DEFAULT_P_RANGE[i] // scale), DEFAULT_P_RANGE[i] // scale
                else:  # what the previous run of P-planes needed, with room to grow
                    p_lo, p_hi = 2 * self._seen_d[2 * i], 2 * self._seen_d[2 * i + 1]
                m = [
                    _m_for(max(levels[i], 0), scale),
                    _m_for(max(-levels[i], 0), scale),
                    min(MAX_M, _m_for(max(p_hi, 0), scale)),
                    min(MAX_M, _m_for(max(-p_lo, 0), scale)),
                ]
                m_fields[i] = m
                ranges.append(
                    [-(m[1] * 60 // scale), m[0] * 60 // scale, -(m[3] * 60 // scale), m[2] * 60 // scale]
                )
            else:
                ranges.append([0, 0, 0, 0])
        for k in range(4):
            j = 0
            for n in range(3, NUM_FAPS + 1):
                if n in (3, 19, 31, 39, 43, 48, 51, 61, 65):
                    j = 0
                if j % 4 == 0:
                    w.bit(1)
                j += 1
                if mask[n - 1]:
                    w.write(m_fields[n - 1][k], 5)
        self._ranges = ranges
        self._mask = mask
        self._models = {}
        self._since_intra = 1
        self._seen_d = [0, 0] * NUM_FAPS
        self.intra_planes += 1
        bmax = self._bmax()
        if mask[0]:
            v = frame.viseme
            blend = min(bmax, quantise(v.blend, q) if q else v.blend)
            enc = ArithEncoder(w)
            enc.intra(v.select1, 15)
            enc.intra(v.select2, 15)
            enc.intra(blend, bmax + 1)
            enc.finish()
            w.bit(v.definition)
            self._vis = [v.select1, v.select2, blend * (q or 1)]
        if mask[1]:
            e = frame.expression
            i1 = min(bmax, quantise(e.intensity1, q) if q else e.intensity1)
            i2 = min(bmax, quantise(e.intensity2, q) if q else e.intensity2)
            enc = ArithEncoder(w)
            enc.intra(e.select1, 7)
            enc.intra(i1, bmax + 1)
            enc.intra(e.select2, 7)
            enc.intra(i2, bmax + 1)
            enc.finish()
            w.bit(e.init_face)
            w.bit(e.definition)
            self._expr = [e.select1, i1 * (q or 1), e.select2, i2 * (q or 1)]
        enc = ArithEncoder(w)
        for i in range(2, NUM_FAPS):
            if mask[i]:
                imin, imax = ranges[i][0], ranges[i][1]
                enc.intra(levels[i] - imin, imax - imin + 1)
                step = self._step(i)
                self._rec[i] = levels[i] * step if step else levels[i]
        enc.finish()

    def _p_plane(self, frame: Frame, diffs: list[int], mask: list[bool], skip: int) -> None:
        w, q = self.w, self.q
        self._header(False, skip, frame)
        models = self._models
        bmax = self._bmax()
        scale = q or 1
        if mask[0]:
            v = frame.viseme
            target = min(bmax, quantise(v.blend, q) if q else v.blend) * scale
            enc = ArithEncoder(w)
            enc.inter(v.select1 - self._vis[0] + 14, _model(models, -1, 29))
            enc.inter(v.select2 - self._vis[1] + 14, _model(models, -2, 29))
            db = (target - self._vis[2]) // scale
            enc.inter(db + bmax, _model(models, -3, 2 * bmax + 1))
            enc.finish()
            w.bit(v.definition)
            self._vis = [v.select1, v.select2, self._vis[2] + db * scale]
        if mask[1]:
            e = frame.expression
            t1 = min(bmax, quantise(e.intensity1, q) if q else e.intensity1) * scale
            t2 = min(bmax, quantise(e.intensity2, q) if q else e.intensity2) * scale
            d1, d2 = (t1 - self._expr[1]) // scale, (t2 - self._expr[3]) // scale
            enc = ArithEncoder(w)
            enc.inter(e.select1 - self._expr[0] + 6, _model(models, -4, 13))
            enc.inter(d1 + bmax, _model(models, -5, 2 * bmax + 1))
            enc.inter(e.select2 - self._expr[2] + 6, _model(models, -6, 13))
            enc.inter(d2 + bmax, _model(models, -7, 2 * bmax + 1))
            enc.finish()
            w.bit(e.init_face)
            w.bit(e.definition)
            self._expr = [e.select1, self._expr[1] + d1 * scale, e.select2, self._expr[3] + d2 * scale]
        enc = ArithEncoder(w)
        seen = self._seen_d
        for i in range(2, NUM_FAPS):
            if mask[i]:
                pmin, pmax = self._ranges[i][2], self._ranges[i][3]
                d = diffs[i]
                enc.inter(d - pmin, _model(models, i, pmax - pmin + 1))
                step = self._step(i)
                self._rec[i] += d * step if step else d
                if d < seen[2 * i]:
                    seen[2 * i] = d
                elif d > seen[2 * i + 1]:
                    seen[2 * i + 1] = d
        enc.finish()
        self._since_intra += 1


def encode_sequence(
    frames: Iterable[Frame],
    *,
    fap_quant: int = 1,
    frame_rate: float = 25.0,
    intra_interval: int | None = None,
    start_codes: str = "none",
    time_codes: bool = False,
    intra: list[bool] | None = None,
) -> bytes:
    """A whole stream from frames known in advance: P ranges fitted exactly to each run of P-planes.

    ``intra``: a list to fill with, per frame, whether it became an I-plane."""
    frames = list(frames)
    options = dict(
        fap_quant=fap_quant,
        frame_rate=frame_rate,
        intra_interval=intra_interval,
        start_codes=start_codes,
        time_codes=time_codes,
    )
    # Pass 1: the widest P ranges, to learn where the I-planes fall and which P levels each run needs.
    probe = FbaEncoder(**options)
    scale = fap_quant or 1
    widest = MAX_M * 60 // scale
    runs: list[dict[int, list[int]]] = []
    for frame in frames:
        before = probe.intra_planes
        probe._planned = [dict.fromkeys(range(2, NUM_FAPS), (-widest, widest))]
        probe.encode(frame)
        if probe.intra_planes != before:
            runs.append({})
        else:
            seen = probe._seen_d
            run = runs[-1]
            for i in range(2, NUM_FAPS):
                if frame.mask[i]:
                    lo_hi = run.setdefault(i, [0, 0])
                    lo_hi[0] = min(lo_hi[0], seen[2 * i])
                    lo_hi[1] = max(lo_hi[1], seen[2 * i + 1])
    # Pass 2: the same planes, each run's P ranges fitted to what it needs.
    encoder = FbaEncoder(**options)
    encoder._planned = [{i: (lo, hi) for i, (lo, hi) in run.items()} for run in runs]
    out = bytearray()
    for frame in frames:
        before = encoder.intra_planes
        out += encoder.encode(frame)
        if intra is not None:
            intra.append(encoder.intra_planes != before)
    out += encoder.close()
    return bytes(out)
