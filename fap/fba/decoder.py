"""Decoding FBA bitstreams: a push decoder fed byte chunks of any size, yielding each plane as soon as
its last bit has arrived. Reading a file goes through the same code."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..bits import BitReader
from ..errors import FapFormatError
from ..frame import Expression, Frame, Viseme
from ..table import FAPS, NUM_FAPS
from .arith import ArithDecoder, InterModel, StuffingError
from .arith import model_for as _model
from .tables import (
    BAP_DEFAULT_RANGE,
    BAP_GROUPS,
    BAP_PRED_SCALE,
    BAP_QUANT_STEPS,
    DEFAULT_I_RANGE,
    DEFAULT_P_RANGE,
    END_CODE,
    LOW_LEVEL_GROUPS,
    NUM_BAPS,
    OBJECT_START_CODES,
    PLANE_START_CODES,
    QUANT_STEPS,
)

#: Bits that surely hold a whole plane: a plane this far from the end of the buffer is decoded at once.
_SAFE_PLANE_BITS = 1 << 17
_GROUP_FIRST = frozenset(g[0] for g in LOW_LEVEL_GROUPS)


class FbaDecodeError(FapFormatError):
    """A stream that does not decode; names the bit offset, the frame index and the field."""

    def __init__(
        self,
        message: str,
        *,
        offset: int,
        frame: int | None = None,
        field: str = "",
        source: str | None = None,
    ) -> None:
        self.frame = frame
        self.field = field
        self.detail = message
        where = []
        if frame is not None:
            where.append(f"frame {frame}")
        if field:
            where.append(field)
        super().__init__(f"{' '.join(where)}: {message}" if where else message, offset=offset, source=source)


@dataclass(frozen=True)
class Notice:
    """A fault the decoder reads past (a marker bit of 0, odd stuffing, ...): a conformance warning."""

    offset: int
    frame: int | None
    field: str
    message: str

    def __str__(self) -> str:
        frame = f"frame {self.frame} " if self.frame is not None else ""
        return f"{frame}{self.field}: {self.message} (bit {self.offset})"


@dataclass(frozen=True)
class TraceEntry:
    """One field as read: its bit offset, its width (0 for a value an arithmetic segment carries)."""

    offset: int
    bits: int
    field: str
    value: int | str


class _NeedMore(Exception):
    """The buffer ends inside a plane: wait for more bytes."""


@dataclass
class Plane:
    """One decoded plane (one frame) with its header fields."""

    index: int
    intra: bool
    #: Object mask: 1 FAPs, 2 BAPs, 3 both.
    mask: int
    skip: int
    time: float
    #: (frame_rate, seconds, frequency_offset) where the plane sends it.
    rate_code: tuple[int, int, int] | None
    #: (hours, minutes, seconds) where the plane sends it.
    time_code: tuple[int, int, int] | None
    frame: Frame | None
    #: BAP values by BAP number, where the plane carries BAPs.
    bap: dict[int, int] | None
    offset: int
    fap_quant: int | None = None
    bap_quant: int | None = None


@dataclass
class _Part:
    """What persists between planes for the FAP or the BAP part."""

    quant: int = 0
    coding_type: int = 0
    mask: list[bool] = field(default_factory=list)
    ranges: list[list[int]] | None = None  # [imin, imax, pmin, pmax] per parameter
    models: dict[int, InterModel] = field(default_factory=dict)
    values: dict[int, int] = field(default_factory=dict)
    seen_intra: bool = False
    plan: list = field(default_factory=list)


class _State:
    def __init__(self) -> None:
        self.started = False
        self.ended = False
        self.index = 0
        self.rate = 25.0
        self.clock: float | None = None
        self.number = -1  # frame number of the last plane (skipped frames counted)
        self.fap = _Part(mask=[False] * NUM_FAPS)
        self.bap = _Part(mask=[False] * NUM_BAPS)
        self.viseme = [0, 0, 0, 0]  # select1, select2, blend, def
        self.expression = [0, 0, 0, 0, 0, 0]
        self.notices: list[Notice] = []

    def copy(self) -> _State:
        new = _State.__new__(_State)
        new.__dict__ = dict(self.__dict__)
        new.viseme = list(self.viseme)
        new.expression = list(self.expression)
        new.notices = list(self.notices)
        new.fap = _copy_part(self.fap)
        new.bap = _copy_part(self.bap)
        return new


def _copy_part(part: _Part) -> _Part:
    """A copy to decode into when the plane may still be incomplete (push decoding near the buffer's end)."""
    models = {key: model.copy() for key, model in part.models.items()}
    plan = [(i, model.copy(), pmin, step) for i, model, pmin, step in part.plan]
    ranges = [list(r) for r in part.ranges] if part.ranges is not None else None
    return _Part(
        part.quant,
        part.coding_type,
        list(part.mask),
        ranges,
        models,
        dict(part.values),
        part.seen_intra,
        plan,
    )


class FbaDecoder:
    """Push decoder: ``feed(chunk)`` returns the planes completed by that chunk; ``close()`` the rest.

    ``strict``: a fault raises :class:`FbaDecodeError`. Otherwise decoding stops at the fault, the planes
    before it are kept and ``fault`` holds the error.
    ``trace``: record every field read in ``trace`` (for bit dumps and conformance checks).
    """

    #: The most notices kept: a stream with a broken writer would otherwise repeat one per plane.
    MAX_NOTICES = 1000

    def __init__(self, *, strict: bool = False, source: str | None = None, trace: bool = False) -> None:
        self.strict = strict
        self.source = source
        self.trace: list[TraceEntry] | None = [] if trace else None
        self._buf = b""
        self._bitpos = 0  # position in _buf
        self._consumed_bits = 0  # bits dropped from the front of the buffer
        self._state = _State()
        self.fault: FbaDecodeError | None = None
        self.end: str | None = None  # "end_code" or "end_of_data" once the stream is over
        self.start_code: int | None = None

    @property
    def notices(self) -> list[Notice]:
        return self._state.notices

    @property
    def warnings(self) -> list[str]:
        return [str(n) for n in self._state.notices]

    @property
    def frame_rate(self) -> float:
        return self._state.rate

    def feed(self, chunk: bytes, *, last: bool = False) -> list[Plane]:
        """Add bytes; ``last=True`` says no more will come (the same as ``feed`` then ``close``)."""
        if self.fault is not None or self.end is not None:
            return []
        self._buf = self._buf[self._bitpos >> 3 :] + bytes(chunk)
        self._consumed_bits += (self._bitpos >> 3) << 3
        self._bitpos &= 7
        return self.close() if last else self._run(final=False)

    def close(self) -> list[Plane]:
        if self.fault is not None or self.end is not None:
            return []
        planes = self._run(final=True)
        if self.end is None and self.fault is None:
            self.end = "end_of_data"
        return planes

    # -------------------------------------------------------------------------------------------------

    def _run(self, final: bool) -> list[Plane]:
        planes: list[Plane] = []
        while self.end is None and self.fault is None:
            reader = BitReader(self._buf, self._bitpos)
            near_end = reader.remaining < _SAFE_PLANE_BITS
            state = self._state.copy() if near_end and not final else self._state
            mark = len(self.trace) if self.trace is not None else 0
            try:
                plane = self._step(reader, state, final)
            except _NeedMore:
                self._untrace(mark)
                return planes
            except FbaDecodeError as err:
                if not final and reader.max_pos > reader.nbits:
                    self._untrace(mark)
                    return planes  # the fault may only be the end of what has arrived: wait for more
                if reader.pos > reader.nbits:  # what failed was the zeros past the end: say so
                    err = FbaDecodeError(
                        f"the stream is truncated: it ends at bit {self._consumed_bits + reader.nbits}",
                        offset=self._consumed_bits + reader.nbits,
                        frame=err.frame,
                        field=err.field,
                    )
                self._fail(err)
                return planes
            if not final and reader.max_pos > reader.nbits:
                self._untrace(mark)
                return planes  # its look-ahead ran past the data: decode again when more arrives
            if reader.pos > reader.nbits:
                self._fail(
                    FbaDecodeError(
                        f"the stream is truncated: the plane needs {reader.pos - reader.nbits} bits more",
                        offset=self._consumed_bits + reader.nbits,
                        frame=state.index,
                        field="plane",
                    )
                )
                return planes
            self._state = state
            self._bitpos = reader.pos
            if plane is not None:
                planes.append(plane)
        return planes

    def _untrace(self, mark: int) -> None:
        """Forget the fields of a plane that will be decoded again once more bytes arrive."""
        if self.trace is not None:
            del self.trace[mark:]

    def _read(self, r: BitReader, n: int, fld: str) -> int:
        """Read an n-bit header field, recording it when tracing."""
        if self.trace is None:
            return r.read(n)
        at = self._consumed_bits + r.pos
        value = r.read(n)
        self.trace.append(TraceEntry(at, n, fld, value))
        return value

    def _note(self, st: _State, offset: int, fld: str, message: str) -> None:
        if len(st.notices) < self.MAX_NOTICES:
            st.notices.append(Notice(self._consumed_bits + offset, st.index, fld, message))

    def _start_code(self, r: BitReader, st: _State, fld: str) -> int:
        """Stuffing up to the next byte boundary (checked: a 0 then 1s), then a 32-bit start code."""
        at = r.pos
        n = 8 - (at & 7)
        stuffing = r.read(n)
        if stuffing != (1 << (n - 1)) - 1:
            self._note(st, at, "stuffing", f"expected 0{'1' * (n - 1)} before {fld}, got {stuffing:0{n}b}")
        if self.trace is not None:
            self.trace.append(TraceEntry(self._consumed_bits + at, n, "stuffing", f"{stuffing:0{n}b}"))
        return self._read(r, 32, fld)

    def _fail(self, err: FbaDecodeError) -> None:
        err.source = self.source
        err.args = (err._compose(),)
        if self.strict:
            raise err
        self.fault = err

    def _error(self, reader: BitReader, state: _State, fld: str, message: str) -> FbaDecodeError:
        return FbaDecodeError(message, offset=self._consumed_bits + reader.pos, frame=state.index, field=fld)

    def _step(self, r: BitReader, st: _State, final: bool) -> Plane | None:
        """Decode what comes next: the object start code, a plane, or the end."""
        if not st.started:
            if r.remaining < 32:
                if final:
                    raise self._error(r, st, "fba_object_start_code", "the stream ends before its start code")
                raise _NeedMore
            code = self._read(r, 32, "fba_object_start_code")
            if code not in OBJECT_START_CODES:
                raise FbaDecodeError(
                    f"not an FBA stream: expected start code 0x000001BA (or 0x00000101), got 0x{code:08X}",
                    offset=self._consumed_bits,
                    field="fba_object_start_code",
                )
            st.started = True
            self.start_code = code
            return None
        aligned = 8 - (r.pos & 7)
        if r.remaining < aligned + 32:
            if not final:
                raise _NeedMore
            if self._only_padding(r):
                self.end = "end_of_data"
                return None
        else:
            peek = r.peek_bytealigned(32)
            if peek in PLANE_START_CODES:
                # A flush writes a plane start code ahead of the next plane; the stream may end there.
                if r.remaining < aligned + 64 and not final:
                    raise _NeedMore
                after = r.pos + aligned + 32
                if after + 32 <= r.nbits and BitReader(r.data, after).read(32) == END_CODE:
                    self._start_code(r, st, "fba_object_plane_start_code")
                    self._read(r, 32, "end_code")
                    return self._ended(r, st)
                if after + 8 > r.nbits:
                    self._start_code(r, st, "fba_object_plane_start_code")
                    self.end = "end_of_data"
                    return None
            if peek == END_CODE:
                self._start_code(r, st, "end_code")
                return self._ended(r, st)
        if final and self._only_padding(r):
            self.end = "end_of_data"
            return None
        return self._plane(r, st)

    def _ended(self, r: BitReader, st: _State) -> None:
        self.end = "end_code"
        if r.remaining >= 8:
            self._note(st, r.pos, "end_code", f"{r.remaining // 8} bytes after the end code were ignored")

    @staticmethod
    def _only_padding(r: BitReader) -> bool:
        rest = r.remaining
        if rest < 8:
            return True
        tail = r.peek(rest) if rest <= 64 else None
        if tail is None:
            return False
        aligned = 8 - (r.pos & 7)
        # stuffing (0 then 1s) plus a lone 0x7F byte, or nothing but zeros
        return (
            tail == 0
            or rest == aligned + 8
            and (tail >> 8) == (1 << (aligned - 1)) - 1
            and (tail & 0xFF) == 0x7F
        )

    def _marker(self, r: BitReader, st: _State, fld: str) -> None:
        if self._read(r, 1, fld) != 1:
            r.pos -= 1
            if self.strict:
                raise self._error(r, st, fld, "marker bit is 0, expected 1")
            self._note(st, r.pos, fld, "marker bit is 0, expected 1")
            r.pos += 1

    def _temporal(self, r: BitReader, st: _State, intra: bool, prefix: str):
        rate_code = time_code = None
        rd = self._read
        if intra:
            if rd(r, 1, f"{prefix}.is_frame_rate"):
                rate_code = (
                    rd(r, 8, f"{prefix}.frame_rate"),
                    rd(r, 4, f"{prefix}.seconds"),
                    rd(r, 1, f"{prefix}.frequency_offset"),
                )
                rate = rate_code[0] + rate_code[1] / 16
                if rate_code[2]:
                    rate *= 1000 / 1001
                if rate <= 0:
                    raise self._error(r, st, f"{prefix}.frame_rate", "frame rate 0 is not allowed")
                st.rate = rate
            if rd(r, 1, f"{prefix}.is_time_code"):
                hours = rd(r, 5, f"{prefix}.time_code_hours")
                minutes = rd(r, 6, f"{prefix}.time_code_minutes")
                self._marker(r, st, f"{prefix}.time_code.marker_bit")
                time_code = (hours, minutes, rd(r, 6, f"{prefix}.time_code_seconds"))
        skip = 0
        if rd(r, 1, f"{prefix}.skip_frames"):
            while True:
                part = rd(r, 4, f"{prefix}.number_of_frames_to_skip")
                skip += part
                if part != 15:
                    break
                if r.overrun:
                    raise self._error(
                        r, st, f"{prefix}.number_of_frames_to_skip", "runs past the end of the data"
                    )
        return rate_code, time_code, skip

    def _plane(self, r: BitReader, st: _State) -> Plane:
        start = self._consumed_bits + r.pos
        if r.peek_bytealigned(32) in PLANE_START_CODES:
            self._start_code(r, st, "fba_object_plane_start_code")
        if self.trace is not None:
            self.trace.append(TraceEntry(self._consumed_bits + r.pos, 0, "plane", st.index))
        intra = bool(self._read(r, 1, "is_intra"))
        mask = self._read(r, 2, "fba_object_mask")
        if mask == 0:
            raise self._error(r, st, "fba_object_mask", "object mask 0 (neither FAPs nor BAPs)")
        rate_code = time_code = None
        skip = 0
        if mask & 1:
            rate_code, time_code, skip = self._temporal(r, st, intra, "fap_temporal_header")
        if mask == 2:
            rate_code, time_code, skip = self._temporal(r, st, intra, "bap_temporal_header")
        if time_code is not None:
            time = time_code[0] * 3600 + time_code[1] * 60 + time_code[2]
        elif st.clock is None:
            time = skip / st.rate
        else:
            time = st.clock + (skip + 1) / st.rate
        st.clock = time
        st.number += skip + 1
        frame = bap = None
        try:
            if mask & 1:
                frame = self._fap_data(r, st, intra)
                frame.time = time
            if mask & 2:
                bap = self._bap_data(r, st, intra)
        except StuffingError as err:
            raise self._error(r, st, "arithmetic segment", str(err)) from None
        plane = Plane(
            st.index,
            intra,
            mask,
            skip,
            time,
            rate_code,
            time_code,
            frame,
            bap,
            start,
            st.fap.quant if mask & 1 else None,
            st.bap.quant if mask & 2 else None,
        )
        st.index += 1
        return plane

    def _group_masks(self, r: BitReader, st: _State, groups, size: int, kind: str) -> list[bool]:
        """Marker bit and 2-bit mask type per group: 0 none, 1 or 2 one bit per parameter, 3 all."""
        mask = [False] * size
        for g, numbers in enumerate(groups, start=1):
            self._marker(r, st, f"{kind}_group[{g}].marker_bit")
            at = r.pos
            mask_type = self._read(r, 2, f"{kind}_group[{g}].mask_type")
            if mask_type in (1, 2):
                for n in numbers:
                    mask[n - 1] = bool(self._read(r, 1, f"{kind}_group[{g}].{kind}[{n}]"))
                if not any(mask[n - 1] for n in numbers):
                    self._note(st, at, f"{kind}_group[{g}].mask_type", f"type {mask_type} selects nothing")
            elif mask_type == 3:
                for n in numbers:
                    mask[n - 1] = True
        return mask

    # ------------------------------------------------------------------------------------------ FAPs

    def _fap_data(self, r: BitReader, st: _State, intra: bool) -> Frame:
        part = st.fap
        if intra:
            part.quant = self._read(r, 5, "fap_quant")
            part.mask = mask = self._group_masks(r, st, ((1, 2),) + LOW_LEVEL_GROUPS, NUM_FAPS, "fap")
            self._read(r, 1, "fba_suggested_gender")
            part.coding_type = self._read(r, 1, "fba_object_coding_type")
            if part.coding_type:
                r.pos -= 1  # report the field's own position
                raise self._error(r, st, "fba_object_coding_type", "coding type 1 (DCT) is not supported")
            self._fap_ranges(r, st)
            part.seen_intra = True
            part.models = {}
        elif not part.seen_intra:
            raise self._error(r, st, "is_intra", "a P-plane before any I-plane: nothing to predict from")
        q = part.quant
        scale = q or 1
        bmax = (63 + scale // 2) // scale
        mask = part.mask
        ranges = part.ranges
        viseme = expression = None
        if mask[0]:
            v = st.viseme
            seg = r.pos
            dec = ArithDecoder(r)
            if intra:
                v[0], v[1] = dec.intra(15), dec.intra(15)
                v[2] = dec.intra(bmax + 1) * (q or 1)
            else:
                m = part.models
                v[0] += dec.inter(_model(m, -1, 29)) - 14
                v[1] += dec.inter(_model(m, -2, 29)) - 14
                v[2] += (dec.inter(_model(m, -3, 2 * bmax + 1)) - bmax) * (q or 1)
            dec.finish()
            self._segment(r, seg, "viseme_segment", ("viseme_select1", "viseme_select2", "viseme_blend"), v)
            v[3] = self._read(r, 1, "viseme_def")
            viseme = self._structured(r, st, Viseme, v, "viseme")
        if mask[1]:
            e = st.expression
            seg = r.pos
            dec = ArithDecoder(r)
            if intra:
                e[0], e[1] = dec.intra(7), dec.intra(bmax + 1) * (q or 1)
                e[2], e[3] = dec.intra(7), dec.intra(bmax + 1) * (q or 1)
            else:
                m = part.models
                e[0] += dec.inter(_model(m, -4, 13)) - 6
                e[1] += (dec.inter(_model(m, -5, 2 * bmax + 1)) - bmax) * (q or 1)
                e[2] += dec.inter(_model(m, -6, 13)) - 6
                e[3] += (dec.inter(_model(m, -7, 2 * bmax + 1)) - bmax) * (q or 1)
            dec.finish()
            names = ("expression_select1", "expression_intensity1")
            names += ("expression_select2", "expression_intensity2")
            self._segment(r, seg, "expression_segment", names, e)
            e[4] = self._read(r, 1, "init_face")
            e[5] = self._read(r, 1, "expression_def")
            expression = self._structured(r, st, Expression, e, "expression")
        values = part.values
        seg = r.pos
        dec = ArithDecoder(r)
        if intra:
            for i in range(2, NUM_FAPS):
                if mask[i]:
                    imin, imax = ranges[i][0], ranges[i][1]
                    step = QUANT_STEPS[i] * q
                    level = dec.intra(imax - imin + 1) + imin
                    values[i] = level * step if step else level
            # What every P-plane until the next I-plane needs, per masked FAP: (index, model, pmin, step).
            part.plan = [
                (i, InterModel(ranges[i][3] - ranges[i][2] + 1), ranges[i][2], QUANT_STEPS[i] * q or 1)
                for i in range(2, NUM_FAPS)
                if mask[i]
            ]
        else:
            inter = dec.inter
            for i, model, pmin, step in part.plan:
                values[i] += (inter(model) + pmin) * step
        dec.finish()
        if self.trace is not None:
            masked = [i for i in range(2, NUM_FAPS) if mask[i]]
            names = [f"fap[{i + 1}] {FAPS[i].name}" for i in masked]
            self._segment(r, seg, "fap_segment", names, values, masked)
        vals = np.zeros(NUM_FAPS)
        for i, v in values.items():
            if mask[i]:
                vals[i] = v
        return Frame(vals, mask, viseme=viseme, expression=expression, index=st.number)

    def _segment(self, r: BitReader, start: int, fld: str, names, values, keys=None) -> None:
        """Trace an arithmetic segment: its extent, then the values it carried (width 0)."""
        if self.trace is None:
            return
        at = self._consumed_bits + start
        self.trace.append(TraceEntry(at, r.pos - start, fld, f"{r.pos - start} bits"))
        for name, key in zip(names, keys if keys is not None else range(len(names)), strict=True):
            self.trace.append(TraceEntry(at, 0, name, values[key]))

    def _structured(self, r, st, kind, fields, what):
        # blend/intensity = symbol x fap_quant may reach 64 (e.g. 32 x 2); the standard's scale ends at 63.
        fields = [min(f, 63) for f in fields]
        try:
            return kind(*fields)
        except FapFormatError:
            raise
        except ValueError as err:
            raise self._error(r, st, what, str(err)) from None

    def _fap_ranges(self, r: BitReader, st: _State) -> None:
        part = st.fap
        scale = part.quant or 1
        if part.ranges is None:
            part.ranges = [
                [
                    -(DEFAULT_I_RANGE[i] // scale),
                    DEFAULT_I_RANGE[i] // scale,
                    -(DEFAULT_P_RANGE[i] // scale),
                    DEFAULT_P_RANGE[i] // scale,
                ]
                for i in range(NUM_FAPS)
            ]
        flags = self._read(r, 4, "is_i_new_max.is_i_new_min.is_p_new_max.is_p_new_min")
        names = ("i_max", "i_min", "p_max", "p_min")
        for k in range(4):
            if not flags >> (3 - k) & 1:
                continue
            slot = (1, 0, 3, 2)[k]  # i_max -> ranges[1], i_min -> ranges[0], ...
            j = 0
            for n in range(3, NUM_FAPS + 1):
                if n in _GROUP_FIRST:
                    j = 0
                if j % 4 == 0:
                    self._marker(r, st, f"new_minmax.{names[k]}.marker_bit")
                j += 1
                if part.mask[n - 1]:
                    m = self._read(r, 5, f"new_minmax.{names[k]}[{n}]") * 60 // scale
                    part.ranges[n - 1][slot] = m if slot % 2 else -m

    # ------------------------------------------------------------------------------------------ BAPs

    def _bap_data(self, r: BitReader, st: _State, intra: bool) -> dict[int, int]:
        part = st.bap
        if intra:
            part.quant = self._read(r, 5, "bap_quant")
            part.mask = mask = self._group_masks(r, st, BAP_GROUPS, NUM_BAPS, "bap")
            self._read(r, 1, "bap_suggested_gender")
            part.coding_type = self._read(r, 1, "bap_coding_type")
            if part.coding_type:
                raise self._error(r, st, "bap_coding_type", "coding type 1 (DCT) is not supported")
            scale = BAP_PRED_SCALE[part.quant] or 1
            flags = self._read(r, 4, "bap_is_i_new_max.is_i_new_min.is_p_new_max.is_p_new_min")
            if part.ranges is None:
                part.ranges = [
                    [
                        lo // scale if lo >= 0 else -(-lo // scale),
                        hi // scale,
                        plo // scale if plo >= 0 else -(-plo // scale),
                        phi // scale,
                    ]
                    for lo, hi, plo, phi in BAP_DEFAULT_RANGE
                ]
                if not flags:
                    self._note(st, r.pos, "bap_new_minmax", "no BAP ranges sent: assumed the default +-1860")
            for k in range(4):
                if not flags >> (3 - k) & 1:
                    continue
                slot = (1, 0, 3, 2)[k]
                for numbers in BAP_GROUPS:
                    for j, b in enumerate(numbers):
                        if j % 4 == 0:
                            self._marker(r, st, "bap_new_minmax.marker_bit")
                        if mask[b - 1]:
                            m = self._read(r, 5, f"bap_new_minmax[{b}]") * 60 // scale
                            part.ranges[b - 1][slot] = m if slot % 2 else -m
            part.seen_intra = True
            part.models = {}
        elif not part.seen_intra:
            raise self._error(r, st, "is_intra", "a BAP P-plane before any BAP I-plane")
        scale = BAP_PRED_SCALE[part.quant]
        values = part.values
        seg = r.pos
        dec = ArithDecoder(r)
        out: dict[int, int] = {}
        for numbers in BAP_GROUPS:
            for b in numbers:
                i = b - 1
                if not part.mask[i]:
                    continue
                imin, imax, pmin, pmax = part.ranges[i]
                step = BAP_QUANT_STEPS[i] * scale
                if intra:
                    level = dec.intra(imax - imin + 1) + imin
                    values[i] = level * step if step else level
                else:
                    model = part.models.get(i)
                    if model is None:
                        model = part.models[i] = InterModel(pmax - pmin + 1)
                    d = dec.inter(model) + pmin
                    values[i] = values.get(i, 0) + (d * step if step else d)
                out[b] = values[i]
        dec.finish()
        self._segment(r, seg, "bap_segment", [f"bap[{b}]" for b in out], out, list(out))
        return out


def decode_bytes(
    data: bytes, *, strict: bool = False, source: str | None = None
) -> tuple[list[Plane], FbaDecoder]:
    """Decode a whole stream; returns its planes and the decoder (for ``end``, ``fault``, ``warnings``)."""
    decoder = FbaDecoder(strict=strict, source=source)
    return decoder.feed(data, last=True), decoder
