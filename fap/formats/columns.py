"""Column names shared by the tabular formats (CSV, JSON lines): FAP names, plus the fields of FAPs 1-2."""

from __future__ import annotations

VISEME_FIELDS = ("viseme_select1", "viseme_select2", "viseme_blend", "viseme_def")
EXPRESSION_FIELDS = (
    "expression_select1",
    "expression_intensity1",
    "expression_select2",
    "expression_intensity2",
    "init_face",
    "expression_def",
)


def number_text(value: float) -> str:
    """Shortest text that reads back as exactly ``value`` (integers without a decimal point)."""
    return str(int(value)) if float(value).is_integer() else repr(float(value))


def json_number(value: float) -> int | float:
    return int(value) if float(value).is_integer() else float(value)
