"""``kinsim view --web`` opened in a real headless Chromium (Debian's ``chromium``, driven by
Python's playwright over the DevTools protocol): the address it prints loads the recording
with software rendering, and the page shows the posed robot and the verdict's text: the 3D
view (top left) shows several DH frames apart (a posed chain, not all at the origin), the
verdict panel (below it, on the left) lines of text."""

from __future__ import annotations

import io
import os
import re
import shutil
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from numpy.typing import NDArray
from scipy import ndimage

from kinsim.recording.screenshot import free_port

# Flags for Chromium as root with no GPU: WebGL through SwiftShader, nothing fetched.
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--use-angle=swiftshader",
    "--use-gl=angle",
    "--enable-unsafe-swiftshader",
    "--enable-webgl",
    "--ignore-gpu-blocklist",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
LOAD_S = 300.0  # [s] 45-90 s to load a recording here; a loaded machine takes longer
VIEWPORT = {"width": 1600, "height": 1000}

# DH frames' x axes seen apart: 2-4 marks on the PUMA circle (coincident frames and the
# labels at their origins overlap some), at most one while the transforms are still on
# their way (the links then sit unposed at the origin).
MIN_AXIS_BLOBS = 2
# The chain's grey geometry, connected, spans this share of the 3D view's height when posed
# (0.47-0.50 seen on the PUMA circle); its links alone, at the origin, 0.26.
MIN_ROBOT_HEIGHT = 0.38
# Lines of text in the verdict's panels: titles and "No data available." / "(empty)" make 4;
# the verdict with its figures 13.
MIN_TEXT_LINES = 7


@dataclass(frozen=True)
class WebView:
    axis_blobs: int  # separate red (x axis) marks in the 3D view
    robot_height: float  # height of the largest grey shape / the 3D view's height
    text_lines: int  # lines of text in the verdict panels' area

    @property
    def posed(self) -> bool:
        return self.axis_blobs >= MIN_AXIS_BLOBS and self.robot_height >= MIN_ROBOT_HEIGHT

    @property
    def verdict_text(self) -> bool:
        return self.text_lines >= MIN_TEXT_LINES


def analyse(rgb: NDArray[np.uint8]) -> WebView:
    """Measure a ``(H, W, 3)`` screenshot of the whole viewer page: the 3D view is its top
    left, the verdict panels below it on the left (the recording's layout)."""
    img = rgb.astype(np.int16)
    h, w = img.shape[:2]
    view = img[int(0.04 * h) : int(0.58 * h), : int(0.48 * w)]
    r, g, b = view[..., 0], view[..., 1], view[..., 2]
    # The frames' x axes are a pinkish red, ~(240, 48, 96); the worst-error marker and its
    # label, drawn before the transforms arrive, are a plain red (g ~ b): not counted.
    red = (r > 200) & (g < 100) & (b > 70) & (b - g > 25)
    labels, n = ndimage.label(ndimage.binary_dilation(red, iterations=2))
    sizes = ndimage.sum(red, labels, range(1, n + 1)) if n else np.zeros(0)
    # Robot: grey with little colour, unlike the view's background.
    spread = view.max(axis=2) - view.min(axis=2)
    lum = view.mean(axis=2)
    robot = (spread < 18) & (np.abs(lum - np.median(lum)) > 25) & (lum > 40) & (lum < 200)
    shapes, count = ndimage.label(robot)
    height = 0.0
    if count:
        largest = 1 + int(np.argmax(ndimage.sum(robot, shapes, range(1, count + 1))))
        rows = np.nonzero((shapes == largest).any(axis=1))[0]
        height = float(rows[-1] - rows[0] + 1) / view.shape[0]
    panel = img[int(0.6 * h) : int(0.97 * h), : int(0.28 * w)].mean(axis=2)
    ink = np.abs(panel - np.median(panel)) > 90
    inked = ink.sum(axis=1) >= 3
    # Lines of text: runs of inked rows.
    lines = int(np.count_nonzero(inked[1:] & ~inked[:-1]) + int(inked[0]))
    return WebView(int(np.count_nonzero(sizes >= 40)), height, lines)


def chromium() -> str | None:
    """A Chromium executable: $KINSIM_CHROMIUM, Debian's binary, or one on PATH."""
    named = os.environ.get("KINSIM_CHROMIUM")
    if named:
        return named
    # Debian's /usr/bin/chromium is a shell launcher; the binary behind it takes the flags.
    if Path("/usr/lib/chromium/chromium").is_file():
        return "/usr/lib/chromium/chromium"
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return None


