"""Tracking with the makers' masses under the two feed-forwards a run offers.

For every built-in scenario of a serial arm, the run end to end twice: with the default
feed-forward (``kv qd + M_jj qdd`` per joint, gravity through the actuators) and with
computed torque (``[sim] computed_torque = true``: inverse dynamics of the commands, the
whole mass matrix and Coriolis terms). Prints the tracking (max and RMS, mm and deg), the
largest share of a motor's limit used, and the verdict of each.

    python benchmarks/feedforward.py
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def main() -> None:
    from kinsim.scenario.load import load_scenario, scenario_files
    from kinsim.scenario.stream import stream_run

    head = (
        f"{'scenario':<26} {'feed-forward':<16} {'trk max':>8} {'trk rms':>8} "
        f"{'rot max':>8} {'torque':>7} {'verdict':<10}"
    )
    print(head)
    print(f"{'':<26} {'':<16} {'[mm]':>8} {'[mm]':>8} {'[deg]':>8} {'[max]':>7}")
    for path in scenario_files(ROOT / "scenarios"):
        sc = load_scenario(path)
        if sc.mechanism.kind != "serial" or sc.ik_solver:
            continue
        for label, ct in (("M_jj diagonal", False), ("computed torque", True)):
            run = dataclasses.replace(sc, sim=dataclasses.replace(sc.sim, computed_torque=ct))
            r = stream_run(run)
            ratio = r.physical.get("max_torque_ratio", math.nan)
            print(
                f"{sc.name:<26} {label:<16} {r.max_tracking * 1e3:>8.3f} "
                f"{r.rms_tracking * 1e3:>8.3f} {math.degrees(r.max_tracking_rot):>8.4f} "
                f"{float(ratio):>7.2f} {r.verdict:<10}"
            )


if __name__ == "__main__":
    main()
