"""Everything about a batch of runs that can be checked before the first physics step.

:func:`prepare` takes every scenario of a ``kinsim run`` and checks, before any of them
runs or touches a log: that no two share a name (they would write the same recording),
that the log folder is a folder kinsim can write, that each model compiles and its servos
are stable at the scenario's settings (:mod:`kinsim.physics.stability`), that each run
fits in memory and its recording on the disk. The compiled simulations are kept for the
runs, so nothing is built twice. On a pool of workers (:func:`kinsim.jobs.parallel.
prepare_on`) the workers compile and check the models, side by side, and keep them for
the runs they get.
"""

from __future__ import annotations

import os
import shutil
import uuid
from dataclasses import dataclass
from pathlib import Path

from kinsim.errors import ParameterError, RecordingError, ScenarioError
from kinsim.jobs.models import simulation
from kinsim.model.memory import available_bytes
from kinsim.physics.harness import Simulation
from kinsim.scenario.spec import Scenario
from kinsim.scenario.stream import CHUNK_STEPS

MEMORY_SHARE = 0.6
"""A run may plan to use at most this share of the memory available when it starts."""
PROCESS_BYTES = 400e6
"""What a run's process holds before its first sample: MuJoCo, dm_control, Rerun, numba
and the compiled IK (measured: ~340 MB)."""
MAP_COST_STEPS = 200_000
"""A workspace map's cost in steps of a run: a run that misses targets measures its path
against its arm's map (:mod:`kinsim.scenario.unreached`), which for a serial arm samples
10^6 configurations (~2.5 s on this machine's core, a run's step ~12 us), unless the
map is kept on disk (:mod:`kinsim.workspace.stored`: read in ~1 ms)."""
BRANCH_COST = 1 / 32
"""What each branch a sample solves beyond a 6-joint arm's eight adds to a step's cost, in
steps: a redundant arm solved at many values of its redundant joint (``[ik] redundancy``)
solves every branch at every value (measured, 2026-12-24: ``panda_redundant_obstacle``,
37 x 8 branches, 3,001 steps, takes 1.06 s, ~350 us a step, where the default suite's
other runs take 6-65 us a step)."""
WIDE_BRANCHES = 8
"""Branches a sample may solve before :data:`BRANCH_COST` counts (a 6-joint closed form's)."""
RECORDED_SAMPLE_BYTES = 60.0
"""Bytes a recorded sample takes per temporal entity (measured: ~35 with Rerun's
row ids, times and compression; 17 entities on the PUMA 560)."""


@dataclass(frozen=True)
class Prepared:
    """A scenario checked for running, and its compiled simulation (None where a worker
    process checked it: the worker compiles its own, :func:`kinsim.jobs.parallel.
    prepare_on`)."""

    scenario: Scenario
    sim: Simulation | None

    @property
    def steps(self) -> int:
        """Samples of the run (one physics step each)."""
        return round(self.scenario.motion.duration / self.scenario.sim.timestep) + 1

    @property
    def cost(self) -> float:
        """What the run is expected to cost, in steps (what hands the longest runs out
        first, :mod:`kinsim.jobs.parallel`): its steps, more a step where a sample solves
        more branches than a 6-joint arm's eight (:data:`BRANCH_COST`: a redundant arm at
        many values of its redundant joint), and :data:`MAP_COST_STEPS` more where it
        expects to leave the workspace and must build its map."""
        mech = self.scenario.mechanism
        wide = max(0, len(mech.branch_labels) - WIDE_BRANCHES)
        cost = self.steps * (1.0 + BRANCH_COST * wide)
        if self.scenario.expect == "unreachable":
            from kinsim.workspace.build import default_map_kept  # ~30 ms: where it may

            if not default_map_kept(mech):
                cost += MAP_COST_STEPS
        return cost


def run_bytes(sim: Simulation, steps: int) -> float:
    """A generous estimate of the memory [bytes] one run holds at its peak.

    A run streams (:mod:`kinsim.scenario.stream`): what it holds is its process, the
    pieces in flight (the trace, every IK branch of every sample and their FK
    verification, the measures: calibrated on the PUMA 560 circle), and the little that
    grows with the run: numeric IK keyframes and the recording's overview paths, a few
    bytes a step.
    """
    nsite, nbody = len(sim.site_names), len(sim.body_names)
    per_sample = 400.0 * (nsite + nbody + len(sim.joint_names)) + 4000.0
    in_flight = min(steps, 3 * CHUNK_STEPS) * per_sample
    return PROCESS_BYTES + in_flight + 8.0 * steps


