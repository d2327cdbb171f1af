"""Malformed .fap input: each fault gives its documented error, with line and column; lenient reading
keeps the good frames before it."""

import pytest

import fap
from fap import FapFormatError, FapWarning

MASK = " ".join(["0", "0", "1", "1"] + ["0"] * 64)  # FAPs 3 and 4
GOOD = f"2.1 t 25 3\n{MASK}\n0 10 20\n{MASK}\n1 11 21\n{MASK}\n2 12 22\n"


def lines(*body):
    return ("\n".join(body) + "\n").encode()


CASES = [
    # (name, text, line, column, message)
    (
        "truncated value line",
        lines("2.1 t 25 2", MASK, "0 10 20", MASK, "1 11"),
        5,
        5,
        "expected 2 values after the frame number for the 2 set mask flags, got 1 (truncated line?)",
    ),
    (
        "file ends after a mask",
        lines("2.1 t 25 2", MASK, "0 10 20", MASK),
        5,
        1,
        "file ends after a mask line",
    ),
    (
        "non-numeric token",
        lines("2.1 t 25 2", MASK, "0 10 20", MASK, "1 11 2x1"),
        5,
        6,
        "expected a number for FAP 4, got '2x1'",
    ),
    (
        "wrong mask length",
        lines("2.1 t 25 2", MASK, "0 10 20", MASK + " 0 0", "1 11 21"),
        4,
        139,
        "expected a mask line of 68 flags (FAPs 1..68; Greta writes 69), got 70",
    ),
    (
        "not a mask",
        lines("2.1 t 25 2", MASK, "0 10 20", "0 0 1 x"),
        4,
        7,
        "expected a mask line of 68 flags 0/1",
    ),
    ("too many values", lines("2.1 t 25 1", MASK, "0 10 20 30"), 3, 9, "got 3 (too many values)"),
    ("bad frame number", lines("2.1 t 25 1", MASK, "zero 10 20"), 3, 1, "expected a frame number"),
    (
        "bad viseme",
        lines("2.1 t 25 1", " ".join(["1"] + ["0"] * 67), "0 20"),
        3,
        3,
        "FAP 1 (viseme) viseme_select1 must be an integer in 0..14, got 20",
    ),
]


@pytest.mark.parametrize(("name", "text", "line", "column", "message"), CASES, ids=[c[0] for c in CASES])
def test_strict_mode_names_line_and_column(name, text, line, column, message):
    with pytest.raises(FapFormatError) as err:
        fap.read(text, format="fap-text", strict=True)
    assert (err.value.line, err.value.column) == (line, column)
    assert message in str(err.value)
    assert str(err.value).startswith(f"line {line}, column {column}: ")


@pytest.mark.parametrize(("name", "text", "line", "column", "message"), CASES, ids=[c[0] for c in CASES])
def test_lenient_mode_keeps_good_frames_and_warns(name, text, line, column, message):
    with pytest.warns(FapWarning, match="kept the"):
        seq = fap.read(text, format="fap-text")
    good_frames = 1 if line > 3 else 0
    assert len(seq) == good_frames
    if good_frames:
        assert seq.frames[0].faps == {3: 10, 4: 20}
    assert message in seq.info.fault


@pytest.mark.parametrize(
    ("header", "column", "message"),
    [
        ("x t 25 1", 1, "expected a version number such as 2.1"),
        ("2.1 t 25", 5, "expected a frame rate (a positive number), got 't'"),
        ("2.1 t -25 1", 7, "expected a frame rate (a positive number), got '-25'"),
        ("2.1 t 25 1.5", 10, "expected a frame count (an integer >= 0), got '1.5'"),
        ("2.1 25", 1, "expected a header '<version> <name> <fps> <nframes>'"),
    ],
)
def test_impossible_headers_fail_even_when_lenient(header, column, message):
    with pytest.raises(FapFormatError) as err:
        fap.read(lines(header, MASK, "0 10 20"), format="fap-text")
    assert err.value.line == 1 and err.value.column == column and message in str(err.value)


def test_header_without_a_name_is_read():
    seq = fap.read(lines("2.1 25 1", MASK, "0 10 20"), format="fap-text", strict=True)
    assert seq.name == "" and len(seq) == 1 and "header without a name" in seq.info.features


def test_empty_file():
    with pytest.raises(FapFormatError, match="empty file"):
        fap.read(b"# only a comment\n", format="fap-text")


def test_count_mismatch_is_a_warning_lenient_and_an_error_strict():
    text = GOOD.replace("25 3", "25 5").encode()
    with pytest.warns(FapWarning, match="announces 5 frames, the file holds 3"):
        assert len(fap.read(text)) == 3
    with pytest.raises(FapFormatError, match="line 1: the header announces 5"):
        fap.read(text, strict=True)


def test_lenient_dialect_features():
    body = (
        "# comment first\r\n2.1 session 25 2\r\n# between\r\n"
        + MASK
        + "\r\n1 5 6.5\r\n\r\n"
        + MASK
        + "\r\n4 7 8\r\n"
    )
    seq = fap.read(body.encode())
    assert [f.index for f in seq] == [1, 4]
    assert seq.frames[1].time == 4 / 25
    assert {
        "CRLF line endings",
        "comment lines before the header",
        "comment lines between frames",
        "float values",
        "frames numbered from 1",
        "gaps in frame numbers",
    } <= set(seq.info.features)


def test_high_level_forms_are_told_apart_by_token_count():
    mask = " ".join(["1", "1", "1"] + ["0"] * 65)
    both_full = f"2.1 t 25 1\n{mask}\n0 3 7 20 0 2 40 5 10 1 0 100\n"
    f = fap.read(both_full.encode()).frames[0]
    assert f.viseme.as_tuple() == (3, 7, 20, 0)
    assert f.expression.as_tuple() == (2, 40, 5, 10, 1, 0)
    assert f.faps == {3: 100}
    single = f"2.1 t 25 1\n{mask}\n0 3 2 100\n"
    f = fap.read(single.encode()).frames[0]
    assert f.viseme.as_tuple() == (3, 0, 63, 0) and f.expression.as_tuple() == (2, 63, 0, 0, 0, 0)
    mixed = f"2.1 t 25 1\n{mask}\n0 3 7 20 0 2 100\n"  # FAP 1 full, FAP 2 single
    f = fap.read(mixed.encode()).frames[0]
    assert f.viseme.select2 == 7 and f.expression.select1 == 2 and f.faps == {3: 100}