def test_pixel_checks_refuse_a_blank_page() -> None:
    """The loading screen (one colour) shows neither a robot nor a verdict."""
    for shade in (0, 40, 255):
        seen = analyse(np.full((1000, 1600, 3), shade, np.uint8))
        assert not seen.posed
        assert not seen.verdict_text


def test_pixel_checks_refuse_links_at_one_place() -> None:
    """Unposed, the links overlap at the origin (a short grey shape) and every frame's x axis
    is drawn on the same spot (one red mark); posed, they stand apart."""
    page = np.full((1000, 1600, 3), 250, np.uint8)
    page[300:420, 300:360] = 120  # the links, stacked
    page[330:336, 330:460] = (240, 48, 96)  # one arrow drawn six times
    seen = analyse(page)
    assert (seen.axis_blobs, seen.posed) == (1, False)
    page[100:500, 300:330] = 120  # a standing chain
    for y in (120, 220, 320):
        page[y : y + 6, 340:460] = (240, 48, 96)
    assert analyse(page).posed


@pytest.fixture(scope="module")
def puma_circle(tmp_path_factory: pytest.TempPathFactory) -> Path:
    logs = tmp_path_factory.mktemp("web-logs")
    subprocess.run(
        [sys.executable, "-m", "kinsim", "run", "puma_circle", "--logs", str(logs)],
        check=True,
        capture_output=True,
        timeout=300,
        env={**os.environ, "MUJOCO_GL": "egl"},
    )
    return logs / "puma_circle.rrd"


@pytest.fixture
def served(puma_circle: Path) -> Iterator[tuple[str, int]]:
    """The address `kinsim view --web` prints, and its web port, while it serves."""
    web, grpc = free_port(), free_port()
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    cmd = [sys.executable, "-m", "kinsim", "view", str(puma_circle), "--web"]
    cmd += ["--web-port", str(web), "--grpc-port", str(grpc)]
    with subprocess.Popen(
        cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        try:
            assert proc.stdout is not None
            line = proc.stdout.readline()
            match = re.search(r"(http://127\.0\.0\.1:\d+/\S*)", line)
            assert match, line
            yield match.group(1), web
        finally:
            proc.terminate()
            proc.communicate(timeout=30)
    with pytest.raises(ConnectionRefusedError):
        socket.create_connection(("127.0.0.1", web), timeout=1).close()


@pytest.mark.slow
@pytest.mark.skipif(
    chromium() is None,
    reason="no Chromium found (apt-get install chromium, or set KINSIM_CHROMIUM)",
)
def test_view_web_shows_the_posed_robot_and_verdict_in_headless_chromium(
    served: tuple[str, int], tmp_path: Path
) -> None:
    exe = chromium()
    assert exe is not None
    from PIL import Image
    from playwright.sync_api import TimeoutError as PageBusy
    from playwright.sync_api import sync_playwright

    address, _ = served
    assert "renderer=webgl" in address  # WebGPU crashes on software rendering
    shot = tmp_path / "view_web.png"
    start = time.monotonic()
    seen: WebView | None = None
    with sync_playwright() as pw:
        browser = pw.chromium.launch_persistent_context(
            str(tmp_path / "profile"),  # a fresh profile
            executable_path=exe,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport=VIEWPORT,
        )
        try:
            page = browser.new_page()
            page.goto(address, timeout=60_000)
            while time.monotonic() - start < LOAD_S:
                time.sleep(3)
                try:  # a page busy loading may not paint within the default 30 s
                    png = page.screenshot(timeout=90_000)
                except PageBusy:
                    continue
                seen = analyse(np.asarray(Image.open(io.BytesIO(png)).convert("RGB")))
                if seen.posed and seen.verdict_text:
                    shot.write_bytes(png)
                    break
            else:
                shot.write_bytes(page.screenshot(timeout=90_000))
        finally:
            browser.close()
    took = time.monotonic() - start
    keep = os.environ.get("KINSIM_SHOTS")  # a folder to keep the picture in, to look at it
    if keep:
        shutil.copy(shot, Path(keep) / shot.name)
    assert seen is not None
    assert seen.posed, f"no posed robot after {took:.0f} s: {seen} (see {shot})"
    assert seen.verdict_text, f"no verdict text after {took:.0f} s: {seen} (see {shot})"
    print(f"loaded in {took:.0f} s: {seen}")
