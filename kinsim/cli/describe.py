"""``kinsim import`` and ``kinsim export``: robot descriptions in and out, each proven by
MuJoCo (the certificate: FK of the DH table against MuJoCo's FK of the file)."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
from pathlib import Path
from typing import Any

from kinsim.errors import ParameterError, UsageError
from kinsim.ik.robot import load_robot
from kinsim.model.catalog import (
    LOCAL_MODELS,
    MODELS_ENV,
    builtin_models,
    models_root,
    search_folders,
)
from kinsim.model.fields import probe
from kinsim.physics.certificate import Certificate
from kinsim.physics.importer import Imported, import_robot, write_import
from kinsim.physics.urdf_export import export_urdf


def _certificate_lines(cert: Certificate, against: str) -> list[str]:
    verdict = "PASS" if cert.passed else "FAIL"
    return [
        f"  certificate: {cert.samples} random configurations, {against}",
        f"    max position error [m]  : {cert.position_error:.3e}",
        f"    max rotation error [rad]: {cert.rotation_error:.3e}",
        f"    verdict (<= {cert.tolerance:g}): {verdict}  ({cert.seconds:.3f} s)",
    ]


def _rows(imported: Imported) -> list[dict[str, Any]]:
    out = []
    for row, name, source in zip(
        imported.table.rows, imported.table.joint_names, imported.joint_names, strict=True
    ):
        out.append(
            {
                "name": name,
                "file_joint": source,
                "type": row.joint_type.value,
                "alpha_deg": math.degrees(row.alpha),
                "a_m": row.a,
                "d_m": row.d,
                "theta_deg": math.degrees(row.theta),
                "limits": [row.lower, row.upper],
            }
        )
    return out


def _same(a: Path, b: Path) -> bool:
    try:
        return a.resolve() == b.resolve()
    except (OSError, RuntimeError):
        return False


def _where(name: str, models: Path, chosen: bool) -> str | None:
    """A note when a name will not find the model written to ``models``, else ``None``.

    The default ``./models`` refuses a built-in name (that folder is there to be found by
    name, and a built-in name always finds the built-in model), and is refused itself
    where it is kinsim's own built-in folder (the current folder is a kinsim checkout)."""
    if not chosen and _same(models, models_root()):
        # In a kinsim checkout: every test and `kinsim build` would take the import as
        # one of kinsim's own models.
        raise ParameterError(
            "--models",
            f"./models here is kinsim's own built-in models folder ({models_root()}): run "
            "kinsim import from your own folder, or pass --models models to add a built-in model",
        )
    if name in builtin_models() and not _same(models, models_root()):
        if not chosen:
            raise ParameterError(
                "--name",
                f"{name!r} is a built-in model, which that name always finds first; "
                "choose another --name",
            )
        return (
            f"{name!r} is a built-in model, which that name finds first: load "
            f"{models / name / f'{name}.toml'} by its path"
        )
    if any(_same(models, folder) for folder in search_folders()):
        return None
    return (
        f"{models} is not searched by name: load {models / name / f'{name}.toml'} by its "
        f"path, or add {models} to ${MODELS_ENV}"
    )


