"""Load a scenario file and run it from Python: IK plans the path, MuJoCo simulates it,
the simulated tool is compared with analytic FK, and the verdict says whether all agree.

The scenario is the committed ``scenarios/puma_circle.toml`` (the PUMA 560 drawing a
0.1 m circle in 4 s). Nothing is written: ``logs=None`` skips the ``.rrd`` recording
(``kinsim run puma_circle`` writes ``logs/puma_circle.rrd``).

Run: ``python examples/scenario_from_python.py`` (exit 0 when the verdict is the expected one).
"""

from __future__ import annotations

import sys
from pathlib import Path

import kinsim

SCENARIO = Path(__file__).resolve().parents[1] / "scenarios" / "puma_circle.toml"


def main() -> int:
    scenario = kinsim.load_scenario(SCENARIO)
    result = kinsim.run_scenario(scenario, logs=None)
    print(f"{result.name} on {result.robot}: {result.steps} steps")
    print(f"  consistency {result.max_consistency:.1e} m (simulated sites vs analytic FK)")
    print(f"  tracking    {result.max_tracking * 1e3:.3f} mm max (tool vs FK of the commands)")
    print(f"  task        {result.max_task * 1e3:.3f} mm max (tool vs the Cartesian target)")
    print(f"  IK failures {result.ik_failures}, branch switches {result.branch_switches}")
    for reason in result.reasons:
        print(f"  {reason}")
    print(f"verdict: {result.verdict} (expected {result.expected})")
    return 0 if result.ok else 1


if __name__ == "__main__":
    sys.exit(main())
