"""A cross-section of a workspace map through any plane: an image of its voxels.

The plane is sampled on a square pixel grid of the voxel's pitch, spanned by two unit
vectors ``u, v`` in it; each pixel takes the values of the voxel its centre lies in. For
a plane normal to a world axis the pixels are the voxels of one layer exactly (their
centres coincide).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from kinsim.errors import ParameterError
from kinsim.model.bounds import MAX_LENGTH
from kinsim.model.transforms import FloatArray
from kinsim.workspace.grid import Grid
from kinsim.workspace.map import WorkspaceMap

AXES = "xyz"
_AXIS_TOL = 1e-12


@dataclass(frozen=True)
class Plane:
    """A plane through ``point`` [m] with unit ``normal`` (world frame)."""

    point: tuple[float, float, float]
    normal: tuple[float, float, float]

    def __post_init__(self) -> None:
        p, n = np.array(self.point, dtype=float), np.array(self.normal, dtype=float)
        if p.shape != (3,) or not np.all(np.isfinite(p)) or np.any(np.abs(p) > MAX_LENGTH):
            raise ParameterError("plane", f"expected a finite point within {MAX_LENGTH:g} m")
        big = float(np.max(np.abs(n))) if n.shape == (3,) and np.all(np.isfinite(n)) else 0.0
        if not big > 0.0:
            raise ParameterError("plane", "expected a finite, non-zero normal")
        unit = n / big  # scaled first, so that neither 1e308 nor 1e-300 over- or underflows
        unit /= np.linalg.norm(unit)
        object.__setattr__(self, "point", (float(p[0]), float(p[1]), float(p[2])))
        object.__setattr__(self, "normal", (float(unit[0]), float(unit[1]), float(unit[2])))

    @classmethod
    def axis(cls, axis: str, value: float) -> Plane:
        """The plane ``axis = value`` (``axis`` one of x, y, z; ``value`` [m])."""
        if axis not in AXES:
            raise ParameterError("plane", f"expected an axis x, y or z, got {axis!r}")
        k = AXES.index(axis)
        point, normal = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
        point[k], normal[k] = value, 1.0
        return cls((point[0], point[1], point[2]), (normal[0], normal[1], normal[2]))

    @property
    def axis_index(self) -> int | None:
        """The world axis the plane is normal to, or None for an oblique plane."""
        n = np.abs(np.array(self.normal))
        k = int(np.argmax(n))
        return k if n[k] > 1.0 - _AXIS_TOL else None

    def basis(self) -> tuple[FloatArray, FloatArray]:
        """In-plane unit vectors ``u, v`` (``u x v = normal``): for a plane normal to an axis
        the other two axes in order (x-y, x-z (v = z up), y-z); else ``u`` horizontal."""
        k = self.axis_index
        if k == 0:
            return np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
        if k == 1:
            return np.array([1.0, 0.0, 0.0]), np.array([0.0, 0.0, 1.0])
        if k == 2:
            return np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
        n = np.array(self.normal)
        u = np.cross([0.0, 0.0, 1.0], n)
        u /= np.linalg.norm(u)
        return u, np.cross(n, u)

    def label(self) -> str:
        """e.g. ``"y = 0 m"``, or the point and normal of an oblique plane."""
        k = self.axis_index
        if k is not None:
            # Rounded so that a plane computed as origin + voxel / 2 does not read -1e-16.
            return f"{AXES[k]} = {round(self.point[k], 12) + 0.0:.4g} m"
        p = ", ".join(f"{v:.4g}" for v in self.point)
        n = ", ".join(f"{v:.4g}" for v in self.normal)
        return f"through ({p}) m, normal ({n})"

    def axis_names(self) -> tuple[str, str]:
        """Names of the image axes, e.g. ``("x [m]", "z [m]")``."""
        k = self.axis_index
        if k is not None:
            names = [a for i, a in enumerate(AXES) if i != k]
            return f"{names[0]} [m]", f"{names[1]} [m]"
        return "u [m] (horizontal in the plane)", "v [m] (in the plane)"


@dataclass(frozen=True, eq=False)
class Section:
    """The values of a map over a plane: ``(H, W)`` images, row 0 at the lowest ``v``.

    Attributes:
        plane: The plane.
        u0, v0: In-plane coordinates [m] of pixel ``(0, 0)``'s centre (from ``plane.point``).
        pixel: Pixel edge [m].
        reachable: Pixels whose voxel is reached.
        branches: Branch count per pixel (-1 where not reached), or None.
        measure: Best manipulability per pixel (NaN where not reached).
        oriented: Per pixel, :meth:`Oriented.shown` (the orientations reached, or the
            branches with the given orientation; -1 where not tried), or None.
        points: ``(H, W, 3)`` world centres of the pixels [m].
    """

    plane: Plane
    u0: float
    v0: float
    pixel: float
    reachable: np.ndarray
    branches: np.ndarray | None
    measure: FloatArray
    oriented: np.ndarray | None
    points: FloatArray

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """``(u_min, u_max, v_min, v_max)`` [m] of the image's outer edges."""
        h, w = self.reachable.shape
        half = 0.5 * self.pixel
        return (
            self.u0 - half,
            self.u0 + (w - 1) * self.pixel + half,
            self.v0 - half,
            self.v0 + (h - 1) * self.pixel + half,
        )

    @property
    def area(self) -> float:
        """Reached area of the section [m^2]."""
        return float(self.reachable.sum()) * self.pixel**2


