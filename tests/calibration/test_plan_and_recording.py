"""Planning beats random configurations on observability; the recording holds the
residual vectors before and after at each measured configuration and the report."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from rerun.chunk import RrdReader

import kinsim
from kinsim.calibration import calibrate, read_measurements
from kinsim.calibration.plan import plan
from kinsim.calibration.report import report_lines
from kinsim.recording.calibration import (
    AFTER,
    BEFORE,
    MEASURED,
    REPORT,
    magnification,
    write_calibration,
)

GOOD = Path(__file__).parents[1] / "data" / "calibration" / "puma560_positions.csv"


def test_plan_is_more_observable_than_random() -> None:
    robot = kinsim.load_robot("puma560")
    result = plan(robot, 40, seed=1)
    assert result.q.shape == (40, 6)
    assert robot.within_limits(result.q).all()
    assert result.observability > 1.05 * result.random_observability
    assert len({tuple(row) for row in result.q}) == 40
    assert plan(robot, 40, seed=1).q.tolist() == result.q.tolist()  # deterministic


def _static(path: Path) -> dict[str, dict[str, list]]:
    out: dict[str, dict[str, list]] = {}
    for chunk in RrdReader(path).stream():
        batch = chunk.to_record_batch()
        cols = out.setdefault(chunk.entity_path.lstrip("/"), {})
        for name in batch.schema.names:
            cols[name] = batch.column(name).to_pylist()
    return out


def test_recording_holds_residuals_and_report(tmp_path: Path) -> None:
    robot = kinsim.load_robot("puma560")
    meas = read_measurements(GOOD, robot)
    cal = calibrate(robot, meas)
    lines = report_lines(cal, str(GOOD))
    path = write_calibration(robot, cal, lines, tmp_path / "cal.rrd")
    data = _static(path)
    factor = magnification(float(np.linalg.norm(cal.position_before, axis=1).max()), robot.reach)
    for entity, res in ((BEFORE, cal.position_before), (AFTER, cal.position_after)):
        cols = data[entity]
        vec = np.array(next(v for k, v in cols.items() if k.endswith("vectors"))[-1])
        org = np.array(next(v for k, v in cols.items() if k.endswith("origins"))[-1])
        np.testing.assert_allclose(vec, np.asarray(res) * factor, atol=1e-5)  # float32
        np.testing.assert_allclose(org + vec, meas.position, atol=1e-5)
    pts = np.array(next(v for k, v in data[MEASURED].items() if k.endswith("positions"))[-1])
    assert pts.shape == (40, 3)
    text = next(v for k, v in data[REPORT].items() if k.endswith("text"))[-1][0]
    assert f"magnified {factor:g}x" in text
    assert "joint1.d: indistinguishable from base.z" in text
    assert magnification(1e-3, 1.0) == 100.0
    assert magnification(3e-3, 1.0) == 50.0
