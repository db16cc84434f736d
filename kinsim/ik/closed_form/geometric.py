"""Closed forms of 6-joint arms recognised by the geometry of their axis lines.

:func:`match` classifies a chain (:func:`kinsim.ik.closed_form.poe.classify`) and binds the compiled
subproblem solver of its family (:mod:`kinsim.ik.closed_form.six_dof`) to its geometry. Nothing
depends on how the table is written: sign conventions, joint offsets, base and tool
transforms, standard or modified DH give the same axis lines, hence the same solutions.

Branch labels are geometric, fixed per column, and found once per arm from one generic
pose (each column is one root of each subproblem, and a root keeps its meaning):

* ``left``/``right`` -- seen with axis 1 pointing up, the arm's plane (normal to axis 2)
  is offset to the left of the reach, or to the right (an arm without offset: ``left``
  reaches forwards along ``axis 2 x axis 1``);
* ``up``/``down`` -- the elbow (axis 3) lies above or below the line from the shoulder
  (axis 2) to the wrist (axis 4), seen with the reach pointing away;
* ``noflip``/``flip`` -- the wrist's sign: ``(axis 4 x axis 6) . axis 5 >= 0``, or not;
* ``boom+``/``boom-`` (a prismatic third joint) -- the boom reaches from the shoulder
  towards the wrist, or through the shoulder away from it.

For the seed lecture's PUMA 560 and Stanford arm these are the lecture's branches (the
tests compare them with its closed forms).
"""

from __future__ import annotations

import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinsim.ik import rules
from kinsim.ik.closed_form import six_dof
from kinsim.ik.closed_form.families import ClosedForm, DeferredOne, OneKernel, Verified
from kinsim.ik.closed_form.poe import Axes, axes_of, classify, offsets, reversed_axes
from kinsim.model import jit
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray, inverse, pose_error

_PARALLEL_MIN = 64
"""Batches of at least this many targets use every core."""


def _threaded(m: int) -> bool:
    """Whether a batch of ``m`` targets takes the threaded kernel: a large batch, where
    the calling thread may launch more than one of numba's threads. A run's threads, the
    workers of ``-j`` and sweeps have one each: the single-core kernel then answers (the
    same numbers, no launch), and a first run on an empty cache never compiles the
    threaded one (seconds)."""
    if m < _PARALLEL_MIN:
        return False
    numba = sys.modules.get("numba")
    return numba is None or int(numba.get_num_threads()) > 1


_CALIBRATION_SEEDS = 64
_ORDER = {"left": 0, "right": 1, "up": 0, "down": 1, "boom+": 0, "boom-": 1, "noflip": 0, "flip": 1}


