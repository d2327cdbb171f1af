import pytest

from fap import FAPU, Conformation, FapFormatError
from fap.formats.fdp_files import read_conformation, write_visage_fdp, write_xface_fdp

from .conftest import POINTS as FACE

# The shared test face with a fractional mouth corner and a chin point, so coordinates round-trip as text.
POINTS = {**FACE, "8.3": (26.5, -25, 5), "2.1": (0, -60.25, 5)}


def test_visage_text_fdp_round_trip():
    conf = Conformation.from_points(POINTS)
    text = write_visage_fdp(conf, "my face")
    assert text.startswith("# FDP file.\n") and "\n1.0 my_face 0 0 0 0 0 0\n" in text
    assert "    2.1 0 -60.25 5 0.0\n" in text
    assert read_conformation(text.encode()) == conf


def test_visage_fdp_without_fapu_comment_measures_fapu_and_skips_absent_points():
    lines = ["# FDP file.", "1.0 face.wrl 0 0 0 0 0 0"]
    lines += [f"    {k} {x} {y} {z} 0.12" for k, (x, y, z) in POINTS.items()]
    lines += ["    4.1 -10000 -10000 -10000 0.0", "NUL  1", "UL  1 2 3 0.5"]
    conf = read_conformation("\n".join(lines).encode())
    assert "4.1" not in conf.points and conf.fapu.MW0 == 52.5 and conf.fapu.MNS0 == 18


def test_xface_fdp_fapu_round_trip():
    conf = Conformation(fapu=FAPU(IRISD0=13.3, ES0=69.9, ENS0=43.6, MNS0=35.5, MW0=52.6))
    back = read_conformation(write_xface_fdp(conf).encode())
    assert back.fapu == conf.fapu
    real_shape = (
        b'<?xml version="1.0"?>\n<xfdp>\n<head>\n<file version="0.2"/>\n'
        b'<fapu ES0="69.9" IRISD0="13.3" ENS0="43.6" MNS0="35.5" MW0="52.6"/>\n</head>\n'
        b'<source><entity alias="Rest" category="Expression"/></source>\n'
        b'<fdp name="2.1" index="455" affects="Skin"><indices>1 2</indices></fdp>\n</xfdp>\n'
    )
    assert read_conformation(real_shape).fapu == conf.fapu


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"# FDP file.\n1.0 f 0 0 0 0 0 0\n    13.1 0 0 0 0.0\n", "expected a feature point id"),
        (b"# FDP file.\n1.0 f 0 0 0 0 0 0\n    2.1 0 zero 0 0.0\n", "coordinates must be numbers"),
        (b"# FDP file.\n1.0 f 0 0 0 0 0 0\n    2.1 0 0 0 0.0\n", "missing"),
        (b"<xfdp><head><fapu ES0='1'/></head></xfdp>", "lacks the attribute"),
        (b"<xfdp><head>", "not well-formed XML"),
        (b"hello", "not an FDP file"),
    ],
)
def test_bad_fdp_files(data, message):
    with pytest.raises(FapFormatError, match=message):
        read_conformation(data)
