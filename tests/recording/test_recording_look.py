"""Tests that look: built-in runs' recordings rendered by the Rerun viewer (software
rendering, :mod:`kinsim.recording.screenshot`) and checked by their pixels.

What the recording promises a person (issue 21): the verdict's colour at a glance (green
for PASS and EXPECTED-FAIL, red for FAIL), the bounds drawn as red lines on the plots, and
the arm filling a good share of the 3D view: every built-in scenario, and a failing run
beside a passing one. Each shot takes 10-30 s. CI installs Xvfb,
Mesa's software Vulkan and xdotool (``.ci/run``); without them the tests say so and skip.
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import numpy as np
import pytest
from sharing import Shared

from kinsim.jobs.run import run_scenario
from kinsim.recording.screenshot import LAVAPIPE, take
from kinsim.recording.verdict_view import GREEN, RED
from kinsim.scenario.load import load_scenario

ROOT = Path(__file__).resolve().parents[2]
pytestmark = [
    pytest.mark.slow,
    pytest.mark.skipif(
        not (shutil.which("Xvfb") and shutil.which("xdotool") and Path(LAVAPIPE).exists()),
        reason="needs Xvfb, xdotool and Mesa's software Vulkan (apt-get install xvfb "
        "xdotool mesa-vulkan-drivers; .ci/run installs them)",
    ),
]


def _shot(name: str, tmp: Path, tracking: float | None = None) -> np.ndarray:
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    if tracking is not None:
        sc = dataclasses.replace(
            sc, tolerances=dataclasses.replace(sc.tolerances, tracking=tracking)
        )
    run_scenario(sc, tmp, keep="none")
    import matplotlib.image as mpimg

    out = take(tmp / f"{sc.name}.rrd", tmp / f"{sc.name}.png", (1600, 1000))
    image = np.asarray(mpimg.imread(out))
    return np.round(255 * image[..., :3]).astype(int)


def _share(image: np.ndarray, color: tuple[int, int, int], tol: int = 12) -> float:
    """The share of pixels within ``tol`` of ``color`` on every channel."""
    return float((np.abs(image - np.array(color)) <= tol).all(axis=-1).mean())


SCENARIOS = sorted(p.stem for p in (ROOT / "scenarios").glob("*.toml"))


@pytest.mark.parametrize("name", SCENARIOS)
def test_every_scenario_shows_its_verdict_and_bounds(
    name: str, tmp_path: Path, shared: Shared
) -> None:
    """Each built-in scenario's default layout: its verdict's colour, green when the run
    did what its scenario expects (PASS or EXPECTED-FAIL; every built-in one does), and
    the bounds drawn as red lines, the mechanism spanning 40% of the 3D view or more."""
    from kinsim.recording.layout import LIMIT_COLOR

    image = shared.get(("look", name), lambda: _shot(name, tmp_path))
    assert _share(image, GREEN) > 2e-3
    assert _share(image, RED) < _share(image, GREEN) / 4
    right = image[:, image.shape[1] // 2 :]
    rows = (np.abs(right - np.array(LIMIT_COLOR)) <= 20).all(axis=-1).sum(axis=1)
    assert len(np.flatnonzero(rows > 0.15 * right.shape[1] / 2)) >= 2
    assert max(_arm_extent(image)) >= 0.4


@pytest.fixture(scope="module")
def shots(tmp_path_factory: pytest.TempPathFactory, shared: Shared) -> dict[str, np.ndarray]:
    # The default shots are the ones the test above took (10-60 s each): taken once.
    tmp = tmp_path_factory.mktemp("look")
    return {
        "pass": shared.get(("look", "puma_circle"), lambda: _shot("puma_circle", tmp)),
        "fail": _shot("puma_circle", tmp / "tight", tracking=2e-5),
        "expected": shared.get(
            ("look", "ur5e_through_floor"), lambda: _shot("ur5e_through_floor", tmp)
        ),
    }


def test_the_verdict_colour_says_pass_or_fail(shots: dict[str, np.ndarray]) -> None:
    for kind, colour, other in (
        ("pass", GREEN, RED),
        ("expected", GREEN, RED),
        ("fail", RED, GREEN),
    ):
        image = shots[kind]
        # The banner: a block of its colour (a few thousandths of the window at least).
        assert _share(image, colour) > 2e-3, kind
        assert _share(image, other) < _share(image, colour) / 4, kind


def test_bounds_are_drawn_as_red_lines(shots: dict[str, np.ndarray]) -> None:
    from kinsim.recording.layout import LIMIT_COLOR

    for kind, image in shots.items():
        right = image[:, image.shape[1] // 2 :]  # the plots' column
        rows = (np.abs(right - np.array(LIMIT_COLOR)) <= 20).all(axis=-1).sum(axis=1)
        # Several long horizontal red lines (one per bounded plot).
        long_rows = np.flatnonzero(rows > 0.15 * right.shape[1] / 2)
        assert len(long_rows) >= 3, kind


def _arm_extent(image: np.ndarray) -> tuple[float, float]:
    """The share of the 3D view's height and width the links span: kinsim's robot
    material, lit, is a light grey, apart from the dark background, the blue-grey floor
    and the plots."""
    h, w = image.shape[:2]
    view = image[int(0.04 * h) : int(0.54 * h), : w // 2]
    grey = (np.abs(view - view.mean(axis=-1, keepdims=True)) < 10).all(axis=-1)
    bright = view.mean(axis=-1) > 120
    ys, xs = np.nonzero(grey & bright)
    if not len(ys):
        return 0.0, 0.0
    return (ys.max() - ys.min()) / view.shape[0], (xs.max() - xs.min()) / view.shape[1]


def test_the_arm_fills_the_3d_view(shots: dict[str, np.ndarray]) -> None:
    for kind in ("pass", "expected"):
        assert max(_arm_extent(shots[kind])) >= 0.4, (kind, _arm_extent(shots[kind]))
