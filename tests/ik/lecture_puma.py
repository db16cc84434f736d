"""Closed-form IK of PUMA-like arms (Pieper: three intersecting wrist axes).

Family (modified DH, any lengths): twists ``alpha_1 = -90, alpha_2 = 0, alpha_3 = -90``
deg, ``alpha_4, alpha_5 = +-90`` deg; ``a_1 = a_4 = a_5 = d_5 = 0``; ``a_2 != 0``; any
``a_3, d_2 + d_3, d_4``, any ``alpha_0, a_0, d_1, d_6``, joint offsets, base and tool.
This is the seed lecture's (and Craig's) PUMA 560 table.

The wrist centre ``p`` (origin of frames 4-6) fixes the arm (Craig, Introduction to
Robotics, sec. 4.7, re-derived here in the same symbols, ``d3`` standing for ``d_2 + d_3``):

* ``theta_1 = atan2(p_y, p_x) - atan2(d3, +-rho)``, ``rho = sqrt(p_x^2 + p_y^2 - d3^2)``;
* ``a3 c3 - d4 s3 = K = (|p|^2 - a2^2 - a3^2 - d3^2 - d4^2) / (2 a2)``, so
  ``theta_3 = atan2(a3, d4) - atan2(K, +-sqrt(a3^2 + d4^2 - K^2))``;
* with ``u = c1 p_x + s1 p_y``, ``A = a2 c3 + a3``, ``B = a2 s3 - d4``:
  ``theta_23 = atan2(B u - A p_z, A u + B p_z)``, ``theta_2 = theta_23 - theta_3``;

then the wrist (:mod:`lecture_wrist`) gives ``theta_4..6``: eight branches in all.

Branch labels, fixed per column: shoulder ``left`` when the shoulder offset ``d3`` points
to the left of the reach ``u`` (seen from above, ``z_0`` up), else ``right``; elbow ``up``
when the elbow lies above the shoulder-wrist line as seen with the reach pointing away
(``a2 (a3 s3 + d4 c3) u > 0``); wrist ``noflip`` with ``theta_5 >= 0``, ``flip`` with
``theta_4 + pi, -theta_5, theta_6 + pi``.

Singular (flagged, representative set): shoulder (``rho = 0``), elbow stretched or folded
(``a3^2 + d4^2 = K^2``, the workspace boundary), wrist centre on the joint-2 axis
(``theta_2`` free: taken from ``q_ref``), wrist (``theta_5 = 0``: ``theta_4`` from
``q_ref``, else ``theta_4`` and ``theta_6`` share the rotation evenly).
"""

from __future__ import annotations

import numpy as np
from lecture_wrist import wrist_angles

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
from kinsim.model.transforms import FloatArray
from kinsim.model.trig import cos_sin

# A squared-length discriminant within this (times the arm's length scale squared) of
# zero counts as zero: the workspace boundary [-].
DISC_TOL = 1e-14
# Wrist centre this close (times the length scale) to the joint-2 axis leaves theta_2
# free [-].
AXIS_TOL = 1e-10


