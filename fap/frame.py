"""The frame and sequence types that every codec, tracker and player speaks."""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field

import numpy as np

from .arkit import ArkitTrack
from .checks import check_field, check_number
from .conformation import Conformation
from .errors import FapValueError
from .table import FAPS, NUM_FAPS, fap


@dataclass(frozen=True, slots=True)
class Viseme:
    """FAP 1: a blend of two visemes. ``blend`` 63 shows ``select1``, 0 shows ``select2``."""

    select1: int
    select2: int = 0
    blend: int = 63
    definition: int = 0

    def __post_init__(self) -> None:
        for name, high in (("select1", 14), ("select2", 14), ("blend", 63), ("definition", 1)):
            object.__setattr__(
                self, name, check_field(f"FAP 1 (viseme) viseme_{name}", getattr(self, name), 0, high)
            )

    def as_tuple(self) -> tuple[int, int, int, int]:
        return (self.select1, self.select2, self.blend, self.definition)


@dataclass(frozen=True, slots=True)
class Expression:
    """FAP 2: two expressions with their intensities (0..63)."""

    select1: int
    intensity1: int = 63
    select2: int = 0
    intensity2: int = 0
    init_face: int = 0
    definition: int = 0

    def __post_init__(self) -> None:
        limits = (
            ("select1", 6),
            ("intensity1", 63),
            ("select2", 6),
            ("intensity2", 63),
            ("init_face", 1),
            ("definition", 1),
        )
        for name, high in limits:
            label = name if name == "init_face" else f"expression_{name}"
            object.__setattr__(
                self, name, check_field(f"FAP 2 (expression) {label}", getattr(self, name), 0, high)
            )

    def as_tuple(self) -> tuple[int, int, int, int, int, int]:
        return (self.select1, self.intensity1, self.select2, self.intensity2, self.init_face, self.definition)


class Frame:
    """One instant of animation: which FAPs are set and their values.

    ``values[n - 1]`` holds low-level FAP n (3..68) and is 0 where ``mask[n - 1]`` is False; FAPs 1 and
    2 are set when ``viseme`` / ``expression`` is not None (``mask[0]`` / ``mask[1]`` follow them).
    ``index`` is the frame number, ``time`` its presentation time in seconds.
    """

    __slots__ = ("values", "mask", "viseme", "expression", "index", "time")

    def __init__(
        self,
        values: Iterable[float] | None = None,
        mask: Iterable[bool] | None = None,
        *,
        viseme: Viseme | None = None,
        expression: Expression | None = None,
        index: int = 0,
        time: float | None = None,
    ) -> None:
        vals = np.zeros(NUM_FAPS) if values is None else np.array(values, dtype=float)
        if vals.shape != (NUM_FAPS,):
            raise FapValueError(f"a frame's values must be 68 numbers (FAPs 1..68), got shape {vals.shape}")
        msk = (vals != 0) if mask is None else np.array(mask, dtype=bool)
        if msk.shape != (NUM_FAPS,):
            raise FapValueError(f"a frame's mask must be 68 flags (FAPs 1..68), got shape {msk.shape}")
        if not np.all(np.isfinite(vals)):
            bad = int(np.flatnonzero(~np.isfinite(vals))[0])
            check_number(FAPS[bad], vals[bad])  # raises with the standard phrasing
        msk[0] = viseme is not None
        msk[1] = expression is not None
        vals[~msk] = 0.0
        vals[:2] = 0.0
        self.values = vals
        self.mask = msk
        self.viseme = viseme
        self.expression = expression
        self.index = int(index)
        self.time = time

    @classmethod
    def from_faps(cls, faps: Mapping[int | str, float], **kwargs: object) -> Frame:
        """Build a frame from ``{fap number or name: value}`` for low-level FAPs 3..68."""
        values = np.zeros(NUM_FAPS)
        mask = np.zeros(NUM_FAPS, dtype=bool)
        for key, value in faps.items():
            spec = fap(key)
            if spec.high_level:
                raise FapValueError(f"{spec.label} is set through viseme=/expression=, not as a number")
            values[spec.number - 1] = check_number(spec, value)
            mask[spec.number - 1] = True
        return cls(values, mask, **kwargs)  # type: ignore[arg-type]

    @property
    def faps(self) -> dict[int, float]:
        """The set low-level FAPs as ``{number: value}``."""
        return {int(i) + 1: float(self.values[i]) for i in np.flatnonzero(self.mask[2:]) + 2}

    def get(self, key: int | str, default: float | None = None) -> float | None:
        spec = fap(key)
        return float(self.values[spec.number - 1]) if self.mask[spec.number - 1] else default

    def __getitem__(self, key: int | str) -> float:
        spec = fap(key)
        if not self.mask[spec.number - 1]:
            raise KeyError(f"{spec.label} is not set in frame {self.index}")
        return float(self.values[spec.number - 1])

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Frame):
            return NotImplemented
        return (
            self.index == other.index
            and self.time == other.time
            and self.viseme == other.viseme
            and self.expression == other.expression
            and np.array_equal(self.mask, other.mask)
            and np.array_equal(self.values, other.values)
        )

    def __repr__(self) -> str:
        parts = [f"index={self.index}"]
        if self.time is not None:
            parts.append(f"time={self.time:g}")
        if self.viseme:
            parts.append(f"viseme={self.viseme.as_tuple()}")
        if self.expression:
            parts.append(f"expression={self.expression.as_tuple()}")
        parts.append("faps={" + ", ".join(f"{n}: {v:g}" for n, v in self.faps.items()) + "}")
        return f"Frame({', '.join(parts)})"


