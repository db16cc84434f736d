"""Writing files atomically: a recording goes to a temporary file beside its destination
and replaces it only when complete; what a killed process left is swept by the next run."""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

import rerun as rr

from kinsim.errors import RecordingError
from kinsim.recording.entities import APP_ID, TEMP_SUFFIX, temp_path


class RecordingFile:
    """A recording written to a temporary file beside its destination and moved into
    place only when complete (``os.replace``): a failure, Ctrl-C or a killed process
    leaves the previous recording, if any, as it was.

    Raises:
        RecordingError: The file cannot be created (on construction) or written.
    """

    def __init__(self, path: Path, blueprint: Any) -> None:
        self.path = path
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            # Same folder, so os.replace is atomic; mode 0o666 lets the umask decide, like
            # open(); the process id in the name lets a later run sweep what a killed one left.
            self._tmp = temp_path(path)
            os.close(os.open(self._tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
        except OSError as exc:
            raise RecordingError(f"{path}: cannot write the recording: {_reason(exc)}") from None
        self.rec = rr.RecordingStream(APP_ID)
        self.recording_id = self.rec.get_recording_id()
        self._open = True
        # A None blueprint is sent later (rec.send_blueprint), once the run shows what to frame.
        self.run(lambda rec: rec.save(self._tmp, default_blueprint=blueprint), finish=False)

    def run(self, log: Callable[[Any], None], finish: bool = True) -> None:
        """Log with ``log(rec)`` and, with ``finish``, complete the file; on any failure
        remove the temporary file (a writer failure is one :class:`RecordingError`)."""
        try:
            log(self.rec)
            if finish:
                self.rec.flush()
                self.rec.disconnect()
                os.replace(self._tmp, self.path)
                self._open = False
        except (RuntimeError, OSError) as exc:
            # Rerun's file writer stops on a full disk or a file-size limit and says so here.
            self.abort()
            free = _free_bytes(self.path.parent)
            raise RecordingError(
                f"{self.path}: cannot write the recording ({_reason(exc)}; "
                f"{free / 1e6:.1f} MB free there); the previous recording, if any, is unchanged"
            ) from None
        except BaseException:
            # Ctrl-C, SIGTERM or any failure: leave no half-written file, keep the old one.
            self.abort()
            raise

    def abort(self) -> None:
        """Stop writing and remove the temporary file (nothing replaces the destination)."""
        if self._open:
            self._open = False
            self.rec.disconnect()
            self._tmp.unlink(missing_ok=True)


def _reason(exc: BaseException) -> str:
    return getattr(exc, "strerror", None) or str(exc) or type(exc).__name__


def _free_bytes(folder: Path) -> float:
    try:
        return float(shutil.disk_usage(folder).free)
    except OSError:
        return math.nan


def sweep_stale(folder: Path, gone: int | None = None) -> list[Path]:
    """Remove temporary recordings that killed kinsim processes left in ``folder``.

    Only kinsim's own temporary files (``.<name>.rrd.<pid>.<hex>.kinsim-tmp``) whose
    process no longer runs are removed; a running process's file is left alone. ``gone``:
    a process known to have died, whose files go too (a dead process not yet reaped by
    its parent still looks alive).
    """
    removed: list[Path] = []
    try:
        candidates = list(folder.glob(f".*.rrd.*{TEMP_SUFFIX}"))
    except OSError:
        return removed
    for tmp in candidates:
        parts = tmp.name[: -len(TEMP_SUFFIX)].split(".")
        pid = int(parts[-2]) if len(parts) >= 3 and parts[-2].isdigit() else -1
        if pid > 0 and pid != gone and _alive(pid):
            continue
        try:
            tmp.unlink()
            removed.append(tmp)
        except OSError:
            pass
    return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
