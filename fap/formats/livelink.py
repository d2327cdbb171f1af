"""Live Link Face CSV takes (Epic's iPhone app): ``Timecode,BlendShapeCount``, then ARKit's blendshapes
and the nine head and eye rotations, one row per captured frame.

Columns are read by name, in any case and any order (the app writes PascalCase with ``JawRight`` before
``JawLeft``; other writers use ARKit's camelCase or the enum's order), so a take with 51 or 61 columns,
or only some of the shapes, reads. ``Timecode`` is ``HH:MM:SS:FF.fff`` (hours may pass 99; ``FF`` a frame
at the timecode's rate, 60 in the app, ``.fff`` a fraction of a frame): a row's time is its timecode
from the first row's; where a timecode does not parse, the row index over ``fps`` is used instead.

Reading gives FAPs through an :class:`~fap.arkit.ArkitMap` (``arkit_map``: semantic or fitted) and the
head rotations as FAPs 48-50, and keeps the weights themselves on the sequence (``sequence.arkit``), so
that writing the take back reproduces every value. Writing a sequence without them solves the weights
from the FAPs (bounded least squares). ``swap_mouth`` exchanges mouthLeft and mouthRight, as some takes
need (an importer carries the same switch "to compensate for a Live Link Face bug").
"""

from __future__ import annotations

import csv
import io
import math
import re

import numpy as np

from ..arkit import (
    ARKIT_NAMES,
    LIVELINK_CSV_NAMES,
    LIVELINK_ROTATIONS,
    NUM_SHAPES,
    ArkitTrack,
    get_map,
    shape_index,
)
from ..errors import FapFormatError
from ..fapu import AU
from ..frame import FapSequence, Frame, SourceInfo
from ..table import NUM_FAPS
from ..words import quoted
from .faults import Faults, mode_for

#: The app's timecode rate (frames per second of the ``FF`` field).
TIMECODE_RATE = 60
_TIMECODE = re.compile(r"^(\d+):(\d{1,2}):(\d{1,2})[:;](\d{1,3})(?:\.(\d+))?$")
_ROT_LOWER = {n.lower(): i for i, n in enumerate(LIVELINK_ROTATIONS)}
#: Capture rates a take's median row spacing is snapped to (within 2 %).
_RATES = (24.0, 25.0, 30.0, 48.0, 50.0, 60.0, 120.0)
# Head rotations in the take (radians) -> FAPs 48 pitch, 49 yaw, 50 roll (AU = 1e-5 rad). The signs
# are ARKit's as importers apply them; not checked against a device here.
_HEAD = {48: "HeadPitch", 49: "HeadYaw", 50: "HeadRoll"}
_MOUTH = (ARKIT_NAMES.index("mouthLeft"), ARKIT_NAMES.index("mouthRight"))


def looks_like_livelink(head: bytes) -> bool:
    first = head.decode("latin-1").lstrip("\ufeff\xef\xbb\xbf").split("\n", 1)[0]
    cells = [c.strip().lower() for c in first.split(",")]
    return len(cells) >= 3 and cells[0] == "timecode" and cells[1] == "blendshapecount"


def parse_timecode(text: str, rate: float = TIMECODE_RATE) -> float | None:
    """``HH:MM:SS:FF.fff`` -> seconds (None if it is not one)."""
    m = _TIMECODE.match(text.strip())
    if not m:
        return None
    h, mi, s, ff, sub = m.groups()
    frames = int(ff) + (float("0." + sub) if sub else 0.0)
    return int(h) * 3600 + int(mi) * 60 + int(s) + frames / rate


def format_timecode(seconds: float, rate: float = TIMECODE_RATE) -> str:
    frames_total = round(seconds * rate * 1000) / 1000  # to the thousandth of a frame, as the app writes
    whole = math.floor(frames_total)
    sub = round((frames_total - whole) * 1000)
    if sub == 1000:
        whole, sub = whole + 1, 0
    secs, ff = divmod(whole, int(rate))
    h, rest = divmod(int(secs), 3600)
    mi, s = divmod(rest, 60)
    return f"{h:02d}:{mi:02d}:{s:02d}:{ff:02d}.{sub:03d}"


