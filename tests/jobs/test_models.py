"""Models shared by a batch's runs (kinsim.jobs.models): one compiled model per plant and
obstacles inside the scope, a copy under each scenario's settings; nothing
shared outside it or across threads; the runs the same as on their own models."""

from __future__ import annotations

import dataclasses
import os
import threading
from pathlib import Path

import pytest
from circle_scenario import puma_circle

from kinsim.errors import ModelFileError
from kinsim.ik.robot import Robot, load_mechanism
from kinsim.jobs.models import share_for_good, shared_models, simulation
from kinsim.physics.harness import Simulation
from kinsim.scenario.load import load_scenario
from kinsim.scenario.spec import Scenario
from kinsim.scenario.stream import stream_run

OBSTACLE = '[[obstacles]]\nkind = "sphere"\nname = "ball"\npos = [0.9, 0.9, 0.9]\nsize = [0.05]\n'


def scenario(tmp_path: Path, name: str, tables: str = "", robot: str = "puma560") -> Scenario:
    path = tmp_path / f"{name}.toml"
    path.write_text(puma_circle(0.3, 0.05, robot=robot, tables=tables))
    return load_scenario(path)


def test_scenarios_of_one_robot_share_its_model(tmp_path: Path) -> None:
    with shared_models():
        a = scenario(tmp_path, "a")
        b = scenario(tmp_path, "b", "[sim]\nbandwidth = 90.0\ngravity = false\n")
        c = scenario(tmp_path, "c")
        d = scenario(tmp_path, "d", "[sim]\ntimestep = 0.002\n")
        e = scenario(tmp_path, "e", OBSTACLE)
        assert a.simulated is b.simulated  # the model file, loaded once
        sa, sb, sc_, sd, se = (simulation(s) for s in (a, b, c, d, e))
        assert sc_ is sa  # the same settings: the same model
        assert sb is not sa
        assert sb.settings == b.sim
        assert sb.world() is sa.world()  # the collision model: the base's
        assert sd is not sa  # another timestep: a copy too
        assert sd.model.opt.timestep == 0.002
        assert sd.world() is sa.world()
        assert se.world() is not sa.world()  # other obstacles: another model
        assert len(se.obstacles) == 1
    # Outside the scope: each its own.
    a2 = scenario(tmp_path, "a")
    assert a2.simulated is not a.simulated
    assert simulation(a2) is not simulation(a2)


def test_another_thread_shares_nothing(tmp_path: Path) -> None:
    got: list[Simulation] = []
    with shared_models():
        a = scenario(tmp_path, "a")
        mine = simulation(a)
        t = threading.Thread(target=lambda: got.append(simulation(a)))
        t.start()
        t.join()
        assert simulation(a) is mine
    assert got[0] is not mine


def test_runs_on_shared_models_are_the_runs_on_their_own(tmp_path: Path) -> None:
    tables = ["", "[sim]\nbandwidth = 90.0\ndampratio = 0.7\n", '[sim]\nintegrator = "Euler"\n']
    alone = []
    for i, t in enumerate(tables):
        sc = scenario(tmp_path, f"s{i}", t)
        alone.append(stream_run(sc, Simulation(sc.simulated, sc.sim, sc.obstacles)).record())
    with shared_models():
        shared = []
        for i, t in enumerate(tables):
            sc = scenario(tmp_path, f"s{i}", t)
            shared.append(stream_run(sc, simulation(sc)).record())
    assert shared == alone
    assert len({r["max_tracking"] for r in alone}) == 3


def test_a_worker_shares_for_its_whole_life(tmp_path: Path) -> None:
    a = scenario(tmp_path, "a")
    got: list[Simulation] = []

    def worker() -> None:  # a thread of its own, as a worker process's main thread
        share_for_good()
        share_for_good()  # once is enough
        got.extend(simulation(load_scenario(a.path)) for _ in range(2))

    t = threading.Thread(target=worker)
    t.start()
    t.join()
    assert got[0] is got[1]
    assert simulation(a) is not simulation(a)  # this thread: still its own


def test_a_fifo_in_the_scope_is_refused_not_read(tmp_path: Path) -> None:
    fifo = tmp_path / "arm.toml"
    os.mkfifo(fifo)
    with shared_models(), pytest.raises(ModelFileError, match="regular file"):
        load_mechanism(fifo)  # would block forever if opened


def test_a_mechanism_that_is_more_than_its_model_gets_its_own(tmp_path: Path) -> None:
    class Wrapped(Robot):  # a user's solver, say
        @property
        def model_text(self) -> str | None:
            return None

    with shared_models():
        a = scenario(tmp_path, "a")
        wrapped = dataclasses.replace(a, plant=Wrapped(a.simulated.table))  # type: ignore[attr-defined]
        assert simulation(wrapped) is not simulation(wrapped)
        assert simulation(a) is simulation(a)
