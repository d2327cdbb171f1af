"""Conformation files: visage's text FDP (feature point coordinates) and Xface's XML ``.fdp`` (FAPU).

visage text FDP::

    # FDP file.
    1.0 <filename> 0 0 0 0 0 0
        2.1 x y z mesh.vertex          one line per point; all coordinates < -9999 = absent

visage keeps no FAPU in the file; this project writes them as a ``# FAPU ES0=... `` comment line, which
its reader honours (without it, FAPU are measured from the points). Xface's ``<xfdp>`` holds
``<head><fapu ES0=.. IRISD0=.. ENS0=.. MNS0=.. MW0=../></head>``; its points are mesh vertex indices,
which this project has no use for.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

from ..conformation import Conformation
from ..errors import FapError, FapFormatError
from ..fapu import FAPU, FAPU_DEFINITIONS
from ..feature_points import FEATURE_POINTS
from .columns import number_text

_ABSENT = -9999.0
_FAPU_COMMENT = re.compile(r"#\s*FAPU\b(.*)")
_PAIR = re.compile(r"(\w+)=(\S+)")


def looks_like_visage_fdp(head: bytes) -> bool:
    return head.lstrip().lower().startswith(b"# fdp file")


def looks_like_xface_fdp(head: bytes) -> bool:
    return b"<xfdp" in head[:2048]


def read_visage_fdp(data: bytes | str, *, source: str | None = None) -> Conformation:
    text = data.decode("latin-1") if isinstance(data, bytes) else data
    points: dict[str, tuple[float, float, float]] = {}
    fapu_values: dict[str, float] = {}
    header_seen = False
    for line_no, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if not tokens:
            continue
        if tokens[0].startswith("#"):
            match = _FAPU_COMMENT.match(line.strip())
            if match:
                fapu_values = {k: float(v) for k, v in _PAIR.findall(match.group(1))}
            continue
        if not header_seen:
            header_seen = True  # "1.0 <filename> 0 0 0 0 0 0": version, name, head translation/rotation
            continue
        if tokens[0] in ("NUL", "NLL", "UL", "LL"):
            continue  # visage's extra lip-contour vertices
        if tokens[0] not in FEATURE_POINTS:
            raise FapFormatError(
                f"expected a feature point id such as 2.1, got {tokens[0]!r}",
                source=source,
                line=line_no,
                column=line.index(tokens[0]) + 1,
            )
        if len(tokens) < 4:
            raise FapFormatError(
                f"feature point {tokens[0]}: expected 'id x y z [mesh.vertex]', got {line.strip()!r}",
                source=source,
                line=line_no,
                column=len(line) + 1,
            )
        try:
            xyz = tuple(float(t) for t in tokens[1:4])
        except ValueError:
            raise FapFormatError(
                f"feature point {tokens[0]}: coordinates must be numbers, got {tokens[1:4]}",
                source=source,
                line=line_no,
                column=line.index(tokens[1]) + 1,
            ) from None
        if all(c < _ABSENT for c in xyz):
            continue
        points[tokens[0]] = xyz
    try:
        fapu = FAPU(**{k: fapu_values[k] for k in FAPU_DEFINITIONS}) if fapu_values else None
        return Conformation.from_points(points, fapu=fapu)
    except (FapError, KeyError) as err:
        raise FapFormatError(f"cannot make a conformation: {err}", source=source) from None


def write_visage_fdp(conf: Conformation, name: str = "face") -> str:
    fapu = " ".join(f"{k}={number_text(v)}" for k, v in conf.fapu.as_dict().items())
    header_name = re.sub(r"\s+", "_", name) or "face"
    lines = ["# FDP file.", f"# FAPU {fapu}", f"1.0 {header_name} 0 0 0 0 0 0"]
    for point_id in FEATURE_POINTS:  # standard order
        if point_id in conf.points:
            xyz = " ".join(number_text(c) for c in conf.points[point_id])
            lines.append(f"    {point_id} {xyz} 0.0")  # mesh.vertex: no mesh here; readers ignore it
    return "\n".join(lines) + "\n"


def read_xface_fdp(data: bytes | str, *, source: str | None = None) -> Conformation:
    try:
        root = ET.fromstring(data)
    except ET.ParseError as err:
        line, column = err.position
        raise FapFormatError(
            f"not well-formed XML: {err}", source=source, line=line, column=column + 1
        ) from None
    node = root.find("./head/fapu")
    if node is None:
        node = root.find(".//fapu")
    if node is None:
        raise FapFormatError(
            "no <fapu ES0=.. IRISD0=.. ENS0=.. MNS0=.. MW0=../> element in <head>", source=source
        )
    try:
        fapu = FAPU(**{k: float(node.attrib[k]) for k in FAPU_DEFINITIONS})
    except KeyError as err:
        raise FapFormatError(f"<fapu> lacks the attribute {err.args[0]}", source=source) from None
    except (ValueError, FapError) as err:
        raise FapFormatError(f"<fapu>: {err}", source=source) from None
    return Conformation(fapu=fapu)


def write_xface_fdp(conf: Conformation) -> str:
    fapu = " ".join(f'{k}="{number_text(v)}"' for k, v in conf.fapu.as_dict().items())
    return (
        '<?xml version="1.0" encoding="UTF-8"?>\n<xfdp>\n  <head>\n    <file version="0.2"/>\n'
        f"    <fapu {fapu}/>\n"
        '    <translation x="0" y="0" z="0"/>\n'
        '    <rotation axis_x="0" axis_y="0" axis_z="1" axis_angle="0"/>\n'
        "  </head>\n</xfdp>\n"
    )


def read_conformation(data: bytes, *, source: str | None = None) -> Conformation:
    """Read either kind of ``.fdp``, sniffed from its content."""
    if looks_like_xface_fdp(data):
        return read_xface_fdp(data, source=source)
    if looks_like_visage_fdp(data):
        return read_visage_fdp(data, source=source)
    raise FapFormatError(
        "not an FDP file: expected '# FDP file.' (visage) or an <xfdp> document (Xface)",
        source=source,
        line=1,
    )