def read_livelink(
    data: bytes | str,
    *,
    source: str | None = None,
    strict: bool = False,
    faults: str | None = None,
    swap_mouth: bool = False,
    arkit_map: str | None = None,
    fps: float | None = None,
) -> FapSequence:
    info = SourceInfo(format="livelink", dialect="live-link-face")
    handler = Faults(info, source, mode_for(strict, faults))
    text = data.decode("utf-8-sig", errors="replace") if isinstance(data, bytes) else data
    rows = csv.reader(io.StringIO(text))
    try:
        header = [c.strip() for c in next(rows)]
    except StopIteration:
        raise FapFormatError(
            "no header row: expected 'Timecode,BlendShapeCount,...'", source=source
        ) from None
    frame_col = next((c for c, n in enumerate(header) if n.lower() == "frame"), None)
    shape_cols: list[tuple[int, int]] = []  # (column, shape index)
    rot_cols: list[tuple[int, int]] = []
    ignored = []
    for col, name in enumerate(header):
        if col < 2:
            continue
        index = shape_index(name)
        if index is not None:
            shape_cols.append((col, index))
        elif name.lower() in _ROT_LOWER:
            rot_cols.append((col, _ROT_LOWER[name.lower()]))
        elif name and col != frame_col:
            ignored.append(name)
    if not shape_cols:
        raise FapFormatError("no ARKit blendshape column (EyeBlinkLeft, JawOpen, ...)", source=source, line=1)
    if len({i for _, i in shape_cols}) != len(shape_cols):
        raise FapFormatError("a blendshape is named by two columns", source=source, line=1)
    if ignored:
        info.warnings.append(f"columns not read: {', '.join(ignored)}")
    info.note(f"{len(shape_cols)} blendshapes" + (f", {len(rot_cols)} rotations" if rot_cols else ""))
    weights, rotations, times, codes, numbers = [], [], [], [], []
    for line_no, row in enumerate(rows, start=2):
        if not any(cell.strip() for cell in row):
            continue
        try:
            w, r = _row(row, header, shape_cols, rot_cols, line_no)
            if frame_col is not None:
                numbers.append(_frame_number(row, frame_col, line_no))
        except FapFormatError as err:
            handler.stop(err, len(weights))
            break
        weights.append(w)
        rotations.append(r)
        codes.append(row[0].strip())
        times.append(parse_timecode(row[0]))
    w = np.array(weights).reshape(-1, NUM_SHAPES)
    rot = np.array(rotations).reshape(-1, len(LIVELINK_ROTATIONS))
    if swap_mouth:
        w[:, list(_MOUTH)] = w[:, list(_MOUTH[::-1])]
        info.note("mouthLeft and mouthRight swapped")
    seconds, rate = _times(times, fps, info)
    if frame_col is not None:
        # the tracker's own CSV: each row's source frame number (gaps between them), its time that
        # number over the rate, the rate frames per second of timecode between rows
        indices = np.array(numbers, int)
        steps = np.diff(seconds)
        ok = steps > 0
        if ok.any() and not fps:
            rate = _snap(float(np.median(np.diff(indices)[ok] / steps[ok])))
        seconds = indices / rate
    else:
        indices = np.round(seconds * rate).astype(int)
    mapping = get_map(arkit_map or "semantic")
    values = mapping.to_faps(w) if len(w) else np.zeros((0, NUM_FAPS))
    mask = np.zeros(NUM_FAPS, bool)
    mask[[f - 1 for f in mapping.faps]] = True
    heads = {f: LIVELINK_ROTATIONS.index(n) for f, n in _HEAD.items()}
    frames = []
    for k in range(len(w)):
        v, m = values[k].copy(), mask.copy()
        for number, col in heads.items():
            if not np.isnan(rot[k, col]):
                v[number - 1], m[number - 1] = rot[k, col] / AU, True
        frames.append(Frame(v, m, index=int(indices[k]), time=float(seconds[k])))
    track = ArkitTrack(indices, w, rot, codes)
    return FapSequence(frames=frames, fps=rate, name="", info=info, arkit=track)


def _row(row, header, shape_cols, rot_cols, line_no):
    if len(row) > len(header):
        raise FapFormatError(f"{len(row)} fields, the header has {len(header)}", line=line_no)
    w = np.zeros(NUM_SHAPES)
    r = np.full(len(LIVELINK_ROTATIONS), np.nan)
    for cols, out in ((shape_cols, w), (rot_cols, r)):
        for col, index in cols:
            cell = row[col].strip() if col < len(row) else ""
            if not cell:
                continue
            try:
                value = float(cell)
            except ValueError:
                raise FapFormatError(
                    f"column {header[col]!r}: expected a number, got {quoted(cell)}",
                    line=line_no,
                    column=col + 1,
                ) from None
            if not math.isfinite(value):
                raise FapFormatError(
                    f"column {header[col]!r}: not a finite number", line=line_no, column=col + 1
                )
            out[index] = value
    return w, r


