"""Joint ranges and the 2 pi periodicity of revolute joints.

A revolute angle and that angle plus a multiple of 2 pi are the same arm configuration;
:func:`wrap_into_limits` picks the representative inside the joint range (nearest to a
reference when one is given).
"""

from __future__ import annotations

import numpy as np

from kinsim.model.chain import SerialChain
from kinsim.model.transforms import FloatArray

# A joint value this close outside its range is round-off: it is snapped onto the limit
# [rad or m] (moving the tool by far less than the 1e-9 m verification tolerance).
LIMIT_SNAP = 1e-10


def wrap_into_limits(robot: SerialChain, q: FloatArray, q_ref: FloatArray | None) -> FloatArray:
    """Move revolute angles of ``q`` ``(M, K, dof)`` by multiples of 2 pi into their range.

    Among the in-range values the one nearest to ``q_ref`` ``(M, dof)`` (clipped into the
    range: the same choice, see below) is taken (without
    ``q_ref``: an in-range angle stays put, an out-of-range one takes the in-range value
    nearest to it); an angle that fits nowhere takes the value with the smallest limit
    violation. Values within :data:`LIMIT_SNAP` outside a limit (revolute or prismatic)
    are set onto it.
    """
    two_pi = 2.0 * np.pi
    lo, hi = robot.limits[:, 0], robot.limits[:, 1]
    revolute = ~robot.prismatic
    if q_ref is not None:
        # The in-range value nearest a reference outside the range is the one nearest the
        # range's end on that side: clipping the reference changes no choice, and keeps a
        # wild reference (degrees given for radians) from pushing every solution out.
        q_ref = np.clip(q_ref, lo, hi)
    if q_ref is None:
        b = q.copy()
    else:
        b = q + np.round((q_ref[:, None, :] - q) / two_pi) * np.where(revolute, two_pi, 0.0)
    # Only the (few) values outside their range need more work; flat indices keep the
    # gather and scatter cheap.
    idx = np.flatnonzero((b < lo) | (b > hi))
    if idx.size == 0:
        return b
    joint = idx % q.shape[-1]
    lo_s, hi_s = lo[joint], hi[joint]
    flat = b.reshape(-1)
    bs = flat[idx]
    rev = revolute[joint]
    if q_ref is None:
        out = np.where(rev, _nearest_in_range(bs, lo_s - LIMIT_SNAP, hi_s + LIMIT_SNAP), bs)
    else:
        centre = np.broadcast_to(q_ref[:, None, :], q.shape).reshape(-1)[idx]
        out = np.where(rev, _fit(bs, centre, lo_s - LIMIT_SNAP, hi_s + LIMIT_SNAP), bs)
    snap = (out >= lo_s - LIMIT_SNAP) & (out <= hi_s + LIMIT_SNAP)
    flat[idx] = np.where(snap, np.clip(out, lo_s, hi_s), out)
    return b


def _nearest_in_range(b: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """The ``b + 2 pi k`` in ``[lo, hi]`` nearest to out-of-range angles ``b``, else the
    one of the two representatives around the range with the smaller violation.

    Below the range the nearest candidate is the smallest representative ``>= lo``; above
    it the largest ``<= hi``; if that one overshoots, no representative fits.
    """
    two_pi = 2.0 * np.pi
    below = b < lo
    # First representative on the far side of the violated limit, moving towards the range.
    k = np.ceil(np.where(below, lo - b, b - hi) / two_pi)
    near = np.where(below, b + two_pi * k, b - two_pi * k)
    fits = (near >= lo) & (near <= hi)
    back = np.where(below, near - two_pi, near + two_pi)
    viol_near = np.where(below, near - hi, lo - near)
    viol_back = np.where(below, lo - back, back - hi)
    out: FloatArray = np.where(fits | (viol_near <= viol_back), near, back)
    return np.where((b >= lo) & (b <= hi), b, out)


def _fit(b: FloatArray, centre: FloatArray, lo: FloatArray, hi: FloatArray) -> FloatArray:
    """In-range neighbour ``b +- 2 pi`` nearest to ``centre``, else the least violation.

    ``b`` is the 2 pi representative nearest to ``centre``; ``centre`` lies in (or next to)
    the range, so no other representative can be nearer.
    """
    two_pi = 2.0 * np.pi
    up, dn = b + two_pi, b - two_pi
    in_b = (b >= lo) & (b <= hi)
    in_up = (up >= lo) & (up <= hi)
    in_dn = (dn >= lo) & (dn <= hi)
    nearer_up = np.abs(up - centre) <= np.abs(dn - centre)
    shifted = np.where(in_up & (nearer_up | ~in_dn), up, dn)
    viol_b = np.maximum(lo - b, 0.0) + np.maximum(b - hi, 0.0)
    viol_up = np.maximum(lo - up, 0.0) + np.maximum(up - hi, 0.0)
    viol_dn = np.maximum(lo - dn, 0.0) + np.maximum(dn - hi, 0.0)
    least = np.where(viol_up < viol_b, up, b)
    least = np.where(viol_dn < np.minimum(viol_b, viol_up), dn, least)
    out: FloatArray = np.where(in_b, b, np.where(in_up | in_dn, shifted, least))
    return out
