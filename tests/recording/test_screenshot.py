"""``kinsim.recording.screenshot`` (``benchmarks/rerun_screenshot.sh``): two shots at once on
their own X displays and ports, the pointer off the window, nothing left running."""

from __future__ import annotations

import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from kinsim.errors import RecordingError
from kinsim.recording import screenshot
from kinsim.recording.write import write_recording
from tests.recording.test_record import make_run

TOOLS = all(shutil.which(t) for t in ("Xvfb", "xdotool")) and Path(screenshot.LAVAPIPE).is_file()


def test_size_is_parsed_or_refused() -> None:
    assert screenshot.parse_size("1600x1000") == (1600, 1000)
    for bad in ("1600", "0x100", "1600x99999", "axb"):
        with pytest.raises(RecordingError, match="screenshot: "):
            screenshot.parse_size(bad)


@pytest.mark.slow
def test_a_missing_recording_is_one_line(tmp_path: Path) -> None:
    out = subprocess.run(
        [sys.executable, "-m", "kinsim.recording.screenshot", str(tmp_path / "no.rrd"), "x.png"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert out.returncode == 2
    missing = tmp_path / "no.rrd"
    assert out.stderr.strip() == f"kinsim: error: screenshot: {missing}: no such recording"


def _running(folder: Path) -> list[str]:
    """Command lines of the running processes naming ``folder`` (this test's own; others
    may take screenshots on this machine at the same time)."""
    out = subprocess.run(["ps", "-eo", "args="], capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if str(folder) in line]


@pytest.mark.slow
@pytest.mark.skipif(not TOOLS, reason="needs Xvfb, xdotool and mesa-vulkan-drivers (apt-get)")
def test_two_shots_at_once_are_pictures_and_leave_nothing_running(tmp_path: Path) -> None:
    from PIL import Image

    rec = write_recording(make_run(300, seed=3), tmp_path / "s.rrd")
    with ThreadPoolExecutor(2) as pool:
        shots = list(
            pool.map(lambda k: screenshot.take(rec, tmp_path / f"s{k}.png", (800, 500)), (0, 1))
        )
    for shot in shots:
        pixels = np.asarray(Image.open(shot).convert("RGB"))
        assert pixels.shape[:2] >= (500, 800)
        assert pixels.std() > 10  # a viewer, not a blank window
    assert _running(tmp_path) == []


@pytest.mark.slow
@pytest.mark.skipif(not TOOLS, reason="needs Xvfb, xdotool and mesa-vulkan-drivers (apt-get)")
def test_a_shot_that_times_out_leaves_nothing_running(tmp_path: Path) -> None:
    rec = write_recording(make_run(300, seed=4), tmp_path / "t.rrd")
    with pytest.raises(RecordingError, match=r"no picture after 0\.5 s"):
        screenshot.take(rec, tmp_path / "t.png", (800, 500), timeout_s=0.5)
    assert not (tmp_path / "t.png").exists()
    assert _running(tmp_path) == []