def default_plane(wmap: WorkspaceMap) -> Plane:
    """A planar map's own plane; else the vertical x-z plane through ``frame0``."""
    g = wmap.grid
    if any(g.flat):
        k = g.flat.index(True)
        return Plane.axis(AXES[k], float(g.origin[k] + 0.5 * g.voxel))
    return Plane.axis("y", float(wmap.frame0[1]))


def _pixels(g: Grid, plane: Plane) -> tuple[FloatArray, np.ndarray, np.ndarray, int, int]:
    """Pixel centres ``(H, W, 3)`` of ``plane`` over the box of ``g``, their voxel indices
    ``(H W, 3)`` and in-box mask, and ``H, W``."""
    u, v = plane.basis()
    p0 = np.array(plane.point)
    lo, hi = g.lower(), g.upper()
    corners = np.array(np.meshgrid(*zip(lo, hi, strict=True))).reshape(3, -1).T
    cu, cv = (corners - p0) @ u, (corners - p0) @ v
    pitch = g.voxel
    if plane.axis_index is not None:
        # Align pixel centres with voxel centres: the section is one layer of voxels.
        ou = (np.array(g.origin) + 0.5 * pitch - p0) @ u
        ov = (np.array(g.origin) + 0.5 * pitch - p0) @ v
        u_start = ou + pitch * math.ceil((cu.min() - ou) / pitch - 1e-9)
        v_start = ov + pitch * math.ceil((cv.min() - ov) / pitch - 1e-9)
    else:
        u_start, v_start = float(cu.min()) + 0.5 * pitch, float(cv.min()) + 0.5 * pitch
    w = max(1, math.ceil((cu.max() - u_start) / pitch - 1e-9))
    h = max(1, math.ceil((cv.max() - v_start) / pitch - 1e-9))
    su = u_start + pitch * np.arange(w)
    sv = v_start + pitch * np.arange(h)
    pts = p0 + su[None, :, None] * u + sv[:, None, None] * v
    flat_pts = pts.reshape(-1, 3)
    ijk, inbox = g.cells(flat_pts)
    on_plane = np.all(
        ~np.array(g.flat) | (np.abs(flat_pts - (g.lower() + 0.5 * g.voxel)) <= 0.5 * g.voxel), -1
    )
    return pts, ijk, inbox & on_plane, h, w


def check_plane(g: Grid, plane: Plane) -> None:
    """Refuse a plane that misses the box of grid ``g`` (or a planar grid's plane).

    Raises:
        ParameterError: it does.
    """
    if not _pixels(g, plane)[2].any():
        raise ParameterError("plane", f"the plane {plane.label()} does not cut the map")


