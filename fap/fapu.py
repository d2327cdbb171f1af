"""Facial Animation Parameter Units: the face's own yardsticks, measured on the neutral face."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .errors import FapValueError
from .table import FAPS, fap

#: One angle unit, in radians.
AU = 1e-5

#: For each distance FAPU, the two feature points and the axis (0 = x, 1 = y) it is measured between.
FAPU_DEFINITIONS: dict[str, tuple[str, str, int]] = {
    "IRISD0": ("3.1", "3.3", 1),
    "ES0": ("3.5", "3.6", 0),
    "ENS0": ("3.5", "9.15", 1),
    "MNS0": ("9.15", "2.2", 1),
    "MW0": ("8.3", "8.4", 0),
}


@dataclass(frozen=True, slots=True)
class FAPU:
    """The five neutral-face distances (in model units); one FAPU is the distance / 1024.

    Angles use AU = 1e-5 rad whatever the face.
    """

    IRISD0: float
    ES0: float
    ENS0: float
    MNS0: float
    MW0: float

    def __post_init__(self) -> None:
        for name in FAPU_DEFINITIONS:
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise FapValueError(f"FAPU {name} must be a positive distance, got {value!r}")

    @classmethod
    def from_points(cls, points: Mapping[str, Sequence[float]]) -> FAPU:
        """Measure the FAPU on a neutral face given feature point coordinates (x left, y up)."""
        values = {}
        for name, (a, b, axis) in FAPU_DEFINITIONS.items():
            missing = [p for p in (a, b) if p not in points]
            if missing:
                raise FapValueError(
                    f"FAPU {name} is measured between feature points {a} and {b}; "
                    f"missing {', '.join(missing)}"
                )
            values[name] = abs(float(points[a][axis]) - float(points[b][axis]))
        return cls(**values)

    def unit(self, name: str) -> float:
        """Size of one unit of FAPU ``name`` ("MNS", "MW", ..., or "AU") in model units or radians."""
        if name == "AU":
            return AU
        try:
            return getattr(self, name + "0") / 1024.0
        except AttributeError:
            raise FapValueError(
                f"unknown FAPU {name!r}; expected one of IRISD, ES, ENS, MNS, MW, AU"
            ) from None

    def scale(self, key: int | str) -> float:
        """Model units (or radians) per FAP unit for one FAP; FAPs 1 and 2 have no unit and raise."""
        spec = fap(key)
        if spec.high_level:
            raise FapValueError(f"{spec.label} is a high-level FAP and has no FAPU")
        return self.unit(spec.fapu)

    def scales(self) -> np.ndarray:
        """The per-FAP scale of all 68 FAPs as an array (index n - 1 for FAP n; 0 for FAPs 1 and 2)."""
        return np.array([0.0 if s.high_level else self.unit(s.fapu) for s in FAPS])

    def to_model(self, key: int | str, value: float) -> float:
        """A FAP value to a displacement in model units (or an angle in radians)."""
        return value * self.scale(key)

    def from_model(self, key: int | str, displacement: float) -> float:
        """A displacement in model units (or an angle in radians) to a FAP value."""
        return displacement / self.scale(key)

    def as_dict(self) -> dict[str, float]:
        return {name: getattr(self, name) for name in FAPU_DEFINITIONS}
