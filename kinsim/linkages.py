"""Closed chains of the seed lecture: the five-bar linkage and the planar quadruped "doggy".

Both live in the lecture's x-y plane (y up for the quadruped) and are solved in steps, as
the lecture does, vectorised over a batch of targets.

**Five-bar** (:class:`FiveBar`). Base points ``O = (0, 0)`` and ``D = (d, 0)``. The left crank
``l1`` turns about ``O`` to ``B``; the left coupler is one rigid bar through ``B`` carrying the
joint ``A`` at ``l5`` and the end point ``E`` at ``l2`` along the same line; the right crank
``l3`` turns about ``D`` to ``C``; the right coupler ``l4`` joins ``C`` to ``A``:

    x_A = l1 cos t1 + l5 cos t2 = d + l3 cos t3 + l4 cos t4
    y_A = l1 sin t1 + l5 sin t2 =     l3 sin t3 + l4 sin t4
    x_e = l1 cos t1 + l2 cos t2,   y_e = l1 sin t1 + l2 sin t2

``t1 .. t4`` are **absolute** angles of the links from the x axis; ``t1`` and ``t3`` are
actuated. The joint angles a hinge measures are ``t1`` (at O), ``t2 - t1`` (at B),
``t3`` (at D), ``t4 - t3`` (at C) and ``t4 - t2`` (passive, at A): see
:func:`fivebar_joint_angles`.

IK from the end point (the lecture's three steps): (1) ``t1, t2`` from ``(x_e, y_e)`` as a
two-link arm ``l1, l2``; (2) ``A`` from ``t1, t2``; (3) ``t3, t4`` from ``A`` as a two-link
arm ``l3, l4`` based at ``D``. Each of steps 1 and 3 has two branches: four working modes,
labelled ``"<left>/<right>"`` with ``+`` when the elbow angle (``t2 - t1`` resp.
``t4 - t3``) is positive. The forward problem from ``(t1, t3)`` intersects the circles about
``B`` (radius ``l5``) and ``C`` (radius ``l4``): two assembly modes, ``+`` when ``A`` lies to
the left of ``B -> C``.

**Quadruped** (:class:`Quadruped`). A rigid body with pose ``(x_B, y_B, phi_B)`` carries two
hips (points in the body frame); each leg is a thigh and a shank ending at a fixed foot on
the ground. Steps: (1) the body pose gives the hip points ``A`` (rear leg) and ``C`` (front
leg); (2) from ``A`` and the rear foot: ``theta_1, theta_2``; (3) from ``C`` and the front foot:
``theta_3, theta_4``. ``theta_1``/``theta_3`` (hips) are **relative to the body's x axis** and
``theta_2``/``theta_4`` (knees) **relative to the thigh**: what MuJoCo hinges measure. The
thigh's absolute angle is ``phi_B + theta_1``, the shank's ``phi_B + theta_1 + theta_2``.
Knee branches: ``+`` for a positive knee angle, ``-`` for a negative one.

Parameters are frozen dataclasses loaded from ``models/<name>/linkage.toml``
(:func:`load_linkage`, :func:`builtin_linkage_names`). Unreachable targets give masks
(``valid``/``reachable`` False, angles 0.0), never an exception or NaN.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from kinsim._fields import Fields
from kinsim.dh import models_root
from kinsim.errors import KinsimError, ModelFileError
from kinsim.transforms import FloatArray

LINKAGE_FILE = "linkage.toml"
# A cosine beyond +-1 by less than this is an assembly boundary, not a failure [-].
COS_TOL = 1e-12


# ---------------------------------------------------------------------------------------
# Parameters


@dataclass(frozen=True)
class FiveBar:
    """Five-bar linkage parameters (SI units). See the module docstring for the geometry."""

    name: str
    l1: float
    """Left crank O -> B [m]."""
    l2: float
    """B -> end point E along the left coupler [m]."""
    l3: float
    """Right crank D -> C [m]."""
    l4: float
    """Right coupler C -> A [m]."""
    l5: float
    """B -> joint A along the left coupler [m]."""
    d: float
    """Base offset: D = (d, 0) [m]."""
    home: tuple[float, float]
    """Nominal actuated angles ``(t1, t3)`` [rad], absolute."""
    home_mode: str = "+"
    """Assembly mode of the home pose: ``"+"`` or ``"-"``."""
    description: str = ""

    def __post_init__(self) -> None:
        for key in ("l1", "l2", "l3", "l4", "l5"):
            if not getattr(self, key) > 0.0:
                raise ValueError(f"FiveBar.{key}: expected a length > 0")
        if self.home_mode not in ("+", "-"):
            raise ValueError("FiveBar.home_mode: expected '+' or '-'")

    @property
    def base_left(self) -> tuple[float, float]:
        """Pivot O of the left crank [m]."""
        return (0.0, 0.0)

    @property
    def base_right(self) -> tuple[float, float]:
        """Pivot D of the right crank [m]."""
        return (self.d, 0.0)

    def home_angles(self) -> FloatArray:
        """Absolute ``(t1, t2, t3, t4)`` [rad] of the home pose.

        Raises:
            KinsimError: the home pose cannot be assembled.
        """
        pose = fivebar_forward(self, [self.home[0]], [self.home[1]])
        k = pose.modes.index(self.home_mode)
        if not pose.valid[0, k]:
            raise KinsimError(f"{self.name}: home angles {self.home} cannot be assembled")
        out: FloatArray = pose.angles[0, k].copy()
        return out


@dataclass(frozen=True)
class Leg:
    """One planar leg: hip on the body, thigh, shank, fixed foot (SI units)."""

    hip: tuple[float, float]
    """Hip point in the body frame [m]."""
    foot: tuple[float, float]
    """Foot point in the world (fixed on the ground) [m]."""
    thigh: float
    """Hip -> knee [m]."""
    shank: float
    """Knee -> foot [m]."""
    knee: str = "+"
    """Knee branch of the home pose: ``"+"`` or ``"-"``."""

    def __post_init__(self) -> None:
        if not (self.thigh > 0.0 and self.shank > 0.0):
            raise ValueError("Leg: expected thigh and shank lengths > 0")
        if self.knee not in ("+", "-"):
            raise ValueError("Leg.knee: expected '+' or '-'")


@dataclass(frozen=True)
class Quadruped:
    """The lecture's planar quadruped ("doggy"): a body and two legs (SI units)."""

    name: str
    rear: Leg
    """Leg at hip A: angles ``theta_1`` (hip), ``theta_2`` (knee)."""
    front: Leg
    """Leg at hip C: angles ``theta_3`` (hip), ``theta_4`` (knee)."""
    home: tuple[float, float, float]
    """Nominal body pose ``(x_B, y_B, phi_B)`` [m, m, rad]."""
    description: str = ""

    def home_angles(self) -> FloatArray:
        """Relative ``(theta_1, theta_2, theta_3, theta_4)`` [rad] of the home pose.

        Raises:
            KinsimError: the home pose cannot be reached.
        """
        sol = quadruped_ik(self, np.array([self.home]))
        k = sol.branches.index(f"{self.rear.knee}/{self.front.knee}")
        if not sol.valid[0, k]:
            raise KinsimError(f"{self.name}: home body pose {self.home} cannot be reached")
        out: FloatArray = sol.angles[0, k].copy()
        return out