def _frame_number(row, col: int, line_no: int) -> int:
    cell = row[col].strip() if col < len(row) else ""
    if not cell.isdigit():
        raise FapFormatError(f"column 'frame': expected a frame number, got {quoted(cell)}", line=line_no)
    return int(cell)


def _snap(rate: float) -> float:
    """A measured rate as the common one it is within 2 % of (else to 3 decimals)."""
    near = min(_RATES, key=lambda r: abs(r - rate))
    return near if abs(near - rate) < 0.02 * near else round(rate, 3)


def _times(times: list[float | None], fps: float | None, info: SourceInfo) -> tuple[np.ndarray, float]:
    """Each row's seconds from the first, and the capture rate."""
    n = len(times)
    if n and all(t is not None for t in times):
        t = np.array(times, float)
        t = t - t[0]
        steps = np.diff(t)
        steps = steps[steps > 0]
        if fps:
            rate = float(fps)
        elif len(steps):
            rate = _snap(1.0 / float(np.median(steps)))
        else:
            rate = float(TIMECODE_RATE)
        return t, rate
    rate = float(fps or TIMECODE_RATE)
    if n:
        info.warnings.append(f"timecodes not all HH:MM:SS:FF.fff: rows timed by index at {rate:g} fps")
    return np.arange(n) / rate, rate


def write_livelink(sequence: FapSequence, *, arkit_map: str | None = None, frame_column: bool = False) -> str:
    """The take's CSV: the header Live Link Face writes (61 values), then one row per frame; with
    ``frame_column``, a last column ``frame`` holds each row's frame number (importers that read by name
    pass over it; ones that read by position read the 61 values before it)."""
    frames = list(sequence)
    indices = [f.index for f in frames]
    track = sequence.arkit
    if track is not None and track.matches(indices):
        weights, rotations, codes = track.weights, track.rotations.copy(), track.timecodes
    else:
        values = np.stack([f.values for f in frames]) if frames else np.zeros((0, NUM_FAPS))
        mask = np.stack([f.mask for f in frames]) if frames else np.zeros((0, NUM_FAPS), bool)
        weights = get_map(arkit_map or "semantic").to_weights(values, mask) if frames else np.zeros((0, 52))
        rotations = np.full((len(frames), len(LIVELINK_ROTATIONS)), np.nan)
        for number, name in _HEAD.items():
            rotations[:, LIVELINK_ROTATIONS.index(name)] = np.where(
                mask[:, number - 1], values[:, number - 1] * AU, np.nan
            )
        codes = None
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    extra = ["frame"] if frame_column else []
    w.writerow(["Timecode", "BlendShapeCount", *LIVELINK_CSV_NAMES, *LIVELINK_ROTATIONS, *extra])
    order = [shape_index(n) for n in LIVELINK_CSV_NAMES]
    rot = np.nan_to_num(rotations, nan=0.0)
    for k, frame in enumerate(frames):
        code = codes[k] if codes else format_timecode(sequence.frame_time(frame))
        cells = [f"{v:.10f}" for v in weights[k, order]] + [f"{v:.10f}" for v in rot[k]]
        last = [str(frame.index)] if frame_column else []
        w.writerow([code, str(NUM_SHAPES + len(LIVELINK_ROTATIONS)), *cells, *last])
    return out.getvalue()


def weights_csv(indices, weights: np.ndarray, fps: float) -> str:
    """Scores per frame (``indices``: the source's frame numbers, also in a last ``frame`` column) as a Live
    Link Face CSV: every ARKit column, each row's timecode its frame number over the stream's ``fps``
    (written with the app's 60 frames a second in the ``FF`` field, so any importer reads the same time),
    the rotations 0 (the tracker writes them with ``fap-encode --blendshapes``)."""
    seq = FapSequence(
        [Frame(index=int(i), time=int(i) / fps) for i in indices],
        fps=fps,
        arkit=ArkitTrack(
            np.asarray(indices, int),
            np.asarray(weights, float).reshape(-1, NUM_SHAPES),
            np.zeros((len(indices), len(LIVELINK_ROTATIONS))),
        ),
    )
    return write_livelink(seq, frame_column=True)


__all__ = [
    "format_timecode",
    "looks_like_livelink",
    "parse_timecode",
    "read_livelink",
    "weights_csv",
    "write_livelink",
]
