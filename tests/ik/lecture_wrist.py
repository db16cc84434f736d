"""Spherical wrist: the last three joints' angles from the wrist's rotation.

With ``a_3 = a_4 = a_5 = d_5 = 0`` and twists ``alpha_4, alpha_5`` of +-90 deg the wrist
rotation factors as ``R_3^6 = Rx(alpha_3) Rz(t4) Rx(alpha_4) Rz(t5) Rx(alpha_5) Rz(t6)``,
which is a Z-Y-Z Euler product ``Rz(t4) Ry(-s t5) Rz(e t6) E`` (``s = sign(alpha_4)``;
``e = 1, E = I`` when ``alpha_5 = -alpha_4``, else ``e = -1, E = Rx(180 deg)``).

Two solutions per rotation ("noflip" with ``t5 >= 0`` and "flip" with
``t4 + pi, -t5, t6 + pi``). At ``sin t5 = 0`` only ``t4 + t6`` (or ``t4 - t6``) is fixed:
the representative set then gives the "noflip" column ``t4`` of the reference
configuration ("flip" has ``t4 + pi``); without one, ``t4`` and ``t6`` share the rotation
about the aligned axes evenly (``|t4| = |t6|``, which keeps both inside symmetric limits
whenever that is possible). The pose is flagged singular.
"""

from __future__ import annotations

import numpy as np

from kinsim.model.transforms import FloatArray

# |sin t5| below which t4 is no longer determined by the target [-].
SINGULAR_SIN = 1e-10


def wrist_angles(
    n_36: FloatArray,
    alpha_3: float,
    alpha_4: float,
    alpha_5: float,
    t4_ref: FloatArray | None,
) -> tuple[FloatArray, np.ndarray]:
    """Wrist angles for rotations ``R_3^6`` ``(M, 3, 3)``.

    Args:
        n_36: Rotation of frame 6 in frame 3 (before the wrist's own ``Rx(alpha_3)``).
        alpha_3: Twist of row 4 [rad].
        alpha_4: Twist of row 5 [rad], +-pi/2.
        alpha_5: Twist of row 6 [rad], +-pi/2.
        t4_ref: ``(M,)`` angle [rad] used for ``t4`` at a wrist singularity, or None: then
            ``t4`` and ``t6`` share the rotation about the aligned axes evenly.

    Returns:
        ``(M, 2, 3)`` angles ``(t4, t5, t6)`` [rad] for noflip, flip; ``(M,)`` singular mask.
    """
    ca, sa = np.cos(alpha_3), np.sin(alpha_3)
    if abs(ca) < 1e-15:
        ca = 0.0
    if abs(sa) < 1e-15:
        sa = 0.0
    # n = Rx(alpha_3)^T n_36, row by row (twists are usually 0 or +-90 deg: exact).
    n = np.empty_like(n_36)
    n[:, 0] = n_36[:, 0]
    n[:, 1] = ca * n_36[:, 1] + sa * n_36[:, 2]
    n[:, 2] = ca * n_36[:, 2] - sa * n_36[:, 1]
    same = np.sin(alpha_4) * np.sin(alpha_5) > 0
    if same:
        # n @ Rx(180)^T flips the y and z columns.
        n[:, :, 1:] *= -1.0
    sb = np.hypot(n[:, 0, 2], n[:, 1, 2])
    cb = n[:, 2, 2]
    b = np.arctan2(sb, cb)
    singular = sb < SINGULAR_SIN
    s4 = 1.0 if np.sin(alpha_4) > 0 else -1.0
    # a + c (or a - c) from the well-conditioned combination, so c stays accurate as sin b -> 0.
    sum_ac = np.arctan2(n[:, 1, 0] - n[:, 0, 1], n[:, 0, 0] + n[:, 1, 1])
    dif_ac = np.arctan2(-(n[:, 1, 0] + n[:, 0, 1]), -(n[:, 0, 0] - n[:, 1, 1]))
    # At the singularity the "noflip" column (the second when s4 > 0) gets t4 = t4_ref, or
    # without a reference half the rotation about the aligned axes (|t4| = |t6|).
    shift = np.pi if s4 > 0 else 0.0
    shared = 0.5 * np.where(cb >= 0.0, sum_ac, dif_ac)
    a_rep = (shared if t4_ref is None else t4_ref) - shift
    a = np.where(singular, a_rep, np.arctan2(n[:, 1, 2], n[:, 0, 2]))
    c = np.where(cb >= 0.0, sum_ac - a, a - dif_ac)
    eps6 = -1.0 if same else 1.0
    out = np.empty((n.shape[0], 2, 3))
    # Branch with sin b >= 0 gives t5 = -s4 * b; "noflip" is the one with t5 >= 0.
    first = np.stack([a, -s4 * b, eps6 * c], axis=-1)
    second = np.stack([a + np.pi, s4 * b, eps6 * (c + np.pi)], axis=-1)
    if s4 < 0:
        out[:, 0], out[:, 1] = first, second
    else:
        out[:, 0], out[:, 1] = second, first
    return out, singular
