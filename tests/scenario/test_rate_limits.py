"""Scenarios judge their commands against joint speed, acceleration and jerk limits:
a fast joint path breaks the Panda's published limits, and the verdict says where."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from kinsim.cli import main

FAST = """robot = "panda"
angle_unit = "deg"
length_unit = "m"

[path]
kind = "joint"
duration = {duration}
waypoints = [[0, -20, 0, -120, 0, 100, 45], [60, -20, 0, -120, 0, 100, 45]]

[limits]
{limits}
"""


def _run(tmp_path: Path, capsys: pytest.CaptureFixture[str], **fields: str) -> dict[str, object]:
    path = tmp_path / "fast.toml"
    path.write_text(FAST.format(**fields))
    main(["run", str(path), "--json", "--logs", str(tmp_path / "logs")])
    out = json.loads(capsys.readouterr().out)
    results = out["results"] if isinstance(out, dict) else out
    return dict(results[0])


@pytest.mark.slow
def test_a_fast_joint_path_breaks_the_published_velocity_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 60 deg of joint 1 in 0.5 s, quintic: peak speed 60 deg * 1.875 / 0.5 s = 225 deg/s
    # = 3.93 rad/s (by hand), above Franka's 2.175 rad/s, at mid-path (t = 0.25 s).
    r = _run(tmp_path, capsys, duration="0.5", limits='velocity = "model"')
    assert r["verdict"] == "fail"
    (reason,) = [x for x in r["reasons"] if "velocity limit" in x]  # type: ignore[union-attr]
    assert "panda_joint1" in reason or "joint1" in reason
    t = float(reason.split("t = ")[1].split(" s")[0])
    assert 0.0 < t < 0.25  # the first breach, before the peak
    motion = r["motion"]
    assert motion["max_velocity_fraction"] == pytest.approx(3.927 / 2.175, rel=1e-3)  # type: ignore[index]


def test_the_same_path_slower_keeps_to_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 3 s: peak 0.654 rad/s, 30% of the limit; acceleration and jerk well inside too.
    r = _run(
        tmp_path,
        capsys,
        duration="3.0",
        limits='velocity = "model"\nacceleration = "model"\njerk = "model"',
    )
    assert r["verdict"] == "pass", r["reasons"]
    motion = r["motion"]
    assert motion["max_velocity_fraction"] == pytest.approx(0.6545 / 2.175, rel=1e-3)  # type: ignore[index]


def test_explicit_limits_in_the_files_units(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 100 deg/s for every joint: the 3 s path peaks at 37.5 deg/s, the 0.5 s one at 225.
    slow = _run(tmp_path, capsys, duration="3.0", limits="velocity = 100")
    assert slow["verdict"] == "pass"
    fast = _run(tmp_path, capsys, duration="0.5", limits="velocity = 100")
    assert fast["verdict"] == "fail"
    assert any("rad/s > 1.74533 rad/s" in x for x in fast["reasons"])  # type: ignore[union-attr]
