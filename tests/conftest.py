import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED = ROOT.parent / "shared"
CORPUS = SHARED / "corpus"


def corpus_file(*parts: str) -> Path:
    """A file of the shared corpus of other tools' files; the test skips, saying why, where it is absent."""
    path = CORPUS.joinpath(*parts)
    if not path.is_file():
        pytest.skip(f"corpus file {path} is absent (the shared corpus sits beside the repository in CI)")
    return path


#: A neutral face in millimetres (x toward the face's left, y up): the points the FAPU are measured on.
POINTS = {
    "3.1": (32, 40, 0),
    "3.3": (32, 28, 0),
    "3.5": (32, 34, 0),
    "3.6": (-32, 34, 0),
    "9.15": (0, -6, 10),
    "2.2": (0, -24, 8),
    "8.3": (26, -25, 5),
    "8.4": (-26, -25, 5),
}


@pytest.fixture
def no_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        yield
