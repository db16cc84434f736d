"""Generated model texts kept on disk (kinsim.physics.stored): a simulation made from a
kept text is the one its rig writes anew, field for field; another model, settings,
obstacles, kind or MuJoCo gives another file; a damaged file, an unwritable folder or a
mechanism that is more than its model never gives a wrong model."""

from __future__ import annotations

import dataclasses
import pickle
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import builtin_linkage_names, builtin_robot_names, load_linkage
from kinsim.model.mechanism import Mechanism
from kinsim.physics import stored
from kinsim.physics.harness import Obstacle, Simulation
from kinsim.physics.rigs import rig_for
from kinsim.physics.settings import INTEGRATORS, SimSettings

NAMES = [
    pytest.param(n, marks=pytest.mark.slow) if n == "panda" else n
    for n in (*builtin_robot_names(), *builtin_linkage_names())
]
BOX = Obstacle("box", "crate", (0.6, -0.3, 0.2), (0.1, 0.2, 0.15), (0.1, 0.0, 0.3))


@pytest.fixture(autouse=True)
def cache_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache" / "kinsim" / "models"


def _mechanism(name: str) -> Mechanism:
    return load_linkage(name) if name in builtin_linkage_names() else load_robot(name)


def _arrays(model: Any) -> dict[str, bytes]:
    """Every array and number of a compiled model and of its options, as bytes."""
    out: dict[str, bytes] = {}
    for owner, prefix in ((model, ""), (model.opt, "opt."), (model.stat, "stat.")):
        for key in dir(owner):
            if key.startswith("_"):
                continue
            value = getattr(owner, key)
            if isinstance(value, np.ndarray):
                out[prefix + key] = value.dtype.str.encode() + value.tobytes()
            elif isinstance(value, int | float) and not isinstance(value, bool):
                out[prefix + key] = repr(value).encode()
    return out


def _same(got: Simulation, want: Simulation) -> None:
    assert got.xml == want.xml
    assert got.actuated_names == want.actuated_names
    assert got.inertia.dtype == want.inertia.dtype
    assert got.inertia.tobytes() == want.inertia.tobytes()
    assert got.kv.tobytes() == want.kv.tobytes()
    assert _arrays(got.model) == _arrays(want.model)


