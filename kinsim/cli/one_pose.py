"""Robots for the commands that compute one pose and end (``kinsim fk``, ``kinsim ik``).

Such a process never wins back what numba costs: importing it and loading the machine
code of the closed-form IK kernels takes ~1.2 s, compiling them on an empty cache ~15 s of
CPU, while one pose takes milliseconds with the same kernels interpreted. Where kinsim is
the program (the ``kinsim`` script, ``python -m kinsim``; not a library or a test calling
:func:`kinsim.cli.main` in its own process), the kernels imported from here on run
interpreted (:func:`kinsim.model.jit.interpret`): the same code, the same numbers. A
numeric IK (the Panda's, a redundant arm's 73 seeds) runs its seeds all at once in numpy
(:mod:`kinsim.ik.numeric.lm_numpy`, the kernel's operations to the bit): one sample at a
time, interpreted, they would take seconds.
"""

from __future__ import annotations

import sys
from pathlib import Path

from kinsim.ik.robot import Robot, load_mechanism
from kinsim.ik.robot import load_robot as _load_robot
from kinsim.model import jit

__all__ = ["load_mechanism", "load_robot"]


def kinsim_is_the_program() -> bool:
    """Whether this process is kinsim's command line (it ends after one command)."""
    program = sys.modules.get("__main__")
    spec = getattr(program, "__spec__", None)
    if spec is not None and spec.name == "kinsim.__main__":
        return True
    return Path(getattr(program, "__file__", None) or "").name == "kinsim"


def load_robot(name_or_path: str | Path) -> Robot:
    """:func:`kinsim.ik.robot.load_robot` for a command of one pose (see the module)."""
    if kinsim_is_the_program():
        jit.interpret()
    return _load_robot(name_or_path)
