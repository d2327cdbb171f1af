"""A face's conformation (FDP): its neutral feature points and the FAPU measured on them."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .errors import FapValueError
from .fapu import FAPU
from .feature_points import feature_point


@dataclass
class Conformation:
    """Neutral feature point positions (model units, x left, y up, z forward) and the face's FAPU.

    ``points`` may hold any subset of the 84 feature points; ``fapu`` is measured from them unless given.
    """

    fapu: FAPU
    points: dict[str, np.ndarray] = field(default_factory=dict)
    name: str = ""

    @classmethod
    def from_points(
        cls, points: Mapping[str, Sequence[float]], *, fapu: FAPU | None = None, name: str = ""
    ) -> Conformation:
        clean: dict[str, np.ndarray] = {}
        for point_id, xyz in points.items():
            feature_point(point_id)  # raises on an unknown id
            arr = np.asarray(xyz, dtype=float).reshape(-1)
            if arr.shape == (2,):
                arr = np.append(arr, 0.0)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise FapValueError(
                    f"feature point {point_id} must be 2 or 3 finite coordinates, got {xyz!r}"
                )
            clean[point_id] = arr
        return cls(fapu=fapu if fapu is not None else FAPU.from_points(clean), points=clean, name=name)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Conformation):
            return NotImplemented
        return (
            self.fapu == other.fapu
            and self.points.keys() == other.points.keys()
            and all(np.array_equal(self.points[k], other.points[k]) for k in self.points)
        )
