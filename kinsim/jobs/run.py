"""One scenario run, simulated and recorded; its baseline compared or rewritten.

The recording layer (Rerun, ~0.6 s to import, and the workspace pictures) is loaded by a
run that records or keeps a baseline, not by one that does neither (``kinsim run
--no-record``, a sweep's worker): ``tests/jobs/test_run_imports.py``.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from kinsim.errors import RecordingError
from kinsim.model import jit
from kinsim.physics.harness import Simulation
from kinsim.scenario.pieces import Collect, Sink
from kinsim.scenario.result import RunData, ScenarioResult
from kinsim.scenario.spec import Scenario
from kinsim.scenario.stream import Progress, stream_run

if TYPE_CHECKING:
    from kinsim.recording.baseline import BaselineTap, Difference

VIEWER_PORT = 9876
"""The live viewer's port: Rerun's default (:data:`kinsim.recording.stream.VIEWER_PORT`)."""


def run_scenario(
    scenario: Scenario,
    logs: Path | None = Path("logs"),
    *,
    spawn: bool = False,
    viewer_port: int = VIEWER_PORT,
    sim: Simulation | None = None,
    keep: str = "full",
    progress: Progress | None = None,
    workspace: bool = False,
) -> ScenarioResult:
    """Run one scenario end to end and write ``logs/<name>.rrd`` (``logs=None``: no file).

    The run streams in pieces (:func:`kinsim.scenario.stream.stream_run`): its recording
    is written as it goes, decimated by the scenario's ``[record]`` table. A run that
    diverged has a failed verdict and no recording (the previous one stays). Kernels that
    compile during the run (a first run on an empty numba cache, :mod:`kinsim.model.jit`)
    are not counted in its wall time: they are the installation's cost, not the run's.

    Args:
        scenario: The scenario.
        logs: Folder of the recording, or None.
        spawn: Stream the recording to a live viewer too, while it runs.
        viewer_port: The live viewer's port (one already listening there is used).
        sim: The scenario's compiled simulation, if a preflight check built it.
        keep: What :attr:`ScenarioResult.data` keeps: ``"full"`` every sample (memory
            grows with the run), ``"baseline"`` a baseline's samples, ``"none"`` nothing.
        progress: Called after each piece with the samples done and the run's samples.
        workspace: Overlay the cross-section of the mechanism's workspace map through the
            path in the recording (:func:`kinsim.jobs.workspace.run_overlay`).

    Raises:
        ScenarioError: the scenario cannot be run as written (e.g. an unknown branch).
        RecordingError: the recording cannot be written.
    """
    sinks: list[Sink] = []
    recorder = None
    if logs is not None:
        from kinsim.jobs.workspace import run_overlay
        from kinsim.recording.stream import RecordingSink

        # The overlay is cut through the path as the recording kept it (an overview).
        overlay = (lambda points: run_overlay(scenario.mechanism, points)) if workspace else None
        recorder = RecordingSink(
            Path(logs) / f"{scenario.name}.rrd",
            spawn=spawn,
            overlay=overlay,
            viewer_port=viewer_port,
        )
        sinks.append(recorder)
    holder: Collect | BaselineTap | None = None
    if keep == "full":
        holder = Collect()
    elif keep == "baseline":
        from kinsim.recording.baseline import BaselineTap

        holder = BaselineTap()
    if holder is not None:
        sinks.append(holder)
    jit.watch()
    compiling = jit.seconds()
    result = stream_run(scenario, sim, sinks, progress=progress)
    compile_s = jit.seconds() - compiling
    if compile_s > 0.0:
        result = replace(result, wall_time=max(0.0, result.wall_time - compile_s))
    data = None if holder is None else holder.data
    if recorder is None or recorder.written is None:
        return replace(result, data=data)
    return replace(result, data=data, recording=str(recorder.written), record_time=recorder.seconds)


TIMING_KEYS = ("wall_time", "record_time")
"""Summary figures a baseline comparison ignores: they differ from run to run."""


def _data(result: ScenarioResult) -> RunData:
    if result.data is None:
        raise RecordingError(f"{result.name}: the run kept no data to compare or record")
    return result.data


def baseline_differences(result: ScenarioResult, folder: Path) -> list[Difference]:
    """How a run differs from its committed baseline ``folder/<name>.rrd``; empty if not."""
    if result.data is None:
        note = "the run produced no data to compare (" + "; ".join(result.reasons) + ")"
        return [Difference(result.name, "run", None, "", "", 0.0, note)]
    from kinsim.recording.baseline import compare_to_baseline

    return compare_to_baseline(
        _data(result), folder / f"{result.name}.rrd", ignore_summary=TIMING_KEYS
    )


def update_baseline(result: ScenarioResult, folder: Path) -> bool:
    """Rewrite the baseline of a run if it differs (or is missing); True if written.

    Rerun stamps row ids and times into every file: only a baseline that changed is
    rewritten, so that an unchanged one is not a new binary in the history.
    """
    target = folder / f"{result.name}.rrd"
    if target.is_file() and not baseline_differences(result, folder):
        return False
    from kinsim.recording.write import write_recording

    folder.mkdir(parents=True, exist_ok=True)
    write_recording(_data(result), target, baseline=True)
    return True
