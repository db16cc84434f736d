"""Which closed-form IK branch a configuration belongs to, from its joint values alone.

A workspace map counts, per voxel, the distinct IK branches whose configurations reach it.
Solving IK for every sample would cost ~5 us each; instead each sample is labelled by the
sign conditions that tell the closed form's branches apart (:mod:`kinsim.ik.planar`,
:mod:`kinsim.ik.puma`, :mod:`kinsim.ik.stanford`), re-derived here from their equations.
Column ``k`` of :meth:`Classifier.classify` is column ``k`` of the closed form's solutions
(``robot.ik_batch``): the tests solve the FK pose of random configurations and find each
one in the column this module names.

In the closed forms' symbols (``t = q + theta offsets``):

* planar 3R: ``down`` when the lecture's elbow angle ``t2 + n2 - n1`` (``n_i = pi`` for a
  negative link length) has ``sin >= 0``, else ``up``;
* planar RPR: ``d+`` when the slide ``d >= -c.u`` (the root of ``|c + d u| = r`` with the
  plus sign), else ``d-``;
* PUMA-like: the wrist centre in frame 1 is ``(u, d3)`` with
  ``u = a2 c2 + a3 c23 - d4 s23``: shoulder ``left`` when ``sign(u)`` is the sign of ``d3``;
  elbow ``up`` when ``sign(d4 c3 + a3 s3) = sign(a2) sign(u)``; wrist ``noflip`` when
  ``sin t5 >= 0``;
* Stanford-like: the wrist centre in frame 1 is ``(s2 b, d2)`` with the boom
  ``b = d3 + d3_offset + d4``: shoulder ``left`` when ``sign(s2 b)`` is the sign of ``d2``;
  ``boom+`` when ``b >= 0``; wrist as above.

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
from kinsim.model.trig import cos_sin


@dataclass(frozen=True)
class Classifier:
    """Labels configurations with their closed-form branch column."""

    method: str
    """The closed form's method, e.g. ``"closed-form:puma"``."""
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


def _wrist_flip(q: FloatArray, theta5: float) -> np.ndarray:
    """0 (noflip) where ``sin(q5 + theta5) >= 0``, else 1 (flip)."""
    return np.where(_upper_half(q[:, 4] + theta5), 0, 1)


def _puma(t: DHTable) -> Callable[[FloatArray], np.ndarray]:
    r = t.rows
    a2, a3 = r[2].a, r[3].a
    d3, d4 = r[1].d + r[2].d, r[3].d
    sh_left = 1.0 if d3 >= 0.0 else -1.0
    sign_a2 = 1.0 if a2 > 0 else -1.0

    # d4 c3 + a3 s3 = h sin(t3 + beta) and a3 c23 - d4 s23 = h cos(t23 + beta), with
    # h = hypot(a3, d4), beta = atan2(d4, a3): one cosine and sign tests of reduced angles.
    h, beta = math.hypot(a3, d4), math.atan2(d4, a3)

    def classify(q: FloatArray) -> np.ndarray:
        t2 = q[:, 1] + r[1].theta
        t3 = q[:, 2] + r[2].theta
        c2, _ = cos_sin(t2)
        c, _ = cos_sin(t2 + t3 + beta)
        u_pos = a2 * c2 + h * c >= 0.0
        el_pos = _upper_half(t3 + beta)
        shoulder = np.where(u_pos == (sh_left > 0), 0, 1)
        elbow = np.where(el_pos == (u_pos == (sign_a2 > 0)), 0, 1)
        return 4 * shoulder + 2 * elbow + _wrist_flip(q, r[4].theta)

    return classify


def _stanford(t: DHTable) -> Callable[[FloatArray], np.ndarray]:
    r = t.rows
    sh_left = 1.0 if r[1].d >= 0.0 else -1.0
    boom_const = r[2].d + r[3].d

    def classify(q: FloatArray) -> np.ndarray:
        boom = q[:, 2] + boom_const
        # sign(s2 b) >= 0: sin t2 >= 0 and b >= 0, or both negative.
        s_rho_pos = _upper_half(q[:, 1] + r[1].theta) == (boom >= 0.0)
        shoulder = np.where(s_rho_pos == (sh_left > 0), 0, 1)
        sense = np.where(boom >= 0.0, 0, 1)
        return 4 * shoulder + 2 * sense + _wrist_flip(q, r[4].theta)

    return classify


_FAMILIES: dict[str, Callable[[DHTable], Callable[[FloatArray], np.ndarray]]] = {
    "closed-form:planar_3r": _planar_3r,
    "closed-form:planar_rpr": _planar_rpr,
    "closed-form:puma": _puma,
    "closed-form:stanford": _stanford,
}


def classifier(chain: SerialChain) -> Classifier | None:
    """The branch classifier of ``chain``'s closed form, or None when its IK is numeric."""
    form = closed_form(chain)
    if form is None or form.method not in _FAMILIES:
        return None
    fn = _FAMILIES[form.method](chain.table.to_modified())
    return Classifier(form.method, tuple(form.branches), fn)