def section(wmap: WorkspaceMap, plane: Plane) -> Section:
    """The cross-section of ``wmap`` through ``plane`` (see the module docstring).

    Raises:
        ParameterError: the plane misses the map's box (or a planar map's plane).
    """
    g = wmap.grid
    pts, ijk, inbox, h, w = _pixels(g, plane)
    if not inbox.any():
        raise ParameterError("plane", f"the plane {plane.label()} does not cut the map")
    u, v = plane.basis()
    rel = pts[0, 0] - np.array(plane.point)
    idx = g.flat_index(ijk)
    reach = (wmap.reachable.ravel()[idx] & inbox).reshape(h, w)
    counts = wmap.branch_count
    branches = None
    if counts is not None:
        branches = np.where(reach, counts.ravel()[idx].reshape(h, w).astype(np.int16), -1)
    measure = np.where(reach, wmap.manipulability.ravel()[idx].reshape(h, w), np.nan)
    oriented = None
    if wmap.oriented is not None:
        got = wmap.oriented.shown().ravel()[idx].reshape(h, w).astype(np.int32)
        oriented = np.where(inbox.reshape(h, w), got, -1)
    return Section(
        plane=plane,
        u0=float(rel @ u),
        v0=float(rel @ v),
        pixel=g.voxel,
        reachable=reach,
        branches=branches,
        measure=measure,
        oriented=oriented,
        points=pts,
    )


def in_plane(sec: Section, points: FloatArray) -> FloatArray:
    """``(..., 2)`` in-plane coordinates ``(u, v)`` [m] of world ``points`` ``(..., 3)``
    (projected along the normal), in the frame of :attr:`Section.extent`."""
    u, v = sec.plane.basis()
    rel = np.asarray(points, dtype=float) - np.array(sec.plane.point)
    return np.stack([rel @ u, rel @ v], axis=-1)


def to_world(sec: Section, uv: FloatArray) -> FloatArray:
    """``(..., 3)`` world points [m] of in-plane coordinates ``uv`` ``(..., 2)``."""
    u, v = sec.plane.basis()
    q = np.asarray(uv, dtype=float)
    out: FloatArray = np.array(sec.plane.point) + q[..., :1] * u + q[..., 1:2] * v
    return out


def height_line(
    sec: Section, z: float, extent: tuple[float, float, float, float] | None = None
) -> FloatArray | None:
    """``(2, 2)`` in-plane end points ``(u, v)`` [m] of where the horizontal plane at
    height ``z`` [m] (a floor) cuts the section, clipped to ``extent`` (``u_min, u_max,
    v_min, v_max``; default :attr:`Section.extent`); None for a horizontal section
    (parallel to it) or where the line misses the extent."""
    u, v = sec.plane.basis()
    gu, gv = float(u[2]), float(v[2])
    rhs = z - sec.plane.point[2]
    if math.hypot(gu, gv) < 1e-9:
        return None
    u_lo, u_hi, v_lo, v_hi = sec.extent if extent is None else extent
    # The line gu * a + gv * b = rhs, clipped to the box by its crossings of the edges.
    ends: list[tuple[float, float]] = []
    if abs(gv) > 1e-12:
        ends += [(a, (rhs - gu * a) / gv) for a in (u_lo, u_hi)]
    if abs(gu) > 1e-12:
        ends += [((rhs - gv * b) / gu, b) for b in (v_lo, v_hi)]
    tol = 1e-9 * max(1.0, u_hi - u_lo, v_hi - v_lo)
    inside = sorted(
        {
            (round(a, 12), round(b, 12))
            for a, b in ends
            if u_lo - tol <= a <= u_hi + tol and v_lo - tol <= b <= v_hi + tol
        }
    )
    if len(inside) < 2:
        return None
    return np.array([inside[0], inside[-1]], dtype=float)


def outline(sec: Section) -> FloatArray:
    """``(S, 2, 2)`` segments ``(u, v)`` [m] of the reached region's edge: every pixel side
    between a reached pixel and an unreached one (or the image's border)."""
    r = np.pad(sec.reachable, 1)
    half = 0.5 * sec.pixel
    segments = []
    # Vertical sides: reached pixel (i, j) beside an unreached one at j - 1 or j + 1.
    for dj in (-1, 1):
        i, j = np.nonzero(r[1:-1, 1:-1] & ~r[1:-1, 1 + dj : r.shape[1] - 1 + dj])
        uc, vc = sec.u0 + j * sec.pixel + dj * half, sec.v0 + i * sec.pixel
        segments.append(np.stack([np.stack([uc, vc - half], -1), np.stack([uc, vc + half], -1)], 1))
    for di in (-1, 1):
        i, j = np.nonzero(r[1:-1, 1:-1] & ~r[1 + di : r.shape[0] - 1 + di, 1:-1])
        uc, vc = sec.u0 + j * sec.pixel, sec.v0 + i * sec.pixel + di * half
        segments.append(np.stack([np.stack([uc - half, vc], -1), np.stack([uc + half, vc], -1)], 1))
    return np.concatenate(segments).reshape(-1, 2, 2)
