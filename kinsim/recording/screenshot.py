"""Screenshots of the Rerun viewer without a display: a private Xvfb, Mesa's software Vulkan.

``python -m kinsim.recording.screenshot logs/puma_circle.rrd out.png [WIDTHxHEIGHT]`` (or
``sh benchmarks/rerun_screenshot.sh ...``) needs ``apt-get install xvfb mesa-vulkan-drivers
xdotool`` once. Each shot gets its own X display (Xvfb picks a free one: ``-displayfd``), its
own free TCP port, a fresh ``HOME`` and runtime folder, so shots taken at the same time, or a
viewer already listening on 9876, never see each other's data. The pointer is moved to the far
corner of a screen twice the window's size before the viewer opens, so no hover tooltip shows.
Every process started is ended by its process group, on success, error, timeout or Ctrl-C
(the ``rerun`` Python wrapper would otherwise leave its ``rerun_cli`` child running).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator, Sequence
from pathlib import Path

from kinsim.errors import RecordingError
from kinsim.recording.write import viewer_executable

LAVAPIPE = "/usr/share/vulkan/icd.d/lvp_icd.x86_64.json"  # Mesa's software Vulkan driver
DEFAULT_SIZE = (1600, 1000)  # [px] the viewer's window
DEFAULT_TIMEOUT_S = 180.0  # [s] ~15-30 s a shot here; a loaded machine takes longer
_XVFB_READY_S = 15.0  # [s] the most Xvfb may take to name its display


def parse_size(text: str) -> tuple[int, int]:
    """``"1600x1000"`` -> ``(1600, 1000)``; sizes from 64 to 8192 pixels a side."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX]\s*(\d+)\s*", text)
    if match is None:
        raise RecordingError(f"screenshot: expected a size WIDTHxHEIGHT, got {text!r}")
    width, height = int(match.group(1)), int(match.group(2))
    if not (64 <= width <= 8192 and 64 <= height <= 8192):
        raise RecordingError(f"screenshot: size {text!r} out of range (64..8192 a side)")
    return width, height


