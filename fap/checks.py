"""Validation of FAP values, with one phrasing: '<what> must be <expected>, got <found>'."""

from __future__ import annotations

import math

from .errors import FapValueError
from .table import FapSpec


def _fail(what: str, expected: str, found: object) -> FapValueError:
    return FapValueError(f"{what} must be {expected}, got {found!r}")


def check_number(spec: FapSpec, value: object) -> float:
    """A low-level FAP value: any finite number (text formats carry floats)."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        try:
            value = float(value)  # numpy scalars and numeric strings
        except (TypeError, ValueError):
            raise _fail(spec.label, "a finite number", value) from None
        if not math.isfinite(value):
            raise _fail(spec.label, "a finite number", value)
    return float(value)


def check_default_range(spec: FapSpec, value: float) -> None:
    """Strict check: an integer inside the FAP's default intra range (in levels of its quant step)."""
    limit = spec.i_range * spec.quant_step
    if value != int(value) or abs(value) > limit:
        raise _fail(
            spec.label,
            f"an integer in {-spec.i_range}..{spec.i_range} levels of {spec.quant_step} (|value| <= {limit})",
            value,
        )


def check_field(what: str, value: object, low: int, high: int) -> int:
    """An integer field of a high-level FAP (select, blend, intensity, flag)."""
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            value = int(value)
        else:
            try:
                value = int(value)  # numpy integers
            except (TypeError, ValueError):
                raise _fail(what, f"an integer in {low}..{high}", value) from None
    if not low <= value <= high:
        raise _fail(what, f"an integer in {low}..{high}", value)
    return value
