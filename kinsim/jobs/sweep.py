"""``kinsim sweep``: every variant of a sweep file run, one row each, resumable.

The variants (:mod:`.sweep_file`) run in batches on a local pool of worker processes
(spawned, one numba thread each), or on a Ray cluster (``ray_address``; Ray is an
optional dependency, ``pip install 'kinsim[ray]'``). Each finished variant is appended
to ``<out>/variants.csv`` at once, in one write, and flushed to disk: a sweep that is
killed keeps every row it finished, and the next run with the same sweep file skips
those and runs the rest (a row half-written by the kill is dropped and its variant run
again), so that no variant is lost and none is counted twice. ``manifest.json`` records
what the rows depend on (the sweep file, its scenario, kinsim's version): results of a
different sweep are never mixed in. When every variant is done the sweep writes
``variants.parquet`` (the same rows, typed), ``summary.json`` and ``sweep.rrd`` (metrics
against parameters, :mod:`kinsim.recording.sweep`).

Past the ~500-line guide on purpose: running the variants, the journal that makes a
sweep resumable (written and read back by the same column rules), the local pool, Ray
and the outputs are one sweep's life cycle around its journal.
"""

from __future__ import annotations

import csv
import fcntl
import io
import json
import logging
import math
import os
import socket
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from kinsim.errors import KinsimError, RemoteError, UsageError
from kinsim.jobs.models import shared_models, simulation
from kinsim.jobs.pool import WorkerPool, cores, task_scope
from kinsim.jobs.sweep_file import DH_FIELDS, Sweep, Value, variant

METRICS = (
    "verdict",
    "ok",
    "steps",
    "max_consistency",
    "max_tracking",
    "rms_tracking",
    "max_tracking_rot",
    "rms_tracking_rot",
    "max_task",
    "ik_failures",
    "branch_switches",
    "wall_time",
    "reasons",
)
"""The figures of each variant's row (SI units: m, rad, s), after its parameters."""
INTEGERS = ("steps", "ik_failures", "branch_switches")
JOURNAL = "variants.csv"
Row = dict[str, Any]


@dataclass(frozen=True)
class SweepRun:
    """What a sweep did: every row (by variant), and how many ran now or were resumed."""

    sweep: Sweep
    out: Path
    rows: list[Row]
    ran: int
    resumed: int
    seconds: float


# -- in a worker ------------------------------------------------------------------------


def run_batch(
    sweep: Sweep, items: Sequence[tuple[int, dict[str, Value]]], record: str
) -> list[Row]:
    """Run variants ``(index, values)`` of ``sweep``; one row each (in a worker)."""
    logging.getLogger("absl").setLevel(logging.CRITICAL)
    rows = []
    with task_scope(), shared_models():
        for index, values in items:
            rows.append(_run_variant(sweep, index, values, record))
    return rows


def _run_variant(sweep: Sweep, index: int, values: dict[str, Value], record: str) -> Row:
    # Imported here: MuJoCo, Rerun and numba load in the workers that run variants, not
    # in the parent that only schedules them (and validates the sweep file).
    from kinsim.recording.stream import RecordingSink
    from kinsim.scenario.stream import stream_run

    start = time.perf_counter()
    row: Row = {"variant": index, **values}
    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            sc = variant(sweep, values)
            sc = replace(sc, name=f"{sweep.name}_{index:05d}")
            sim = simulation(sc)  # shared by the batch's variants (shared_models)
            sinks = [RecordingSink(Path(record) / f"{sc.name}.rrd")] if record else []
            res = stream_run(sc, sim, sinks)
        figures = res.record()
        row.update({k: figures[k] for k in METRICS if k in figures})
        row.update(ok=res.ok, wall_time=time.perf_counter() - start)
        row["reasons"] = " | ".join(res.reasons)
    except KinsimError as exc:
        # A combination of values that no single value showed to be invalid.
        row.update(_invalid(str(exc)), wall_time=time.perf_counter() - start)
    return row