class _Counted:
    """Counts the rig builds of one mechanism kind (a kept text is read, not built)."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, mech: Mechanism) -> None:
        self.calls = 0
        rig = type(rig_for(mech))
        real = rig.build

        def build(this: Any, settings: SimSettings) -> Any:
            self.calls += 1
            return real(this, settings)

        monkeypatch.setattr(rig, "build", build)


def _settings(rng: np.random.Generator, base: SimSettings) -> SimSettings:
    return dataclasses.replace(
        base,
        bandwidth=float(base.bandwidth * rng.uniform(0.3, 1.5)),
        dampratio=float(rng.uniform(0.5, 1.5)),
        timestep=float(base.timestep * rng.choice([0.5, 1.0, 2.0])),
        gravity=bool(rng.random() < 0.5),
        integrator=str(rng.choice(list(INTEGRATORS))),
    )


@pytest.mark.parametrize("name", NAMES)
def test_a_kept_model_is_the_model_built_anew(
    name: str, cache_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    mech = _mechanism(name)
    counted = _Counted(monkeypatch, mech)
    rng = np.random.default_rng(sum(map(ord, name)))
    base = rig_for(mech).default_settings
    cases = [(base, ()), (_settings(rng, base), ()), (_settings(rng, base), (BOX,))]
    built = [Simulation(mech, s, obs) for s, obs in cases]
    assert counted.calls == len(cases)
    assert len(list(cache_home.glob("*.pkl"))) == len(cases)
    # Another object of the same model, as another process has: read, not built.
    again = _mechanism(name)
    for (settings, obstacles), want in zip(cases, built, strict=True):
        got = Simulation(again, settings, obstacles)
        _same(got, want)
    assert counted.calls == len(cases)
    # And what was kept is what the rig writes with no cache at all.
    monkeypatch.setenv("XDG_CACHE_HOME", str(cache_home / "elsewhere"))
    for (settings, obstacles), want in zip(cases, built, strict=True):
        _same(Simulation(again, settings, obstacles), want)
    assert counted.calls == 2 * len(cases)


def test_another_model_settings_obstacles_kind_or_mujoco_is_another_file(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    robot = load_robot("planar_3r")
    rows = list(robot.table.rows)
    rows[1] = dataclasses.replace(rows[1], a=rows[1].a + 1e-12)
    nudged = Robot(dataclasses.replace(robot.table, rows=tuple(rows)))
    s = SimSettings()

    class Kind(Robot):  # another kind of the same model: its rig may build another one
        pass

    moved = dataclasses.replace(BOX, pos=(0.6, -0.3, 0.2 + 1e-12))
    files = [
        stored.model_file(robot, s, ()),
        stored.model_file(nudged, s, ()),
        stored.model_file(robot, dataclasses.replace(s, bandwidth=s.bandwidth + 1e-9), ()),
        stored.model_file(robot, dataclasses.replace(s, gravity=False), ()),
        stored.model_file(robot, s, (BOX,)),
        stored.model_file(robot, s, (moved,)),
        stored.model_file(Kind(robot.table), s, ()),
    ]
    with monkeypatch.context() as mp:
        mp.setattr(stored.mujoco, "__version__", "0.0.0")
        files.append(stored.model_file(robot, s, ()))
    assert None not in files
    assert len(set(files)) == len(files)
    assert stored.model_file(load_robot("planar_3r"), SimSettings(), ()) == files[0]


def test_a_mechanism_that_is_more_than_its_model_is_not_kept(
    cache_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    robot = load_robot("planar_3r")

    class Wrapped(Robot):  # a user's solver, say: more than the table says
        @property
        def model_text(self) -> str | None:
            return None

    assert stored.model_file(Wrapped(robot.table), SimSettings(), ()) is None
    counted = _Counted(monkeypatch, robot)
    want = Simulation(robot)
    for _ in range(2):
        _same(Simulation(Wrapped(robot.table)), want)
    assert counted.calls == 3
    assert [p.name for p in cache_home.glob("*.pkl")] == [
        stored.model_file(robot, want.settings, ()).name  # type: ignore[union-attr]
    ]


def test_a_damaged_file_is_written_again(cache_home: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    robot = load_robot("planar_3r")
    want = Simulation(robot)
    (path,) = cache_home.glob("*.pkl")
    counted = _Counted(monkeypatch, robot)
    good = path.read_bytes()
    other_type = pickle.dumps({"xml": want.xml})
    for n, damage in enumerate((b"", b"not a pickle", good[:100], other_type), start=1):
        path.write_bytes(damage)
        _same(Simulation(robot), want)
        assert counted.calls == n
        assert path.read_bytes() == good  # replaced whole
        _same(Simulation(robot), want)
        assert counted.calls == n
    assert not any(cache_home.glob(".tmp-*"))


def test_an_unwritable_cache_builds_every_time(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # its models folder cannot be made
    robot = load_robot("planar_3r")
    counted = _Counted(monkeypatch, robot)
    want = Simulation(robot)
    _same(Simulation(robot), want)
    assert counted.calls == 2
    assert blocker.read_text() == ""


def test_a_with_settings_copy_writes_the_text_of_its_settings(cache_home: Path) -> None:
    robot = load_robot("puma560")
    other = dataclasses.replace(SimSettings(), bandwidth=90.0, gravity=False)
    copy = Simulation(robot).with_settings(other)
    assert copy.xml == Simulation(robot, other).xml
    assert copy.xml != Simulation(robot).xml


_DM_PROBE = """
import json, sys
from kinsim.ik.robot import load_robot
from kinsim.physics.harness import Simulation
from kinsim.physics.settings import SimSettings
Simulation(load_robot("puma560"), SimSettings())
before = "dm_control.mjcf" in sys.modules
from kinsim.physics import engine
engine.mjcf.RootElement(model="probe")
print(json.dumps([before, "dm_control.mjcf" in sys.modules]))
"""


@pytest.mark.slow
def test_a_simulation_from_a_kept_text_imports_no_dm_control(cache_home: Path) -> None:
    """dm_control's mjcf (~0.13 s of a process's start-up) is imported where a model is
    written, not where its kept text is read; ``engine.mjcf`` imports it on first use."""
    import json
    import os
    import subprocess
    import sys

    env = {**os.environ, "XDG_CACHE_HOME": str(cache_home.parents[1])}

    def probe() -> list[bool]:
        done = subprocess.run(
            [sys.executable, "-c", _DM_PROBE],
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
            env=env,
        )
        got: list[bool] = json.loads(done.stdout.splitlines()[-1])
        return got

    assert probe() == [True, True]  # an empty cache: the model is written (and kept)
    assert any(cache_home.iterdir())
    assert probe() == [False, True]  # read from the kept text: no dm_control until asked
