"""How much memory the machine has free: what plans of large allocations are checked against."""

from __future__ import annotations

import math


def available_bytes() -> float:
    """Memory available to a new allocation [bytes] (``MemAvailable``), or inf if unknown."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    return math.inf