# ---------------------------------------------------------------------------------------
# Two-link steps


def _two_link(
    x: FloatArray, y: FloatArray, l1: float, l2: float
) -> tuple[FloatArray, FloatArray, np.ndarray]:
    """Both branches of a two-link arm reaching ``(x, y)`` from the origin.

    Returns:
        ``(M, 2)`` first-link absolute angles, ``(M, 2)`` elbow angles (relative, branch
        ``+`` then ``-``) [rad], ``(M,)`` reachable mask.
    """
    r2 = x * x + y * y
    c = (r2 - l1 * l1 - l2 * l2) / (2.0 * l1 * l2)
    ok = (np.abs(c) <= 1.0 + COS_TOL) & (r2 > 0.0)
    delta = np.arccos(np.clip(c, -1.0, 1.0))
    elbow = np.stack([delta, -delta], axis=-1)
    first = np.arctan2(y, x)[:, None] - np.arctan2(l2 * np.sin(elbow), l1 + l2 * np.cos(elbow))
    return first, elbow, ok


def _circles(p: FloatArray, rp: float, q: FloatArray, rq: float) -> tuple[FloatArray, np.ndarray]:
    """Angles (about ``p``) of the intersections of circle(p, rp) and circle(q, rq).

    Returns:
        ``(M, 2)`` absolute angles [rad] (``+``: left of ``p -> q``, then ``-``), ``(M,)`` ok.
    """
    v = q - p
    rho = np.hypot(v[:, 0], v[:, 1])
    safe = np.where(rho > 0.0, rho, 1.0)
    c = (rho * rho + rp * rp - rq * rq) / (2.0 * safe * rp)
    ok = (np.abs(c) <= 1.0 + COS_TOL) & (rho > 0.0)
    eps = np.arccos(np.clip(c, -1.0, 1.0))
    base = np.arctan2(v[:, 1], v[:, 0])
    return np.stack([base + eps, base - eps], axis=-1), ok


