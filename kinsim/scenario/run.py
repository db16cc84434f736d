"""Run a scenario: path -> plan -> MuJoCo -> measure -> verdict. One path for every
mechanism; recording the result is the next layer's job (:mod:`kinsim.jobs`).

The stages meet in :mod:`kinsim.scenario.stream`, which takes a run in pieces; here
:func:`simulate` keeps every piece and returns the whole run's arrays with its figures.
The stages themselves are plain functions elsewhere: :func:`~kinsim.scenario.plan.plan`
(IK along the path), the :class:`~kinsim.physics.harness.Simulation` (MuJoCo), the rig's
readouts and consistency (:mod:`kinsim.physics.rig`), :func:`~kinsim.scenario.measure.measure`
and :func:`~kinsim.scenario.verdict.judge`.
"""

from __future__ import annotations

from dataclasses import replace

from kinsim.physics.harness import Simulation
from kinsim.scenario.measure import measure, velocities
from kinsim.scenario.pieces import Collect
from kinsim.scenario.result import ScenarioResult
from kinsim.scenario.spec import Scenario
from kinsim.scenario.stream import CHUNK_STEPS, stream_run

__all__ = ["measure", "simulate", "velocities"]


def simulate(
    scenario: Scenario, sim: Simulation | None = None, *, chunk: int = CHUNK_STEPS
) -> ScenarioResult:
    """Run one scenario end to end, without recording it (see :func:`kinsim.jobs.run_scenario`),
    and keep its arrays (:attr:`ScenarioResult.data`; they grow with the run's duration).

    Args:
        scenario: The scenario.
        sim: Its compiled simulation, if one was built already (by a preflight check).
        chunk: Samples per piece of the run (the result does not depend on it).

    A run that MuJoCo cannot finish (it diverged) is a result too: verdict ``fail``, with
    the scenario file, the time, the joint and what to change as its reason, and no data.

    Raises:
        ScenarioError: the scenario cannot be run as written (e.g. an unknown branch).
    """
    keep = Collect()
    result = stream_run(scenario, sim, [keep], chunk=chunk)
    return replace(result, data=keep.data)