def cmd_import(args: argparse.Namespace) -> int:
    """Import a URDF or MJCF chain; write the model only if its certificate passes: to
    ``--models``, else ``./models`` of the current folder (found there by name)."""
    imported = import_robot(
        args.file,
        base=args.base,
        tip=args.tip,
        convention=args.convention,
        name=args.name,
        samples=args.samples,
        seed=args.seed,
    )
    cert = imported.certificate
    models = Path(args.models) if args.models else Path(LOCAL_MODELS)
    table = imported.table
    notes = list(imported.notes)
    written = []
    if cert.passed:
        hint = _where(table.name, models, bool(args.models))
        written = write_import(imported, models, args.force)
        notes += [hint] if hint else []
    if args.json:
        print(
            json.dumps(
                {
                    "robot": table.name,
                    "source": str(imported.source),
                    "format": imported.kind,
                    "base": imported.chain.base,
                    "tip": imported.chain.tip,
                    "convention": table.convention.value,
                    "joint_types": table.joint_types,
                    "joints": _rows(imported),
                    "certificate": cert.to_dict(),
                    "notes": notes,
                    "written": [str(p) for p in written],
                },
                indent=2,
            )
        )
        return 0 if cert.passed else 1
    print(
        f"{table.name}: {imported.source.name} ({imported.kind.upper()}), "
        f"{imported.chain.base} -> {imported.chain.tip}: {table.dof} joints "
        f"{table.joint_types}, {table.convention.value} DH"
    )
    print(
        f"  {'joint':<24} {'type':<4} {'alpha[deg]':>12} {'a[m]':>12} {'d[m]':>12} "
        f"{'theta[deg]':>12}"
    )
    for row in _rows(imported):
        print(
            f"  {row['name']:<24} {row['type']:<4} {row['alpha_deg']:>12.6f} "
            f"{row['a_m']:>12.6f} {row['d_m']:>12.6f} {row['theta_deg']:>12.6f}"
        )
    print("\n".join(_certificate_lines(cert, "the DH table against MuJoCo's FK of the file")))
    for note in notes:
        print(f"  note: {note}")
    if written:
        print(f"  wrote {', '.join(str(p) for p in written)}")
    else:
        print("  nothing written: the table does not reproduce the file")
    return 0 if cert.passed else 1


def _output(args: argparse.Namespace, name: str) -> Path:
    """Where ``export`` writes: a file, or ``<robot>.urdf`` in a folder (an existing one,
    or one named with a trailing slash, which must exist); an existing file that is not a
    URDF is replaced only with ``--force``, as ``import`` replaces a model."""
    text = args.output or f"{name}.urdf"
    path = Path(text)
    if text.endswith(("/", os.sep)) and not probe(path, "is_dir"):
        raise UsageError(f"--output: {text} is not a folder (create it first)")
    if probe(path, "is_dir"):
        path = path / f"{name}.urdf"
    if not probe(path.parent if str(path.parent) else Path("."), "is_dir"):
        raise UsageError(f"--output: {path.parent} is not a folder")
    if probe(path) and not probe(path, "is_file"):
        raise UsageError(f"--output: {path} exists and is not a regular file")
    if probe(path, "is_file") and not getattr(args, "force", False) and not _is_urdf(path):
        raise UsageError(f"--output: {path} exists and is not a URDF; pass --force to replace it")
    return path


def _is_urdf(path: Path) -> bool:
    try:
        with path.open("rb") as fh:
            head = fh.read(1 << 16)
    except OSError:
        return False
    return b"<robot" in head


def cmd_export(args: argparse.Namespace) -> int:
    """Write a kinsim model as a URDF proven by MuJoCo; nothing is written if it fails."""
    if not args.urdf:
        raise UsageError("export: choose a format: --urdf")
    robot = load_robot(args.robot)
    path = _output(args, robot.name)
    text, cert = export_urdf(robot, args.samples, args.seed)
    if cert.passed:
        tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
        try:
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, path)
        except OSError as exc:
            with contextlib.suppress(OSError):  # a read-only folder refuses this too
                tmp.unlink(missing_ok=True)
            raise UsageError(f"--output: cannot write {path} ({exc.strerror or exc})") from None
    if args.json:
        out = {"robot": robot.name, "urdf": str(path) if cert.passed else None}
        print(json.dumps({**out, "certificate": cert.to_dict()}, indent=2))
        return 0 if cert.passed else 1
    print(f"{robot.name}: URDF, {robot.dof} joints {robot.joint_types}")
    print("\n".join(_certificate_lines(cert, "MuJoCo's FK of the URDF against kinsim's FK")))
    print(f"  wrote {path}" if cert.passed else "  nothing written: MuJoCo reads another robot")
    return 0 if cert.passed else 1
