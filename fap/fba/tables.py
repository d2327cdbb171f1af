"""Facts of the bitstream: start codes, group sizes, default ranges, the BAP tables."""

from __future__ import annotations

import csv
import io
from importlib import resources

from ..table import FAPS, GROUPS

OBJECT_START_CODES = (0x000001BA, 0x00000101)
PLANE_START_CODES = (0x000001BB, 0x00000103)
END_CODE = 0x000001B1
OBJECT_START_CODE, PLANE_START_CODE = OBJECT_START_CODES[0], PLANE_START_CODES[0]

#: Low-level FAPs 3..68 grouped as the bitstream walks them (groups 2..10).
LOW_LEVEL_GROUPS = GROUPS[1:]
QUANT_STEPS = [spec.quant_step for spec in FAPS]


def ceil60(levels: int) -> int:
    return -(-levels // 60) * 60


#: Default I / P range per FAP (index n - 1), rounded up to a multiple of 60 (before division by fap_quant).
DEFAULT_I_RANGE = [ceil60(spec.i_range) for spec in FAPS]
DEFAULT_P_RANGE = [ceil60(spec.p_range) for spec in FAPS]

BAP_PRED_SCALE = (
    0,
    1,
    2,
    3,
    5,
    7,
    9,
    11,
    14,
    17,
    20,
    23,
    27,
    31,
    35,
    39,
    43,
    47,
    52,
    57,
    62,
    67,
    72,
    77,
    82,
    88,
    94,
    100,
    106,
    113,
    120,
    127,
)


def _tsv(name: str) -> list[dict[str, str]]:
    text = resources.files("fap").joinpath(f"data/{name}").read_text(encoding="utf-8")
    return list(csv.DictReader(io.StringIO(text), delimiter="\t"))


_BAPS = _tsv("bap-table.tsv")
NUM_BAPS = len(_BAPS)
BAP_NAMES = [row["name"] for row in _BAPS]
BAP_QUANT_STEPS = [int(row["quant_step"]) for row in _BAPS]
BAP_DEFAULT_RANGE = [(int(r["i_min"]), int(r["i_max"]), int(r["p_min"]), int(r["p_max"])) for r in _BAPS]
#: The 24 BAP groups, each a tuple of BAP numbers in coding order.
BAP_GROUPS: tuple[tuple[int, ...], ...] = tuple(
    tuple(int(b) for b in row["baps_in_coding_order"].split(",")) for row in _tsv("bap-groups.tsv")
)