def recording_bytes(sc: Scenario, sim: Simulation, steps: int) -> float:
    """A generous estimate of the size [bytes] of a run's recording, as its ``[record]``
    table decimates it (``benchmarks/long_run.py`` measures the real size)."""
    kept = steps / sc.record.stride(sc.sim.timestep) + 1
    entities = len(sim.body_names) + 10  # tool, target, command points; joints; errors
    errors = steps * 4 * RECORDED_SAMPLE_BYTES if sc.record.errors == "full" else 0.0
    return 2e6 + kept * entities * RECORDED_SAMPLE_BYTES + errors


def check_logs(folder: Path) -> None:
    """The log folder exists (or is created) and takes a new file; else one line."""
    try:
        if folder.exists() and not folder.is_dir():
            raise RecordingError(f"{folder}: --logs: expected a folder, got a file")
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / f".kinsim-probe.{os.getpid()}.{uuid.uuid4().hex}"
        try:
            probe.write_bytes(b"")
        finally:  # a signal's exception (Ctrl-C, SIGTERM) right after the write, too
            probe.unlink(missing_ok=True)
    except RecordingError:
        raise
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise RecordingError(
            f"{folder}: --logs: cannot write recordings there ({reason})"
        ) from None


def prepare(scenarios: list[Scenario], logs: Path | None) -> list[Prepared]:
    """Check every scenario for running, in order, before any runs (see the module)."""
    check_names(scenarios)
    if logs is not None:
        check_logs(logs)
    out = []
    memory = available_bytes()
    need_disk = 0.0
    for sc in scenarios:
        check_mechanism(sc)
        sim = simulation(sc)
        est = estimate(sc, sim)
        check_memory(sc, est, memory)
        need_disk += est.disk
        out.append(Prepared(sc, sim))
    check_disk(logs, need_disk)
    return out


@dataclass(frozen=True)
class Estimate:
    """What one scenario's run needs: its steps, memory [bytes] and recording [bytes]."""

    steps: int
    memory: float
    disk: float


def check_names(scenarios: list[Scenario]) -> None:
    """No two scenarios share a name (they would write the same recording)."""
    seen: dict[str, Scenario] = {}
    for sc in scenarios:
        if sc.name in seen:
            raise ScenarioError(
                sc.path,
                "name",
                f"expected a unique scenario name; {sc.name!r} is also the name of "
                f"{seen[sc.name].path} (both would write {sc.name}.rrd)",
            )
        seen[sc.name] = sc


def check_mechanism(sc: Scenario) -> None:
    """A mechanism's own check (a user's IK function must import)."""
    early = getattr(sc.mechanism, "preflight", None)
    if early is not None:
        try:
            early()
        except ParameterError as exc:
            raise ScenarioError(sc.path, exc.field, exc.reason) from None


def estimate(sc: Scenario, sim: Simulation) -> Estimate:
    """Check that ``sim``'s servos are stable at the scenario's settings; what its run
    needs (:func:`run_bytes`, :func:`recording_bytes`)."""
    _check_stability(sc, sim)
    steps = round(sc.motion.duration / sc.sim.timestep) + 1
    return Estimate(steps, run_bytes(sim, steps), recording_bytes(sc, sim, steps))


def check_memory(sc: Scenario, est: Estimate, memory: float) -> None:
    """The run fits in :data:`MEMORY_SHARE` of ``memory`` [bytes]."""
    if est.memory > MEMORY_SHARE * memory:
        raise ScenarioError(
            sc.path,
            "path.duration",
            f"{est.steps:,} steps would need about {est.memory / 1e9:.1f} GB of memory, "
            f"{memory / 1e9:.1f} GB is available: shorten the path or lengthen sim.timestep",
        )


def check_disk(logs: Path | None, need: float) -> None:
    """The recordings, ``need`` bytes in all, fit on the disk of ``logs``."""
    if logs is None:
        return
    free = float(shutil.disk_usage(logs).free)
    if need > free:
        raise RecordingError(
            f"{logs}: --logs: the recordings need about {need / 1e6:.0f} MB, "
            f"{free / 1e6:.0f} MB is free there"
        )


def _check_stability(sc: Scenario, sim: Simulation) -> None:
    s = sc.sim
    st = sim.stability()
    if st.stable:
        return
    raise ScenarioError(
        sc.path,
        "sim.bandwidth",
        f"the servos would diverge: with sim.timestep = {s.timestep:g} s and the "
        f"{s.integrator} integrator, the stiffest servo mode ({st.w_max:.4g} rad/s, joint "
        f"{st.joint}) is unstable; lower sim.bandwidth to at most {st.max_bandwidth:.4g} "
        f"rad/s or sim.timestep to at most {st.max_timestep:.3g} s"
        + (", or use implicitfast" if s.integrator in ("Euler", "RK4") else ""),
    )
