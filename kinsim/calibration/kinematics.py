"""Tool poses as functions of the parameters, and their analytic identification Jacobian.

Every parameter moves the tool by an elementary motion of the chain at its place: a twist
or a length of the walk's row ``r`` turns or slides about (along) the ``x`` axis of frame
``r - 1``, ``beta`` turns about the ``y`` axis between them, ``theta`` and ``d`` about
(along) axis ``r``, the base's six about its own axes, the tool's about the tool point.
So column ``k`` of the Jacobian is ``[u x (p - o); u]`` for a rotation about the line
``(o, u)`` and ``[u; 0]`` for a translation along ``u``: exact at any parameter values,
one walk of the chain for every column (tests check it against finite differences).

Rows of a pose Jacobian are ``[vx vy vz wx wy wz]``: the tool point's velocity [m] and
the tool's angular velocity [rad] per unit change of each parameter, in the world frame.
Everything is batched over the configurations (numpy; a 6-joint walk of 100
configurations and its 42 columns take about 0.2 ms, less than a compiled kernel's call
overhead would save).
"""

from __future__ import annotations

import numpy as np

from kinsim.calibration.parameters import ParameterSpace, frame_change
from kinsim.model.transforms import FloatArray


def _cross(u: FloatArray, v: FloatArray) -> FloatArray:
    """Row-wise cross product of ``(..., 3)`` arrays (broadcasting)."""
    return np.stack(
        [
            u[..., 1] * v[..., 2] - u[..., 2] * v[..., 1],
            u[..., 2] * v[..., 0] - u[..., 0] * v[..., 2],
            u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0],
        ],
        axis=-1,
    )


def _row_constant(alpha: float, a: float, beta: float) -> FloatArray:
    """``Rx(alpha) Dx(a) Ry(beta)`` (4x4)."""
    ca, sa, cb, sb = np.cos(alpha), np.sin(alpha), np.cos(beta), np.sin(beta)
    return np.array(
        [
            [cb, 0.0, sb, a],
            [sa * sb, ca, -sa * cb, 0.0],
            [-ca * sb, sa, ca * cb, 0.0],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def _z_screws(theta: FloatArray, d: FloatArray) -> FloatArray:
    """``Rz(theta) Dz(d)`` for ``(N,)`` arrays: ``(N, 4, 4)``."""
    out = np.zeros((len(theta), 4, 4))
    c, s = np.cos(theta), np.sin(theta)
    out[:, 0, 0], out[:, 0, 1], out[:, 1, 0], out[:, 1, 1] = c, -s, s, c
    out[:, 2, 2], out[:, 2, 3], out[:, 3, 3] = 1.0, d, 1.0
    return out


def poses(space: ParameterSpace, x: FloatArray, q: FloatArray) -> FloatArray:
    """``world_T_tool`` ``(N, 4, 4)`` at parameter changes ``x`` and joints ``q`` ``(N, n)``."""
    return _walk(space, x, q, with_jacobian=False)[0]


def pose_jacobian(
    space: ParameterSpace, x: FloatArray, q: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """``world_T_tool`` ``(N, 4, 4)`` and the identification Jacobian ``(N, 6, P)``, one
    column per candidate of ``space`` (rows ``[v; w]``, see the module doc)."""
    pose, jac = _walk(space, x, q, with_jacobian=True)
    assert jac is not None
    return pose, jac


def _walk(
    space: ParameterSpace, x: FloatArray, q: FloatArray, with_jacobian: bool
) -> tuple[FloatArray, FloatArray | None]:
    q = np.asarray(q, dtype=float)
    x = np.asarray(x, dtype=float)
    n_conf = q.shape[0]
    alpha, a, beta, theta, d = space.row_values(x)
    base_v = space.frame_values(x, "base")
    base = space.base @ frame_change(base_v)
    frame = np.broadcast_to(base, (n_conf, 4, 4))
    # Per row: frame r-1, the frame after Rx Dx Ry (its y axis and origin), frame r.
    before: list[FloatArray] = []
    middle: list[FloatArray] = []
    after: list[FloatArray] = []
    for r in range(space.dof):
        mid = frame @ _row_constant(float(alpha[r]), float(a[r]), float(beta[r]))
        if space.prismatic[r]:
            zs = _z_screws(np.full(n_conf, theta[r]), d[r] + q[:, r])
        else:
            zs = _z_screws(theta[r] + q[:, r], np.full(n_conf, d[r]))
        nxt = mid @ zs
        if with_jacobian:
            before.append(frame)
            middle.append(mid)
            after.append(nxt)
        frame = nxt
    tool_v = space.frame_values(x, "tool")
    flange = frame @ space.tool  # the tool frame before its change
    pose = flange @ frame_change(tool_v)
    if not with_jacobian:
        return pose, None
    p = pose[:, :3, 3]
    jac = np.zeros((n_conf, 6, space.size))

    def rotation(k: int | None, u: FloatArray, o: FloatArray) -> None:
        if k is not None:
            jac[:, :3, k] = _cross(u, p - o)
            jac[:, 3:, k] = u

    def translation(k: int | None, u: FloatArray) -> None:
        if k is not None:
            jac[:, :3, k] = u

    # Base: B Dxyz(t) Rx(rx) Ry(ry) Rz(rz); the rotations turn about the moved origin.
    kb = space.index("base", -1, "x")
    assert kb is not None
    rb = space.base[:3, :3]
    ob = space.base[:3, :3] @ base_v[:3] + space.base[:3, 3]
    rx = frame_change(np.array([0, 0, 0, base_v[3], 0, 0.0]))[:3, :3]
    rxy = frame_change(np.array([0, 0, 0, base_v[3], base_v[4], 0.0]))[:3, :3]
    for i in range(3):
        translation(kb + i, np.broadcast_to(rb[:, i], (n_conf, 3)))
    for i, rot in enumerate((np.eye(3), rx, rxy)):
        rotation(kb + 3 + i, np.broadcast_to(rb @ rot[:, i], (n_conf, 3)), ob)
    for r in range(space.dof):
        f0, fm, f1 = before[r], middle[r], after[r]
        x_axis, o_prev = f0[:, :3, 0], f0[:, :3, 3]
        rotation(space.index("joint", r, "alpha"), x_axis, o_prev)
        translation(space.index("joint", r, "a"), x_axis)
        rotation(space.index("joint", r, "beta"), fm[:, :3, 1], fm[:, :3, 3])
        z_axis, o_r = f1[:, :3, 2], f1[:, :3, 3]
        rotation(space.index("joint", r, "theta"), z_axis, o_r)
        translation(space.index("joint", r, "d"), z_axis)
    # Tool: F Tn Dxyz(t) Rx Ry Rz; its rotations turn about the tool point itself.
    kt = space.index("tool", -1, "x")
    assert kt is not None
    rt = flange[:, :3, :3]
    for i in range(3):
        translation(kt + i, rt[:, :, i])
    rx = frame_change(np.array([0, 0, 0, tool_v[3], 0, 0.0]))[:3, :3]
    rxy = frame_change(np.array([0, 0, 0, tool_v[3], tool_v[4], 0.0]))[:3, :3]
    for i, rot in enumerate((np.eye(3), rx, rxy)):
        rotation(kt + 3 + i, rt @ rot[:, i], p)
    return pose, jac
