"""The 84 MPEG-4 feature points of groups 2-11, loaded from the package's table."""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from importlib import resources

from .errors import FapValueError
from .table import FAPS


@dataclass(frozen=True, slots=True)
class FeaturePoint:
    id: str
    group: int
    index: int
    description: str
    #: True where the standard's wording could not be checked (the id is still right).
    approximate: bool
    #: FAP numbers that move this point.
    moved_by: tuple[int, ...]


def _load() -> dict[str, FeaturePoint]:
    raw = resources.files(__package__).joinpath("data/feature_points.tsv").read_text(encoding="utf-8")
    movers: dict[str, list[int]] = {}
    for spec in FAPS:
        movers.setdefault(spec.feature_point, []).append(spec.number)
    points = {}
    for row in csv.DictReader(io.StringIO(raw), delimiter="\t"):
        group, index = (int(part) for part in row["id"].split("."))
        points[row["id"]] = FeaturePoint(
            id=row["id"],
            group=group,
            index=index,
            description=row["description"],
            approximate=row["approximate"] == "1",
            moved_by=tuple(movers.get(row["id"], ())),
        )
    return points


#: Feature points by id ("2.1" ... "11.6"), in standard order.
FEATURE_POINTS: dict[str, FeaturePoint] = _load()


def feature_point(point_id: str) -> FeaturePoint:
    try:
        return FEATURE_POINTS[point_id]
    except KeyError:
        raise FapValueError(
            f"a feature point id is 'group.index' with group 2..11 (e.g. '2.1'), got {point_id!r}"
        ) from None
