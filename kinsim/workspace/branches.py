"""Which closed-form IK branch a configuration belongs to, from its joint values alone.

A workspace map counts, per voxel, the distinct IK branches whose configurations reach it.
Solving IK for every sample would cost ~5 us each; instead each sample is labelled by the
sign conditions that tell the closed form's branches apart: the planar arms' re-derived
here from :mod:`kinsim.ik.closed_form.planar`'s equations, the 6-joint arms' geometric words from
:func:`kinsim.ik.closed_form.geometric.branch_classifier`.
Column ``k`` of :meth:`Classifier.classify` is column ``k`` of the closed form's solutions
(``robot.ik_batch``): the tests solve the FK pose of random configurations and find each
one in the column this module names.

In the closed forms' symbols (``t = q + theta offsets``):

* planar 3R: ``down`` when the lecture's elbow angle ``t2 + n2 - n1`` (``n_i = pi`` for a
  negative link length) has ``sin >= 0``, else ``up``;
* planar RPR: ``d+`` when the slide ``d >= -c.u`` (the root of ``|c + d u| = r`` with the
  plus sign), else ``d-``;
* 6-joint arms: shoulder, elbow (or boom) and wrist words from the axis lines at the
  configuration (:mod:`kinsim.ik.closed_form.geometric`).

At a singular configuration (where branches meet) a sample gets one of the meeting
branches; such samples have measure zero.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from kinsim.ik.closed import closed_form
from kinsim.model.chain import SerialChain
from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray, dh_link


@dataclass(frozen=True)
class Classifier:
    """Labels configurations with their closed-form branch column."""

    method: str
    """The closed form's method, e.g. ``"closed-form:spherical_wrist_parallel"``."""
    labels: tuple[str, ...]
    """The closed form's branch labels, in its column order."""
    classify: Callable[[FloatArray], np.ndarray]
    """``q (N, dof) -> (N,)`` int column index."""


def _planar_3r(t: DHTable) -> Callable[[FloatArray], np.ndarray]:
    r = t.rows
    n1 = np.pi if r[1].a < 0 else 0.0
    n2 = np.pi if r[2].a < 0 else 0.0
    offset = r[1].theta + n2 - n1

    def classify(q: FloatArray) -> np.ndarray:
        return np.where(_upper_half(q[:, 1] + offset), 0, 1)

    return classify


def _planar_rpr(t: DHTable) -> Callable[[FloatArray], np.ndarray]:
    r = t.rows

    def g(d: float) -> FloatArray:
        return dh_link(r[1].alpha, r[1].a, r[1].theta, r[1].d + d) @ dh_link(
            r[2].alpha, r[2].a, 0.0, 0.0
        )

    c = g(0.0)[:2, 3]
    u = g(1.0)[:2, 3] - c
    cu = float(c @ u)

    def classify(q: FloatArray) -> np.ndarray:
        return np.where(q[:, 1] + cu >= 0.0, 0, 1)

    return classify


def _upper_half(angle: FloatArray) -> np.ndarray:
    """``sin(angle) >= 0``, from the angle reduced into ``[0, 2 pi)`` (no sine needed)."""
    out: np.ndarray = np.remainder(angle, 2.0 * math.pi) <= math.pi
    return out


_FAMILIES: dict[str, Callable[[DHTable], Callable[[FloatArray], np.ndarray]]] = {
    "closed-form:planar_3r": _planar_3r,
    "closed-form:planar_rpr": _planar_rpr,
}


def classifier(chain: SerialChain) -> Classifier | None:
    """The branch classifier of ``chain``'s closed form, or None when its IK is numeric."""
    form = closed_form(chain)
    if form is None:
        return None
    if form.method in _FAMILIES:
        fn = _FAMILIES[form.method](chain.table.to_modified())
        return Classifier(form.method, tuple(form.branches), fn)
    # A 6-joint arm: its branch words from its axis lines (kinsim.ik.closed_form.geometric).
    from kinsim.ik.closed_form.geometric import (
        branch_classifier,  # numba: loaded for these arms anyway
    )

    branch = branch_classifier(chain)
    return None if branch is None else Classifier(form.method, tuple(form.branches), branch)