def _e(angle: FloatArray) -> FloatArray:
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def _vec(values: ArrayLike, what: str) -> FloatArray:
    a = np.atleast_1d(np.asarray(values, dtype=float))
    if a.ndim != 1:
        raise KinsimError(f"{what}: expected a scalar or a 1-D array, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise KinsimError(f"{what}: expected finite numbers")
    return a


# ---------------------------------------------------------------------------------------
# Five-bar


@dataclass(frozen=True)
class FiveBarSolution:
    """Five-bar IK (or forward) results for ``M`` inputs and ``K`` modes."""

    angles: FloatArray
    """``(M, K, 4)`` absolute ``(t1, t2, t3, t4)`` [rad]; 0.0 where not valid."""
    end: FloatArray
    """``(M, K, 2)`` end point E [m]; 0.0 where not valid."""
    valid: np.ndarray
    """``(M, K)`` bool: the mode exists (the loop closes)."""
    modes: tuple[str, ...]
    """``K`` mode labels."""

    @property
    def reachable(self) -> np.ndarray:
        """``(M,)`` bool: at least one mode exists."""
        out: np.ndarray = np.asarray(self.valid.any(axis=1))
        return out


def fivebar_points(fb: FiveBar, angles: ArrayLike) -> dict[str, FloatArray]:
    """Joint points ``O, B, A, E, C, D`` ``(..., 2)`` [m] of absolute angles ``(..., 4)``.

    ``A`` is computed from the left side (``B + l5 e(t2)``); the right side's ``A`` is
    ``C + l4 e(t4)``, equal to it when the loop closes.
    """
    t = np.asarray(angles, dtype=float)
    b = fb.l1 * _e(t[..., 0])
    c = np.array(fb.base_right) + fb.l3 * _e(t[..., 2])
    return {
        "O": np.broadcast_to(np.array(fb.base_left), b.shape).copy(),
        "B": b,
        "A": b + fb.l5 * _e(t[..., 1]),
        "A_right": c + fb.l4 * _e(t[..., 3]),
        "E": b + fb.l2 * _e(t[..., 1]),
        "C": c,
        "D": np.broadcast_to(np.array(fb.base_right), b.shape).copy(),
    }


def fivebar_joint_angles(angles: ArrayLike) -> FloatArray:
    """Relative joint angles ``(t1, t2 - t1, t3, t4 - t3, t4 - t2)`` ``(..., 5)`` [rad].

    The first four are the hinges at O, B, D, C; the last is the passive hinge at A.
    """
    t = np.asarray(angles, dtype=float)
    return np.stack(
        [t[..., 0], t[..., 1] - t[..., 0], t[..., 2], t[..., 3] - t[..., 2], t[..., 3] - t[..., 1]],
        axis=-1,
    )


def fivebar_ik(fb: FiveBar, x_e: ArrayLike, y_e: ArrayLike) -> FiveBarSolution:
    """Every working mode reaching the end point ``(x_e, y_e)`` [m] (the lecture's steps).

    Returns:
        Four modes ``"+/+", "+/-", "-/+", "-/-"`` (left elbow ``t2 - t1``, right elbow
        ``t4 - t3``).
    """
    x, y = _vec(x_e, "x_e"), _vec(y_e, "y_e")
    if x.shape != y.shape:
        raise KinsimError(f"x_e, y_e: expected equal shapes, got {x.shape} and {y.shape}")
    m = x.size
    # Step 1: t1, t2 from the end point (two-link arm l1, l2).
    t1, elbow, ok1 = _two_link(x, y, fb.l1, fb.l2)
    t2 = t1 + elbow
    angles = np.zeros((m, 4, 4))
    valid = np.zeros((m, 4), dtype=bool)
    modes = []
    for i, left in enumerate("+-"):
        # Step 2: the coupler joint A.
        a = fb.l1 * _e(t1[:, i]) + fb.l5 * _e(t2[:, i])
        # Step 3: t3, t4 from A (two-link arm l3, l4 based at D).
        rel = a - np.array(fb.base_right)
        t3, elbow_r, ok3 = _two_link(rel[:, 0], rel[:, 1], fb.l3, fb.l4)
        for j, right in enumerate("+-"):
            k = 2 * i + j
            modes.append(f"{left}/{right}")
            angles[:, k] = np.stack([t1[:, i], t2[:, i], t3[:, j], t3[:, j] + elbow_r[:, j]], -1)
            valid[:, k] = ok1 & ok3
    angles[~valid] = 0.0
    end = np.where(valid[..., None], fivebar_points(fb, angles)["E"], 0.0)
    return FiveBarSolution(angles=angles, end=end, valid=valid, modes=tuple(modes))


def fivebar_forward(fb: FiveBar, t1: ArrayLike, t3: ArrayLike) -> FiveBarSolution:
    """Both assembly modes for the actuated angles ``(t1, t3)`` [rad].

    Returns:
        Two modes ``"+"`` (A left of B -> C) and ``"-"``.
    """
    a1, a3 = _vec(t1, "t1"), _vec(t3, "t3")
    if a1.shape != a3.shape:
        raise KinsimError(f"t1, t3: expected equal shapes, got {a1.shape} and {a3.shape}")
    b = fb.l1 * _e(a1)
    c = np.array(fb.base_right) + fb.l3 * _e(a3)
    t2, ok = _circles(b, fb.l5, c, fb.l4)
    angles = np.zeros((a1.size, 2, 4))
    for k in range(2):
        a = b + fb.l5 * _e(t2[:, k])
        t4 = np.arctan2(a[:, 1] - c[:, 1], a[:, 0] - c[:, 0])
        angles[:, k] = np.stack([a1, t2[:, k], a3, t4], axis=-1)
    valid = np.repeat(ok[:, None], 2, axis=1)
    angles[~valid] = 0.0
    end = np.where(valid[..., None], fivebar_points(fb, angles)["E"], 0.0)
    return FiveBarSolution(angles=angles, end=end, valid=valid, modes=("+", "-"))


# ---------------------------------------------------------------------------------------
# Quadruped


@dataclass(frozen=True)
class QuadrupedSolution:
    """Quadruped IK results for ``M`` body poses and ``K = 4`` knee-branch combinations."""

    angles: FloatArray
    """``(M, 4, 4)`` relative ``(theta_1, theta_2, theta_3, theta_4)`` [rad]; 0.0 where not
    valid."""
    absolute: FloatArray
    """``(M, 4, 4)`` absolute (thigh, shank, thigh, shank) angles [rad] of rear, front."""
    hips: FloatArray
    """``(M, 2, 2)`` hip points A (rear), C (front) in the world [m]."""
    knees: FloatArray
    """``(M, 4, 2, 2)`` knee points of rear, front [m]; 0.0 where not valid."""
    valid: np.ndarray
    """``(M, 4)`` bool: both legs reach their feet in this combination."""
    branches: tuple[str, ...]
    """``"<rear knee>/<front knee>"``: ``"+/+", "+/-", "-/+", "-/-"``."""

    @property
    def reachable(self) -> np.ndarray:
        """``(M,)`` bool: both feet reachable (then every combination is valid)."""
        out: np.ndarray = np.asarray(self.valid.any(axis=1))
        return out


def quadruped_hips(qd: Quadruped, body: ArrayLike) -> FloatArray:
    """Step 1: hip points A, C ``(M, 2, 2)`` [m] of body poses ``(M, 3)`` (x_B, y_B, phi_B)."""
    pose = np.atleast_2d(np.asarray(body, dtype=float))
    if pose.ndim != 2 or pose.shape[1] != 3 or not np.all(np.isfinite(pose)):
        raise KinsimError(f"body: expected finite poses of shape (m, 3), got {pose.shape}")
    c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
    out = np.empty((pose.shape[0], 2, 2))
    for i, leg in enumerate((qd.rear, qd.front)):
        hx, hy = leg.hip
        out[:, i, 0] = pose[:, 0] + c * hx - s * hy
        out[:, i, 1] = pose[:, 1] + s * hx + c * hy
    return out


def quadruped_ik(qd: Quadruped, body: ArrayLike) -> QuadrupedSolution:
    """Leg angles for body poses ``(M, 3)`` ``(x_B, y_B, phi_B)`` [m, m, rad], feet fixed."""
    pose = np.atleast_2d(np.asarray(body, dtype=float))
    hips = quadruped_hips(qd, pose)
    m = pose.shape[0]
    per_leg = []
    for i, leg in enumerate((qd.rear, qd.front)):
        rel = np.array(leg.foot) - hips[:, i]
        thigh, knee, ok = _two_link(rel[:, 0], rel[:, 1], leg.thigh, leg.shank)
        per_leg.append((thigh, knee, ok))
    angles = np.zeros((m, 4, 4))
    absolute = np.zeros((m, 4, 4))
    knees = np.zeros((m, 4, 2, 2))
    valid = np.zeros((m, 4), dtype=bool)
    branches = []
    for i, rk in enumerate("+-"):
        for j, fk in enumerate("+-"):
            k = 2 * i + j
            branches.append(f"{rk}/{fk}")
            (th_r, kn_r, ok_r), (th_f, kn_f, ok_f) = per_leg
            absolute[:, k] = np.stack(
                [th_r[:, i], th_r[:, i] + kn_r[:, i], th_f[:, j], th_f[:, j] + kn_f[:, j]], -1
            )
            angles[:, k] = np.stack(
                [th_r[:, i] - pose[:, 2], kn_r[:, i], th_f[:, j] - pose[:, 2], kn_f[:, j]], -1
            )
            knees[:, k, 0] = hips[:, 0] + qd.rear.thigh * _e(th_r[:, i])
            knees[:, k, 1] = hips[:, 1] + qd.front.thigh * _e(th_f[:, j])
            valid[:, k] = ok_r & ok_f
    # Hip angles in (-pi, pi]: they are joint readings, not directions.
    angles[..., [0, 2]] = np.angle(np.exp(1j * angles[..., [0, 2]]))
    angles[~valid] = 0.0
    absolute[~valid] = 0.0
    knees[~valid] = 0.0
    return QuadrupedSolution(
        angles=angles,
        absolute=absolute,
        hips=hips,
        knees=knees,
        valid=valid,
        branches=tuple(branches),
    )


# ---------------------------------------------------------------------------------------
# Files


def builtin_linkage_names() -> list[str]:
    """Names of the built-in linkages (folders under ``models/`` holding ``linkage.toml``)."""
    root = models_root()
    if not root.is_dir():
        return []
    return sorted(p.name for p in root.iterdir() if (p / LINKAGE_FILE).is_file())


def load_linkage(name_or_path: str | Path) -> FiveBar | Quadruped:
    """A built-in linkage by name, or one from a ``linkage.toml`` file (or its folder).

    Raises:
        ModelFileError: the file is missing or malformed (naming file, field, expectation).
    """
    text = str(name_or_path)
    path = Path(text)
    if text in builtin_linkage_names():
        path = models_root() / text / LINKAGE_FILE
    elif path.is_dir() and (path / LINKAGE_FILE).is_file():
        path = path / LINKAGE_FILE
    f = Fields(path, ModelFileError)
    if not path.is_file() and path.suffix != ".toml":
        raise f.fail(
            "",
            f"no such linkage; expected a built-in name ({', '.join(builtin_linkage_names())}) "
            "or the path of a linkage .toml file",
        )
    return parse_linkage(f.load(), path)


def parse_linkage(data: dict[str, Any], path: str | Path) -> FiveBar | Quadruped:
    """Validate parsed TOML of a linkage file and build its dataclass in SI units."""
    f = Fields(path, ModelFileError)
    if "kind" not in data:
        raise f.fail("kind", 'missing; expected "fivebar" or "quadruped"')
    kind = f.string(data["kind"], "kind", ["fivebar", "quadruped"])
    common = ("kind", "name", "angle_unit", "length_unit")
    if kind == "fivebar":
        f.keys(data, "", (*common, "links", "home"), ("description",))
    else:
        f.keys(data, "", (*common, "rear", "front", "home"), ("description",))
    name = f.string(data["name"], "name")
    if not name:
        raise f.fail("name", "expected a non-empty string")
    angle, length = f.units(data)
    description = f.string(data.get("description", ""), "description")
    if kind == "fivebar":
        links = f.table(data["links"], "links")
        f.keys(links, "links", ("l1", "l2", "l3", "l4", "l5", "d"), ())
        lv = {k: f.number(links[k], f"links.{k}", positive=k != "d") * length for k in links}
        home = f.table(data["home"], "home")
        f.keys(home, "home", ("t1", "t3"), ("mode",))
        mode = f.string(home.get("mode", "+"), "home.mode", ["+", "-"])
        fb = FiveBar(
            name=name,
            l1=lv["l1"],
            l2=lv["l2"],
            l3=lv["l3"],
            l4=lv["l4"],
            l5=lv["l5"],
            d=lv["d"],
            home=(f.number(home["t1"], "home.t1") * angle, f.number(home["t3"], "home.t3") * angle),
            home_mode=mode,
            description=description,
        )
        try:
            fb.home_angles()
        except KinsimError:
            raise f.fail(
                "home", "the home angles cannot be assembled (the loop does not close)"
            ) from None
        return fb
    legs = []
    for key in ("rear", "front"):
        t = f.table(data[key], key)
        f.keys(t, key, ("hip", "foot", "thigh", "shank"), ("knee",))
        legs.append(
            Leg(
                hip=_point(f, t["hip"], f"{key}.hip", length),
                foot=_point(f, t["foot"], f"{key}.foot", length),
                thigh=f.number(t["thigh"], f"{key}.thigh", positive=True) * length,
                shank=f.number(t["shank"], f"{key}.shank", positive=True) * length,
                knee=f.string(t.get("knee", "+"), f"{key}.knee", ["+", "-"]),
            )
        )
    home = f.table(data["home"], "home")
    f.keys(home, "home", ("body",), ())
    bx, by, bphi = f.vector(home["body"], "home.body", 3)
    qd = Quadruped(
        name=name,
        rear=legs[0],
        front=legs[1],
        home=(bx * length, by * length, bphi * angle),
        description=description,
    )
    try:
        qd.home_angles()
    except KinsimError:
        raise f.fail("home.body", "the feet cannot be reached from this body pose") from None
    return qd


def _point(f: Fields, value: Any, field: str, length: float) -> tuple[float, float]:
    x, y = f.vector(value, field, 2)
    return (x * length, y * length)
