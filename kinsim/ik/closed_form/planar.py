"""Closed-form IK of planar 3-DOF arms: 3R (the lecture's wrist-point method) and RPR.

Angles here are the lecture's: ``theta_1`` from the x axis, ``theta_2``, ``theta_3`` relative
to the previous link, ``phi_e = theta_1 + theta_2 + theta_3``.

**3R** (modified DH ``RRR`` with ``alpha_1 = alpha_2 = 0``; any ``alpha_0, a_0``, ``d_i``,
offsets, base and tool). Lecture 05:

* wrist point ``x_w = x_e - l3 cos phi_e``, ``y_w = y_e - l3 sin phi_e`` (for a general
  tool, the wrist is the target with the tool transform removed);
* ``beta = acos((l1^2 + l2^2 - r^2) / (2 l1 l2))``, ``r^2 = x_w^2 + y_w^2``;
  ``theta_2 = pi - beta``;
* ``gamma = acos((r^2 + l1^2 - l2^2) / (2 r l1))``, ``alpha = atan2(y_w, x_w)``,
  ``theta_1 = alpha - gamma``, ``theta_3 = phi_e - theta_1 - theta_2`` (branch ``"down"``);
* the other branch (``"up"``, the lecture's elbow-up configuration):
  ``theta_1' = theta_1 + 2 gamma``, ``theta_2' = -theta_2``,
  ``theta_3' = theta_3 + 2 (theta_2 - gamma)``.

Boundary (``r = l1 + l2`` or ``|l1 - l2|``): both branches coincide, flagged singular. With
``l1 = l2`` and the wrist on joint 1 (``r = 0``) ``theta_1`` is free: it is taken from
``q_ref`` (0 without one), flagged singular.

**RPR** (modified DH ``RPR``, prismatic axis in the plane, joint 3 parallel to joint 1).
The wrist (frame 3 origin) in the turning frame 1 is ``c + d u`` (``u`` the unit slide
direction), so ``|c + d u| = r`` gives ``d = -c.u +- sqrt((c.u)^2 - |c|^2 + r^2)`` (branches
``"d+"``, ``"d-"``), then ``theta_1`` from the wrist's direction and ``theta_3`` from
``phi_e``.
"""

from __future__ import annotations

import numpy as np

from kinsim.ik.closed_form.families import (
    Candidates,
    ClosedForm,
    ends,
    inner_map,
    is_angle,
    is_zero,
    length_scale,
)
from kinsim.model.dh import DHTable
from kinsim.model.transforms import FloatArray, dh_link

# A cosine beyond +-1 by less than this is the workspace boundary, not outside it [-].
COS_TOL = 1e-12
# Wrist this close to joint 1 (times l1 + l2) leaves theta_1 free when l1 = l2 [-].
ORIGIN_TOL = 1e-12


def lecture_3r(
    x_e: FloatArray,
    y_e: FloatArray,
    phi_e: FloatArray,
    l1: float,
    l2: float,
    l3: float,
    theta1_free: FloatArray | float = 0.0,
) -> tuple[FloatArray, FloatArray, np.ndarray, np.ndarray]:
    """The lecture's planar 3R IK, both branches.

    Args:
        x_e: End-point x [m], shape ``(M,)``.
        y_e: End-point y [m].
        phi_e: End-effector orientation [rad].
        l1: Link length [m] (> 0).
        l2: Link length [m] (> 0).
        l3: Link length [m] from the wrist to the end point.
        theta1_free: ``theta_1`` used where it is free (``l1 = l2``, wrist at the origin).

    Returns:
        ``(M, 3)`` down-branch (``theta_1 = alpha - gamma``) and ``(M, 3)`` up-branch angles
        [rad], ``(M,)`` reachable mask, ``(M,)`` singular mask.
    """
    x_w = x_e - l3 * np.cos(phi_e)
    y_w = y_e - l3 * np.sin(phi_e)
    r2 = x_w * x_w + y_w * y_w
    r = np.sqrt(r2)
    cos_beta = (l1 * l1 + l2 * l2 - r2) / (2.0 * l1 * l2)
    reachable = np.abs(cos_beta) <= 1.0 + COS_TOL
    beta = np.arccos(np.clip(cos_beta, -1.0, 1.0))
    theta2 = np.pi - beta
    at_origin = r <= ORIGIN_TOL * (l1 + l2)
    cos_gamma = (r2 + l1 * l1 - l2 * l2) / (2.0 * np.where(at_origin, 1.0, r) * l1)
    gamma = np.where(at_origin, 0.0, np.arccos(np.clip(cos_gamma, -1.0, 1.0)))
    alpha = np.where(at_origin, theta1_free, np.arctan2(y_w, x_w))
    theta1 = alpha - gamma
    theta3 = phi_e - theta1 - theta2
    down = np.stack([theta1, theta2, theta3], axis=-1)
    up = np.stack([theta1 + 2.0 * gamma, -theta2, theta3 + 2.0 * (theta2 - gamma)], axis=-1)
    singular = reachable & ((np.abs(np.abs(cos_beta) - 1.0) <= COS_TOL) | at_origin)
    return down, up, reachable, singular


