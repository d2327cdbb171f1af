"""ARKit's 52 face blendshapes and MPEG-4 FAPs, both ways.

The 52 names in one place: :data:`ARKIT_NAMES` in ARKit's enum order (Apple's
``ARFaceAnchor.BlendShapeLocation`` as Unreal's ``EARFaceBlendShape`` numbers it, the order of Live Link
Face's UDP packet), :data:`LIVELINK_CSV_NAMES` in Live Link Face's CSV column order (``JawRight`` before
``JawLeft``, ``MouthRight`` before ``MouthLeft``), and :data:`LIVELINK_ROTATIONS`, the nine head and eye
rotations both carry after the shapes.

A :class:`ArkitMap` is linear: ``FAPs = B w + c`` for the 52 weights ``w`` (0..1). Two maps ship:

* ``semantic``: the readable table ``fap/data/arkit-semantic.tsv`` (chosen amplitudes, ``c = 0``);
* ``fitted``: measured by ``tools/fit_arkit.py`` on tracked video where both the 52 scores and the FAPs
  of every frame are known (``fap/data/arkit-fitted.json``, with its provenance).

:meth:`ArkitMap.faps` goes from weights to FAPs; :meth:`ArkitMap.weights` the other way, by bounded
least squares (``0 <= w <= 1``, a small ridge that picks one of two opposite shapes, such as jawLeft /
jawRight, rather than both), solved for every frame at once by accelerated projected gradient.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np

from .errors import FapError
from .table import FAPS, NUM_FAPS

#: ARKit's enum order (lowerCamelCase, as ARKit names them).
ARKIT_NAMES: tuple[str, ...] = (
    "eyeBlinkLeft", "eyeLookDownLeft", "eyeLookInLeft", "eyeLookOutLeft", "eyeLookUpLeft",
    "eyeSquintLeft", "eyeWideLeft", "eyeBlinkRight", "eyeLookDownRight", "eyeLookInRight",
    "eyeLookOutRight", "eyeLookUpRight", "eyeSquintRight", "eyeWideRight", "jawForward", "jawLeft",
    "jawRight", "jawOpen", "mouthClose", "mouthFunnel", "mouthPucker", "mouthLeft", "mouthRight",
    "mouthSmileLeft", "mouthSmileRight", "mouthFrownLeft", "mouthFrownRight", "mouthDimpleLeft",
    "mouthDimpleRight", "mouthStretchLeft", "mouthStretchRight", "mouthRollLower", "mouthRollUpper",
    "mouthShrugLower", "mouthShrugUpper", "mouthPressLeft", "mouthPressRight", "mouthLowerDownLeft",
    "mouthLowerDownRight", "mouthUpperUpLeft", "mouthUpperUpRight", "browDownLeft", "browDownRight",
    "browInnerUp", "browOuterUpLeft", "browOuterUpRight", "cheekPuff", "cheekSquintLeft",
    "cheekSquintRight", "noseSneerLeft", "noseSneerRight", "tongueOut",
)  # fmt: skip
NUM_SHAPES = len(ARKIT_NAMES)


def pascal(name: str) -> str:
    """``eyeBlinkLeft`` -> ``EyeBlinkLeft`` (Live Link Face's spelling)."""
    return name[0].upper() + name[1:]


def _livelink_order() -> tuple[str, ...]:
    order = list(ARKIT_NAMES)
    for left, right in (("jawLeft", "jawRight"), ("mouthLeft", "mouthRight")):
        i, j = order.index(left), order.index(right)
        order[i], order[j] = order[j], order[i]
    return tuple(pascal(n) for n in order)


#: Live Link Face's CSV columns after ``Timecode,BlendShapeCount`` (PascalCase; right before left for
#: the jaw and the mouth, unlike the enum).
LIVELINK_CSV_NAMES: tuple[str, ...] = _livelink_order()
#: The nine rotations after the shapes, in radians (CSV columns and UDP values 52..60).
LIVELINK_ROTATIONS: tuple[str, ...] = (
    "HeadYaw", "HeadPitch", "HeadRoll", "LeftEyeYaw", "LeftEyePitch", "LeftEyeRoll",
    "RightEyeYaw", "RightEyePitch", "RightEyeRoll",
)  # fmt: skip

_BY_LOWER = {n.lower(): i for i, n in enumerate(ARKIT_NAMES)}


def shape_index(name: str) -> int | None:
    """The enum index of a shape named in any case (``JawOpen``, ``jawOpen``, ``jawopen``), or None."""
    return _BY_LOWER.get(name.strip().lower())


#: What one weight of each FAP unit is worth when the solver compares residuals of different FAPs: the
#: eyeballs' AU are some 30 times smaller than a displacement FAPU for the same visible motion.
_UNIT_WEIGHT = {"AU": 1.0 / 30.0}


@dataclass
class ArkitTrack:
    """The ARKit weights a sequence was read from, kept so that writing it back as blendshapes is lossless:
    one row per frame (``indices``: the frames' numbers), weights in :data:`ARKIT_NAMES` order, the nine
    :data:`LIVELINK_ROTATIONS` (radians; NaN where the source had none) and the source's timecodes."""

    indices: np.ndarray
    weights: np.ndarray
    rotations: np.ndarray
    timecodes: list[str] | None = None

    def matches(self, indices) -> bool:
        """Whether the track still describes frames numbered ``indices`` (in time order)."""
        return len(indices) == len(self.indices) and bool(np.array_equal(np.asarray(indices), self.indices))


@dataclass
class ArkitMap:
    """``FAPs = basis @ w + offset``: ``basis`` is 68 x 52 (rows FAP 1..68, columns :data:`ARKIT_NAMES`)."""

    name: str
    basis: np.ndarray
    offset: np.ndarray
    provenance: str = ""

    @property
    def faps(self) -> tuple[int, ...]:
        """The FAP numbers the map moves."""
        rows = np.flatnonzero(np.abs(self.basis).sum(1) > 0)
        return tuple(int(r) + 1 for r in rows)

    def to_faps(self, weights: np.ndarray) -> np.ndarray:
        """(n x 52) weights -> (n x 68) FAP values (0 where the map moves nothing)."""
        w = np.atleast_2d(np.asarray(weights, float))
        if w.shape[1] != NUM_SHAPES:
            raise FapError(f"expected {NUM_SHAPES} blendshape weights per frame, got {w.shape[1]}")
        return w @ self.basis.T + self.offset

    def to_weights(
        self,
        values: np.ndarray,
        mask: np.ndarray | None = None,
        *,
        ridge: float = 1e-3,
        iterations: int = 400,
    ) -> np.ndarray:
        """(n x 68) FAP values (``mask``: which are set; unset FAPs are not fitted) -> (n x 52) weights in
        0..1 minimising the weighted residual plus ``ridge`` |w|^2."""
        f = np.atleast_2d(np.asarray(values, float))
        m = np.ones_like(f, bool) if mask is None else np.atleast_2d(np.asarray(mask, bool))
        rows = np.array([r - 1 for r in self.faps])
        scale = np.array([_UNIT_WEIGHT.get(FAPS[r].fapu, 1.0) for r in rows])
        # Rows scaled so that a residual of one FAPU (AU /30) counts the same in every FAP, then the whole
        # problem by its largest shape so that the ridge means the same for every map.
        a = self.basis[rows] * scale[:, None]
        norm = float(np.abs(a).max()) or 1.0
        a = a / norm
        target = (f[:, rows] - self.offset[rows]) * scale / norm
        keep = m[:, rows]
        w = np.zeros((f.shape[0], NUM_SHAPES))
        # Frames that set the same FAPs share one normal matrix: the iteration is then a 52 x 52 product
        # per step (a live frame costs a few milliseconds, a file's frames go together).
        patterns, which = np.unique(keep, axis=0, return_inverse=True)
        for k, pattern in enumerate(patterns):
            sel = np.flatnonzero(which.reshape(-1) == k)
            ak = a[pattern]
            q = ak.T @ ak + ridge * np.eye(NUM_SHAPES)
            w[sel] = _box_least_squares(q, target[np.ix_(sel, np.flatnonzero(pattern))] @ ak, iterations)
        return w


def _box_least_squares(q: np.ndarray, b: np.ndarray, iterations: int) -> np.ndarray:
    """Rows w minimising 1/2 w Q w' - b w' with 0 <= w <= 1: accelerated projected gradient (FISTA), stopped
    early once no weight moves by 1e-9."""
    step = 1.0 / float(np.linalg.eigvalsh(q)[-1])
    w = np.zeros_like(b)
    y, t = w.copy(), 1.0
    for i in range(iterations):
        nxt = np.clip(y - step * (y @ q - b), 0.0, 1.0)
        t_next = (1 + np.sqrt(1 + 4 * t * t)) / 2
        y = nxt + ((t - 1) / t_next) * (nxt - w)
        if i % 25 == 24 and np.abs(nxt - w).max() < 1e-9:
            return nxt
        w, t = nxt, t_next
    return w


def _parse_semantic(text: str) -> np.ndarray:
    basis = np.zeros((NUM_FAPS, NUM_SHAPES))
    seen = set()
    for line_no, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.startswith("#") or line.startswith("shape\t"):
            continue
        name, faps, _what = line.split("\t")
        index = shape_index(name)
        if index is None or name != ARKIT_NAMES[index]:
            raise FapError(f"arkit-semantic.tsv line {line_no}: unknown shape {name!r}")
        seen.add(index)
        for item in faps.split():
            number, value = item.split(":")
            basis[int(number) - 1, index] = float(value)
    if len(seen) != NUM_SHAPES:
        missing = [ARKIT_NAMES[i] for i in range(NUM_SHAPES) if i not in seen]
        raise FapError(f"arkit-semantic.tsv: no row for {', '.join(missing)}")
    return basis


def _data(name: str) -> str:
    return resources.files(__package__).joinpath(f"data/{name}").read_text(encoding="utf-8")


@cache
def semantic_map() -> ArkitMap:
    """The readable table (``fap/data/arkit-semantic.tsv``)."""
    return ArkitMap("semantic", _parse_semantic(_data("arkit-semantic.tsv")), np.zeros(NUM_FAPS))


def map_from_json(text: str) -> ArkitMap:
    doc = json.loads(text)
    basis = np.zeros((NUM_FAPS, NUM_SHAPES))
    offset = np.zeros(NUM_FAPS)
    names = doc["shapes"]
    if sorted(names) != sorted(ARKIT_NAMES):
        raise FapError("a fitted ARKit map must name the 52 ARKit shapes")
    columns = [ARKIT_NAMES.index(n) for n in names]
    for number, row in doc["basis"].items():
        basis[int(number) - 1, columns] = row
    for number, value in doc["offset"].items():
        offset[int(number) - 1] = value
    return ArkitMap(doc.get("name", "fitted"), basis, offset, doc.get("provenance", ""))


def map_to_json(m: ArkitMap, **extra: object) -> str:
    rows = m.faps
    doc = {
        "name": m.name,
        "provenance": m.provenance,
        **extra,
        "shapes": list(ARKIT_NAMES),
        "basis": {str(r): [round(float(v), 3) for v in m.basis[r - 1]] for r in rows},
        "offset": {str(r): round(float(m.offset[r - 1]), 3) for r in rows},
    }
    return json.dumps(doc, indent=1) + "\n"


@cache
def fitted_map() -> ArkitMap:
    """The map measured on tracked video (``fap/data/arkit-fitted.json``, written by tools/fit_arkit.py)."""
    try:
        return map_from_json(_data("arkit-fitted.json"))
    except FileNotFoundError:
        raise FapError("fap/data/arkit-fitted.json is missing: run tools/fit_arkit.py") from None


MAPS = {"semantic": semantic_map, "fitted": fitted_map}


def get_map(name: str = "semantic") -> ArkitMap:
    try:
        return MAPS[name]()
    except KeyError:
        raise FapError(f"unknown ARKit map {name!r}: expected {' or '.join(MAPS)}") from None


def faps_from_arkit(weights: np.ndarray, map: str = "semantic") -> np.ndarray:
    """(n x 52) weights in :data:`ARKIT_NAMES` order -> (n x 68) FAP values."""
    return get_map(map).to_faps(weights)


def arkit_from_faps(values: np.ndarray, mask: np.ndarray | None = None, map: str = "semantic") -> np.ndarray:
    """(n x 68) FAP values -> (n x 52) weights in 0..1 (bounded least squares)."""
    return get_map(map).to_weights(values, mask)


__all__ = [
    "ARKIT_NAMES",
    "LIVELINK_CSV_NAMES",
    "LIVELINK_ROTATIONS",
    "MAPS",
    "NUM_SHAPES",
    "ArkitMap",
    "ArkitTrack",
    "arkit_from_faps",
    "faps_from_arkit",
    "fitted_map",
    "get_map",
    "map_from_json",
    "map_to_json",
    "pascal",
    "semantic_map",
    "shape_index",
]
