"""``kinsim view`` without a display, ``--web`` served and fetched over HTTP, ``--summary``
in the run table's units; ``kinsim run --spawn`` streamed to a listening viewer."""

from __future__ import annotations

import math
import os
import re
import socket
import subprocess
import sys
import time
import urllib.request
import warnings
from pathlib import Path

import pytest
from rerun.chunk import RrdReader

from kinsim import cli
from kinsim.cli.runs import has_display
from kinsim.recording.read import read_recording
from kinsim.recording.write import viewer_executable, write_recording
from tests.recording.test_record import make_run

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def recording(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return write_recording(make_run(300, seed=2), tmp_path_factory.mktemp("view") / "v.rrd")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def headless_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["MUJOCO_GL"] = "egl"
    return env


def kinsim(*args: str) -> list[str]:
    return [sys.executable, "-m", "kinsim", *args]


def test_has_display_reads_the_environment() -> None:
    if sys.platform in ("darwin", "win32"):
        pytest.skip("a native window always opens there")
    assert not has_display({})
    assert has_display({"DISPLAY": ":0"})
    assert has_display({"WAYLAND_DISPLAY": "wayland-0"})
    assert not has_display({"DISPLAY": ""})


@pytest.mark.slow
@pytest.mark.skipif(sys.platform in ("darwin", "win32"), reason="always a display there")
def test_view_without_a_display_is_one_line_pointing_to_web(recording: Path) -> None:
    out = subprocess.run(
        kinsim("view", str(recording)), env=headless_env(), capture_output=True, text=True
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("kinsim: error: view: no display")
    assert "--web" in lines[0]
    assert out.stdout == ""


@pytest.mark.slow
def test_view_web_serves_the_viewer_until_stopped(recording: Path) -> None:
    web, grpc = free_port(), free_port()
    cmd = kinsim("view", str(recording), "--web", "--web-port", str(web), "--grpc-port", str(grpc))
    with subprocess.Popen(
        cmd, env=headless_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    ) as proc:
        try:
            assert proc.stdout is not None
            line = proc.stdout.readline()  # printed once the viewer answers
            match = re.search(r"(http://127\.0\.0\.1:\d+/\S*)", line)
            assert match, line
            address = match.group(1)
            assert f":{web}/" in address
            assert f"%3A{grpc}%2Fproxy" in address
            with urllib.request.urlopen(address, timeout=10) as reply:
                assert reply.status == 200
                assert "rerun" in reply.read().decode(errors="replace").lower()
            time.sleep(0.5)
            assert proc.poll() is None  # still serving
        finally:
            proc.terminate()
            proc.communicate(timeout=20)
    # Its viewer went with it: nothing answers on the port any more.
    with pytest.raises(ConnectionRefusedError):
        socket.create_connection(("127.0.0.1", web), timeout=1).close()


@pytest.mark.slow
@pytest.mark.parametrize("which", ["--web-port", "--grpc-port"])
def test_view_web_on_a_taken_port_is_one_line(recording: Path, which: str) -> None:
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        # Someone else answers there: it must not pass for the viewer.
        ports = {"--web-port": str(free_port()), "--grpc-port": str(free_port())}
        ports[which] = str(port)
        out = subprocess.run(
            kinsim("view", str(recording), "--web", *(x for kv in ports.items() for x in kv)),
            env=headless_env(),
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert out.returncode == 2, out
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0] == f"kinsim: error: view {which}: port {port} is in use; choose a free one"


def test_view_summary_in_the_run_tables_units(
    recording: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rec = read_recording(recording)
    assert cli.main(["view", str(recording), "--summary"]) == 0
    out = capsys.readouterr().out
    mm = re.search(r"max_tracking \[mm\]\s+(\S+)", out)
    deg = re.search(r"max_tracking_rot \[deg\]\s+(\S+)", out)
    assert mm, out
    assert deg, out
    # The same figures, formatted as the run table formats them.
    assert mm.group(1) == f"{rec.summary['max_tracking'] * 1e3:.3f}"
    assert deg.group(1) == f"{math.degrees(rec.summary['max_tracking_rot']):.4f}"


def rows(path: Path, entity: str) -> int:
    """Rows of one entity in a file's recording store (read without kinsim's checks: what
    `rerun --save` wrote when stopped has no footer, which Rerun warns about)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reader = RrdReader(path)
    (store,) = reader.recordings()
    return sum(
        c.num_rows for c in reader.stream(store=store) if c.entity_path.lstrip("/") == entity
    )


@pytest.mark.slow
def test_run_spawn_streams_to_a_listening_viewer(tmp_path: Path) -> None:
    port = free_port()
    live = tmp_path / "live.rrd"
    env = headless_env()
    env["HOME"] = str(tmp_path)
    # `rerun --save` listens like a viewer and writes what it receives: a viewer without a
    # window.
    with subprocess.Popen(
        [viewer_executable(), "--port", str(port), "--save", str(live)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    ) as viewer:
        _stream_to(viewer, port, env, tmp_path)
    written = tmp_path / "logs" / "fivebar_figure_eight.rrd"
    for entity in ("joints/q_cmd", "errors/tracking", "world/tool_sim", "meta/summary"):
        assert rows(live, entity) == rows(written, entity) > 0, entity


def _stream_to(viewer: subprocess.Popen[bytes], port: int, env: dict[str, str], tmp: Path) -> None:
    tmp_path = tmp
    try:
        for _ in range(100):
            try:
                socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
                break
            except OSError:
                time.sleep(0.1)
        out = subprocess.run(
            kinsim(
                "run",
                "fivebar_figure_eight",
                "--spawn",
                "--viewer-port",
                str(port),
                "--logs",
                str(tmp_path / "logs"),
            ),
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
        )
        assert out.returncode == 0, out.stderr
        time.sleep(1.0)
    finally:
        viewer.terminate()
        viewer.wait(timeout=20)


@pytest.mark.slow
@pytest.mark.skipif(sys.platform in ("darwin", "win32"), reason="always a display there")
def test_run_spawn_without_display_or_viewer_is_one_line(tmp_path: Path) -> None:
    out = subprocess.run(
        kinsim(
            "run",
            "fivebar_figure_eight",
            "--spawn",
            "--viewer-port",
            str(free_port()),
            "--logs",
            str(tmp_path),
        ),
        env=headless_env(),
        capture_output=True,
        text=True,
        timeout=120,
        cwd=ROOT,
    )
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, out.stderr
    assert lines[0].startswith("kinsim: error: run --spawn"), out.stderr
    assert not list(tmp_path.iterdir())  # no run, no file
