"""The compiled FK kernels (numba) against the numpy kernel, and when numba is loaded.

The numpy kernel is tested against independent references (hand products, the lecture's
closed forms) in test_fk.py and test_dh.py; here the compiled kernel must give its numbers
(to 1e-15) over random configurations of every built-in robot and of random DH tables of
both conventions, with prismatic joints and base and tool transforms. The compiled FK
program must give the scalar walk's bits (the workspace kernels' positions, the compiled FK
of earlier releases), and the compiled Jacobian and frames the numpy kernel's bits, NaN, inf, huge
angles and batches that are split over threads included. The compiled manipulability is
checked against the product of the Jacobian's singular values (SVD).
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from same_bits import assert_same_bits

import kinsim
from kinsim.model import fastfk
from kinsim.model.bounds import MAX_JOINT_VALUE
from kinsim.model.chain import SerialChain, manipulability
from kinsim.model.dh import Convention, DHRow, DHTable, Frame, JointType

BUILTINS = ["panda", "planar_3r", "planar_rpr", "puma560", "stanford", "ur5e"]
N = 20_000

pytestmark = pytest.mark.skipif(fastfk.kernels() is None, reason="numba is not installed")


# The kernels behind the public calls, unchecked: these tests feed them values the public
# calls refuse (far beyond the joints' bounds, inf), to pin the kernels' own bits.


def numpy_fk(chain: SerialChain, q: np.ndarray, monkeypatch: pytest.MonkeyPatch) -> np.ndarray:
    with monkeypatch.context() as m:
        m.setenv(fastfk.DISABLE_ENV, "1")
        return chain._fk_rows(q)


def numpy_fk_all(chain: SerialChain, q: np.ndarray, monkeypatch: pytest.MonkeyPatch) -> np.ndarray:
    with monkeypatch.context() as m:
        m.setenv(fastfk.DISABLE_ENV, "1")
        return chain._fk_all_rows(q)


def numpy_fk_jacobian(
    chain: SerialChain, q: np.ndarray, monkeypatch: pytest.MonkeyPatch
) -> tuple[np.ndarray, np.ndarray]:
    with monkeypatch.context() as m:
        m.setenv(fastfk.DISABLE_ENV, "1")
        pose, jac = chain._jacobian_rows(q, with_pose=True)
        assert pose is not None
        return pose, jac


def accepted(chain: SerialChain, q: np.ndarray) -> np.ndarray:
    """Rows of ``q`` the public calls take: no value beyond the bounds (NaN passes)."""
    out: np.ndarray = ~(np.abs(q) > MAX_JOINT_VALUE).any(axis=1)
    return out


def hostile_q(chain: SerialChain, n: int, rng: np.random.Generator) -> np.ndarray:
    """Configurations within and far beyond the limits, exact zeros and quarter turns,
    NaN, inf and angles beyond the cosine table's reach."""
    q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1], size=(n, chain.dof))
    q[: n // 4] *= 50.0
    q[n // 4 : n // 4 + 10] = 0.0
    q[n // 4 + 10 : n // 4 + 20] = np.pi / 2 * rng.integers(-4, 5, size=(10, chain.dof))
    q[-1, 0], q[-2, -1], q[-3, 0], q[-4, 0], q[-5, 0] = np.nan, np.inf, -np.inf, 1e17, 1e300
    q[-6, 0] = 1.4e16
    return q


def random_frame(rng: np.random.Generator) -> Frame:
    return Frame.from_xyz_rpy(rng.uniform(-1, 1, 3), rng.uniform(-np.pi, np.pi, 3))


def random_table(rng: np.random.Generator, convention: Convention) -> DHTable:
    rows = []
    for _ in range(int(rng.integers(1, 9))):
        alpha = float(rng.choice([0.0, np.pi / 2, -np.pi / 2, rng.uniform(-np.pi, np.pi)]))
        prismatic = rng.random() < 0.3
        rows.append(
            DHRow(
                joint_type=JointType.PRISMATIC if prismatic else JointType.REVOLUTE,
                alpha=alpha,
                a=float(rng.choice([0.0, rng.uniform(-1, 1)])),
                d=float(rng.choice([0.0, rng.uniform(-1, 1)])),
                theta=float(rng.choice([0.0, rng.uniform(-np.pi, np.pi)])),
                lower=-1.0 if prismatic else -np.pi,
                upper=1.0 if prismatic else np.pi,
            )
        )
    base = random_frame(rng) if rng.random() < 0.7 else Frame()
    tool = random_frame(rng) if rng.random() < 0.7 else Frame()
    return DHTable("random", convention, tuple(rows), base=base, tool=tool)


@pytest.mark.parametrize("name", BUILTINS)
def test_compiled_fk_equals_numpy_on_builtins(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    robot = kinsim.load_robot(name)
    q = robot.random_q(N, np.random.default_rng(11))
    k = fastfk.kernels()
    assert k is not None
    got = fastfk.fk(k, robot.kernel_tables, q)
    want = numpy_fk(robot, q, monkeypatch)
    assert np.max(np.abs(got - want)) <= 1e-15
    pos, _ = fastfk.positions_manipulability(k, robot.kernel_tables, q)
    assert_same_bits(pos, got[:, :3, 3])


@pytest.mark.parametrize("seed", range(40))
def test_compiled_fk_equals_numpy_on_random_tables(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(500 + seed)
    convention = Convention.STANDARD if seed % 2 else Convention.MODIFIED
    chain = SerialChain(random_table(rng, convention))
    q = rng.uniform(chain.limits[:, 0], chain.limits[:, 1], size=(2000, chain.dof))
    # Beyond the limits too: the kernels take any finite angle.
    q[:500] *= 50.0
    k = fastfk.kernels()
    assert k is not None
    got = fastfk.fk(k, chain.kernel_tables, q)
    want = numpy_fk(chain, q, monkeypatch)
    assert np.max(np.abs(got - want)) <= 1e-15


@pytest.mark.parametrize("name", BUILTINS)
def test_compiled_manipulability_equals_svd(name: str) -> None:
    robot = kinsim.load_robot(name)
    q = robot.random_q(5000, np.random.default_rng(12))
    k = fastfk.kernels()
    assert k is not None
    pos, got = fastfk.positions_manipulability(k, robot.kernel_tables, q)
    want = manipulability(robot.jacobian(q))
    # |det J| (or a Gram determinant) against the product of singular values: the same
    # number, computed differently, to rounding of the arm's scale.
    scale = float(want.max())
    assert np.max(np.abs(got - want)) <= 1e-9 * scale
    assert np.max(np.abs(pos - robot.fk(q)[:, :3, 3])) <= 1e-15


def test_cells_kernel_bins_like_the_grid() -> None:
    from kinsim.workspace.grid import grid_for

    robot = kinsim.load_robot("puma560")
    q = robot.random_q(20_000, np.random.default_rng(13))
    grid = grid_for(np.full(3, -0.6), np.full(3, 0.6), 0.05, np.zeros(3, dtype=bool))
    k = fastfk.kernels()
    assert k is not None
    cell, manip, dist = fastfk.cells_manipulability(
        k, robot.kernel_tables, q, np.array(grid.origin), grid.voxel, grid.shape, np.zeros(3)
    )
    pos = robot.fk(q)[:, :3, 3]
    ijk, inside = grid.cells(pos)
    want = np.where(inside, grid.flat_index(ijk), -1)
    assert (~inside).any()
    assert inside.any()
    np.testing.assert_array_equal(cell, want)
    np.testing.assert_allclose(dist, np.linalg.norm(pos, axis=1), rtol=0, atol=1e-15)
    np.testing.assert_allclose(manip, manipulability(robot.jacobian(q)), rtol=0, atol=1e-10)


def test_nan_and_inf_give_nan() -> None:
    robot = kinsim.load_robot("puma560")
    q = np.zeros((4, 6))
    q[1, 0], q[2, 3], q[3, 5] = np.nan, np.inf, -np.inf
    k = fastfk.kernels()
    assert k is not None
    out = fastfk.fk(k, robot.kernel_tables, q)
    assert np.all(np.isfinite(out[0]))
    for i in (1, 2, 3):
        assert np.isnan(out[i, :3]).any()


@pytest.mark.parametrize("seed", range(30))
@pytest.mark.parametrize("n", [700, 20_000])
def test_compiled_fk_is_the_scalar_walk_and_jacobian_the_numpy_kernel_bit_for_bit(
    seed: int, n: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    rng = np.random.default_rng(900 + seed)
    if seed < len(BUILTINS):
        chain: SerialChain = kinsim.load_robot(BUILTINS[seed])
    else:
        chain = SerialChain(random_table(rng, Convention(("modified", "standard")[seed % 2])))
    q = hostile_q(chain, n, rng)
    k = fastfk.kernels()
    assert k is not None
    with np.errstate(all="ignore"):
        pos, _ = fastfk.positions_manipulability(k, chain.kernel_tables, q)
        pose = chain._fk_rows(q)  # n >= USE_BATCH, kernels loaded: compiled
        assert_same_bits(pose[:, :3, 3], pos)
        pose_j, jac = chain._jacobian_rows(q, with_pose=True)
        assert pose_j is not None
        want_pose, want_jac = numpy_fk_jacobian(chain, q, monkeypatch)
        assert_same_bits(jac, want_jac)
        assert_same_bits(pose_j, want_pose)
        assert_same_bits(chain._jacobian_rows(q, with_pose=False)[1], want_jac)
        # Every frame: the numpy kernel traced, the same bits (a run's consistency check).
        assert_same_bits(chain._fk_all_rows(q), numpy_fk_all(chain, q, monkeypatch))
        # The public calls: the kernels' bits on every row they take (NaN rows included),
        # in any batch shape; hostile_q's huge and infinite rows they refuse.
        ok = accepted(chain, q)
        assert np.isnan(q[ok]).any()
        assert not ok.all()
        q_ok = q[ok]
        assert_same_bits(chain.fk(q_ok.reshape(1, -1, chain.dof))[0], chain._fk_rows(q_ok))
        pose_p, jac_p = chain.fk_jacobian(q_ok)
        assert_same_bits(jac_p, want_jac[ok])
        assert_same_bits(pose_p, want_pose[ok])
        assert_same_bits(chain.jacobian(q_ok), want_jac[ok])


def test_program_opcodes_are_the_kernels() -> None:
    from kinsim.model import fk_kernels, fkprogram

    names = ["LOAD_Q", "MUL", "MUL_C", "ADD", "ADD_C", "SUB", "SUB_C", "C_SUB", "NEG"]
    names += ["COS_SIN", "COS_SIN_LIBM", "STORE", "STORE_C"]
    for name in names:
        assert getattr(fkprogram, f"_{name}") == getattr(fk_kernels, f"OP_{name}"), name


def test_small_and_odd_batches_agree(monkeypatch: pytest.MonkeyPatch) -> None:
    """Sizes around a block, the serial limit and a thread chunk, and empty batches."""
    from kinsim.model import fk_kernels

    robot = kinsim.load_robot("puma560")
    k = fastfk.kernels()
    assert k is not None
    rng = np.random.default_rng(15)
    sub, serial = fk_kernels.SUB, fk_kernels._SERIAL * fk_kernels.SUB
    for n in (0, 1, sub - 1, sub, sub + 1, serial - 1, serial, serial + 1, serial + 3 * sub + 5):
        q = robot.random_q(n, rng)
        out = fastfk.fk(k, robot.kernel_tables, q)
        pos, _ = fastfk.positions_manipulability(k, robot.kernel_tables, q)
        assert_same_bits(out[:, :3, 3], pos)
        np.testing.assert_array_equal(out[:, 3], np.tile([0.0, 0.0, 0.0, 1.0], (n, 1)))
        if n >= fastfk.USE_BATCH:
            assert_same_bits(robot.jacobian(q), numpy_fk_jacobian(robot, q, monkeypatch)[1])


def test_large_batches_use_the_compiled_kernel_and_agree(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    robot = kinsim.load_robot("ur5e")
    q = robot.random_q(512, np.random.default_rng(14))
    assert fastfk.wanted(1) is not None  # loaded by the tests above: every batch
    assert fastfk.wanted(0) is None
    assert np.max(np.abs(robot.fk(q) - numpy_fk(robot, q, monkeypatch))) <= 1e-15
    monkeypatch.setenv(fastfk.DISABLE_ENV, "1")
    assert fastfk.wanted(fastfk.LOAD_BATCH) is None


def test_small_batches_and_import_load_no_numba() -> None:
    code = (
        "import sys, numpy as np, kinsim\n"
        "r = kinsim.load_robot('puma560')\n"
        "r.fk(np.zeros((1000, 6))); r.jacobian(np.zeros((1000, 6)))\n"
        "print('numba' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("seed", range(8))
def test_small_batches_once_loaded_are_the_numpy_kernel_bit_for_bit(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Below WALK_BATCH the compiled FK is the numpy kernel traced: the same bits, the
    signs of zeros included (q = 0 and quarter turns among the rows), on built-in and
    random arms of both conventions, one configuration and small batches alike."""
    assert fastfk.kernels() is not None
    rng = np.random.default_rng(1300 + seed)
    arms: list[SerialChain] = [kinsim.load_robot(name) for name in BUILTINS]
    arms += [SerialChain(random_table(rng, Convention(c))) for c in ("modified", "standard")] * 20
    for chain in arms:
        for n in (1, 2, 33, fastfk.WALK_BATCH - 1):
            q = hostile_q(chain, max(n, 40), rng)[:n] if n > 1 else np.zeros((1, chain.dof))
            with np.errstate(all="ignore"):
                assert fastfk.wanted(n) is not None
                assert_same_bits(chain._fk_rows(q), numpy_fk(chain, q, monkeypatch))
                assert_same_bits(chain.fk(q[0]), numpy_fk(chain, q[:1], monkeypatch)[0])
                assert_same_bits(chain._fk_all_rows(q), numpy_fk_all(chain, q, monkeypatch))
