"""Time writing a 2,000-step recording (PUMA 560, 7 bodies) against per-step logging.

Run: /tmp/venv/bin/python benchmarks/bench_record.py [--steps 2000]
Prints the columnar write time (first call, including Rerun's import; then the median and
minimum of warm calls, and the process CPU time over all threads, which shared cores
disturb less), the baseline-mode write time, file sizes, and the ratio against logging the
same data with one ``rec.log`` per step, measured in the same run.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from kinsim.ik.robot import load_robot
from kinsim.physics.geoms import Geom
from kinsim.recording.entities import body_entity
from kinsim.recording.write import write_recording
from kinsim.scenario.events import Event
from kinsim.scenario.result import RunData


def synthetic_run(steps: int) -> RunData:
    """A PUMA 560 sweep: FK frames as body poses, small synthetic errors."""
    robot = load_robot("puma560")
    rng = np.random.default_rng(0)
    t = np.arange(steps) * 0.002
    q = 0.5 * np.sin(2 * np.pi * 0.3 * t[:, None] + rng.uniform(0, 1, robot.dof))
    frames = robot.fk_all(q)
    tool = robot.fk(q)[:, :3, 3]
    bodies = tuple(f"link{i}" for i in range(frames.shape[1]))
    geoms = tuple(Geom(b, "capsule", (0.04, 0.1, 0.0)) for b in bodies)
    err = np.abs(1e-4 * rng.standard_normal(steps))
    return RunData(
        scenario="bench",
        robot="puma560",
        scenario_source="name = 'bench'\n",
        time=t,
        joint_names=tuple(f"j{i + 1}" for i in range(robot.dof)),
        q_cmd=q,
        q_sim=q + 1e-4,
        body_names=bodies,
        body_poses=frames,
        geoms=geoms,
        target_path=tool,
        tool_cmd=tool,
        tool_sim=tool + 1e-5,
        errors={"consistency": err * 1e-10, "tracking": err, "tracking_rot": err, "task": err},
        manipulability=np.abs(np.sin(t)),
        events=(Event(float(t[steps // 2]), "branch_switch", "0 -> 1"),),
        summary={"max_tracking": float(err.max()), "verdict": "pass"},
    )


def per_step(data: RunData, path: Path) -> None:
    """The slow way columnar logging replaces: one ``rec.log`` per entity per step."""
    import rerun as rr

    from kinsim.model.transforms import matrix_to_quat

    rec = rr.RecordingStream("kinsim-bench")
    rec.save(path)
    quats = np.roll(matrix_to_quat(data.body_poses[..., :3, :3]), -1, axis=-1)
    for k, t in enumerate(data.time):
        rec.set_time("sim_time", duration=float(t))
        rec.log("joints/q_cmd", rr.Scalars(data.q_cmd[k]))
        rec.log("joints/q_sim", rr.Scalars(data.q_sim[k]))
        for name, series in data.errors.items():
            rec.log(f"errors/{name}", rr.Scalars(series[k]))
        rec.log("singularity/manipulability", rr.Scalars(data.manipulability[k]))
        for b, body in enumerate(data.body_names):
            rec.log(
                body_entity(body),
                rr.Transform3D(
                    translation=data.body_poses[k, b, :3, 3],
                    quaternion=rr.Quaternion(xyzw=quats[k, b]),
                ),
            )
        rec.log("world/tool_sim", rr.Points3D([data.tool_sim[k]]))
    rec.flush()
    rec.disconnect()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    data = synthetic_run(args.steps)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        t0 = time.perf_counter()
        write_recording(data, out / "first.rrd")
        first = time.perf_counter() - t0
        warm, cpu = [], []
        for i in range(args.repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            write_recording(data, out / f"full{i}.rrd")
            warm.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        base = []
        for i in range(args.repeats):
            t0 = time.perf_counter()
            write_recording(data, out / f"base{i}.rrd", baseline=True)
            base.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        per_step(data, out / "per_step.rrd")
        slow = time.perf_counter() - t0
        full_mb = (out / "full0.rrd").stat().st_size / 1e6
        base_kb = (out / "base0.rrd").stat().st_size / 1e3
    med, med_base = statistics.median(warm), statistics.median(base)
    print(f"steps: {args.steps}, bodies: {len(data.body_names)}, joints: {len(data.joint_names)}")
    print(f"columnar write, first call (incl. rerun import): {1e3 * first:8.1f} ms")
    print(f"columnar write, warm median of {args.repeats}:          {1e3 * med:8.1f} ms")
    print(
        f"columnar write, warm min / CPU time median:     {1e3 * min(warm):8.1f} ms"
        f" / {1e3 * statistics.median(cpu):.1f} ms (all threads)"
    )
    print(f"baseline write, warm median of {args.repeats}:          {1e3 * med_base:8.1f} ms")
    print(f"per-step rec.log (same data, fewer entities):   {1e3 * slow:8.1f} ms")
    print(f"ratio columnar / per-step:                      {med / slow:8.4f}")
    print(f"share of a 1 s run (warm):                      {100 * med:8.1f} %")
    print(f"file size: full {full_mb:.2f} MB, baseline {base_kb:.0f} kB")


if __name__ == "__main__":
    main()
