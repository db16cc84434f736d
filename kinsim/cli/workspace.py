"""``kinsim workspace``: a workspace map built, summarised, drawn and recorded."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import Any

from tqdm import tqdm

from kinsim.cli.args import parse_numbers
from kinsim.errors import ParameterError, UsageError
from kinsim.ik.robot import load_mechanism
from kinsim.jobs.workspace import WorkspaceJob, workspace_job
from kinsim.model.bounds import MAX_LENGTH, MIN_VOXEL
from kinsim.workspace.build import Orientation
from kinsim.workspace.kinds import mapper_for
from kinsim.workspace.section import AXES, Plane


def parse_plane(text: str) -> Plane:
    """``x=V`` / ``y=V`` / ``z=V`` [m], or six numbers: a point [m] and a normal."""
    try:
        return _plane(text)
    except ParameterError as exc:
        raise UsageError(f"--plane: {exc.reason}, got {text!r}") from None


def _plane(text: str) -> Plane:
    compact = text.replace(" ", "")
    if len(compact) >= 2 and compact[0].lower() in AXES and compact[1] == "=":
        (value,) = parse_numbers(compact[2:], "--plane", 1)
        return Plane.axis(compact[0].lower(), value)
    if "," not in compact:
        raise UsageError(
            f"--plane: expected x=V, y=V, z=V or six numbers px,py,pz,nx,ny,nz, got {text!r}"
        )
    v = parse_numbers(compact, "--plane", 6)
    return Plane((v[0], v[1], v[2]), (v[3], v[4], v[5]))


def parse_voxel(text: str | None) -> float | None:
    """The ``--voxel`` edge [m], within ``[MIN_VOXEL, MAX_LENGTH]``."""
    if text is None:
        return None
    (value,) = parse_numbers(text, "--voxel", 1)
    if not MIN_VOXEL <= value <= MAX_LENGTH:
        raise UsageError(
            f"--voxel: expected a voxel edge in [{MIN_VOXEL:g}, {MAX_LENGTH:g}] m, got {text!r}"
        )
    return value


def parse_orientation(text: str | None, mech: Any, deg: bool) -> Orientation | None:
    """``--orientation``: roll,pitch,yaw (a quadruped: one body angle), rad or deg: as many
    numbers as the mechanism's orientation has."""
    if text is None:
        return None
    mapper = mapper_for(mech)
    size = mapper.orientation_size
    if size == 0:
        raise UsageError(f"--orientation: {mapper.orientation_problem()}")
    values = parse_numbers(text, "--orientation", size)
    if deg:
        values = [math.radians(v) for v in values]
    return values[0] if size == 1 else values


def _percent(fractions: dict[str, float] | None) -> str:
    if not fractions:
        return "not counted (numeric IK)"
    return "  ".join(f"{k}: {100.0 * v:.1f}%" for k, v in fractions.items())


def _print(s: dict[str, Any], plane: str, area: float, png: Any, rrd: Any) -> None:
    shape = " x ".join(str(n) for n in s["grid"])
    print(
        f"{s['robot']}: workspace map by {s['method']}, {s['samples']:,} samples "
        f"(seed {s['seed']}), voxel {s['voxel_m'] * 1e3:.4g} mm, grid {shape}"
    )
    if s["dimension"] == 3:
        measure = f"reachable volume        : {s['volume_m3']:.4g} m^3"
    else:
        measure = f"reachable area          : {s['area_m2']:.4g} m^2"
    print(f"  {measure} ({s['reachable_voxels']:,} voxels; boundary voxels count whole)")
    origin = ", ".join(f"{v + 0.0:.4g}" for v in s["frame0_m"])
    print(
        f"  max reach               : {s['max_reach_m']:.4f} m from ({origin}) m "
        f"(closest {s['min_reach_m']:.4f} m)"
    )
    print(f"  envelope                : {s['envelope_voxels']:,} voxels")
    if s["branch_method"]:
        k = len(s["branch_labels"])
        print(f"  IK branches ({s['branch_method']}, {k}): share of the reachable voxels")
        print(f"    {_percent(s['branch_fractions'])}")
    else:
        print("  IK branches             : not counted (numeric IK)")
    print(f"  best measure            : {s['best_measure']:.4g} ({s['measure_name']})")
    print(
        f"  samples per voxel       : median {s['median_hits']:.0f}, "
        f"{100.0 * s['sparse_fraction']:.1f}% of voxels with fewer than 3, "
        f"{s['pinholes']:,} pinholes (unreached, every neighbour reached)"
    )
    o = s.get("oriented")
    if o is not None:
        what = (
            "with the given orientation"
            if o["mode"] == "given"
            else (f"with every one of {o['orientations']} orientations (dexterous)")
        )
        size = o.get("volume_m3", o.get("area_m2"))
        unit = "m^3" if "volume_m3" in o else "m^2"
        print(
            f"  reachable {what}: {size:.4g} {unit}, {o['voxels']:,} voxels, "
            f"{100.0 * o['fraction_of_reachable']:.1f}% of the reachable ({o['method']})"
        )
        if o["branch_fractions"]:
            print(f"    IK branches there: {_percent(o['branch_fractions'])}")
    print(f"  section {plane}: {area:.4g} m^2 reached")
    for label, path in (("png", png), ("rrd", rrd)):
        if path is not None:
            print(f"  {label}: {path}")
    print(f"  time: {s['seconds']:.2f} s")


_OPTIONS = ("samples", "seed", "voxel", "plane", "orientation", "orientations", "color")


def _job(mech: Any, **kwargs: Any) -> WorkspaceJob:
    """:func:`workspace_job`, its argument errors named by their command-line options."""
    try:
        return workspace_job(mech, **kwargs)
    except ParameterError as exc:
        if exc.field in _OPTIONS:
            raise UsageError(f"--{exc.field}: {exc.reason}") from None
        raise


def cmd_workspace(args: argparse.Namespace) -> int:
    """Build a workspace map; print its summary; write the PNG and recording asked for."""
    mech = load_mechanism(args.robot)
    plane = None if args.plane is None else parse_plane(args.plane)
    voxel = parse_voxel(args.voxel)
    orientation = parse_orientation(args.orientation, mech, args.deg)
    bar = tqdm(total=0, desc="kinsim workspace", unit="sample", disable=None, file=sys.stderr)

    def progress(done: int, total: int) -> None:
        bar.total = total
        bar.update(done - bar.n)

    try:
        job = _job(
            mech,
            samples=args.samples,
            seed=args.seed,
            voxel=voxel,
            plane=plane,
            orientation=orientation,
            orientations=args.orientations,
            field=args.color,
            png=args.png,
            rrd=args.rrd,
            progress=progress,
        )
    finally:
        bar.close()
    summary = job.map.summary()
    if args.json:
        summary["section"] = {"plane": job.section.plane.label(), "area_m2": job.section.area}
        summary["png"] = None if job.png is None else str(job.png)
        summary["rrd"] = None if job.rrd is None else str(job.rrd)
        print(json.dumps(summary, indent=2))
        return 0
    _print(summary, job.section.plane.label(), job.section.area, job.png, job.rrd)
    return 0
