"""The :class:`Robot`: a serial chain with its inverse kinematics, and :func:`load_robot`.

:class:`~kinsim.model.chain.SerialChain` gives the forward kinematics and the Jacobian;
:class:`Robot` adds ``ik``, ``ik_batch``, the one-answer ``ik_one`` and the position-only
``ik_position``, and implements the
:class:`~kinsim.model.mechanism.Mechanism` protocol for serial arms: its configuration and
its commands are the joint vector, its output the tool pose.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim.errors import KinsimError, ModelFileError, ShapeError
from kinsim.ik.closed import closed_form
from kinsim.ik.numeric.position import PositionIK, points_of, solve_position, why_not
from kinsim.ik.solution import IKBatch, IKResult, IKSolution, readonly
from kinsim.ik.solve import solve, solve_batch
from kinsim.ik.solve_one import OnePose, compiled_one, one_pose
from kinsim.ik.track import ClosedFormTrack, NumericTrack
from kinsim.model.catalog import builtin_robot_names, load_model, model_path
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable
from kinsim.model.fields import Fields
from kinsim.model.mechanism import Mechanism, PathSolutions, PathSolver, Task, WholePath
from kinsim.model.transforms import FloatArray, pose_error

if TYPE_CHECKING:
    from kinsim.ik.redundancy.redundant import SelfMotion


_NDARRAY = np.ndarray
_FLOAT64 = np.dtype(np.float64)
"""Native float64: any other float64 dtype object (a pickled array's) takes the general
path, with the same answer."""


class Robot(SerialChain):
    """A serial robot: the kinematics of its DH table (see :class:`SerialChain`) and its IK.

    Attributes:
        table: The DH table as written (its own convention).
        name: Robot name.
        dof: Number of joints.
        joint_types: e.g. ``"RRRRRR"``; ``"P"`` marks a prismatic joint.
        joint_names: Joint names base to tip.
        limits: ``(dof, 2)`` read-only array of joint limits [rad] or strokes [m].
    """

    _one_pose: OnePose | bool | None = False
    """The single-target solver that answers :meth:`ik` (:func:`kinsim.ik.solve_one.one_pose`),
    bound at the first call (None: the general path answers; False: not bound yet)."""

    def __getstate__(self) -> dict[str, Any]:
        """Pickled without its bound single-target solver (a closure over compiled code,
        which does not pickle): an unpickled robot binds its own at its first :meth:`ik`.
        So a robot that has solved poses can still go to a process pool or a Ray task."""
        state = dict(self.__dict__)
        state.pop("_one_pose", None)
        return state

    def ik(self, target: ArrayLike, q_ref: ArrayLike | None = None) -> IKSolution:
        """Every solution of one target pose ``world_T_tool`` (4x4); see :mod:`kinsim.ik`."""
        one = self._one_pose
        if one is False:
            one = self._one_pose = one_pose(self, closed_form(self))
        if (
            one is not None
            and type(target) is _NDARRAY
            and target.dtype is _FLOAT64  # `==` costs ~0.1 us of ~5 (a conversion)
            and target.ndim == 2  # the shape and layout: the solver's to check
        ):
            if q_ref is None:
                fast = one(target, None)  # type: ignore[operator]
            elif type(q_ref) is _NDARRAY and q_ref.dtype is _FLOAT64 and q_ref.ndim == 1:
                # The solver refuses a reference of another shape, or beyond
                # MAX_JOINT_VALUE: what checked_q adds (~1 us) is checked only then, and
                # for the targets it was checked for before the general path's checks.
                fast = one(target, q_ref)  # type: ignore[operator]
                if fast is None and target.shape == (4, 4) and target.flags.c_contiguous:
                    self._within_bounds(q_ref, "q_ref")
            else:
                ref = self.checked_q(q_ref, "q_ref")
                fast = compiled_one(self, closed_form(self), target, ref)  # type: ignore[arg-type]
            if fast is not None:
                return fast
        return solve(self, target, q_ref)

    def ik_one(
        self, target: ArrayLike, q_ref: ArrayLike | None = None, *, position_only: bool = False
    ) -> IKResult:
        """One answer to one target: the solution nearest to ``q_ref``, with ``success``
        (Robotics Toolbox's ``ikine_LM``, ikpy's ``inverse_kinematics``): an unreachable
        target is ``success == False``, not an exception.

        Args:
            target: ``world_T_tool`` (4x4); with ``position_only`` a tool position ``(3,)``
                [m] (or a 4x4 pose, of which only the translation counts).
            q_ref: ``(dof,)`` reference [rad, m]; default :meth:`home_config`.
            position_only: The tool orientation is free: Levenberg-Marquardt from
                ``q_ref`` towards the position (:mod:`kinsim.ik.numeric.position`), verified by FK.

        Returns:
            An :class:`IKResult`. For a pose target it is the first row of :meth:`ik` with
            that reference (every solution, nearest first); a redundant arm's numeric
            solutions are those its seeds found, ``q_ref`` the first seed.
        """
        ref = self.home_config() if q_ref is None else self.checked_q(q_ref, "q_ref")
        if ref.shape != (self.dof,):
            raise ShapeError("q_ref", f"({self.dof},)", ref.shape)
        if position_only:
            point = points_of(self, target)
            if point.shape != (3,):
                raise ShapeError("target", "(3,) or (4, 4) for one target", point.shape)
            got = solve_position(self, point, ref)
            ok = bool(got.success)
            return IKResult(
                q=got.q,
                success=ok,
                position_error=float(got.position_error),
                rotation_error=math.nan,
                solutions=int(ok),
                branch="position" if ok else "",
                method="numeric:position",
                reason="" if ok else why_not(self, point),
            )
        sol = self.ik(target, q_ref=ref)
        if sol.reachable:
            return IKResult(
                q=readonly(np.array(sol.q[0])),
                success=True,
                position_error=float(sol.position_error[0]),
                rotation_error=float(sol.rotation_error[0]),
                solutions=len(sol.q),
                branch=sol.branches[0],
                method=sol.method,
            )
        err = pose_error(self.fk(ref), np.asarray(target, dtype=float))
        return IKResult(
            q=readonly(np.array(ref)),
            success=False,
            position_error=float(err.position),
            rotation_error=float(err.rotation),
            solutions=0,
            branch="",
            method=sol.method,
            reason=sol.reason,
        )

    def ik_position(self, points: ArrayLike, q_ref: ArrayLike | None = None) -> PositionIK:
        """Position-only IK of many tool positions ``(..., 3)`` [m] at once, orientation
        free: one answer each, from ``q_ref`` (``(dof,)`` or ``(..., dof)``, default
        :meth:`home_config`) as :meth:`ik_one` with ``position_only`` gives it."""
        ref = self.home_config() if q_ref is None else q_ref
        return solve_position(self, points, ref)

    def ik_batch(self, targets: ArrayLike, q_ref: ArrayLike | None = None) -> IKBatch:
        """Solutions for many target poses ``(m, 4, 4)`` at once, as fixed-shape arrays."""
        return solve_batch(self, targets, q_ref)

    def ik_redundant(
        self, target: ArrayLike, values: ArrayLike, q_ref: ArrayLike | None = None
    ) -> SelfMotion:
        """Every branch of one target at given values of the redundant joint: a 7-joint
        arm whose last (or first) joint, held, leaves a closed form (the Panda's ``q7``);
        see :mod:`kinsim.ik.redundancy.redundant`."""
        # Imported here: the compiled solver loads numba, which FK alone never needs.
        from kinsim.ik.redundancy import redundant

        return redundant.solve_at(self, target, values, q_ref)

    def self_motion(self, target: ArrayLike, samples: int = 181) -> SelfMotion:
        """The self-motion of one target: every branch over ``samples`` values of the
        redundant joint spread over its range (:meth:`ik_redundant`)."""
        from kinsim.ik.redundancy import redundant  # see ik_redundant

        return redundant.self_motion(self, target, samples)

    # -- the Mechanism protocol (kinsim.model.mechanism) ------------------------------------

    kind = "serial"
    task = Task.POSE
    start_note = ""

    @property
    def description(self) -> str:
        """The model file's description."""
        return self.table.description

    @property
    def task_frame(self) -> FloatArray:
        """Targets are ``world_T_tool``: the task frame is the world."""
        return np.eye(4)

    @property
    def actuated_names(self) -> tuple[str, ...]:
        """Every joint is driven."""
        return self.joint_names

    @property
    def config_prismatic(self) -> np.ndarray:
        """The prismatic joints."""
        return self.prismatic

    @property
    def config_limits(self) -> FloatArray:
        """The joint limits."""
        return self.limits

    @property
    def mobility(self) -> int:
        """The number of joints."""
        return self.dof

    @property
    def convention(self) -> str:
        """The table's DH convention."""
        return self.table.convention.value

    @property
    def branch_labels(self) -> tuple[str, ...]:
        """The closed form's branch labels; empty when IK is numeric (one track)."""
        form = closed_form(self)
        return () if form is None else tuple(form.branches)

    def home_config(self) -> FloatArray:
        """The zero configuration, clipped into the joint limits."""
        return np.clip(np.zeros(self.dof), self.limits[:, 0], self.limits[:, 1])

    def solve_path(self, targets: FloatArray, ref: FloatArray) -> PathSolutions:
        """Every branch of the closed form at each target, each continuous from ``ref``
        (:class:`~kinsim.ik.track.ClosedFormTrack`), else one numeric track from ``ref``
        (:class:`~kinsim.ik.track.NumericTrack`): the whole path as one piece."""
        if closed_form(self) is not None:
            return ClosedFormTrack(self, ref)(targets, 0)
        return NumericTrack(self, ref, len(targets), lambda keys: targets[keys])(targets, 0)

    def path_solver(self, ref: FloatArray, path: WholePath) -> PathSolver:
        """Every branch of the closed form tracked from ``ref``, else one numeric track
        from ``ref`` that looks ahead along ``path`` (the trackers of :mod:`kinsim.ik.track`;
        :meth:`solve_path` is the same with the whole path as one piece)."""
        if closed_form(self) is not None:
            return ClosedFormTrack(self, ref)
        return NumericTrack(self, ref, path.samples, path.targets)

    def every_solution(
        self, target: FloatArray, ref: FloatArray
    ) -> tuple[FloatArray, tuple[str, ...]]:
        """Every solution within the limits, nearest to ``ref`` first (:meth:`ik`)."""
        sol = self.ik(target, q_ref=ref)
        return np.asarray(sol.q), sol.branches

    def commands(self, config: FloatArray) -> FloatArray:
        """The joint vector is the command."""
        return np.asarray(config, dtype=float)

    def output(self, commands: FloatArray) -> FloatArray:
        """The tool pose ``world_T_tool`` (:meth:`fk`)."""
        return self.fk(commands)

    def singularity(self, config: FloatArray) -> FloatArray:
        """Yoshikawa's manipulability (:meth:`manipulability`)."""
        return self.manipulability(config)


def load_robot(name_or_path: str | Path) -> Robot:
    """A serial robot by name or from its model ``.toml`` file (or its folder).

    A name is looked up in the built-in models, then ``./models/<name>/`` of the current
    folder, then each folder of ``$KINSIM_MODELS`` (:func:`kinsim.model.catalog.model_path`).
    A URDF or MJCF file is refused with how to import it: ``kinsim import arm.urdf --name
    arm``, then ``load_robot("arm")``, or in memory
    :func:`kinsim.physics.importer.load_description_robot` (this layer compiles no MuJoCo).

    Raises:
        UnknownRobotError: the name is found nowhere (the message lists where it looked).
        ModelFileError: the file is malformed, is a closed chain, or is a URDF or MJCF.
    """
    model, path = load_model(name_or_path, builtin_robot_names())
    if not isinstance(model, DHTable):
        raise ModelFileError(path, "kind", f"expected a serial robot, got {model.kind!r}")
    return Robot(model, source=path)


def load_mechanism(name_or_path: str | Path) -> Mechanism:
    """Any model by name (found as :func:`load_robot` finds one), or any model file: a
    :class:`Robot` for a serial ``kind``, the closed chain itself otherwise (each
    implements the protocol). Within :func:`shared_mechanisms`, one per model file.

    Raises:
        UnknownRobotError: the name is found nowhere (the message lists where it looked).
        ModelFileError: the file is malformed, or is a URDF or MJCF (how to import it).
    """
    shared = _SHARED.get()
    if shared is None:
        return _load_mechanism(name_or_path)
    path = model_path(name_or_path)
    try:
        # A regular file of bounded size, checked before it is opened (not a FIFO).
        key = (str(path), Fields(path, ModelFileError).read_text())
    except KinsimError:  # loading it says what is wrong with it
        return _load_mechanism(name_or_path)
    found = shared.get(key)
    if found is None:
        found = shared[key] = _load_mechanism(path)
    return found


def _load_mechanism(name_or_path: str | Path) -> Mechanism:
    model, path = load_model(name_or_path)
    if isinstance(model, DHTable):
        return Robot(model, source=path)
    return model


_SHARED: ContextVar[dict[tuple[str, str], Mechanism] | None] = ContextVar(
    "kinsim_shared_mechanisms", default=None
)


def share_mechanisms_for_good() -> None:
    """:func:`shared_mechanisms` for the rest of the calling thread's life (a worker
    process's main thread, whose tasks take their turns)."""
    if _SHARED.get() is None:
        _SHARED.set({})


@contextmanager
def shared_mechanisms() -> Iterator[None]:
    """While the context lasts, :func:`load_mechanism` loads each model file once (by
    its path and text): what a sweep's variants do, in a worker, so that each does not
    read its robot again and match its closed form (~14 ms a variant of the PUMA 560),
    and its compiled FK and IK bindings carry over. Nothing in a run changes a mechanism.
    Outside it, every call loads its own (a user may change what they load)."""
    token = _SHARED.set({})
    try:
        yield
    finally:
        _SHARED.reset(token)