def match(table: DHTable) -> ClosedForm | None:
    """The PUMA closed form if ``table`` (modified convention) has the family's shape."""
    r = table.rows
    if table.joint_types != "RRRRRR":
        return None
    shape = (
        is_angle(r[1].alpha, -90)
        and is_zero(r[1].a)
        and is_angle(r[2].alpha, 0)
        and not is_zero(r[2].a)
        and is_angle(r[3].alpha, -90)
        and (is_angle(r[4].alpha, 90) or is_angle(r[4].alpha, -90))
        and is_zero(r[4].a)
        and is_zero(r[4].d)
        and (is_angle(r[5].alpha, 90) or is_angle(r[5].alpha, -90))
        and is_zero(r[5].a)
    )
    if not shape:
        return None
    pre, post = ends(table)
    scale = length_scale(table)
    disc_tol, axis_tol = DISC_TOL * scale**2, AXIS_TOL * scale
    a2, a3 = r[2].a, r[3].a
    d3, d4 = r[1].d + r[2].d, r[3].d
    offsets = np.array([row.theta for row in r])
    alphas = (r[3].alpha, r[4].alpha, r[5].alpha)
    # Column order: shoulder left/right x elbow up/down x wrist noflip/flip.
    sh_left = 1.0 if d3 >= 0.0 else -1.0
    columns = []
    labels = []
    for sh_name, s_rho in (("left", sh_left), ("right", -sh_left)):
        for el_name, up in (("up", True), ("down", False)):
            s_el = np.sign(a2) * s_rho * (1.0 if up else -1.0)
            columns.append((s_rho, s_el))
            labels.extend([f"{sh_name}/{el_name}/noflip", f"{sh_name}/{el_name}/flip"])

    to_inner = inner_map(pre, post)

    def solve(targets: FloatArray, q_ref: FloatArray | None) -> Candidates:
        m = targets.shape[0]
        inner = to_inner(targets)
        t_ref = offsets + (np.zeros((m, 6)) if q_ref is None else q_ref)
        px, py, pz = inner[:, 0, 3], inner[:, 1, 3], inner[:, 2, 3]
        rho2 = px * px + py * py - d3 * d3
        kk = (px * px + py * py + pz * pz - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2.0 * a2)
        el2 = a3 * a3 + d4 * d4 - kk * kk
        ok_arm = (rho2 >= -disc_tol) & (el2 >= -disc_tol)
        singular = ok_arm & ((np.abs(rho2) <= disc_tol) | (np.abs(el2) <= disc_tol))
        rho = np.sqrt(np.maximum(rho2, 0.0))
        el = np.sqrt(np.maximum(el2, 0.0))
        phi_xy = np.arctan2(py, px)
        beta = np.arctan2(a3, d4)
        q = np.zeros((m, 8, 6))
        for k, (s_rho, s_el) in enumerate(columns):
            t1 = phi_xy - np.arctan2(d3, s_rho * rho)
            t3 = beta - np.arctan2(kk, s_el * el)
            (c1, s1), (c3, s3) = cos_sin(t1), cos_sin(t3)
            u = c1 * px + s1 * py
            aa, bb = a2 * c3 + a3, a2 * s3 - d4
            on_axis = np.hypot(u, pz) < axis_tol
            singular |= ok_arm & on_axis
            t23 = np.where(
                on_axis, t_ref[:, 1] + t3, np.arctan2(bb * u - aa * pz, aa * u + bb * pz)
            )
            c23, s23 = cos_sin(t23)
            # n36 = R_0^3^T R_0^6 with R_0^3 = Rz(t1) Rx(-90) Rz(t23), row by row (rows of
            # R_0^6 are r0, r1, r2; h = c1 r0 + s1 r1): cheaper than a batched matmul.
            r06 = inner[:, :3, :3]
            h = c1[:, None] * r06[:, 0] + s1[:, None] * r06[:, 1]
            n36 = np.empty((m, 3, 3))
            n36[:, 0] = c23[:, None] * h - s23[:, None] * r06[:, 2]
            n36[:, 1] = -s23[:, None] * h - c23[:, None] * r06[:, 2]
            n36[:, 2] = c1[:, None] * r06[:, 1] - s1[:, None] * r06[:, 0]
            w, w_sing = wrist_angles(n36, *alphas, None if q_ref is None else t_ref[:, 3])
            singular |= ok_arm & w_sing
            for f in range(2):
                col = q[:, 2 * k + f]
                col[:, 0], col[:, 1], col[:, 2] = t1, t23 - t3, t3
                col[:, 3:] = w[:, f]
        q -= offsets
        ok = np.repeat(ok_arm[:, None], 8, axis=1)
        q[~ok] = 0.0
        return Candidates(q=q, ok=ok, singular=singular)

    return ClosedForm("closed-form:spherical_wrist_parallel", tuple(labels), solve)
