"""A simulation under other settings (``Simulation.with_settings``: what a sweep over the
servos' gains, the timestep, gravity or the integrator runs on) against one built anew
from its MJCF: the same compiled model field for field, the same text, the same run bit
for bit."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
from circle_scenario import puma_circle
from same_bits import assert_same_bits

from kinsim.errors import SettingsError
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import builtin_linkage_names, builtin_robot_names, load_linkage
from kinsim.model.mechanism import Mechanism
from kinsim.physics.harness import Obstacle, Simulation
from kinsim.physics.settings import INTEGRATORS, SimSettings
from kinsim.scenario.load import load_scenario
from kinsim.scenario.pieces import Collect
from kinsim.scenario.stream import stream_run

NAMES = [
    pytest.param(n, marks=pytest.mark.slow) if n == "panda" else n  # ~1.6 s: 7 joints
    for n in (*builtin_robot_names(), *builtin_linkage_names())
]


@pytest.fixture(autouse=True)
def _no_kept_models(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Every model here is written by its rig, none read back (kinsim.physics.stored)."""
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))


def _mechanism(name: str) -> Mechanism:
    return load_linkage(name) if name in builtin_linkage_names() else load_robot(name)


def _fields(obj: object) -> dict[str, bytes]:
    """Every array of a MuJoCo struct (MjModel, its opt, stat, vis parts) as bytes."""
    out: dict[str, bytes] = {}
    for key in dir(obj):
        if key.startswith("_"):
            continue
        value = getattr(obj, key)
        if isinstance(value, np.ndarray):
            out[key] = value.dtype.str.encode() + value.tobytes()
        elif isinstance(value, int | float) and not isinstance(value, bool):
            out[key] = repr(value).encode()
    return out


def _model_bytes(model: object) -> dict[str, bytes]:
    out = {f"model.{k}": v for k, v in _fields(model).items()}
    for part in ("opt", "stat"):
        out |= {f"{part}.{k}": v for k, v in _fields(getattr(model, part)).items()}
    return out


def _other(rng: np.random.Generator, base: SimSettings, serial: bool) -> SimSettings:
    """Random settings: other gains, and (each half the time) another timestep, the
    other gravity, another integrator, the feed-forward off or computed."""
    change: dict[str, object] = {
        "bandwidth": float(base.bandwidth * rng.uniform(0.3, 1.5)),
        "dampratio": float(rng.uniform(0.5, 1.5)),
    }
    if rng.random() < 0.5:
        change["timestep"] = float(base.timestep * rng.choice([0.25, 0.5, 2.0]))
    if rng.random() < 0.5:
        change["gravity"] = not base.gravity
    if rng.random() < 0.5:
        change["integrator"] = str(rng.choice([i for i in INTEGRATORS if i != base.integrator]))
    if rng.random() < 0.5:
        change["feedforward"] = False
    elif serial and rng.random() < 0.5:
        change["computed_torque"] = True
    return dataclasses.replace(base, **change)  # type: ignore[arg-type]


@pytest.mark.parametrize("name", NAMES)
def test_the_model_is_the_one_built_anew(name: str) -> None:
    mech = _mechanism(name)
    base = Simulation(mech)
    rng = np.random.default_rng(sum(map(ord, name)))
    serial = name in builtin_robot_names()
    for _ in range(6):
        settings = _other(rng, base.settings, serial)
        fresh = Simulation(mech, settings)
        tuned = base.with_settings(settings)
        got, want = _model_bytes(tuned.model), _model_bytes(fresh.model)
        assert got.keys() == want.keys()
        differ = sorted(k for k in want if got[k] != want[k])
        assert not differ, f"{name}: {differ}"
        # The model really changed (else the comparison above proves nothing).
        assert got != _model_bytes(base.model)
        assert tuned.xml == fresh.xml
        assert tuned.settings == settings
        np.testing.assert_array_equal(tuned.kv, fresh.kv)
        np.testing.assert_array_equal(tuned.inertia, fresh.inertia)
        np.testing.assert_array_equal(tuned.torque_limits, fresh.torque_limits)
    # The source is untouched.
    assert _model_bytes(base.model) == _model_bytes(Simulation(mech).model)


def test_with_obstacles_it_shares_its_world() -> None:
    ob = Obstacle("box", "block", (0.6, 0.0, 0.1), (0.05, 0.05, 0.05))
    robot = load_robot("puma560")
    base = Simulation(robot, obstacles=[ob])
    world = base.world()
    settings = dataclasses.replace(base.settings, bandwidth=100.0)
    tuned = base.with_settings(settings)
    assert tuned.world() is world
    fresh = Simulation(robot, settings, obstacles=[ob])
    assert _model_bytes(tuned.model) == _model_bytes(fresh.model)
    q = robot.random_q(64, np.random.default_rng(5))
    np.testing.assert_array_equal(tuned.collisions(q), fresh.collisions(q))


def test_a_run_on_it_is_the_same_bit_for_bit(tmp_path: Path) -> None:
    path = tmp_path / "c.toml"
    tables = '[sim]\nbandwidth = 90.0\ndampratio = 0.8\nintegrator = "RK4"\n'
    path.write_text(puma_circle(0.4, 0.05, tables=tables))
    sc = load_scenario(path)
    runs = []
    for sim in (Simulation(sc.simulated, sc.sim), Simulation(sc.simulated).with_settings(sc.sim)):
        sink = Collect()
        stream_run(sc, sim, [sink])
        assert sink.data is not None
        runs.append(sink.data)
    want, got = runs
    assert got.summary == want.summary
    for name in ("q_sim", "body_poses", "tool_sim", "manipulability"):
        assert_same_bits(getattr(got, name), getattr(want, name))
    assert got.errors.keys() == want.errors.keys()
    for key in want.errors:
        assert_same_bits(got.errors[key], want.errors[key])
    # Other gains, another run: the comparison can tell them apart.
    sink = Collect()
    stream_run(sc, Simulation(sc.simulated), [sink])
    assert sink.data is not None
    assert not np.array_equal(sink.data.q_sim, want.q_sim)


def test_computed_torque_of_a_closed_chain_is_refused() -> None:
    base = Simulation(load_robot("planar_3r"))
    assert base.with_settings(base.settings) is base
    chain = Simulation(load_linkage("fivebar"))
    with pytest.raises(SettingsError, match="expected a serial arm"):
        chain.with_settings(dataclasses.replace(chain.settings, computed_torque=True))
