"""numba's BLAS and LAPACK modules loaded without the rest of scipy.linalg
(kinsim.model.jit.load_blas): a process that loads kinsim's compiled kernels imports no
``scipy.linalg`` package, its LAPACK calls (the general 6R method) still give every
solution, a later ``import scipy.linalg`` works on the same modules, and where anything is
not as expected nothing is left half loaded."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
import types
from pathlib import Path
from typing import Any

import pytest

from kinsim.model import jit

_PROBE = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    if sys.argv[1] == "6r-first":
        import kinsim.ik.general_6r.lapack  # LAPACK's addresses taken, nothing else loaded
    import kinsim.model.jit as jit
    if sys.argv[1] == "without":
        jit.load_blas = lambda: False  # numba's own import, as before
    from kinsim.model.pose_kernels import pose_errors
    eye = np.eye(4)[None]
    if sys.argv[1] != "6r-first":
        pose_errors(eye, eye)  # the process's first compiled kernel: numba's target loads
    first = "scipy.linalg" in sys.modules
    # A general 6R arm (no closed-form family): its solver calls LAPACK from compiled code
    # (its module takes LAPACK's addresses as it is imported).
    from kinsim.ik.robot import Robot
    from kinsim.model.dh import DHRow, DHTable
    rng = np.random.default_rng(7)
    rows = tuple(DHRow("R", rng.uniform(-3, 3), rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5),
                       rng.uniform(-3, 3)) for _ in range(6))
    robot = Robot(DHTable("general", "modified", rows))
    q = robot.random_q(5, rng)
    found = []
    for qk, t in zip(q, robot.fk(q)):
        sol = robot.ik(t)
        gap = np.abs(np.remainder(sol.all_q - qk + np.pi, 2 * np.pi) - np.pi).max(axis=1)
        found.append(bool(sol.method == "algebraic:general_6r" and gap.min() < 1e-6))
    after = "scipy.linalg" in sys.modules
    blas = sys.modules.get("scipy.linalg.cython_blas")
    lapack = sys.modules.get("scipy.linalg.cython_lapack")
    import scipy.linalg
    import scipy.linalg.cython_blas as blas_again
    from scipy.linalg import cython_lapack as lapack_again
    same = blas_again is blas and lapack_again is lapack
    solved = scipy.linalg.solve(np.array([[2.0, 0.0], [0.0, 4.0]]), np.array([2.0, 2.0]))
    print(json.dumps({"first": first, "after": after, "found": found,
                      "same": bool(same and blas is not None), "solved": solved.tolist()}))
    """
)


def _probe(mode: str) -> dict[str, Any]:
    done = subprocess.run(
        [sys.executable, "-c", _PROBE, mode],
        capture_output=True,
        text=True,
        timeout=300,
        check=True,
        cwd=Path(__file__).resolve().parents[2],
    )
    out: dict[str, Any] = json.loads(done.stdout.splitlines()[-1])
    return out


@pytest.mark.slow
def test_kernels_load_without_scipy_linalg_and_lapack_still_solves() -> None:
    now = _probe("with")
    assert now["first"] is False  # no scipy.linalg package after the first kernel
    assert now["after"] is False  # nor after the general 6R method's LAPACK calls
    assert now["found"] == [True] * 5  # every original configuration among the solutions
    assert now["same"] is True  # a later import of scipy.linalg shares the modules
    assert now["solved"] == [1.0, 0.5]


@pytest.mark.slow
def test_a_general_6r_arm_first_imports_no_scipy_linalg() -> None:
    """The general 6R method's module takes LAPACK's addresses as it is imported, before
    any kernel is compiled or loaded: it loads the two modules the same short way."""
    got = _probe("6r-first")
    assert got["after"] is False
    assert got["found"] == [True] * 5


@pytest.mark.slow
def test_without_it_numba_imports_scipy_linalg() -> None:
    """The control: numba's own import loads the package (what the test above rules out)."""
    before = _probe("without")
    assert before["first"] is True
    assert before["found"] == [True] * 5


@pytest.fixture
def clean_modules(monkeypatch: pytest.MonkeyPatch) -> dict[str, Any]:
    """sys.modules itself (what the import statement reads) without scipy.linalg and its
    BLAS modules; every entry changed is restored after the test."""
    for name in [n for n in sys.modules if n == "scipy.linalg" or n.startswith("scipy.linalg.")]:
        monkeypatch.delitem(sys.modules, name)
    return sys.modules


def _answer(modules: dict[str, Any]) -> bool:
    """:func:`jit.load_blas`'s answer, asserting that it left ``modules`` as they were."""
    before = dict(modules)
    got = jit.load_blas()
    assert dict(modules) == before
    return got


def _fake_scipy(monkeypatch: pytest.MonkeyPatch, folder: Path) -> None:
    fake = types.ModuleType("scipy")
    fake.__file__ = str(folder / "scipy" / "__init__.py")
    monkeypatch.setitem(sys.modules, "scipy", fake)


def test_already_loaded_is_true_and_loads_nothing(
    clean_modules: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    for name in jit.BLAS_MODULES:
        monkeypatch.setitem(clean_modules, name, types.ModuleType(name))
    assert _answer(clean_modules) is True


def test_package_imported_leaves_it_to_numba(
    clean_modules: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setitem(clean_modules, "scipy.linalg", types.ModuleType("scipy.linalg"))
    assert _answer(clean_modules) is False


def test_another_layout_loads_nothing(
    clean_modules: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _fake_scipy(monkeypatch, tmp_path)  # no linalg folder there
    assert _answer(clean_modules) is False


def test_a_failed_load_leaves_no_module(
    clean_modules: dict[str, Any], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A file of the right name that is no extension module: the load fails, nothing of it
    stays in sys.modules, and the answer is False (numba then imports the usual way)."""
    import importlib.machinery

    linalg = tmp_path / "scipy" / "linalg"
    linalg.mkdir(parents=True)
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    (linalg / f"cython_blas{suffix}").write_bytes(b"not a shared object")
    _fake_scipy(monkeypatch, tmp_path)
    assert _answer(clean_modules) is False
