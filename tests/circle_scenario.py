"""The PUMA 560's circle as a scenario file's text, written once for the tests that need a
short run of their own (scenarios/puma_circle.toml's circle: centre (0.5, 0.1, 0.3) m, the
wrist pointing down), each with its own duration, radius and tables."""

from __future__ import annotations


def puma_circle(
    duration: float,
    radius: float,
    *,
    robot: str = "puma560",
    name: str | None = None,
    turns: int | None = None,
    tables: str = "",
) -> str:
    """The scenario's TOML text: ``duration`` [s], ``radius`` [m], ``turns`` round the circle
    (None: the loader's default), the model ``robot`` (a name or a path), the scenario's
    ``name`` (None: the file's), and ``tables``: more TOML after ``[path]`` (``[ik]``,
    ``[sim]``, ``[tolerances]``)."""
    head = f'robot = "{robot}"\n' + ("" if name is None else f'name = "{name}"\n')
    turn = "" if turns is None else f"turns = {turns}\n"
    return (
        f'{head}angle_unit = "deg"\nlength_unit = "m"\n'
        f'[path]\nkind = "circle"\nduration = {duration!r}\ncenter = [0.5, 0.1, 0.3]\n'
        f"radius = {radius!r}\nrpy = [180.0, 0.0, 0.0]\n{turn}{tables}"
    )
