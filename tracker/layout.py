"""The marker layout: which markers, where on the face, what they stand for, and their colour range.

The default is ``tracker/data/layout.json``; a user's own file has the same form (see the README). The
tracker needs the marker names it computes FAPs from (the four references RL, RR, FL, FR and the ten
expression markers); a layout may change where they sit, their groups and the colour range.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from fap.errors import FapError

REFERENCES = ("RL", "RR", "FL", "FR")
EXPRESSION = ("MT", "MB", "ML", "MR", "BL1", "BL2", "BL3", "BR1", "BR2", "BR3")
NAMES = REFERENCES + EXPRESSION


@dataclass(frozen=True)
class Marker:
    name: str
    where: str
    feature_point: str | None
    role: str
    group: str


@dataclass(frozen=True)
class Layout:
    markers: tuple[Marker, ...]
    hsv_low: tuple[int, int, int]
    hsv_high: tuple[int, int, int]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.markers)

    def index(self, name: str) -> int:
        return self.names.index(name)

    def groups(self) -> dict[str, list[int]]:
        """Search group -> indices of its markers, in layout order."""
        out: dict[str, list[int]] = {}
        for i, m in enumerate(self.markers):
            out.setdefault(m.group, []).append(i)
        return out

    def with_hsv(self, low, high) -> Layout:
        return Layout(self.markers, tuple(int(v) for v in low), tuple(int(v) for v in high))

    def hsv_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        return np.array(self.hsv_low, np.uint8), np.array(self.hsv_high, np.uint8)


def parse_layout(text: str, source: str = "layout") -> Layout:
    try:
        doc = json.loads(text)
        markers = tuple(
            Marker(m["name"], m.get("where", ""), m.get("feature_point"), m["role"], m["group"])
            for m in doc["markers"]
        )
        low, high = doc["hsv"]["low"], doc["hsv"]["high"]
    except (ValueError, KeyError, TypeError) as err:
        raise FapError(f"{source}: not a marker layout ({err})") from None
    names = [m.name for m in markers]
    missing = [n for n in NAMES if n not in names]
    if missing:
        raise FapError(f"{source}: the layout lacks the markers {', '.join(missing)}")
    if len(set(names)) != len(names):
        raise FapError(f"{source}: marker names must be unique")
    if len(low) != 3 or len(high) != 3 or not all(0 <= int(v) <= 255 for v in (*low, *high)):
        raise FapError(f"{source}: hsv low and high must be three numbers in 0..255 each")
    # The tracker works in the canonical order (references first); keep the file's descriptions.
    by_name = {m.name: m for m in markers}
    return Layout(tuple(by_name[n] for n in NAMES), tuple(low), tuple(high))


def load_layout(path: str | Path | None = None) -> Layout:
    """The layout in ``path``, or the default one."""
    if path is None:
        return parse_layout(
            resources.files("tracker").joinpath("data/layout.json").read_text(), "default layout"
        )
    try:
        return parse_layout(Path(path).read_text(), str(path))
    except OSError as err:
        raise FapError(f"{path}: {err.strerror}") from None


DEFAULT_LAYOUT = load_layout()
