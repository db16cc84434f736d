"""Default workspace maps kept on disk (kinsim.workspace.stored): a map read back is the
map built anew, field for field; a changed model, a wrapper, a damaged file or an
unwritable folder never gives a wrong map."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from kinsim.ik.redundant_path import RedundantRobot
from kinsim.ik.robot import Robot, load_robot
from kinsim.model.catalog import load_linkage
from kinsim.model.mechanism import Mechanism
from kinsim.workspace import build, stored
from kinsim.workspace.build import default_map, workspace_map
from kinsim.workspace.kinds import mapper_for
from kinsim.workspace.map import WorkspaceMap


@pytest.fixture(autouse=True)
def cache_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    return tmp_path / "cache" / "kinsim" / "maps"


def same(a: Any, b: Any, where: str = "map") -> None:
    """Equal field for field (arrays bit for bit, NaN where the other has NaN); the build
    time aside."""
    if dataclasses.is_dataclass(a) and not isinstance(a, type):
        assert type(a) is type(b), where
        for f in dataclasses.fields(a):
            if f.name != "seconds":
                same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert isinstance(b, np.ndarray), where
        assert a.dtype == b.dtype, where
        assert a.shape == b.shape, where
        assert np.array_equal(a, b, equal_nan=a.dtype.kind == "f"), where
    else:
        assert a == b, where


def builder(mech: Mechanism, calls: list[int]) -> Any:
    samples = mapper_for(mech).scenario_samples

    def build_it() -> WorkspaceMap:
        calls.append(1)
        return workspace_map(mech, samples=samples, seed=0)

    return samples, build_it


def refuse() -> WorkspaceMap:
    raise AssertionError("built again: the kept map was not read")


@pytest.mark.parametrize(
    "name", ["planar_3r", pytest.param("ur5e", marks=pytest.mark.slow), "fivebar"]
)
def test_a_kept_map_is_the_map_built_anew(name: str, cache_home: Path) -> None:
    load = load_linkage if name == "fivebar" else load_robot
    mech = load(name)
    calls: list[int] = []
    samples, build_it = builder(mech, calls)
    first = stored.stored_map(mech, samples, 0, build_it)
    assert calls == [1]
    assert len(list(cache_home.glob("*.pkl"))) == 1
    again = load(name)  # another object of the same model, as another process has
    got = stored.stored_map(again, samples, 0, refuse)
    same(got, first)
    same(got, workspace_map(again, samples=samples, seed=0))


def test_default_map_reads_what_another_object_of_the_model_kept() -> None:
    want = default_map(load_robot("planar_3r"))
    build_calls: list[int] = []
    original = build.workspace_map

    def counted(*args: Any, **kwargs: Any) -> WorkspaceMap:
        build_calls.append(1)
        return original(*args, **kwargs)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(build, "workspace_map", counted)
        got = default_map(load_robot("planar_3r"))
    assert build_calls == []
    same(got, want)


def test_another_model_seed_or_count_is_another_file() -> None:
    robot = load_robot("planar_3r")
    rows = list(robot.table.rows)
    rows[1] = dataclasses.replace(rows[1], a=rows[1].a + 1e-12)
    nudged = Robot(dataclasses.replace(robot.table, rows=tuple(rows)))
    files = {
        stored.map_file(robot, 1000, 0),
        stored.map_file(nudged, 1000, 0),
        stored.map_file(robot, 1000, 1),
        stored.map_file(robot, 1001, 0),
    }
    assert None not in files
    assert len(files) == 4
    assert stored.map_file(load_robot("planar_3r"), 1000, 0) == stored.map_file(robot, 1000, 0)


def test_a_mechanism_that_is_more_than_its_model_is_not_kept(cache_home: Path) -> None:
    robot = load_robot("planar_3r")

    class Wrapped(Robot):  # a user's solver, say: more than the table says
        @property
        def model_text(self) -> str | None:
            return None

    assert stored.map_file(Wrapped(robot.table), 1000, 0) is None
    panda = load_robot("panda")
    assert stored.map_file(RedundantRobot(panda.table, np.zeros(3)), 1000, 0) is None
    calls: list[int] = []
    stored.stored_map(Wrapped(robot.table), 1000, 0, _counted(robot, calls))
    stored.stored_map(Wrapped(robot.table), 1000, 0, _counted(robot, calls))
    assert calls == [1, 1]
    assert not cache_home.exists()


def _small(mech: Mechanism, seed: int = 0) -> WorkspaceMap:
    return workspace_map(mech, samples=2000, seed=seed)


def _counted(mech: Mechanism, calls: list[int]) -> Any:
    def build_it() -> WorkspaceMap:
        calls.append(1)
        return _small(mech)

    return build_it


def test_a_damaged_file_is_built_again_and_replaced(cache_home: Path) -> None:
    robot = load_robot("planar_3r")
    want = stored.stored_map(robot, 2000, 0, lambda: _small(robot))
    (path,) = cache_home.glob("*.pkl")
    for damage in (b"", b"not a pickle", path.read_bytes()[:100]):
        path.write_bytes(damage)
        calls: list[int] = []
        got = stored.stored_map(robot, 2000, 0, _counted(robot, calls))
        assert calls == [1]
        same(got, want)
        same(stored.stored_map(robot, 2000, 0, refuse), want)


def test_an_unwritable_cache_leaves_the_map_in_memory(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocker))  # its maps folder cannot be made
    robot = load_robot("planar_3r")
    got = stored.stored_map(robot, 2000, 0, lambda: _small(robot))
    same(got, _small(robot))
    assert not any(tmp_path.glob(".tmp-*"))


def test_only_the_most_recently_used_maps_are_kept(
    cache_home: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(stored.MAPS, "kept", 2)
    robot = load_robot("planar_3r")
    for seed in range(4):
        stored.stored_map(
            robot, 2000, seed, lambda s=seed: workspace_map(robot, samples=2000, seed=s)
        )  # type: ignore[misc]
    kept = {p.name for p in cache_home.glob("*.pkl")}
    assert kept == {stored.map_file(robot, 2000, s).name for s in (2, 3)}  # type: ignore[union-attr]
    assert not any(cache_home.glob(".tmp-*"))