def _rot(k: FloatArray, t: float) -> FloatArray:
    c, s = np.cos(t), np.sin(t)
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def _lines(axes: Axes, points: FloatArray, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """World axis directions and reference points ``(6, 3)`` at ``q`` (joint ``i``'s
    line moved by the joints before it)."""
    r = np.eye(3)
    shift = np.zeros(3)
    h = np.empty((6, 3))
    c = np.empty((6, 3))
    for i in range(6):
        h[i] = r @ axes.h[i]
        c[i] = r @ points[i] + shift
        if axes.prismatic[i]:
            shift = shift + q[i] * h[i]
        else:
            turn = _rot(h[i], q[i])
            shift = turn @ shift + c[i] - turn @ c[i]
            r = turn @ r
    return h, c


def _words(family: str, axes: Axes, points: FloatArray, q: FloatArray) -> tuple[str, ...]:
    """The branch words of configuration ``q``: ``(shoulder, elbow or boom, wrist)``."""
    h, c = _lines(axes, points, q)
    z1, z2 = h[0], h[1]
    w = c[5] - c[0]
    reach = float(w @ np.cross(z2, z1))
    offset = float(w @ z2)
    side = reach * (offset if abs(offset) > 1e-9 * axes.scale else 1.0)
    shoulder = "left" if side > 0 else "right"
    if family == "spherical_wrist_prismatic":
        middle = "boom+" if float((c[3] - c[1]) @ h[2]) >= 0 else "boom-"
    else:
        s, e, wr = c[1], c[2], c[3]
        bend = float(np.linalg.det(np.array([e - s, z2, wr - s])))
        middle = "up" if -np.sign(reach) * bend > 0 else "down"
    wrist = "noflip" if float(np.cross(h[3], h[5]) @ h[4]) >= 0 else "flip"
    return shoulder, middle, wrist


@dataclass(frozen=True)
class Binding:
    """A 6-axis chain bound to its family's kernel, read base to tool or reversed.

    A chain whose axes fit no family read from the base may fit one read from the tool
    (axes 1-3 meeting: a spherical shoulder, as the Panda's with ``q7`` fixed): ``T M^-1 =
    exp(xi_1 q_1) ... exp(xi_6 q_6)`` gives ``M T^-1 = exp(-xi_6 q_6) ... exp(-xi_1 q_1)``,
    the same lines in reverse order with reversed directions, and the target ``M T^-1``.
    """

    family: str
    geometry: FloatArray
    """Packed for :mod:`kinsim.ik.closed_form.six_dof` (columns in label order)."""
    labels: tuple[str, ...]
    reversed: bool
    zero: FloatArray
    """The chain's tool pose at ``q = 0`` (``M``)."""

    @property
    def index(self) -> int:
        """The family's index in :data:`kinsim.ik.closed_form.six_dof.FAMILIES`."""
        return six_dof.FAMILIES.index(self.family)

    def solve(
        self, targets: FloatArray, q_ref: FloatArray | None
    ) -> tuple[FloatArray, np.ndarray, np.ndarray]:
        """``(out (M, 8, WIDTH), singular, rigid)`` for ``targets (M, 4, 4)`` of the chain,
        joints in the chain's order. A reversed binding's status and residuals are those
        of the reversed target: the caller verifies again."""
        m = targets.shape[0]
        t = np.ascontiguousarray(targets, dtype=float)
        refs = np.zeros((m, 6)) if q_ref is None else np.ascontiguousarray(q_ref, dtype=float)
        if self.reversed:
            t = np.ascontiguousarray(self.zero @ inverse(t))
            refs = np.ascontiguousarray(refs[:, ::-1])
        out = np.zeros((m, 8, six_dof.WIDTH))
        singular = np.zeros(m, dtype=bool)
        rigid = np.empty(m, dtype=bool)
        run = six_dof.solve_targets_parallel if _threaded(m) else six_dof.solve_targets
        run(self.index, self.geometry, t, refs, q_ref is not None, out, singular, rigid)
        if self.reversed:
            out[..., :6] = out[..., 5::-1].copy()
        return out, singular, rigid


def bind(
    axes: Axes,
    limits: FloatArray,
    target_of: Callable[[FloatArray], FloatArray],
    walk: six_dof.Walk | None = None,
) -> Binding | None:
    """The binding of a 6-axis chain, forward or reversed, or None if neither fits.

    ``target_of(q (6,))`` is the chain's tool pose at ``q`` (for the calibration of the
    branch labels on a generic pose); ``walk``, the chain's DH walk, verifies the
    candidates of a binding read from the base (a reversed one: the product of
    exponentials of the reversed lines)."""
    if len(axes.h) != 6:
        return None
    for rev in (False, True):
        view = reversed_axes(axes) if rev else axes
        shape = classify(view)
        if not shape.family:
            continue
        lim = np.ascontiguousarray(limits[::-1] if rev else limits)
        p = offsets(view, shape.points)
        dh = None if rev else walk
        raw = Binding(
            shape.family,
            six_dof.pack(view.h, p, view.tool[:3, :3], lim, walk=dh),
            (),
            rev,
            axes.tool,
        )
        words = _labels(raw, view, shape.points, limits, target_of)
        # Columns in reading order: left before right, up (boom+) before down, noflip first.
        labels = tuple(sorted(words, key=lambda w: [_ORDER.get(x, 9) for x in w.split("/")]))
        columns = tuple(labels.index(label) for label in words)
        geometry = six_dof.pack(view.h, p, view.tool[:3, :3], lim, columns, dh)
        return Binding(shape.family, geometry, labels, rev, axes.tool)
    return None


def _labels(
    raw: Binding,
    view: Axes,
    points: FloatArray,
    limits: FloatArray,
    target_of: Callable[[FloatArray], FloatArray],
) -> tuple[str, ...]:
    """Each column's words, read from a generic pose where all eight branches exist."""
    rng = np.random.default_rng(0)
    prismatic = view.prismatic[::-1] if raw.reversed else view.prismatic
    span = np.where(prismatic, 1.0, np.pi)
    for _ in range(_CALIBRATION_SEEDS):
        q = rng.uniform(-span, span)
        q = np.where(prismatic, np.clip(q, limits[:, 0], limits[:, 1]), q)
        out, singular, _ = raw.solve(target_of(q)[None], None)
        candidates = out[0, :, :6]
        if not (out[0, :, 8] == six_dof.VERIFIED).all() or singular[0]:
            continue
        if raw.reversed:
            candidates = candidates[:, ::-1]
        labels = tuple("/".join(_words(raw.family, view, points, c)) for c in candidates)
        if len(set(labels)) == 8:
            return labels
    # No pose told the branches apart (a degenerate arm): name them by their roots.
    return tuple(f"root{a}{b}{c}" for a in "ab" for b in "ab" for c in "ab")


class Kernel:
    """The compiled closed form of a 6-joint chain: a :class:`Binding` and the chain
    (which verifies a reversed binding's solutions by its own FK)."""

    def __init__(self, binding: Binding, chain: SerialChain) -> None:
        self.binding = binding
        self.chain = chain

    def batch(self, targets: FloatArray, q_ref: FloatArray | None) -> Verified:
        """Every branch of ``targets (M, 4, 4)``, wrapped and verified (arrays are views
        into one buffer)."""
        out, singular, rigid = self.binding.solve(targets, q_ref)
        q = out[..., :6]
        if self.binding.reversed:
            m = targets.shape[0]
            err = pose_error(self.chain.fk(q.reshape(-1, 6)).reshape(m, 8, 4, 4), targets[:, None])
            out[..., 6], out[..., 7] = err.position, err.rotation
            good = (err.position <= rules.POSITION_TOL) & (err.rotation <= rules.ROTATION_TOL)
            near = (err.position <= rules.POLISH) & (err.rotation <= rules.POLISH)
            out[..., 8] = np.where(
                good, six_dof.VERIFIED, np.where(near, six_dof.CLOSE, six_dof.FAILED)
            )
            out[~rigid] = 0.0
        status = out[..., 8]
        return Verified(
            q=q,
            verified=status == six_dof.VERIFIED,
            close=status == six_dof.CLOSE,
            position_error=out[..., 6],
            rotation_error=out[..., 7],
            within=out[..., 9] > 0.0,
            singular=singular,
            rigid=rigid,
        )

    def one(self) -> OneKernel | None:
        """The single-target solver of
        :func:`kinsim.ik.closed_form.six_dof.solve_sorted`, bound
        to this arm (None for a reversed binding: its tool pose is verified by the chain's
        FK)."""
        if self.binding.reversed:
            return None
        b = self.binding
        solve = six_dof.solve_sorted
        scratch = np.zeros((six_dof.SCRATCH_ROWS, 12))
        if isinstance(solve, jit.Interpreted):  # one pose of a command: numba not loaded
            py_func = solve.py_func

            def interpreted(*args: Any) -> int:
                # The block comes flagged read-only (for its results' views): numpy writes
                # it only once it is writeable again.
                block = args[5]
                block.setflags(write=True)
                try:
                    return int(py_func(*args))
                finally:
                    block.setflags(write=False)

            return OneKernel(interpreted, b.index, b.geometry, 8, scratch)
        from numba import typeof  # loaded by the compiled kernel already

        # The compiled entry point of the one signature it is called with, found once:
        # the dispatcher's type resolution costs ~1 us of a ~6 us call.
        block = np.empty((1, 2, 8, six_dof.WIDTH))
        args = (b.index, b.geometry, np.eye(4), np.zeros(6), False, block, 0, scratch)
        solve(*args)
        entry = solve.overloads[tuple(map(typeof, args))].entry_point  # type: ignore[attr-defined]
        return OneKernel(entry, b.index, b.geometry, 8, scratch)


def walk_of(chain: SerialChain) -> six_dof.Walk:
    """The chain's DH walk, as its compiled forward kinematics takes it."""
    t = chain.kernel_tables
    return six_dof.Walk(t.links, t.fixed, t.base, t.tool, t.tool_identity)


def match(chain: SerialChain) -> ClosedForm | None:
    """The subproblem closed form of a 6-joint ``chain``, or None if its axes fit none."""
    if chain.dof != 6:
        return None
    binding = bind(axes_of(chain), np.asarray(chain.limits), chain.fk, walk_of(chain))
    if binding is None:
        return None
    kernel = Kernel(binding, chain)
    suffix = "-reversed" if binding.reversed else ""
    return ClosedForm(
        method=f"closed-form:{binding.family}{suffix}",
        branches=binding.labels,
        solve=None,
        verified=kernel.batch,
        one=DeferredOne(kernel.one),
    )


def branch_classifier(chain: SerialChain) -> Callable[[FloatArray], np.ndarray] | None:
    """``q (N, 6) -> (N,)`` the closed-form column of each configuration (the words of
    :func:`_words`, vectorised), or None when ``chain`` has no 6-joint closed form read
    from its base (a reversed binding's words are those of the reversed chain)."""
    axes = axes_of(chain)
    shape = classify(axes)
    binding = (
        bind(axes, np.asarray(chain.limits), chain.fk, walk_of(chain)) if shape.family else None
    )
    if binding is None or binding.reversed:
        return None
    modified = SerialChain(chain.table.to_modified())
    zero = modified.fk_all(np.zeros(6))[1:7]
    # Each reference point in the frame of its joint (it moves with that frame).
    local = np.einsum("kji,kj->ki", zero[:, :3, :3], shape.points - zero[:, :3, 3])
    column = {label: k for k, label in enumerate(binding.labels)}
    family = binding.family

    def branch(q: FloatArray) -> np.ndarray:
        f = modified.fk_all(q)[:, 1:7]
        h = f[..., :3, 2]
        # np.einsum("nkij,kj->nki", rot, local) as einsum sums it ((j0 + j2) + j1), bit
        # for bit, in a third of its time (it was most of a workspace map's classifying).
        rot = f[..., :3, :3]
        terms = [rot[..., j] * local[:, None, j] for j in range(3)]
        c = (terms[0] + terms[2]) + terms[1] + f[..., :3, 3]
        z1, z2 = h[:, 0], h[:, 1]
        w = c[:, 5] - c[:, 0]
        reach = np.einsum("ni,ni->n", w, np.cross(z2, z1))
        offset = np.einsum("ni,ni->n", w, z2)
        side = reach * np.where(np.abs(offset) > 1e-9 * axes.scale, offset, 1.0)
        left = side > 0
        if family == "spherical_wrist_prismatic":
            first = np.einsum("ni,ni->n", c[:, 3] - c[:, 1], h[:, 2]) >= 0
        else:
            rows = np.stack([c[:, 2] - c[:, 1], z2, c[:, 3] - c[:, 1]], axis=1)
            first = -np.sign(reach) * np.linalg.det(rows) > 0
        noflip = np.einsum("ni,ni->n", np.cross(h[:, 3], h[:, 5]), h[:, 4]) >= 0
        words = (
            ("left", "right"),
            ("boom+", "boom-") if family.endswith("prismatic") else ("up", "down"),
            ("noflip", "flip"),
        )
        table = np.array(
            [
                [[column.get(f"{a}/{b}/{c_}", -1) for c_ in words[2]] for b in words[1]]
                for a in words[0]
            ]
        )
        return table[(~left).astype(int), (~first).astype(int), (~noflip).astype(int)]

    return branch
