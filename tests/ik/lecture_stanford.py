"""Closed-form IK of Stanford-like arms (RRPRRR with a spherical wrist).

Family (modified DH, any lengths): types ``RRPRRR``; twists ``alpha_1 = -90``,
``alpha_2 = +90``, ``alpha_3 = 0`` deg, ``alpha_4, alpha_5 = +-90`` deg;
``a_1 = a_2 = a_3 = a_4 = a_5 = d_5 = 0``; any ``d_2`` (shoulder offset), ``d_4``, joint
offsets, ``alpha_0, a_0, d_1, d_6``, base and tool. This is the seed lecture's Stanford
(Scheinman) arm.

The lecture's FK gives the wrist centre ``p = (c1 s2 b - s1 d2, s1 s2 b + c1 d2, c2 b)``
with the boom length ``b = d_3 + d_4`` (``d_3`` the prismatic variable plus its offset).
Hence ``rho = s2 b = +-sqrt(p_x^2 + p_y^2 - d2^2)``,
``theta_1 = atan2(p_y, p_x) - atan2(d2, rho)``, ``b = +-sqrt(rho^2 + p_z^2)``,
``theta_2 = atan2(rho / b, p_z / b)``; the wrist (:mod:`lecture_wrist`) gives the rest.

Eight branches: shoulder ``left`` (offset ``d2`` to the left of the reach ``rho``) or
``right``; boom ``boom+`` (``b > 0``) or ``boom-`` (``b < 0``: the boom reaches through
the shoulder, a solution only where the stroke of ``d_3`` allows it, else it is reported
outside the limits); wrist ``noflip``/``flip``.

Singular (flagged, representative set): ``rho = 0`` (shoulder), ``b = 0`` (``theta_2`` free:
taken from ``q_ref``), ``theta_5 = 0`` (``theta_4`` from ``q_ref``, else shared
evenly with ``theta_6``).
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
from kinsim.model.transforms import FloatArray, rot_x, rot_z

# A squared-length discriminant within this (times the arm's length scale squared) of
# zero counts as zero [-].
DISC_TOL = 1e-14
# A boom shorter than this (times the length scale) leaves theta_2 free [-].
BOOM_TOL = 1e-10


def match(table: DHTable) -> ClosedForm | None:
    """The Stanford closed form if ``table`` (modified convention) has the family's shape."""
    r = table.rows
    if table.joint_types != "RRPRRR":
        return None
    shape = (
        is_angle(r[1].alpha, -90)
        and is_zero(r[1].a)
        and is_angle(r[2].alpha, 90)
        and is_zero(r[2].a)
        and is_angle(r[3].alpha, 0)
        and is_zero(r[3].a)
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
    disc_tol, boom_tol = DISC_TOL * scale**2, BOOM_TOL * scale
    d2 = r[1].d
    boom_const = r[2].d + r[3].d
    # t = q + offsets; the prismatic row's constant theta turns about the boom, like t4.
    offsets = np.array(
        [r[0].theta, r[1].theta, 0.0, r[3].theta + r[2].theta, r[4].theta, r[5].theta]
    )
    alphas = (r[3].alpha, r[4].alpha, r[5].alpha)
    rx_m90, rx_p90 = rot_x(-np.pi / 2), rot_x(np.pi / 2)
    rx_m90[np.abs(rx_m90) < 1e-15] = 0.0
    rx_p90[np.abs(rx_p90) < 1e-15] = 0.0
    sh_left = 1.0 if d2 >= 0.0 else -1.0
    columns = []
    labels = []
    for sh_name, s_rho in (("left", sh_left), ("right", -sh_left)):
        for boom_name, s_b in (("boom+", 1.0), ("boom-", -1.0)):
            columns.append((s_rho, s_b))
            labels.extend([f"{sh_name}/{boom_name}/noflip", f"{sh_name}/{boom_name}/flip"])

    to_inner = inner_map(pre, post)

    def solve(targets: FloatArray, q_ref: FloatArray | None) -> Candidates:
        m = targets.shape[0]
        inner = to_inner(targets)
        t_ref = offsets + (np.zeros((m, 6)) if q_ref is None else q_ref)
        px, py, pz = inner[:, 0, 3], inner[:, 1, 3], inner[:, 2, 3]
        rho2 = px * px + py * py - d2 * d2
        ok_arm = rho2 >= -disc_tol
        singular = ok_arm & (np.abs(rho2) <= disc_tol)
        rho_abs = np.sqrt(np.maximum(rho2, 0.0))
        boom_abs = np.hypot(rho_abs, pz)
        on_shoulder = boom_abs < boom_tol
        singular |= ok_arm & on_shoulder
        phi_xy = np.arctan2(py, px)
        q = np.zeros((m, 8, 6))
        for k, (s_rho, s_b) in enumerate(columns):
            rho = s_rho * rho_abs
            t1 = phi_xy - np.arctan2(d2, rho)
            t2 = np.where(on_shoulder, t_ref[:, 1], np.arctan2(s_b * rho, s_b * pz))
            r03 = rot_z(t1) @ rx_m90 @ rot_z(t2) @ rx_p90
            n36 = np.swapaxes(r03, 1, 2) @ inner[:, :3, :3]
            w, w_sing = wrist_angles(n36, *alphas, None if q_ref is None else t_ref[:, 3])
            singular |= ok_arm & w_sing
            for f in range(2):
                col = q[:, 2 * k + f]
                col[:, 0], col[:, 1], col[:, 2] = t1, t2, s_b * boom_abs - boom_const
                col[:, 3:] = w[:, f]
        q -= offsets
        ok = np.repeat(ok_arm[:, None], 8, axis=1)
        q[~ok] = 0.0
        return Candidates(q=q, ok=ok, singular=singular)

    return ClosedForm("closed-form:spherical_wrist_prismatic", tuple(labels), solve)
