"""A model file written from a table reads back, with kinsim's own loader, as that table."""

from __future__ import annotations

import math
import tomllib
from dataclasses import replace

import numpy as np
import pytest
from random_dh import random_table

from kinsim.ik.robot import load_robot
from kinsim.model.bounds import MAX_JOINT_ANGLE
from kinsim.model.catalog import builtin_robot_names
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable
from kinsim.model.model_text import model_text
from kinsim.model.modelfile import parse_model
from kinsim.model.transforms import pose_error


def read_back(table: DHTable, **kwargs: list[str]) -> DHTable:
    return parse_model(tomllib.loads(model_text(table, **kwargs)), "written.toml")


def close(a: float, b: float) -> bool:
    """Equal within one unit in the last place (the trip through degrees)."""
    return a == b or abs(a - b) <= 2.0 * math.ulp(max(abs(a), abs(b)))


@pytest.mark.parametrize("name", builtin_robot_names())
def test_builtin_tables_read_back(name: str) -> None:
    table = load_robot(name).table
    back = read_back(table, comments=["a comment"], sources=['somewhere "quoted"'])
    assert back.name == table.name
    assert back.convention is table.convention
    assert back.description == table.description
    assert back.joint_names == table.joint_names
    for r, b in zip(table.rows, back.rows, strict=True):
        assert b.joint_type is r.joint_type
        for key in ("alpha", "a", "d", "theta", "lower", "upper"):
            assert close(getattr(r, key), getattr(b, key)), (name, key)


def test_random_tables_read_back_to_the_same_kinematics() -> None:
    rng = np.random.default_rng(5)
    for _ in range(300):
        table = replace(random_table(rng), description='random, with \\ and " in it')
        back = read_back(table)
        assert back.description == table.description
        q = SerialChain(table).random_q(20, rng)
        err = pose_error(SerialChain(table).fk(q), SerialChain(back).fk(q))
        assert err.position.max() <= 1e-14
        assert err.rotation.max() <= 1e-14
        for r, b in zip(table.rows, back.rows, strict=True):
            assert close(r.lower, b.lower)
            assert close(r.upper, b.upper)


def test_limits_at_the_bound_read_back_within_it() -> None:
    table = load_robot("puma560").table
    edge = math.nextafter(MAX_JOINT_ANGLE, 0.0)
    row = replace(table.rows[0], lower=-edge, upper=edge)
    back = read_back(replace(table, rows=(row, *table.rows[1:])))
    assert abs(back.rows[0].lower) <= MAX_JOINT_ANGLE
