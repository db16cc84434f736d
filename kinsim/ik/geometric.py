"""Closed forms of 6-joint arms recognised by the geometry of their axis lines.

:func:`match` classifies a chain (:func:`kinsim.ik.poe.classify`) and binds the compiled
subproblem solver of its family (:mod:`kinsim.ik.six_dof`) to its geometry. Nothing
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

import numpy as np

from kinsim.ik import six_dof
from kinsim.ik.families import ClosedForm, Verified
from kinsim.ik.poe import Axes, axes_of, classify, offsets
from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

_PARALLEL_MIN = 64
"""Batches of at least this many targets use every core."""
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


class Kernel:
    """The compiled solver of one arm: its family and packed geometry."""

    def __init__(self, family: int, geometry: FloatArray) -> None:
        self.family = family
        self.geometry = geometry

    def batch(self, targets: FloatArray, q_ref: FloatArray | None) -> Verified:
        """Every branch of ``targets (M, 4, 4)``, wrapped and verified (arrays are views
        into one buffer)."""
        m = targets.shape[0]
        t = np.ascontiguousarray(targets, dtype=float)
        refs = np.zeros((m, 6)) if q_ref is None else np.ascontiguousarray(q_ref, dtype=float)
        out = np.zeros((m, 8, six_dof.WIDTH))
        singular = np.zeros(m, dtype=bool)
        rigid = np.empty(m, dtype=bool)
        run = six_dof.solve_targets_parallel if m >= _PARALLEL_MIN else six_dof.solve_targets
        run(self.family, self.geometry, t, refs, q_ref is not None, out, singular, rigid)
        status = out[..., 8]
        return Verified(
            q=out[..., :6],
            verified=status == six_dof.VERIFIED,
            close=status == six_dof.CLOSE,
            position_error=out[..., 6],
            rotation_error=out[..., 7],
            within=out[..., 9] > 0.0,
            singular=singular,
            rigid=rigid,
        )

    def one(
        self, target: FloatArray, q_ref: FloatArray | None
    ) -> tuple[bool, int, int, FloatArray] | None:
        """One target ``(1, 4, 4)``: ``(singular, rows, within, out)`` with the rows of
        :func:`kinsim.ik.six_dof.solve_sorted`, or None where the general path must
        answer (invalid input, a candidate to polish)."""
        out = np.empty((8, six_dof.WIDTH))
        has_ref = q_ref is not None
        refs = q_ref if q_ref is not None else _ZERO_REF
        code, singular, rows, inside = six_dof.solve_sorted(
            self.family, self.geometry, target, refs, has_ref, out
        )
        if code:
            return None
        return singular, rows, inside, out


_ZERO_REF = np.zeros((1, 6))


def match(chain: SerialChain) -> ClosedForm | None:
    """The subproblem closed form of a 6-joint ``chain``, or None if its axes fit none."""
    if chain.dof != 6:
        return None
    axes = axes_of(chain)
    shape = classify(axes)
    if not shape.family:
        return None
    family = six_dof.FAMILIES.index(shape.family)
    geometry = six_dof.pack(
        axes.h, offsets(axes, shape.points), axes.tool[:3, :3], np.asarray(chain.limits)
    )
    raw = _labels(shape.family, axes, shape.points, chain, Kernel(family, geometry))
    # Columns in reading order: left before right, up (boom+) before down, noflip first.
    labels = tuple(sorted(raw, key=lambda label: [_ORDER.get(w, 9) for w in label.split("/")]))
    geometry = six_dof.pack(
        axes.h,
        offsets(axes, shape.points),
        axes.tool[:3, :3],
        np.asarray(chain.limits),
        tuple(labels.index(label) for label in raw),
    )
    kernel = Kernel(family, geometry)
    return ClosedForm(
        method=f"closed-form:{shape.family}",
        branches=labels,
        solve=None,
        verified=kernel.batch,
        one=kernel.one,
    )


def _labels(
    family: str, axes: Axes, points: FloatArray, chain: SerialChain, kernel: Kernel
) -> tuple[str, ...]:
    """Each column's words, read from a generic pose where all eight branches exist."""
    rng = np.random.default_rng(0)
    span = np.where(chain.prismatic, 1.0, np.pi)
    for _ in range(_CALIBRATION_SEEDS):
        q = rng.uniform(-span, span)
        q = np.where(chain.prismatic, np.clip(q, *chain.limits.T), q)
        b = kernel.batch(chain.fk(q)[None], None)
        if not b.verified.all() or b.singular[0]:
            continue
        labels = tuple("/".join(_words(family, axes, points, b.q[0, k])) for k in range(8))
        if len(set(labels)) == 8:
            return labels
    # No pose told the branches apart (a degenerate arm): name them by their roots.
    return tuple(f"root{a}{b}{c}" for a in "ab" for b in "ab" for c in "ab")
