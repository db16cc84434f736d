"""The verdict banner of a recording: the headline word and its detail in white on the
verdict's colour, drawn without matplotlib (whose import took ~0.6 s of the first
recording of every process)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from kinsim.recording.verdict_view import GREEN, RED, banner

CASES = [
    ({"verdict": "pass", "expected": "pass"}, GREEN, "PASS"),
    ({"verdict": "collision", "expected": "collision"}, GREEN, "EXPECTED-FAIL"),
    ({"verdict": "torque", "expected": "pass"}, RED, "FAIL"),
]


def _white_columns(image: np.ndarray, rows: slice) -> np.ndarray:
    white = (image[rows] >= 235).all(axis=-1)
    return np.flatnonzero(white.any(axis=0))


@pytest.mark.parametrize(("summary", "colour", "word"), CASES, ids=[c[2] for c in CASES])
def test_the_word_and_detail_are_white_on_the_verdict_colour(
    summary: dict[str, str], colour: tuple[int, int, int], word: str
) -> None:
    image = banner(summary)
    assert image.shape == (120, 720, 3)
    assert image.dtype == np.uint8
    background = (image == np.array(colour, dtype=np.uint8)).all(axis=-1)
    assert background.mean() > 0.8
    assert background[:, -50:].all()  # nothing drawn at the far right
    word_cols = _white_columns(image, slice(15, 75))
    detail_cols = _white_columns(image, slice(85, 110))
    assert len(word_cols)
    assert len(detail_cols)
    # Both start at the left margin (3 % of the width) ...
    assert 15 <= word_cols[0] <= 30
    assert 15 <= detail_cols[0] <= 30
    # ... and the word is drawn at its size (~28 px a letter in DejaVu Sans Bold, 47 px).
    width = word_cols[-1] - word_cols[0]
    assert 20 * len(word) <= width <= 36 * len(word), (word, width)


def test_other_sizes_scale_the_text() -> None:
    small = banner(CASES[0][0], width=360, height=60)
    assert small.shape == (60, 360, 3)
    big_word = _white_columns(banner(CASES[0][0]), slice(15, 75))
    small_word = _white_columns(small, slice(7, 38))
    ratio = (small_word[-1] - small_word[0]) / (big_word[-1] - big_word[0])
    assert 0.4 <= ratio <= 0.6


def test_drawing_a_banner_imports_no_matplotlib() -> None:
    code = (
        "import sys\n"
        "from kinsim.recording.verdict_view import banner\n"
        "banner({'verdict': 'pass', 'expected': 'pass'})\n"
        "print('matplotlib' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"
