"""Reading kinsim recordings back: ``.rrd`` files to arrays, for tests and baselines.

Built on ``rerun.chunk.RrdReader``; the entity paths are those documented in
:mod:`kinsim.recording.entities`. :func:`read_recording` returns a :class:`Recording` (metadata, the
reported summary, and every temporal entity as a :class:`Series`); :func:`run_series` gives
the same series of a run that was never written, so a fresh run can be compared with a
committed baseline without a file.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pyarrow as pa  # type: ignore[import-untyped]
from rerun.chunk import RrdReader

from kinsim.errors import RecordingError
from kinsim.model.fields import probe
from kinsim.model.transforms import FloatArray, quat_to_matrix
from kinsim.recording.entities import (
    EVENTS,
    MANIPULABILITY,
    META_RUN,
    META_SCENARIO,
    META_SUMMARY,
    Q_CMD,
    Q_SIM,
    TARGET,
    TIMELINE,
    TOOL_CMD,
    TOOL_SIM,
    error_entity,
    from_rerun_quat,
)
from kinsim.scenario.events import EVENT_KINDS, Event
from kinsim.scenario.result import RunData


@dataclass(frozen=True, eq=False)
class Series:
    """One entity's values over time.

    Attributes:
        time: ``(T,)`` [s], sorted.
        values: Scalars ``(T, k)`` (``(T,)`` for ``errors/*`` and ``singularity/*``),
            points ``(T, 3)``, body poses ``(T, 4, 4)``, text ``(T,)`` of str.
    """

    time: FloatArray
    values: npt.NDArray[Any]


@dataclass(frozen=True, eq=False)
class Recording:
    """A recording read back from an ``.rrd`` file.

    Attributes:
        path: The file.
        scenario: Scenario name.
        robot: Robot name.
        kinsim_version: Version of kinsim that wrote it.
        baseline: Whether it is a compact baseline recording.
        joint_names: Joint names (columns of ``joints/*``).
        body_names: Body names.
        scenario_source: TOML source of the scenario.
        summary: The reported figures, as written.
        series: Entity path (no leading slash) -> :class:`Series`, for every temporal entity.
        entities: Every entity path in the recording, static ones included.
        static: Entity path -> component (e.g. ``Boxes3D:half_sizes``) -> ``(1, k, ...)`` array,
            for the static data (geometry, metadata, styles).
        events: Branch switches and unreachable samples, by time.
    """

    path: Path
    scenario: str
    robot: str
    kinsim_version: str
    baseline: bool
    joint_names: tuple[str, ...]
    body_names: tuple[str, ...]
    scenario_source: str
    summary: dict[str, Any]
    series: dict[str, Series]
    entities: frozenset[str]
    static: dict[str, dict[str, npt.NDArray[Any]]]
    events: tuple[Event, ...]

    def __getitem__(self, entity: str) -> Series:
        return self.series[entity]

    def __contains__(self, entity: object) -> bool:
        return entity in self.series


def _list_column(col: Any) -> tuple[npt.NDArray[Any], npt.NDArray[Any]] | None:
    """A Rerun list column as (flat values, per-row lengths); ``None`` if nested deeper."""
    if isinstance(col, pa.ChunkedArray):
        col = col.combine_chunks()
    if not (pa.types.is_list(col.type) or pa.types.is_large_list(col.type)):
        return None
    lengths = np.asarray(col.value_lengths().fill_null(0))
    flat = col.flatten()
    if pa.types.is_fixed_size_list(flat.type):
        width = flat.type.list_size
        return np.asarray(flat.flatten()).reshape(-1, width), lengths
    if pa.types.is_string(flat.type) or pa.types.is_large_string(flat.type):
        return np.array(flat.to_pylist(), dtype=object), lengths
    if pa.types.is_integer(flat.type) or pa.types.is_floating(flat.type):
        return np.asarray(flat), lengths
    return None


def _per_row(flat: npt.NDArray[Any], lengths: npt.NDArray[Any], what: str) -> npt.NDArray[Any]:
    if len(lengths) and np.any(lengths != lengths[0]):
        raise RecordingError(f"{what}: expected the same number of values in every row")
    k = int(lengths[0]) if len(lengths) else 1  # no rows: keep the shapes indexable
    return flat.reshape(len(lengths), k, *flat.shape[1:])


def read_recording(path: str | Path) -> Recording:
    """Read a kinsim recording back (built on ``rerun.chunk.RrdReader``).

    Args:
        path: An ``.rrd`` file written by :func:`write_recording`.

    Returns:
        The metadata, the summary and every time series, keyed by entity path.

    Raises:
        RecordingError: The file is missing or is not a kinsim recording.
    """
    path = Path(path)
    if not probe(path, "is_file"):
        raise RecordingError(f"{path}: no such recording file")
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            chunks = list(RrdReader(path).stream())
    except (ValueError, OSError, RuntimeError) as exc:
        raise RecordingError(f"{path}: not a readable Rerun recording ({exc})") from None
    # write_recording always ends a file with its footer: without one it is incomplete.
    if any("no footer" in str(w.message) for w in caught):
        raise RecordingError(f"{path}: incomplete recording (no footer); write it again")

    static: dict[str, dict[str, npt.NDArray[Any]]] = {}
    parts: dict[str, list[tuple[npt.NDArray[Any], dict[str, npt.NDArray[Any]]]]] = {}
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        batch = chunk.to_record_batch()
        comps = {}
        for name in batch.schema.names:
            column = _list_column(batch.column(name)) if ":" in name else None
            if column is not None:
                comps[name] = _per_row(*column, f"{path}: {entity} {name}")
        if chunk.is_static or TIMELINE not in batch.schema.names:
            static.setdefault(entity, {}).update(comps)
            continue
        t_ns = np.asarray(batch.column(TIMELINE).cast("int64"))
        parts.setdefault(entity, []).append((t_ns, comps))

    def text(entity: str) -> str:
        try:
            return str(static[entity]["TextDocument:text"][0, 0])
        except KeyError:
            raise RecordingError(f"{path}: {entity}: missing; not a kinsim recording") from None

    def document(entity: str) -> Any:
        try:
            return json.loads(text(entity))
        except ValueError:
            raise RecordingError(
                f"{path}: {entity}: not the JSON kinsim writes; not a kinsim recording"
            ) from None

    meta = document(META_RUN)
    keys = ("scenario", "robot", "kinsim_version", "baseline", "joint_names", "body_names")
    if not isinstance(meta, dict) or not all(k in meta for k in keys):
        raise RecordingError(
            f"{path}: {META_RUN}: expected the fields {', '.join(keys)}; not a kinsim recording"
        )
    series: dict[str, Series] = {}
    events: list[Event] = []
    for entity, pieces in parts.items():
        t_ns = np.concatenate([p[0] for p in pieces])
        order = np.argsort(t_ns, kind="stable")
        comps = {
            k: np.concatenate([p[1][k] for p in pieces if k in p[1]])[order] for k in pieces[0][1]
        }
        time = t_ns[order] / 1e9
        values = _entity_values(entity, comps)
        if values is None:
            continue
        if entity in (Q_CMD, Q_SIM) and not len(time):
            values = np.zeros((0, len(meta["joint_names"])))
        series[entity] = Series(time=time, values=values)
        kind = entity.removeprefix(EVENTS + "/")
        if entity.startswith(EVENTS + "/") and kind in EVENT_KINDS:
            events += [Event(float(t), kind, str(s)) for t, s in zip(time, values, strict=True)]  # type: ignore[arg-type]
    events.sort(key=lambda e: e.time)
    return Recording(
        path=path,
        scenario=str(meta["scenario"]),
        robot=str(meta["robot"]),
        kinsim_version=str(meta["kinsim_version"]),
        baseline=bool(meta["baseline"]),
        joint_names=tuple(meta["joint_names"]),
        body_names=tuple(meta["body_names"]),
        scenario_source=text(META_SCENARIO),
        summary=document(META_SUMMARY),
        series=series,
        entities=frozenset(static) | frozenset(parts),
        static=static,
        events=tuple(events),
    )


def _entity_values(entity: str, comps: dict[str, npt.NDArray[Any]]) -> npt.NDArray[Any] | None:
    """The documented value array of one temporal entity."""
    if "Scalars:scalars" in comps:
        v = comps["Scalars:scalars"].astype(np.float64)
        if entity.startswith("joints/"):
            return v
        return v[:, 0] if v.shape[1] == 1 else v
    if "Points3D:positions" in comps:
        return comps["Points3D:positions"][:, 0].astype(np.float64)
    if "Transform3D:translation" in comps and "Transform3D:quaternion" in comps:
        n = comps["Transform3D:translation"].shape[0]
        pose = np.tile(np.eye(4), (n, 1, 1))
        pose[:, :3, :3] = quat_to_matrix(from_rerun_quat(comps["Transform3D:quaternion"][:, 0]))
        pose[:, :3, 3] = comps["Transform3D:translation"][:, 0]
        return pose
    if "TextLog:text" in comps:
        return comps["TextLog:text"][:, 0]
    return None


def run_series(data: RunData) -> dict[str, Series]:
    """The series of ``data`` under the entity paths a recording of it would have.

    Lets a fresh run be compared with a recording without writing it first.
    """
    t = data.time
    out = {Q_CMD: Series(t, data.q_cmd), Q_SIM: Series(t, data.q_sim)}
    out.update({error_entity(k): Series(t, v) for k, v in data.errors.items()})
    out[MANIPULABILITY] = Series(t, data.manipulability)
    out[TOOL_CMD] = Series(t, data.tool_cmd)
    out[TOOL_SIM] = Series(t, data.tool_sim)
    if data.target_path is not None:
        out[TARGET] = Series(t, data.target_path)
    return out


@dataclass(frozen=True)
class ViewSpec:
    """One view of a recording's layout, as stored in its blueprint.

    Attributes:
        kind: Rerun's view class, e.g. ``3D``, ``TimeSeries``, ``TextDocument``.
        name: The title the viewer shows.
        origin: The entity the view is rooted at.
        contents: The view's entity queries (``$origin/**``, ``+ /plots/events/**``).
        eye: ``(position, look_target)`` [m] of a 3D view's camera, if set.
        grid: ``(nx, ny, nz, d)`` of a 3D view's grid plane (``n . p = d``), if set.
    """

    kind: str
    name: str
    origin: str
    contents: tuple[str, ...]
    eye: tuple[tuple[float, ...], tuple[float, ...]] | None
    grid: tuple[float, ...] | None = None


def read_layout(path: str | Path) -> tuple[ViewSpec, ...]:
    """The views of the default blueprint stored in a recording file (the last one sent).

    Raises:
        RecordingError: The file is missing, unreadable or holds no blueprint.
    """
    path = Path(path)
    if not probe(path, "is_file"):
        raise RecordingError(f"{path}: no such recording file")
    try:
        reader = RrdReader(path)
        stores = reader.blueprints()
        if not stores:
            raise RecordingError(f"{path}: holds no blueprint (viewer layout)")
        fields: dict[str, dict[str, Any]] = {}
        for chunk in reader.stream(store=stores[-1]):
            batch = chunk.to_record_batch()
            comps = fields.setdefault(chunk.entity_path.lstrip("/"), {})
            for name in batch.schema.names:
                if ":" in name:
                    rows = [r for r in batch.column(name).to_pylist() if r is not None]
                    if rows:
                        comps[name] = rows[-1]
    except (ValueError, OSError, RuntimeError) as exc:
        raise RecordingError(f"{path}: not a readable Rerun recording ({exc})") from None
    views = []
    for entity, comps in sorted(fields.items()):
        if "ViewBlueprint:class_identifier" not in comps:
            continue
        eye_fields = fields.get(f"{entity}/EyeControls3D", {})
        eye = None
        if "EyeControls3D:position" in eye_fields and "EyeControls3D:look_target" in eye_fields:
            eye = (
                tuple(eye_fields["EyeControls3D:position"][0]),
                tuple(eye_fields["EyeControls3D:look_target"][0]),
            )
        plane = fields.get(f"{entity}/LineGrid3D", {}).get("LineGrid3D:plane")
        views.append(
            ViewSpec(
                kind=str(comps["ViewBlueprint:class_identifier"][0]),
                name=str(comps.get("ViewBlueprint:display_name", [""])[0]),
                origin=str(comps.get("ViewBlueprint:space_origin", ["/"])[0]),
                contents=tuple(
                    fields.get(f"{entity}/ViewContents", {}).get("ViewContents:query", [])
                ),
                eye=eye,
                grid=None if plane is None else tuple(float(v) for v in plane[0]),
            )
        )
    return tuple(views)


KINDS = {"meta/run": "run", "meta/workspace": "workspace", "meta/sweep": "sweep"}
"""The document that marks each kind of recording kinsim writes."""


def recording_kind(path: str | Path) -> tuple[str, Any]:
    """Which kind of kinsim recording ``path`` is (``"run"``, ``"workspace"`` or
    ``"sweep"``) and its marking document (parsed JSON).

    Raises:
        RecordingError: missing, unreadable, or not a recording kinsim wrote.
    """
    path = Path(path)
    if not probe(path, "is_file"):
        raise RecordingError(f"{path}: no such recording file")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            chunks = list(RrdReader(path).stream())
    except (ValueError, OSError, RuntimeError) as exc:
        raise RecordingError(f"{path}: not a readable Rerun recording ({exc})") from None
    for chunk in chunks:
        entity = chunk.entity_path.lstrip("/")
        if entity not in KINDS:
            continue
        batch = chunk.to_record_batch()
        if "TextDocument:text" not in batch.schema.names:
            continue
        column = _list_column(batch.column("TextDocument:text"))
        if column is None:
            continue
        values = _per_row(*column, f"{path}: {entity}")
        try:
            return KINDS[entity], json.loads(str(values[0, 0]))
        except (ValueError, IndexError):
            raise RecordingError(
                f"{path}: {entity}: not the JSON kinsim writes; not a kinsim recording"
            ) from None
    raise RecordingError(
        f"{path}: no meta/run, meta/workspace or meta/sweep; not a kinsim recording"
    )
