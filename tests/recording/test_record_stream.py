"""Recording as a run streams: what the [record] table keeps, read back from the file and
compared with the run's full arrays (kept by the same stream)."""

from __future__ import annotations

import itertools
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from kinsim.physics.harness import Simulation
from kinsim.recording.read import read_layout, read_recording
from kinsim.recording.stream import NAN_NOT_JUDGED, RecordingSink, recorded
from kinsim.recording.window_max import WindowMax, window_best
from kinsim.scenario.load import load_scenario
from kinsim.scenario.pieces import Collect
from kinsim.scenario.spec import RecordSettings
from kinsim.scenario.stream import stream_run
from tests.recording.test_layout import view_angles

ROOT = Path(__file__).resolve().parents[2]


def window_reference(values: np.ndarray, stride: int, nan_is_worst: bool) -> np.ndarray:
    """Index of the first largest value of each interval, NaN ranked as the rules say."""
    out = []
    for lo in range(0, len(values), stride):
        w = values[lo : lo + stride]
        nan = np.isnan(w)
        if nan_is_worst and nan.any():
            out.append(lo + int(np.argmax(nan)))
        elif nan.all():
            out.append(lo)
        else:
            out.append(lo + int(np.nanargmax(w)))
    return np.array(out)


@pytest.mark.parametrize("nan_is_worst", [True, False])
def test_window_maxima_in_any_pieces(nan_is_worst: bool) -> None:
    rng = np.random.default_rng(5)
    for _ in range(30):
        n, stride = int(rng.integers(1, 400)), int(rng.integers(1, 40))
        values = rng.choice([0.0, 1.0, 2.0, 3.0], n) + rng.random(n) * (rng.random() < 0.5)
        values[rng.random(n) < 0.05] = np.nan
        time = np.arange(n) * 0.01
        cuts = np.unique(np.r_[0, rng.integers(0, n, int(rng.integers(0, 12))), n])
        w = WindowMax(stride, n, nan_is_worst)
        got_t, got_v = [], []
        for a, b in itertools.pairwise(cuts):
            t, v = w.add(int(a), time[a:b], values[a:b])
            got_t += list(t)
            got_v += list(v)
        k = window_reference(values, stride, nan_is_worst)
        np.testing.assert_array_equal(got_t, time[k])
        np.testing.assert_array_equal(got_v, values[k])


@pytest.mark.parametrize("nan_key", [np.inf, -np.inf])
def test_window_kernel_equals_numpy_reductions(
    nan_key: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    # The compiled one-pass kernel and numpy's reductions pick the same samples: ties
    # (the first), NaN, infinities and signed zeros included.
    import numba  # noqa: F401  (the kernel compiles once numba is loaded)

    from kinsim.recording import window_max

    rng = np.random.default_rng(11)
    for _ in range(200):
        n, stride = int(rng.integers(1, 300)), int(rng.integers(1, 50))
        start = int(rng.integers(0, 500))
        values = rng.choice([0.0, -0.0, 1.0, 2.0, np.inf, -np.inf, np.nan], n)
        values += rng.random(n) * (rng.random() < 0.3)
        compiled = window_best(values, start, stride, nan_key)
        with monkeypatch.context() as m:
            m.setattr(window_max, "_compiled", lambda: None)
            reference = window_best(values, start, stride, nan_key)
        assert window_max._compiled() is not None
        np.testing.assert_array_equal(compiled[0], reference[0])
        np.testing.assert_array_equal(compiled[1], reference[1])


def record_and_keep(name: str, settings: RecordSettings, tmp: Path, chunk: int = 997) -> tuple:
    sc = load_scenario(ROOT / "scenarios" / f"{name}.toml")
    sc = replace(sc, record=settings)
    keep = Collect()
    sink = RecordingSink(tmp / f"{name}.rrd")
    result = stream_run(
        sc, Simulation(sc.simulated, sc.sim, sc.obstacles), [sink, keep], chunk=chunk
    )
    assert keep.data is not None
    assert sink.written is not None
    return sc, result, keep.data, read_recording(sink.written)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["puma_leaves_workspace", "puma_branch_tour"])
