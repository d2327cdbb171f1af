"""fap-encode as a user runs it: real processes, real files, a real video, Ctrl-C."""

import signal
import subprocess
import time

import pytest

import fap
from fap.fba.decoder import decode_bytes
from tracker.synthetic import actor

from .test_cli import command, run


def test_synthetic_to_a_file_with_its_conformation(tmp_path):
    out = tmp_path / "s.fap"
    r = run("fap-encode", "synthetic:speech", "-o", out)
    assert r.returncode == 0, r.stderr
    assert b"150 FAP frames from 240 frames" in r.stderr and b"90 for initialisation" in r.stderr
    seq = fap.read(out)  # a bitstream named .fap is read by its content
    assert seq.info.format == "fba" and len(seq) == 150
    assert seq.conformation is not None and (tmp_path / "s.fdp").is_file()
    assert pytest.approx(actor("synthetic:speech").fapu.MW0, rel=0.02) == seq.conformation.fapu.MW0
    assert {3, 51, 53, 48, 49, 50} <= set(seq.used_faps())
    assert seq.frames[0].index == 90  # frame numbers are the video's


def test_stdout_is_the_bitstream_and_other_formats_by_extension(tmp_path):
    r = run("fap-encode", "synthetic:neutral", "-q")
    assert r.returncode == 0 and r.stderr == b""
    planes, dec = decode_bytes(r.stdout)
    assert dec.fault is None and dec.end == "end_code" and len(planes) == 90
    csv = tmp_path / "s.csv"
    assert run("fap-encode", "synthetic:neutral", "-o", csv, "-q").returncode == 0
    assert fap.read(csv).info.format == "csv"


def test_a_video_file(tmp_path):
    video = tmp_path / "take.mkv"
    actor("synthetic:joy").write(str(video))
    out = tmp_path / "take.fap"
    r = run("fap-encode", video, "-o", out, "--debug-video", tmp_path / "debug.mkv")
    assert r.returncode == 0, r.stderr
    seq = fap.read(out)
    assert len(seq) == 90 and max(f.get("stretch_l_cornerlip_o") for f in seq) > 100  # joy: the smile
    assert (tmp_path / "debug.mkv").stat().st_size > 10_000


def test_no_camera_is_one_clear_line():
    r = run("fap-encode", "webcam:7", "-o", "/dev/null")
    assert r.returncode == 1
    assert r.stderr.count(b"\n") == 1 and b"no camera" in r.stderr and b"synthetic" in r.stderr


def test_ctrl_c_ends_with_a_valid_file(tmp_path):
    out = tmp_path / "live.fap"
    proc = subprocess.Popen(
        command("fap-encode") + ["synthetic:speech", "--realtime", "-o", str(out)],
        stderr=subprocess.PIPE,
    )
    # Wait (bounded) until tracked frames are being written (the protocol takes the first 3 s), then
    # interrupt in the middle of the session.
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline:
        partial = list(tmp_path.glob(".live.fap.*"))
        if partial and partial[0].stat().st_size > 300:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130, err
    assert b"interrupted" in err and b"Traceback" not in err
    planes, dec = decode_bytes(out.read_bytes())
    assert dec.fault is None and dec.end == "end_code" and 0 < len(planes) < 150
