"""Every real file of ../shared/corpus/fap-text reads with the values its text holds (checked by hand)."""

import warnings

import pytest

import fap

from .conftest import corpus_file


def read(name, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # none of these files has a fault
        return fap.read(corpus_file("fap-text", name), **kw)


def test_xface_anger_crlf_windows_path_name():
    s = read("xface_anger.fap")
    assert (len(s), s.fps, s.info.version) == (108, 25, "2.1")
    assert s.name == r"C:\Users\balci\Work\FACE\exml2fap\files\TempFile"
    assert "CRLF line endings" in s.info.features
    f = s.frames[19]
    assert f.index == 19 and f.time == pytest.approx(0.76)
    assert {n: f.faps[n] for n in (3, 4, 5, 14, 16, 17, 19, 23, 25, 37, 41, 48, 49, 50)} == {
        3: 74,
        4: -83,
        5: -48,
        14: 7,
        16: -7,
        17: -12,
        19: -100,
        23: 327,
        25: -434,
        37: 70,
        41: 5,
        48: 823,
        49: -1765,
        50: -779,
    }
    assert not f.mask[20] and not f.mask[21]  # FAPs 21, 22 unset
    assert len(f.faps) == 48
    assert s.frames[-1].index == 107 and s.frames[-1].faps[4] == 10


def test_vreng_joy():
    s = read("vreng_joy.fap")
    assert (len(s), s.fps, s.name, s.info.version) == (20, 10, "joy.fap", "2.1")
    assert s.used_faps() == list(range(31, 39)) + list(range(51, 61))
    f = s.frames[11]
    assert [f.faps[n] for n in range(31, 39)] == [-23, 47, -70, 0, -23, -23, -22, 0]
    assert [f.faps[n] for n in range(51, 61)] == [-134, -96, 137, 109, -153, -153, -211, -172, 77, 134]
    assert s.frames[-1].faps[60] == 115


def test_vreng_eyes_version_2_0_frames_from_1():
    s = read("vreng_eyes_v2.0.fap")
    assert (len(s), s.fps, s.info.version, s.info.dialect) == (52, 2, "2.0", "vreng-2.0")
    assert "frames numbered from 1" in s.info.features
    assert s.frames[0].index == 1 and s.frames[0].time == 0.5
    last = s.frames[-1]
    assert last.index == 52 and last.time == 26.0
    assert [last.faps[n] for n in range(19, 27)] == [-500, -500, 100, 100, 0, 0, -100, -100]
    scaled = read("vreng_eyes_v2.0.fap", rescale_v20=True)
    assert [scaled.frames[-1].faps[n] for n in (19, 21, 25)] == [-25, 5, -5]


def test_greta_69_flags_blank_in_name():
    s = read("greta_AU_Interpolation_1131.fap")
    assert (len(s), s.fps, s.name, s.info.dialect) == (1, 25, "AU Interpolation_1131.fap", "greta")
    assert "69 mask flags" in s.info.features and "blank inside the header name" in s.info.features
    assert s.frames[0].faps == {19: 626, 20: 626, 21: 133, 22: 133}


def test_crystal_comments_between_frames_and_floats():
    s = read("crystal_7_basic_emotion.fap")
    assert (len(s), s.fps, s.name, s.info.dialect) == (7, 25, "Xface::FapFile", "xface")
    assert {"comment lines between frames", "float values"} <= set(s.info.features)
    anger, fear = s.frames[0], s.frames[2]
    assert anger.faps[4] == -154.8 and anger.faps[5] == -44.8 and anger.faps[60] == -114.8
    assert fear.index == 2
    assert [fear.faps[n] for n in (4, 5, 12, 13, 19, 21, 31, 35, 41, 42, 51, 52)] == [
        -100,
        -71.601,
        -71.6014,
        -71.6014,
        -170,
        -130,
        150,
        -37,
        -160.755,
        -160.755,
        -71.601,
        -143.2,
    ]
    assert len(fear.faps) == 34
