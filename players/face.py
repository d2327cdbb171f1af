"""The default face: feature points of a generic adult face, and completing a partial conformation.

Model units are centimetres (x toward the face's left, y up, z forward). The proportions match the
tracker's generic head (``tracker/head.py``): cheekbones at y = 0, lips meeting at y = -4, so the FAPU are
IRISD0 = 1.1, ES0 = 6.2, ENS0 = 4.0, MNS0 = 2.5, MW0 = 5.0.
"""

from __future__ import annotations

import numpy as np

from fap.conformation import Conformation

_HALF = {
    # id: (x, y, z) for the face's left side; its right partner is listed in _PAIRS and mirrored.
    "2.4": (2.2, -4.0, 8.9),
    "2.6": (1.1, -3.9, 9.3),
    "2.8": (1.1, -4.1, 9.25),
    "2.11": (2.0, -6.8, 8.6),
    "2.13": (6.2, -4.3, 3.0),
    "3.1": (3.1, 3.05, 8.6),
    "3.3": (3.1, 1.95, 8.5),
    "3.5": (3.1, 2.5, 8.6),
    "3.7": (4.4, 2.5, 8.0),
    "3.11": (1.8, 2.5, 8.3),
    "3.9": (3.8, 2.1, 8.3),
    "3.13": (3.8, 2.95, 8.4),
    "4.1": (1.3, 3.6, 9.0),
    "4.3": (2.9, 3.95, 8.7),
    "4.5": (4.5, 3.6, 8.1),
    "5.1": (4.3, -2.0, 7.6),
    "5.3": (4.0, 0.0, 8.0),
    "8.3": (2.5, -4.0, 8.9),
    "8.5": (1.25, -3.2, 9.5),
    "8.7": (1.25, -4.8, 9.3),
    "8.9": (0.5, -2.9, 9.7),
    "9.1": (0.9, -1.3, 9.9),
    "10.1": (7.2, 2.0, 0.5),
    "11.3": (5.6, 6.5, 5.5),
}
_PAIRS = {
    "2.4": "2.5", "2.6": "2.7", "2.8": "2.9", "2.11": "2.12", "2.13": "2.14", "3.1": "3.2", "3.3": "3.4",
    "3.5": "3.6", "3.7": "3.12", "3.11": "3.8", "3.9": "3.10", "3.13": "3.14", "4.1": "4.2", "4.3": "4.4",
    "4.5": "4.6", "5.1": "5.2", "5.3": "5.4", "8.3": "8.4", "8.5": "8.6", "8.7": "8.8", "8.9": "8.10",
    "9.1": "9.2", "10.1": "10.2", "11.3": "11.2",
}  # fmt: skip
_MIDDLE = {
    "2.1": (0.0, -7.5, 8.6),
    "2.2": (0.0, -4.0, 9.4),
    "2.3": (0.0, -4.0, 9.35),
    "2.10": (0.0, -6.3, 9.4),
    "7.1": (0.0, -7.0, 1.0),
    "8.1": (0.0, -3.0, 9.7),
    "8.2": (0.0, -5.0, 9.5),
    "9.3": (0.0, -0.6, 11.0),
    "9.15": (0.0, -1.5, 10.0),
    "11.1": (0.0, 8.0, 8.0),
    "11.4": (0.0, 10.5, 0.0),
}


def default_points() -> dict[str, np.ndarray]:
    points = {k: np.array(v, float) for k, v in _MIDDLE.items()}
    for left, right in _PAIRS.items():
        x, y, z = _HALF[left]
        points[left] = np.array([x, y, z])
        points[right] = np.array([-x, y, z])
    return points


def default_conformation() -> Conformation:
    return Conformation.from_points(default_points(), name="default face")


def complete_points(given: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Every point the players draw: the given points kept, the missing ones from the default face fitted
    to the given ones (one scale, from the x and y least-squares slopes, and an offset)."""
    base = default_points()
    shared = [k for k in given if k in base]
    points = dict(base)
    if len(shared) >= 2:
        src = np.array([base[k] for k in shared])
        dst = np.array([given[k] for k in shared], float)

        def slope(axis: int) -> float:
            a, b = src[:, axis], dst[:, axis]
            return float(np.polyfit(a, b, 1)[0]) if np.ptp(a) > 1e-9 and np.ptp(b) > 1e-9 else 1.0

        # one scale keeps the face's proportions; depth keeps the default's shape
        s = (slope(0) + slope(1)) / 2
        offset = (dst - src * s).mean(0)
        points = {k: v * s + offset for k, v in base.items()}
    points.update({k: np.asarray(v, float) for k, v in given.items()})
    return points


def complete(conf: Conformation | None) -> Conformation:
    """A conformation with every point the players draw (:func:`complete_points`), its FAPU kept."""
    if conf is None:
        return default_conformation()
    return Conformation(conf.fapu, complete_points(conf.points), conf.name)
