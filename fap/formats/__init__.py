"""The codec registry: every sequence format the toolkit reads and writes, chosen by name,
then by sniffing the content, then by the file extension."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from ..errors import FapFormatError
from ..frame import FapSequence
from .csv_format import looks_like_csv, read_csv, write_csv
from .fap_text import DIALECTS, looks_like_fap_text, read_fap_text, write_fap_text
from .fba_format import looks_like_fba, read_fba, write_fba
from .jsonl import looks_like_jsonl, read_jsonl, write_jsonl
from .livelink import looks_like_livelink, read_livelink, write_livelink


@dataclass(frozen=True)
class Format:
    name: str
    description: str
    extensions: tuple[str, ...]
    sniff: Callable[[bytes], bool]
    #: ``read(data: bytes, *, source, strict, **options) -> FapSequence``
    read: Callable[..., FapSequence]
    #: ``write(sequence, **options) -> bytes``
    write: Callable[..., bytes]
    binary: bool = False
    #: Writer options this format takes (the CLI passes only these).
    write_options: tuple[str, ...] = ()
    read_options: tuple[str, ...] = ()
    #: True when the format carries the conformation itself (no sidecar .fdp needed).
    carries_conformation: bool = False
    notes: dict[str, str] = field(default_factory=dict)


def _text_writer(fn: Callable[..., str]) -> Callable[..., bytes]:
    def write(sequence: FapSequence, **options: object) -> bytes:
        return fn(sequence, **options).encode("utf-8")

    return write


FORMATS: dict[str, Format] = {}


def register(fmt: Format) -> None:
    """Add a format; sniffing tries formats in registration order (binary ones first)."""
    FORMATS[fmt.name] = fmt


register(
    Format(
        "fba",
        "MPEG-4 FBA bitstream, binary (visage|SDK, ISO reference software)",
        (".fba",),
        looks_like_fba,
        read_fba,
        write_fba,
        binary=True,
        write_options=("fap_quant", "intra_interval", "start_codes"),
    )
)
register(
    Format(
        "fap-text",
        "ASCII .fap (Xface, visage, VREng, Greta, HMI dialects)",
        (".fap",),
        looks_like_fap_text,
        read_fap_text,
        _text_writer(write_fap_text),
        write_options=("dialect", "high_level", "floats", "keep_frame_numbers"),
        read_options=("rescale_v20",),
    )
)
register(
    Format(
        "jsonl",
        "JSON lines: a header object, then one object per frame",
        (".jsonl", ".ndjson"),
        looks_like_jsonl,
        read_jsonl,
        _text_writer(write_jsonl),
        carries_conformation=True,
    )
)
register(
    Format(
        "livelink",
        "Live Link Face CSV take: ARKit's 52 blendshapes and head rotations per row (Epic's iPhone app)",
        (),  # a .csv name means the FAP table; a take is sniffed from its header, or asked for by name
        looks_like_livelink,
        read_livelink,
        _text_writer(write_livelink),
        write_options=("arkit_map",),
        read_options=("swap_mouth", "arkit_map"),
    )
)
register(
    Format(
        "csv",
        "CSV: a row per frame, a column per FAP name, plus frame and time",
        (".csv",),
        looks_like_csv,
        read_csv,
        _text_writer(write_csv),
        write_options=("metadata",),
    )
)


def get_format(name: str) -> Format:
    try:
        return FORMATS[name]
    except KeyError:
        raise FapFormatError(f"unknown format {name!r}; expected one of {', '.join(FORMATS)}") from None


def detect_format(head: bytes, path: str | None = None, explicit: str | None = None) -> Format:
    """The format of an input: explicit name, else sniffed from its first bytes, else by extension."""
    if explicit:
        return get_format(explicit)
    for fmt in sorted(FORMATS.values(), key=lambda f: not f.binary):
        if fmt.sniff(head):
            return fmt
    fmt = format_for_path(path)
    if fmt is not None:
        return fmt
    raise FapFormatError(
        "cannot tell the format from the content or the name: expected a .fap text header, a CSV or "
        f"JSON-lines table, or an FBA bitstream; give the input format ({', '.join(FORMATS)})",
        source=path,
    )


def format_for_path(path: str | None) -> Format | None:
    if not path:
        return None
    lower = path.lower()
    for fmt in FORMATS.values():
        if any(lower.endswith(ext) for ext in fmt.extensions):
            return fmt
    return None


__all__ = ["DIALECTS", "FORMATS", "Format", "detect_format", "format_for_path", "get_format", "register"]