def free_port() -> int:
    """A TCP port nobody listens on at 127.0.0.1 now (the OS's pick)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _need(tool: str, package: str) -> str:
    found = shutil.which(tool)
    if found is None:
        raise RecordingError(f"screenshot: `{tool}` not found (apt-get install {package})")
    return found


def end_group(proc: subprocess.Popen[bytes]) -> None:
    """End ``proc``, started with ``start_new_session=True``, and every process of its group
    (SIGTERM, then SIGKILL after 5 s), also when the leader had already exited."""
    if not hasattr(os, "killpg"):  # Windows: no process groups to signal
        proc.kill()
        proc.wait()
        return
    for sig, wait_s in ((signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, sig)
        try:
            proc.wait(timeout=wait_s)
        except subprocess.TimeoutExpired:
            continue
        # The leader is gone; a child of the group may not be (a wrapper's viewer).
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(proc.pid, signal.SIGKILL)
        return


@contextlib.contextmanager
def xvfb(width: int, height: int) -> Iterator[str]:
    """A private X server, ``":N"`` on a display number Xvfb found free, for the block."""
    exe = _need("Xvfb", "xvfb")
    read_fd, write_fd = os.pipe()
    try:
        proc = subprocess.Popen(
            [exe, "-displayfd", str(write_fd), "-screen", "0", f"{width}x{height}x24"]
            + ["-nolisten", "tcp", "-noreset"],
            pass_fds=(write_fd,),
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            start_new_session=True,
        )
    finally:
        os.close(write_fd)
    try:
        text = b""
        deadline = time.monotonic() + _XVFB_READY_S
        while not text.endswith(b"\n"):
            left = deadline - time.monotonic()
            if left <= 0 or proc.poll() is not None:
                raise RecordingError("screenshot: Xvfb did not start (no free display?)")
            if select.select([read_fd], [], [], min(left, 0.5))[0]:
                chunk = os.read(read_fd, 64)
                if not chunk:
                    raise RecordingError("screenshot: Xvfb closed without naming a display")
                text += chunk
        yield f":{int(text)}"
    finally:
        os.close(read_fd)
        end_group(proc)


def _pointer_to(display: str, x: int, y: int) -> None:
    env = {**os.environ, "DISPLAY": display}
    subprocess.run(
        [_need("xdotool", "xdotool"), "mousemove", str(x), str(y)],
        env=env,
        check=True,
        capture_output=True,
        timeout=10,
    )


def pointer_position(display: str) -> tuple[int, int]:
    """Where the pointer of ``display`` is, in screen pixels."""
    out = subprocess.run(
        [_need("xdotool", "xdotool"), "getmouselocation", "--shell"],
        env={**os.environ, "DISPLAY": display},
        check=True,
        capture_output=True,
        text=True,
        timeout=10,
    ).stdout
    where = dict(line.split("=", 1) for line in out.split() if "=" in line)
    return int(where["X"]), int(where["Y"])


def take(
    recording: str | Path,
    out: str | Path,
    size: tuple[int, int] = DEFAULT_SIZE,
    timeout_s: float = DEFAULT_TIMEOUT_S,
) -> Path:
    """Screenshot of ``recording`` opened in the Rerun viewer, written to ``out`` (PNG).

    ``size`` is the window's size in logical points, as ``rerun --window-size`` takes it (the
    picture is 2x that in pixels here). The window opens at the top left of a screen more
    than twice as large, with the pointer in the screen's far corner, away from it; a
    picture larger than that (a window that could have covered the pointer) is refused.

    Raises:
        RecordingError: A tool is missing, the recording is not a file, the viewer failed,
            wrote nothing, or took longer than ``timeout_s`` (then nothing is left running).
    """
    recording, out = Path(recording), Path(out)
    if not recording.is_file():
        raise RecordingError(f"screenshot: {recording}: no such recording")
    if not Path(LAVAPIPE).is_file():
        raise RecordingError(
            f"screenshot: {LAVAPIPE} not found (apt-get install mesa-vulkan-drivers)"
        )
    width, height = size
    screen = (2 * width + 64, 2 * height + 64)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.unlink(missing_ok=True)  # a stale picture must not pass for this one
    with (
        xvfb(*screen) as display,
        tempfile.TemporaryDirectory(prefix="kinsim-shot-") as tmp,
        tempfile.TemporaryFile() as log,
    ):
        _pointer_to(display, screen[0] - 1, screen[1] - 1)
        home, runtime = Path(tmp, "home"), Path(tmp, "run")
        home.mkdir()
        runtime.mkdir(mode=0o700)
        env = {
            **os.environ,
            "HOME": str(home),
            "XDG_RUNTIME_DIR": str(runtime),
            "DISPLAY": display,
            "VK_ICD_FILENAMES": LAVAPIPE,
        }
        env.pop("WAYLAND_DISPLAY", None)
        cmd = [
            viewer_executable(),
            str(recording),
            "--port",
            str(free_port()),
            "--screenshot-to",
            str(out.resolve()),
            "--window-size",
            f"{width}x{height}",
        ]
        proc = subprocess.Popen(
            cmd,
            env=env,
            stdin=subprocess.DEVNULL,
            stdout=log,
            stderr=log,
            start_new_session=True,
        )
        try:
            code = proc.wait(timeout=timeout_s)
        except subprocess.TimeoutExpired:
            code = None
        finally:
            end_group(proc)
        if code is None or code != 0 or not out.is_file():
            log.seek(0)
            lines = log.read().decode(errors="replace").strip().splitlines()
            if code is None:
                why = f"no picture after {timeout_s:g} s"
            else:
                why = lines[-1] if lines else f"exit status {code}"
            out.unlink(missing_ok=True)
            raise RecordingError(f"screenshot: the Rerun viewer failed on {recording} ({why})")
        # The window opens at the top left, as large as the picture: the pointer was off it.
        shot, pointer = png_size(out), pointer_position(display)
    if pointer[0] < shot[0] and pointer[1] < shot[1]:
        out.unlink()
        raise RecordingError(
            f"screenshot: the window ({shot[0]}x{shot[1]} px) covered the pointer at "
            f"{pointer}; take a smaller size"
        )
    return out


def png_size(path: str | Path) -> tuple[int, int]:
    """Width and height of a PNG file, from its header."""
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        raise RecordingError(f"screenshot: {path} is not a PNG picture")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m kinsim.recording.screenshot",
        description="Screenshot of a recording in the Rerun viewer, without a display.",
    )
    parser.add_argument("recording", help="the .rrd file")
    parser.add_argument("out", help="the PNG to write")
    parser.add_argument("size", nargs="?", default="1600x1000", help="WIDTHxHEIGHT (pixels)")
    parser.add_argument(
        "--timeout", type=float, default=DEFAULT_TIMEOUT_S, help="seconds before giving up"
    )
    args = parser.parse_args(argv)
    try:
        print(take(args.recording, args.out, parse_size(args.size), args.timeout))
    except RecordingError as exc:
        print(f"kinsim: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
