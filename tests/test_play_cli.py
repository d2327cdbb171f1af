"""fap-play as a user runs it: real processes, real files and videos."""

import cv2

import fap

from .test_cli import run


def frames_in(path):
    return int(cv2.VideoCapture(str(path)).get(cv2.CAP_PROP_FRAME_COUNT))


def test_play_a_tracked_session_to_a_video_in_every_face(tmp_path):
    session = tmp_path / "talk.fap"
    assert run("fap-encode", "synthetic:neutral", "-o", session, "-q").returncode == 0
    for model in ("cartoon", "morph", "waters"):
        out = tmp_path / f"{model}.mkv"
        r = run("fap-play", session, "--model", model, "-o", out)
        assert r.returncode == 0, r.stderr
        assert frames_in(out) == 90 and f"90 frames of {model}".encode() in r.stderr
    r = run(
        "fap-play",
        session,
        "--model",
        "all",
        "-o",
        tmp_path / "all.avi",
        "--fps",
        "60",
        "--sheet",
        tmp_path / "s.png",
    )
    assert r.returncode == 0, r.stderr
    assert frames_in(tmp_path / "all.avi") == 179  # 90 frames over 2.97 s, at twice the rate
    cap = cv2.VideoCapture(str(tmp_path / "all.avi"))
    assert (cap.get(cv2.CAP_PROP_FRAME_WIDTH), cap.get(cv2.CAP_PROP_FRAME_HEIGHT)) == (1920, 480)
    sheet = cv2.imread(str(tmp_path / "s.png"))
    assert sheet.shape == (3 * 240 + 24, 6 * 320, 3)


def test_stdin_png_frames_and_no_display(tmp_path):
    text = (
        "2.1 x 25 2\n"
        + " ".join(["0", "0", "1"] + ["0"] * 65)
        + "\n0 300\n"
        + " ".join(["0", "0", "1"] + ["0"] * 65)
        + "\n1 0\n"
    )
    r = run("fap-play", "-", "-o", tmp_path / "frames/", input=text.encode())
    assert r.returncode == 0, r.stderr
    assert sorted(p.name for p in (tmp_path / "frames").iterdir()) == ["000000.png", "000001.png"]
    r = run(
        "fap-play",
        "-",
        "-o",
        tmp_path / "more/",
        "--fps",
        "50",
        "--record",
        tmp_path / "played.csv",
        input=text.encode(),
    )
    assert r.returncode == 0, r.stderr
    played = fap.read(tmp_path / "played.csv")  # --record keeps what was played: interpolated at 50 fps
    assert [f.get("open_jaw") for f in played] == [300, 150, 0]
    r = run("fap-play", "-", input=text.encode())
    assert r.returncode == 1 and r.stderr.count(b"\n") == 1 and b"-o FILE.mp4" in r.stderr
    r = run("fap-play", "-", "-o", tmp_path / "x.gif", input=text.encode())
    assert r.returncode == 1 and b"GIF" in r.stderr


def test_list_players():
    r = run("fap-play", "--list")
    assert r.returncode == 0 and r.stdout.decode().split()[::2][:1] == ["cartoon"]
    assert b"waters" in r.stdout and b"morph" in r.stdout


def test_a_portrait_from_the_performers_neutral_frame(tmp_path):
    from tracker.synthetic import actor

    video = tmp_path / "take.mkv"
    actor("synthetic:neutral").write(str(video))
    r = run("fap-portrait", video, "-o", tmp_path / "me.json")
    assert r.returncode == 0 and b"from the 14 markers" in r.stderr, r.stderr
    assert (tmp_path / "me.png").is_file()
    session = tmp_path / "s.fap"
    assert run("fap-encode", "synthetic:joy", "-o", session, "-q").returncode == 0
    r = run(
        "fap-play", session, "--model", "morph", "--portrait", tmp_path / "me.json", "-o", tmp_path / "m.mkv"
    )
    assert r.returncode == 0 and frames_in(tmp_path / "m.mkv") == 90
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), 0 * cv2.imread(str(tmp_path / "me.png")))
    r = run("fap-portrait", blank, "-o", tmp_path / "x.json")
    assert r.returncode == 1 and b"no face found" in r.stderr