def test_decimated_recording_keeps_every_worst_case(name: str, tmp_path: Path) -> None:
    sc, result, data, rec = record_and_keep(name, RecordSettings(rate=37.0), tmp_path)
    stride = sc.record.stride(sc.sim.timestep)
    assert stride == round(1 / (37.0 * sc.sim.timestep))
    k = recorded(0, result.steps, stride, result.steps)
    assert k[-1] == result.steps - 1
    assert np.all(np.diff(k[:-1]) == stride)
    np.testing.assert_allclose(rec["joints/q_sim"].time, data.time[k], atol=1e-9)
    np.testing.assert_array_equal(rec["joints/q_sim"].values, data.q_sim[k])
    np.testing.assert_array_equal(rec["singularity/manipulability"].values, data.manipulability[k])
    np.testing.assert_allclose(rec["world/tool_sim"].values, data.tool_sim[k], atol=1e-6)
    for key, series in data.errors.items():
        want = window_reference(series, stride, nan_is_worst=key not in NAN_NOT_JUDGED)
        np.testing.assert_array_equal(rec[f"errors/{key}"].values, series[want], err_msg=key)
        np.testing.assert_allclose(rec[f"errors/{key}"].time, data.time[want], atol=1e-9)
    # The reported maxima are in the recording, exactly.
    assert float(np.nanmax(rec["errors/consistency"].values)) == result.max_consistency
    assert float(np.nanmax(rec["errors/tracking"].values)) >= result.max_tracking
    assert rec.summary == result.record()
    assert [(e.time, e.kind) for e in rec.events] == [
        (pytest.approx(e.time, abs=1e-9), e.kind) for e in result.events
    ]
    # Markers sit at the sample at (or just after) each event.
    for kind in {e.kind for e in result.events}:
        events = [e for e in result.events if e.kind == kind]
        at = np.clip(np.searchsorted(data.time, [e.time for e in events]), 0, len(data.time) - 1)
        where = data.target_path if kind == "unreachable" else data.tool_cmd
        got = rec.static[f"world/markers/{kind}"]["Points3D:positions"][0]
        np.testing.assert_allclose(got, where[at], atol=1e-6)


@pytest.mark.slow
def test_full_rate_recording_is_every_step(tmp_path: Path) -> None:
    _, _, data, rec = record_and_keep(
        "puma_circle", RecordSettings(rate=1e5, errors="full"), tmp_path
    )
    np.testing.assert_array_equal(rec["joints/q_cmd"].values, data.q_cmd)
    for key, series in data.errors.items():
        np.testing.assert_array_equal(rec[f"errors/{key}"].values, series)
    import rerun.chunk

    (strip,) = [
        c.to_record_batch().column("LineStrips3D:strips").to_pylist()[0][0]
        for c in rerun.chunk.RrdReader(rec.path).stream()
        if c.entity_path.lstrip("/") == "world/paths/tool_sim"
    ]
    np.testing.assert_allclose(strip, data.tool_sim, atol=1e-6)


@pytest.mark.slow
def test_default_recording_grows_by_tens_of_bytes_a_step(tmp_path: Path) -> None:
    sc = load_scenario(ROOT / "scenarios" / "puma_circle.toml")
    sizes = []
    for duration in (2.0, 6.0):
        run = replace(sc, motion=replace(sc.motion, duration=duration))
        sink = RecordingSink(tmp_path / f"{duration}.rrd")
        stream_run(run, None, [sink])
        assert sink.written is not None
        sizes.append(sink.written.stat().st_size)
    per_step = (sizes[1] - sizes[0]) / 4000
    # 50 Hz of a 1 kHz run: about 30 bytes a step (benchmarks/long_run.py measures it),
    # i.e. about 110 MB an hour.
    assert 5 < per_step < 55, per_step


@pytest.mark.slow
def test_streamed_recording_holds_the_tools_motion_and_a_framed_layout(tmp_path: Path) -> None:
    # Every step recorded (rate above the step rate): the series are the run's own.
    _, result, data, rec = record_and_keep("puma_circle", RecordSettings(rate=1e6), tmp_path)
    for kind, unit in (("speed", "[m/s]"), ("acc", "[m/s²]"), ("jerk", "[m/s³]")):
        series = rec[f"motion/{kind}"]
        np.testing.assert_allclose(series.time, data.time, atol=1e-9)
        names = rec.static[f"motion/{kind}"]["SeriesLines:names"][0]
        for col, source in enumerate(("cmd", "sim")):
            # The summary's maximum is the maximum of the recorded series, exactly.
            got = float(np.nanmax(series.values[:, col]))
            assert got == result.motion[f"max_tool_{kind}_{source}"]
            assert source in str(names[col])
            assert unit in str(names[col])
    (robot,) = [v for v in read_layout(tmp_path / "puma_circle.rrd") if v.kind == "3D"]
    assert robot.eye is not None
    eye, target = np.array(robot.eye[0]), np.array(robot.eye[1])
    points = data.body_poses[..., :3, 3].reshape(-1, 3)
    angles = view_angles(eye, target, points)
    assert np.degrees(angles.max()) < 27.5
    assert rec.static["meta/report"]["TextDocument:text"][0][0].startswith("# PASS")
