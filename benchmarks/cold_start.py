"""A first run against a warm one: ``kinsim run``, ``kinsim fk`` and ``kinsim ik``.

Each command runs as a fresh process (as a user starts it), first with an empty
temporary ``NUMBA_CACHE_DIR`` (what a fresh install sees: every kernel a command needs
compiles), then again on that same, now filled, cache (warm), in the same run. Printed:
wall and CPU time (user + sys of the process and its children) of each, the cold/warm
ratio, and the issue's targets (issue 23):

* a cold ``kinsim run`` at most 1.5x a warm one (one scenario, and the whole suite);
* ``kinsim fk`` / ``kinsim ik`` of one pose under 1 s warm and 3 s cold (wall, 2 cores),
  for every built-in serial robot: the closed forms (interpreted in a one-pose process)
  and the Panda (redundant: its numeric seeds run in numpy,
  :mod:`kinsim.ik.numeric.lm_numpy`), with a Panda target that no seed reaches (every
  seed runs all its iterations: the slowest one pose).

Recordings go to a temporary folder. Other work on the machine inflates wall times (the
CPU figures less so): compare ratios measured in the same run.

    python benchmarks/cold_start.py [--scenario puma_circle] [--no-suite] [--one-pose]
                                    [--repeat 1]
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
POSE = "0.4,0.2,0.3,0,1.57,0"
Q = "0.1,0.2,0.3,0.4,0.5,0.6"
ONE_POSE = (
    ("fk puma560", ["fk", "puma560", "--q", Q]),
    ("fk panda", ["fk", "panda", "--q", "0.2,-0.3,0.1,-2.0,0.1,1.8,0.6"]),
    ("ik puma560", ["ik", "puma560", "--pose", POSE]),
    ("ik stanford", ["ik", "stanford", "--pose", "-0.2613,0.0804,0.3301,-0.1213,-0.0784,0.5756"]),
    ("ik ur5e", ["ik", "ur5e", "--pose", "-0.4919,-0.3094,0.4589,2.4527,0.0070,1.6086"]),
    ("ik planar_3r", ["ik", "planar_3r", "--pose", "0.9406,0.5126,0,0,0,0.4"]),
    ("ik planar_rpr", ["ik", "planar_rpr", "--pose", "0.6767,0.1278,0,0,0,-0.1"]),
    ("ik panda (redundant)", ["ik", "panda", "--pose", "0.5,0.1,0.4,3.14159,0,0"]),
    ("ik panda --list", ["ik", "panda", "--pose", "0.5,0.1,0.4,3.14159,0,0", "--list"]),
    ("ik panda unreachable", ["ik", "panda", "--pose", "0.9,0,0.3,0,0,0"]),
)
"""``kinsim fk`` / ``kinsim ik`` of one pose: (row name, arguments). The closed forms'
targets are FK of a configuration within the limits (all reachable); the last Panda
target is beyond its reach, so that each of its 73 seeds runs all 60 iterations."""


@dataclass(frozen=True)
class Timing:
    wall: float
    cpu: float
    code: int
    last_line: str


def timed(argv: list[str], cache: Path, logs: Path) -> Timing:
    """One process of ``kinsim ARGV`` on numba cache ``cache``: wall and CPU seconds."""
    env = {
        **os.environ,
        "NUMBA_CACHE_DIR": str(cache),
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "kinsim", *argv],
        capture_output=True,
        text=True,
        env=env,
        cwd=logs,
        check=False,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    lines = done.stdout.strip().splitlines() or done.stderr.strip().splitlines() or [""]
    if "Traceback" in done.stderr:  # a crash, whatever its exit status
        return Timing(wall, cpu, -1, done.stderr.strip().splitlines()[-1])
    return Timing(wall, cpu, done.returncode, lines[-1])


def measure(name: str, argv: list[str], target: str, repeat: int, check: str | None) -> None:
    """Cold then warm (best of ``repeat`` each) of one command, printed as one row."""
    colds, warms = [], []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as tmp:
            cache, logs = Path(tmp) / "numba", Path(tmp) / "work"
            logs.mkdir()
            colds.append(timed(argv, cache, logs))
            warms.append(timed(argv, cache, logs))
    cold = min(colds, key=lambda t: t.wall)
    warm = min(warms, key=lambda t: t.wall)
    ratio = cold.wall / warm.wall
    print(
        f"{name:<22} {cold.wall:8.2f} {cold.cpu:8.2f} {warm.wall:8.2f} {warm.cpu:8.2f} "
        f"{ratio:6.2f}x  {target}: {verdict(name, cold, warm)}"
    )
    for label, t in (("cold", cold), ("warm", warm)):
        if t.code not in (0, 1) or (check is not None and check not in t.last_line):
            print(f"  {label}: exit {t.code}, last line: {t.last_line}")
        elif check is not None and label == "cold":
            print(f"  cold: {t.last_line}")


def verdict(name: str, cold: Timing, warm: Timing) -> str:
    if name.startswith("run"):
        return "met" if cold.wall <= 1.5 * warm.wall else "MISSED"
    ok = warm.wall < 1.0 and cold.wall < 3.0
    return "met" if ok else "MISSED"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenario", default="puma_circle", help="the one-scenario run")
    parser.add_argument("--no-suite", action="store_true", help="skip the whole suite's run")
    parser.add_argument("--one-pose", action="store_true", help="only the fk / ik rows")
    parser.add_argument("--repeat", type=int, default=1, help="cold/warm pairs; best kept")
    args = parser.parse_args()
    scenarios = ROOT / "scenarios"
    logs = ["--logs", "logs"]
    print(f"cores: {len(os.sched_getaffinity(0))}, load average: {os.getloadavg()[0]:.1f}")
    print(f"{'command':<22} {'cold s':>8} {'cold cpu':>8} {'warm s':>8} {'warm cpu':>8} ratio")
    for name, argv in ONE_POSE:
        measure(name, argv, "< 1 s warm, < 3 s cold", args.repeat, None)
    if args.one_pose:
        print(f"load average after: {os.getloadavg()[0]:.1f}")
        return
    one = str(scenarios / f"{args.scenario}.toml")
    measure(
        f"run {args.scenario}",
        ["run", one, *logs],
        "cold <= 1.5x warm",
        args.repeat,
        "as expected",
    )
    if not args.no_suite:
        files = sorted(str(p) for p in scenarios.glob("*.toml"))
        measure(
            f"run all ({len(files)})",
            ["run", *files, *logs],
            "cold <= 1.5x warm",
            args.repeat,
            "as expected",
        )
    print(f"load average after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