def _planar_angle(m: FloatArray) -> FloatArray:
    """In-plane angle [rad] of the x axes of transforms ``(M, 4, 4)``."""
    return np.arctan2(m[:, 1, 0], m[:, 0, 0])


def _match_3r(table: DHTable) -> ClosedForm | None:
    r = table.rows
    if not (is_angle(r[1].alpha, 0) and is_angle(r[2].alpha, 0)):
        return None
    a1, a2 = r[1].a, r[2].a
    if is_zero(a1) or is_zero(a2):
        return None
    pre, post = ends(table)
    # d_2 shifts along the common z axis only; with d_1 in pre and d_3 in post the plane is z = 0.
    post = dh_link(0.0, 0.0, 0.0, r[1].d) @ post
    offsets = np.array([row.theta for row in r])
    n1 = np.pi if a1 < 0 else 0.0
    n2 = np.pi if a2 < 0 else 0.0
    l1, l2 = abs(a1), abs(a2)

    to_inner = inner_map(pre, post)

    def solve(targets: FloatArray, q_ref: FloatArray | None) -> Candidates:
        m = targets.shape[0]
        inner = to_inner(targets)
        t_ref = offsets + (np.zeros((m, 3)) if q_ref is None else q_ref)
        free = t_ref[:, 0] + n1
        down, up, ok1, singular = lecture_3r(
            inner[:, 0, 3], inner[:, 1, 3], _planar_angle(inner), l1, l2, 0.0, free
        )
        q = np.stack([down, up], axis=1)
        # Lecture angles are the links' absolute directions; DH angles also carry the
        # offsets and the pi of a negative link length.
        t1 = q[..., 0] - n1
        t2 = q[..., 0] + q[..., 1] - n2 - t1
        t3 = q[..., 0] + q[..., 1] + q[..., 2] - t1 - t2
        q = np.stack([t1, t2, t3], axis=-1) - offsets
        ok = np.repeat(ok1[:, None], 2, axis=1)
        q[~ok] = 0.0
        return Candidates(q=q, ok=ok, singular=singular)

    return ClosedForm("closed-form:planar_3r", ("down", "up"), solve)


def _match_rpr(table: DHTable) -> ClosedForm | None:
    r = table.rows
    if not is_zero(np.cos(r[1].alpha)):
        return None
    pre, post = ends(table)
    offsets = np.array([r[0].theta, 0.0, r[2].theta])
    # Frame 1 (turning with theta_1) to frame 3 before Rz(theta_3), as a function of d.

    def g(d: float) -> FloatArray:
        return dh_link(r[1].alpha, r[1].a, r[1].theta, r[1].d + d) @ dh_link(
            r[2].alpha, r[2].a, 0.0, 0.0
        )

    g0, g1 = g(0.0), g(1.0)
    c, u = g0[:3, 3], g1[:3, 3] - g0[:3, 3]
    axis3 = g0[:3, 2]
    if not (is_zero(u[2]) and is_zero(abs(axis3[2]) - 1.0)):
        return None
    s3 = 1.0 if axis3[2] > 0 else -1.0
    psi = float(np.arctan2(g0[1, 0], g0[0, 0]))
    # The discriminant is a squared length: its tolerance scales with the arm [m^2].
    disc_tol = COS_TOL * length_scale(table) ** 2
    cu = float(c[:2] @ u[:2])
    cc = float(c[:2] @ c[:2])

    to_inner = inner_map(pre, post)

    def solve(targets: FloatArray, q_ref: FloatArray | None) -> Candidates:
        m = targets.shape[0]
        inner = to_inner(targets)
        wx, wy = inner[:, 0, 3], inner[:, 1, 3]
        phi = _planar_angle(inner)
        disc = cu * cu - cc + wx * wx + wy * wy
        ok1 = disc >= -disc_tol
        singular = ok1 & (np.abs(disc) <= disc_tol)
        root = np.sqrt(np.maximum(disc, 0.0))
        q = np.zeros((m, 2, 3))
        for k, sign in enumerate((1.0, -1.0)):
            d = -cu + sign * root
            wc = c[:2, None] + d * u[:2, None]
            t1 = np.arctan2(wy, wx) - np.arctan2(wc[1], wc[0])
            t3 = s3 * (phi - t1 - psi)
            q[:, k, 0], q[:, k, 1], q[:, k, 2] = t1, d, t3
        q -= offsets
        ok = np.repeat(ok1[:, None], 2, axis=1)
        q[~ok] = 0.0
        return Candidates(q=q, ok=ok, singular=singular)

    return ClosedForm("closed-form:planar_rpr", ("d+", "d-"), solve)


def match(table: DHTable) -> ClosedForm | None:
    """A planar 3R or RPR closed form if ``table`` (modified convention) is planar."""
    if table.joint_types == "RRR":
        return _match_3r(table)
    if table.joint_types == "RPR":
        return _match_rpr(table)
    return None
