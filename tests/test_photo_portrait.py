"""A photograph rigged by itself for the morph: the face landmarker places the feature points."""

import cv2
import numpy as np
import pytest

from fap.frame import FapSequence, Frame
from fap.io import write
from players.portrait import load_portrait

from .test_cli import run

skimage_data = pytest.importorskip("skimage.data", reason="scikit-image (the test extra) has the photograph")


@pytest.fixture(scope="module")
def astronaut(tmp_path_factory):
    path = tmp_path_factory.mktemp("photo") / "astronaut.png"
    cv2.imwrite(str(path), cv2.cvtColor(skimage_data.astronaut(), cv2.COLOR_RGB2BGR))
    return path


def test_fap_portrait_rigs_a_photograph_by_the_landmarker(astronaut, tmp_path):
    r = run("fap-portrait", astronaut, "-o", tmp_path / "me.json")
    assert r.returncode == 0 and b"from the face landmarker" in r.stderr, r.stderr
    portrait = load_portrait(tmp_path / "me.json")
    pupils = np.array([portrait.points["3.5"], portrait.points["3.6"]])
    assert pupils[0, 0] > pupils[1, 0]  # the face's own left eye is on the image's right
    assert np.abs(pupils.mean(0) - (226, 104)).max() < 6  # where the astronaut's eyes are
    chin, nose = portrait.points["2.1"], portrait.points["9.3"]
    assert chin[1] > nose[1] + 40


def test_a_photograph_given_to_fap_play_moves_and_keeps_its_teeth(astronaut, tmp_path):
    frames = [Frame.from_faps({}, index=0), Frame.from_faps({3: 500.0}, index=1)]
    write(FapSequence(frames, fps=10.0), tmp_path / "s.fap")
    out = tmp_path / "frames"
    r = run(
        "fap-play",
        tmp_path / "s.fap",
        "--model",
        "morph",
        "--portrait",
        astronaut,
        "--size",
        "512x512",
        "-o",
        f"{out}/",
    )
    assert r.returncode == 0, r.stderr
    neutral, opened = (cv2.imread(str(p)) for p in sorted(out.iterdir()))
    photo = cv2.imread(str(astronaut))
    assert np.array_equal(neutral, photo)  # the neutral frame is the photograph, bit for bit

    # Her smile shows teeth between the lips at neutral: with the jaw open they stay (stretched with the
    # opening, not painted over by the mouth's dark inside, which shows only where the lips part further).
    def teeth(image):
        mouth = image[130:180, 195:252].astype(int)  # the lips: 2.5 at x 204, 2.4 at 243, y 139-155
        return int((mouth.min(axis=2) > 170).sum())

    assert teeth(opened) >= teeth(neutral) > 300, (teeth(opened), teeth(neutral))