def _invalid(reason: str) -> Row:
    nan = math.nan
    return {
        "verdict": "invalid",
        "ok": False,
        "steps": 0,
        **{k: nan for k in METRICS if k.startswith(("max_", "rms_"))},
        "ik_failures": 0,
        "branch_switches": 0,
        "reasons": " ".join(reason.split()),
    }


# -- the journal --------------------------------------------------------------------------


def columns(sweep: Sweep) -> list[str]:
    """The columns of a sweep's table: the variant, its parameters, its figures."""
    return ["variant", *(p.field for p in sweep.parameters), *METRICS]


def _line(cols: list[str], row: Row) -> bytes:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(
        [" ".join(str(row[c]).split()) if c == "reasons" else row[c] for c in cols]
    )
    return buf.getvalue().encode("utf-8")


def read_journal(path: Path, cols: list[str], n: int | None = None) -> dict[int, Row]:
    """The finished rows of a journal by variant; a torn last line is cut off the file.

    Args:
        path: The journal.
        cols: Its columns.
        n: The sweep's variants: a row of another variant, or whose figures do not read
            back, is refused (None: not checked).

    Raises:
        UsageError: not this sweep's table, or a row that no sweep wrote (one line, naming
            the file and the line; ``--restart`` discards it).
    """
    if not path.exists():
        return {}
    if not path.is_file():
        raise UsageError(f"{path}: expected the sweep's table (a file), got a folder or device")
    raw = path.read_bytes()
    end = raw.rfind(b"\n") + 1
    if end < len(raw):
        with path.open("r+b") as fh:  # the line a kill interrupted
            fh.truncate(end)
    restart = "pass --restart to discard the table, or --out for another folder"
    try:
        text = raw[:end].decode("utf-8")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise UsageError(f"{path}: line {line}: not UTF-8 text; {restart}") from None
    reader = csv.reader(io.StringIO(text))
    try:
        head = next(reader, None)
        if head != cols:
            raise UsageError(f"{path}: not the table of this sweep (its columns differ)")
        rows = {}
        for rec in reader:
            row = dict(zip(cols, rec, strict=True)) if len(rec) == len(cols) else None
            if row is None or not _row_reads(row, n):
                raise UsageError(
                    f"{path}: line {reader.line_num}: not a row of this sweep; {restart}"
                )
            rows[int(row["variant"])] = row
    except csv.Error as exc:
        raise UsageError(f"{path}: line {reader.line_num}: {exc}; {restart}") from None
    return rows


def _row_reads(row: Row, n: int | None) -> bool:
    """Whether a journal row holds a variant of the sweep and figures that read back."""
    try:
        i = int(row["variant"])
        if n is not None and not 0 <= i < n:
            return False
        for k in METRICS:
            if k in INTEGERS:
                int(row[k])
            elif k == "ok":
                if row[k] not in ("True", "False"):
                    return False
            elif k not in ("verdict", "reasons"):
                float(row[k])
    except ValueError:
        return False
    return True


def _typed(sweep: Sweep, values: list[dict[str, Value]], row: Row) -> Row:
    """A journal row with its types back: parameters from the sweep, figures parsed."""
    i = int(row["variant"])
    out: Row = {"variant": i, **values[i]}
    for k in METRICS:
        v = row[k]
        if k in INTEGERS:
            out[k] = int(v)
        elif k == "ok":
            out[k] = v in (True, "True")
        elif k in ("verdict", "reasons"):
            out[k] = str(v)
        else:
            out[k] = float(v)
    return out