@dataclass
class SourceInfo:
    """What a reader found: format, dialect, version and the dialect features it met."""

    format: str
    dialect: str = ""
    version: str = ""
    features: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    #: Frame count announced by the file's header, where it has one.
    declared_frames: int | None = None
    #: How many BAPs (body animation) a bitstream carried: decoded, but not part of the FAP frames.
    baps: int = 0
    #: A version 2.0 .fap read without dividing by 20: its values are VREng's, 20 x FAPU.
    unscaled_v20: bool = False
    #: The fault that stopped a lenient reader (the frames before it were kept), or None.
    fault: str | None = None

    def note(self, feature: str) -> None:
        if feature not in self.features:
            self.features.append(feature)


@dataclass
class FapSequence:
    """A session: frames at a frame rate, with the performer's conformation when known."""

    frames: list[Frame]
    fps: float = 25.0
    name: str = ""
    conformation: Conformation | None = None
    info: SourceInfo | None = None
    #: The ARKit blendshape weights the frames came from (a Live Link Face take), where a reader kept
    #: them: a writer of blendshapes gives them back exactly instead of solving them from the FAPs.
    arkit: ArkitTrack | None = None

    def __post_init__(self) -> None:
        if not (self.fps > 0 and np.isfinite(self.fps)):
            raise FapValueError(f"a sequence's frame rate must be a positive number, got {self.fps!r}")

    def __len__(self) -> int:
        return len(self.frames)

    def __iter__(self) -> Iterator[Frame]:
        """Frames in time order (stable for equal times)."""
        return iter(sorted(self.frames, key=self.frame_time))

    def frame_time(self, frame: Frame) -> float:
        return frame.time if frame.time is not None else frame.index / self.fps

    @property
    def duration(self) -> float:
        """Seconds from the first frame's start to the last frame's end."""
        if not self.frames:
            return 0.0
        times = [self.frame_time(f) for f in self.frames]
        return max(times) - min(times) + 1.0 / self.fps

    def used_faps(self) -> list[int]:
        """Numbers of the FAPs set in at least one frame (1 and 2 included), ascending."""
        if not self.frames:
            return []
        any_mask = np.logical_or.reduce([f.mask for f in self.frames])
        return [int(i) + 1 for i in np.flatnonzero(any_mask)]

    def matrix(self) -> tuple[np.ndarray, np.ndarray]:
        """``(values, mask)`` as (frames x 68) arrays, in time order."""
        frames = list(self)
        if not frames:
            return np.zeros((0, NUM_FAPS)), np.zeros((0, NUM_FAPS), dtype=bool)
        return np.stack([f.values for f in frames]), np.stack([f.mask for f in frames])

    def __eq__(self, other: object) -> bool:
        """Same frames, rate, name and conformation (``info`` is about where it came from, not content)."""
        if not isinstance(other, FapSequence):
            return NotImplemented
        return (
            self.frames == other.frames
            and self.fps == other.fps
            and self.name == other.name
            and self.conformation == other.conformation
        )