def _manifest(out: Path, sweep: Sweep, n: int, restart: bool) -> None:
    path = out / "manifest.json"
    mine = {"sweep": sweep.name, "digest": sweep.digest(), "variants": n}
    journal = out / JOURNAL
    if restart:
        journal.unlink(missing_ok=True)
    elif journal.exists():
        try:
            theirs = json.loads(path.read_text())
        except (OSError, ValueError):
            theirs = None
        if theirs != mine:
            raise UsageError(
                f"{out}: holds results of another sweep (its file, its scenario or kinsim's "
                "version differ): pass --restart to discard them, or --out for another folder"
            )
    path.write_text(json.dumps(mine, indent=2) + "\n")


# -- running --------------------------------------------------------------------------------

Progress = Callable[[int, int], None]


def run_sweep(
    sweep: Sweep,
    out: Path,
    *,
    jobs: int | None = None,
    ray_address: str | None = None,
    restart: bool = False,
    progress: Progress | None = None,
) -> SweepRun:
    """Run every variant of ``sweep`` not yet in ``out`` (see the module docstring).

    Args:
        sweep: The sweep.
        out: Its folder (created).
        jobs: Local worker processes (default: one per core); ignored on Ray.
        ray_address: Run on Ray: ``""`` starts a local Ray instance, else the address of
            a cluster. None: the local pool.
        restart: Discard the results already in ``out``.
        progress: Called with the variants done and the variants of the sweep.

    Raises:
        UsageError: ``out`` holds another sweep's results, or Ray is not installed.
        RecordingError: a file cannot be written.
    """
    start = time.perf_counter()
    with _ray_session(ray_address):
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise UsageError(f"{out}: --out: cannot create the folder ({exc.strerror})") from None
        with _exclusive(out):
            try:
                return _run_sweep(sweep, out, start, jobs, ray_address, restart, progress)
            except OSError as exc:  # a full disk, read-only, a folder in a file's place
                where = getattr(exc, "filename2", None) or exc.filename or out
                raise UsageError(f"{where}: --out: cannot write ({exc.strerror or exc})") from None


@contextmanager
def _exclusive(out: Path) -> Iterator[None]:
    """Hold ``out`` for this sweep alone (a lock on the folder itself: no file is left);
    a second sweep on it is refused in one line, where two wrote each variant twice."""
    try:
        fd = os.open(out, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError as exc:
        raise UsageError(f"{out}: --out: cannot open the folder ({exc.strerror})") from None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise UsageError(
                f"{out}: --out: another kinsim sweep is writing there; wait for it to end or "
                "choose another --out"
            ) from None
        except OSError:
            pass  # a file system without locks: run unguarded, as before
        yield
    finally:
        os.close(fd)


RAY_CONNECT_TIMEOUT_S = 5.0
"""How long ``--ray HOST:PORT`` may take to answer before the sweep is refused [s]."""


def _ray_reachable(address: str) -> None:
    """Refuse a Ray address that does not answer, before anything is written: Ray's own
    connect retried for minutes against a dead or black-holed address."""
    text = address.removeprefix("ray://")
    if text == "auto" or ":" not in text:
        return
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        raise UsageError(f"--ray {address}: expected HOST:PORT") from None
    try:
        with socket.create_connection((host.strip("[]"), number), RAY_CONNECT_TIMEOUT_S):
            pass
    except (OSError, ValueError, OverflowError) as exc:
        why = "no answer" if isinstance(exc, TimeoutError) else getattr(exc, "strerror", "")
        raise UsageError(
            f"--ray {address}: cannot connect to Ray ({why or exc} within "
            f"{RAY_CONNECT_TIMEOUT_S:g} s); nothing was written"
        ) from None


def _run_sweep(
    sweep: Sweep,
    out: Path,
    start: float,
    jobs: int | None,
    ray_address: str | None,
    restart: bool,
    progress: Progress | None,
) -> SweepRun:
    values = sweep.variants()
    n = len(values)
    cols = columns(sweep)
    _manifest(out, sweep, n, restart)
    journal = out / JOURNAL
    done = read_journal(journal, cols, n)
    resumed = len(done)
    todo = [(i, values[i]) for i in range(n) if i not in done]
    record = ""
    if sweep.record:
        record = str(out / "variants")
        Path(record).mkdir(exist_ok=True)
    fd = os.open(journal, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o666)
    try:
        if os.fstat(fd).st_size == 0:
            os.write(fd, _line(cols, {c: c for c in cols}))
        count = resumed
        if progress is not None:
            progress(count, n)
        workers = 1 if ray_address is not None else (jobs or cores())
        for rows in _batches(sweep, todo, record, workers, ray_address):
            os.write(fd, b"".join(_line(cols, r) for r in rows))
            os.fsync(fd)
            for r in rows:
                done[int(r["variant"])] = r
            count += len(rows)
            if progress is not None:
                progress(count, n)
    finally:
        os.close(fd)
    typed = [_typed(sweep, values, done[i]) for i in range(n)]
    _write_outputs(sweep, out, typed)
    return SweepRun(sweep, out, typed, len(todo), resumed, time.perf_counter() - start)


def split_batches(todo: list[tuple[int, dict[str, Value]]], workers: int) -> list[list[Any]]:
    """Batches small enough to share the work out, large enough to cost little to send."""
    size = max(1, min(16, len(todo) // (4 * workers) or 1))
    return [todo[i : i + size] for i in range(0, len(todo), size)]


def _batches(
    sweep: Sweep, todo: list[Any], record: str, workers: int, ray_address: str | None
) -> Iterator[list[Row]]:
    if not todo:
        return
    if ray_address is not None:
        yield from _on_ray(sweep, split_batches(todo, cores()), record)
        return
    pool = WorkerPool(min(workers, len(todo)))
    try:
        pending: set[Future[list[Row]]] = {
            pool.executor.submit(run_batch, sweep, b, record) for b in split_batches(todo, workers)
        }
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for f in finished:
                yield f.result()
        pool.executor.shutdown()
    except BaseException:
        pool.stop()
        raise


@contextmanager
def _ray_session(address: str | None) -> Iterator[None]:
    """Ray connected for the sweep (None: nothing to do), before anything is written: a
    sweep that cannot reach its cluster leaves no table behind. What Ray's own C++ core
    prints while it connects (a screen of retries) is kept off the terminal."""
    if address is None:
        yield
        return
    try:
        # Imported here: Ray is an optional dependency (`pip install 'kinsim[ray]'`).
        import ray  # type: ignore[import-not-found,unused-ignore]
    except ImportError:
        raise UsageError("--ray: Ray is not installed; pip install 'kinsim[ray]'") from None
    _ray_reachable(address)
    env = {
        "NUMBA_NUM_THREADS": "1",
        "RUST_LOG": "off",
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }
    started = not ray.is_initialized()
    if started:
        if address:  # Ray's connect retries a second at a time, 20 times by default
            os.environ.setdefault("RAY_gcs_server_port_wait_time_s", f"{RAY_CONNECT_TIMEOUT_S:g}")
        saved = os.dup(2)
        try:
            with open(os.devnull, "wb") as null:
                os.dup2(null.fileno(), 2)
            ray.init(
                address=address or None,
                include_dashboard=False,
                log_to_driver=False,
                logging_level=logging.ERROR,
                runtime_env={"env_vars": env},
            )
        except (ConnectionError, RuntimeError, ValueError) as exc:
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise UsageError(
                f"--ray {address}: cannot connect to Ray ({first}); nothing was written"
            ) from None
        finally:
            os.dup2(saved, 2)
            os.close(saved)
    try:
        yield
    finally:
        if started:
            ray.shutdown()


def _on_ray(sweep: Sweep, batches: list[Any], record: str) -> Iterator[list[Row]]:
    import ray  # type: ignore[import-not-found,unused-ignore]  # connected by _ray_session

    remote = ray.remote(num_cpus=1)(run_batch)
    refs = [remote.remote(sweep, b, record) for b in batches]
    while refs:
        ready, refs = ray.wait(refs, num_returns=1)
        for ref in ready:
            try:
                yield ray.get(ref)
            except ray.exceptions.RayError as exc:
                raise RemoteError(f"a Ray worker failed: {str(exc).splitlines()[0]}") from None


def _write_outputs(sweep: Sweep, out: Path, rows: list[Row]) -> None:
    """The typed table (Parquet), the summary (JSON) and the recording of a finished sweep."""
    # Imported here: pyarrow and Rerun are needed once a sweep is finished, not before.
    import pyarrow as pa  # type: ignore[import-untyped]
    import pyarrow.parquet as pq  # type: ignore[import-untyped]

    from kinsim.recording.sweep import write_sweep_recording

    cols = columns(sweep)
    table = pa.table({c: [r[c] for r in rows] for c in cols})
    tmp = out / ".variants.parquet.tmp"
    try:
        pq.write_table(table, tmp)
        os.replace(tmp, out / "variants.parquet")
    finally:
        tmp.unlink(missing_ok=True)
    summary = summarize(sweep, rows)
    (out / "summary.json").write_text(json.dumps(summary, indent=2, default=str) + "\n")
    write_sweep_recording(
        out / "sweep.rrd",
        sweep.name,
        [p.field for p in sweep.parameters],
        rows,
        json.dumps(summary, default=str),
    )


FIGURES = ("max_consistency", "max_tracking", "rms_tracking", "max_tracking_rot", "max_task")
FIGURE_KINDS = {
    "max_consistency": "length",
    "max_tracking": "length",
    "rms_tracking": "length",
    "max_tracking_rot": "angle",
    "rms_tracking_rot": "angle",
    "max_task": "length",
}
"""What each SI figure measures: printed in the sweep file's length or angle unit."""
_SI = {"length": "m", "angle": "rad"}


def units(sweep: Sweep) -> dict[str, Any]:
    """The units of a sweep's table and summary (SI), and those its printout uses."""
    return {
        "table": {
            **{p.field: _parameter_unit(sweep, p.field) for p in sweep.parameters},
            **{k: _SI[v] for k, v in FIGURE_KINDS.items()},
            "wall_time": "s",
        },
        "shown": {
            **{k: sweep.unit_of(k, v)[0] for k, v in FIGURE_KINDS.items()},
            **{
                p.field: sweep.unit_of(p.field)[0] or _parameter_unit(sweep, p.field)
                for p in sweep.parameters
            },
        },
    }


def _parameter_unit(sweep: Sweep, field: str) -> str:
    if field.startswith("dh."):
        return _SI[DH_FIELDS[field.rsplit(".", 1)[1]]]
    angle, length = sweep.scenario_units
    return f"as in the scenario file (angle_unit {angle!r}, length_unit {length!r})"


def summarize(sweep: Sweep, rows: list[Row]) -> dict[str, Any]:
    """Counts by verdict and, per figure, its range over the variants and the worst one."""
    verdicts: dict[str, int] = {}
    for r in rows:
        verdicts[r["verdict"]] = verdicts.get(r["verdict"], 0) + 1
    figures: dict[str, Any] = {}
    for k in FIGURES:
        finite = [(r[k], r) for r in rows if isinstance(r[k], float) and math.isfinite(r[k])]
        if not finite:
            continue
        worst = max(finite, key=lambda x: x[0])
        figures[k] = {
            "min": min(v for v, _ in finite),
            "max": worst[0],
            "worst_variant": worst[1]["variant"],
            "worst_parameters": {p.field: worst[1][p.field] for p in sweep.parameters},
        }
    return {
        "sweep": sweep.name,
        "scenario": str(sweep.scenario_path),
        "variants": len(rows),
        "ok": sum(bool(r["ok"]) for r in rows),
        "verdicts": verdicts,
        "figures": figures,
        "units": units(sweep),
    }
