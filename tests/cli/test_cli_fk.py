"""The `kinsim list` and `kinsim fk` commands.

The lecture's Assignment 2 (PUMA 560 end-effector position and orientation for a test
configuration) is checked against the product of the lecture's link matrices written out
here by hand, in both the text and the JSON output.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from kinsim.cli import main

# Lecture's PUMA 560 table: alpha_{i-1} [deg], a_{i-1} [m], d_i [m].
PUMA_ALPHA = [0.0, -90.0, 0.0, -90.0, 90.0, -90.0]
PUMA_A = [0.0, 0.0, 0.43180, 0.02032, 0.0, 0.0]
PUMA_D = [0.0, 0.0, 0.12446, 0.43180, 0.0, 0.0]
ASSIGNMENT_Q_DEG = [0.0, 30.0, -90.0, 0.0, 45.0, 0.0]
BAD = Path(__file__).parents[1] / "data" / "bad_models"
ROOT = Path(__file__).resolve().parents[2]


def lecture_link(alpha: float, a: float, theta: float, d: float) -> np.ndarray:
    """The lecture's i-1_T_i with c/s of theta_i and alpha_{i-1}."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st, 0.0, a],
            [st * ca, ct * ca, -sa, -sa * d],
            [st * sa, ct * sa, ca, ca * d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def puma_hand(q_deg: list[float]) -> np.ndarray:
    t = np.eye(4)
    for i in range(6):
        t = t @ lecture_link(
            math.radians(PUMA_ALPHA[i]), PUMA_A[i], math.radians(q_deg[i]), PUMA_D[i]
        )
    return t


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """Fixed-axis X-Y-Z: Rz(yaw) Ry(pitch) Rx(roll), written out."""
    cr, sr, cp, sp, cy, sy = (f(v) for v in (roll, pitch, yaw) for f in (math.cos, math.sin))
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def quat_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def numbers(line: str) -> list[float]:
    return [float(v) for v in re.findall(r"-?\d+\.\d+", line.split(":", 1)[-1])]


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# ---------------------------------------------------------------------------------------
# list


def test_list_names_every_builtin(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, err = run(capsys, "list")
    assert (code, err) == (0, "")
    lines = out.splitlines()
    assert lines[0].split() == ["robot", "dof", "joints", "convention", "description"]
    rows = {line.split()[0]: line.split()[1:4] for line in lines[1:]}
    assert rows == {
        "doggy": ["3", "closed", "linkage"],
        "fivebar": ["2", "closed", "linkage"],
        "panda": ["7", "RRRRRRR", "modified"],
        "planar_3r": ["3", "RRR", "modified"],
        "planar_rpr": ["3", "RPR", "modified"],
        "puma560": ["6", "RRRRRR", "modified"],
        "stanford": ["6", "RRPRRR", "modified"],
        "ur5e": ["6", "RRRRRR", "standard"],
    }


def test_list_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "list", "--json")
    assert code == 0
    rows = json.loads(out)
    assert [r["name"] for r in rows] == sorted(r["name"] for r in rows)
    puma = next(r for r in rows if r["name"] == "puma560")
    assert puma["dof"] == 6
    assert puma["joint_types"] == "RRRRRR"
    assert puma["convention"] == "modified"


def test_list_shows_the_users_own_models_and_where_they_are(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A model of ./models and one of $KINSIM_MODELS are listed after the built-in ones
    with their files; one that does not load is listed with its error (exit 0); a
    user folder's model named like a built-in one is not listed (the name finds the
    built-in one)."""
    text = (ROOT / "models" / "planar_3r" / "planar_3r.toml").read_text(encoding="utf-8")
    here, far = tmp_path / "work", tmp_path / "far"
    for folder, name, body in (
        (here, "myarm", text.replace('name = "planar_3r"', 'name = "myarm"')),
        (here, "broken", "kind = [\n"),
        (here, "puma560", text),
        (far, "farm", text.replace('name = "planar_3r"', 'name = "farm"')),
    ):
        (folder / "models" / name).mkdir(parents=True)
        (folder / "models" / name / f"{name}.toml").write_text(body, encoding="utf-8")
    monkeypatch.chdir(here)
    monkeypatch.setenv("KINSIM_MODELS", str(far / "models"))
    code, out, err = run(capsys, "list")
    assert (code, err) == (0, "")
    names = [line.split()[0] for line in out.splitlines()[1:]]
    assert names[-3:] == ["broken", "myarm", "farm"]
    assert names.count("puma560") == 1
    lines = {line.split()[0]: line for line in out.splitlines()[1:]}
    assert lines["myarm"].split()[1:4] == ["3", "RRR", "modified"]
    assert str(here / "models" / "myarm" / "myarm.toml") in lines["myarm"]
    assert str(far / "models" / "farm" / "farm.toml") in lines["farm"]
    assert "does not load" in lines["broken"]
    assert lines["broken"].count("broken.toml") == 1  # named once, as every user's model
    code, out, _ = run(capsys, "list", "--json")
    rows = {r["name"]: r for r in json.loads(out)}
    assert rows["puma560"]["source"] == "built-in"
    assert rows["myarm"]["source"] == str(here / "models" / "myarm" / "myarm.toml")
    assert "error" in rows["broken"]
    assert "error" not in rows["myarm"]


# ---------------------------------------------------------------------------------------
# fk: the lecture's assignment


def test_fk_puma_assignment_text(capsys: pytest.CaptureFixture[str]) -> None:
    q_text = ",".join(f"{v:g}" for v in ASSIGNMENT_Q_DEG)
    code, out, err = run(capsys, "fk", "puma560", "--q", q_text, "--deg")
    assert (code, err) == (0, "")
    ref = puma_hand(ASSIGNMENT_Q_DEG)
    lines = out.splitlines()
    assert lines[0].startswith("puma560: q = [")
    i = lines.index("tool (world_T_tool):")
    matrix = np.array([numbers(line) for line in lines[i + 1 : i + 5]])
    # Printed with 9 decimals.
    np.testing.assert_allclose(matrix, ref, rtol=0, atol=6e-10)
    by_label = {line.split(":")[0].strip(): line for line in lines[i + 5 :]}
    np.testing.assert_allclose(numbers(by_label["position [m]"]), ref[:3, 3], atol=6e-10)
    rpy = np.radians(numbers(by_label["roll-pitch-yaw [deg]"]))
    np.testing.assert_allclose(rpy_matrix(*rpy), ref[:3, :3], atol=1e-7)
    quat = numbers(by_label["quaternion (wxyz)"])
    np.testing.assert_allclose(quat_matrix(*quat), ref[:3, :3], atol=3e-9)


def test_fk_puma_assignment_json(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "fk", "puma560", "--q", "0,30,-90,0,45,0", "--deg", "--json")
    assert code == 0
    result = json.loads(out)
    ref = puma_hand(ASSIGNMENT_Q_DEG)
    assert result["robot"] == "puma560"
    # --deg shows the configuration as given, in degrees, and says so.
    np.testing.assert_allclose(result["q"], ASSIGNMENT_Q_DEG, rtol=0, atol=1e-12)
    assert result["q_units"] == ["deg"] * 6
    tool = result["tool"]
    assert tool["position_unit"] == "m"
    np.testing.assert_allclose(tool["matrix"], ref, rtol=0, atol=1e-14)
    np.testing.assert_allclose(tool["position"], ref[:3, 3], rtol=0, atol=1e-14)
    assert tool["rpy_unit"] == "deg"
    np.testing.assert_allclose(rpy_matrix(*np.radians(tool["rpy"])), ref[:3, :3], atol=1e-14)
    w, x, y, z = tool["quat_wxyz"]
    assert w >= 0
    assert math.isclose(w * w + x * x + y * y + z * z, 1.0, abs_tol=1e-15)
    np.testing.assert_allclose(quat_matrix(w, x, y, z), ref[:3, :3], atol=1e-14)
    assert "frames" not in result


def test_fk_all_frames_json(capsys: pytest.CaptureFixture[str]) -> None:
    q_deg = [10.0, -40.0, 25.0, 60.0, -30.0, 75.0]
    code, out, _ = run(
        capsys, "fk", "puma560", "--q", ",".join(map(str, q_deg)), "--deg", "--all-frames", "--json"
    )
    assert code == 0
    frames = json.loads(out)["frames"]
    assert len(frames) == 7
    t = np.eye(4)
    np.testing.assert_allclose(frames[0]["matrix"], t, atol=0)
    for k in range(6):
        t = t @ lecture_link(
            math.radians(PUMA_ALPHA[k]), PUMA_A[k], math.radians(q_deg[k]), PUMA_D[k]
        )
        np.testing.assert_allclose(frames[k + 1]["matrix"], t, rtol=0, atol=1e-14)


def test_fk_all_frames_text(capsys: pytest.CaptureFixture[str]) -> None:
    code, out, _ = run(capsys, "fk", "planar_3r", "--q", "0.1,0.2,0.3", "--all-frames")
    assert code == 0
    labels = [line for line in out.splitlines() if line.endswith(":")]
    assert labels == [f"frame {k}:" for k in range(4)] + ["tool (world_T_tool):"]
    assert "roll-pitch-yaw [rad]" in out


def test_fk_radians_and_prismatic_stays_in_metres(capsys: pytest.CaptureFixture[str]) -> None:
    # Stanford: joint 3 is prismatic, so --deg converts only the revolute values.
    code, out, _ = run(capsys, "fk", "stanford", "--q", "30,-60,0.5,10,20,30", "--deg", "--json")
    assert code == 0
    q = json.loads(out)["q"]
    assert json.loads(out)["q_units"] == ["deg", "deg", "m", "deg", "deg", "deg"]
    np.testing.assert_allclose(q, [30, -60, 0.5, 10, 20, 30], atol=1e-12)
    code, out, _ = run(capsys, "fk", "stanford", "--q", "30,-60,0.5,10,20,30", "--deg")
    assert out.splitlines()[0] == ("stanford: q = [30 deg, -60 deg, 0.5 m, 10 deg, 20 deg, 30 deg]")
    code, out, _ = run(capsys, "fk", "planar_rpr", "--q", "0.5, 0.4, -0.5", "--json")
    assert code == 0
    result = json.loads(out)
    assert result["q_units"] == ["rad", "m", "rad"]
    # Lecture: x_e = d c1 + l3 c13, y_e = d s1 + l3 s13 with l3 = 0.2.
    np.testing.assert_allclose(
        result["tool"]["position"],
        [0.4 * math.cos(0.5) + 0.2, 0.4 * math.sin(0.5), 0.0],
        atol=1e-15,
    )
    assert result["tool"]["rpy_unit"] == "rad"


def test_fk_model_file_path(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    from kinsim.model.catalog import models_root

    path = tmp_path / "copy.toml"
    path.write_text((models_root() / "puma560" / "puma560.toml").read_text())
    code, out, _ = run(capsys, "fk", str(path), "--q", "0,30,-90,0,45,0", "--deg", "--json")
    assert code == 0
    np.testing.assert_allclose(
        json.loads(out)["tool"]["matrix"], puma_hand(ASSIGNMENT_Q_DEG), atol=1e-14
    )


def test_fk_negative_first_value(capsys: pytest.CaptureFixture[str]) -> None:
    """``--q -10,...`` works like ``--q=-10,...`` (argparse alone would refuse it)."""
    q_deg = [-10.0, -20.0, 30.0, -40.0, 50.0, -60.0]
    text = ",".join(f"{v:g}" for v in q_deg)
    code, out, err = run(capsys, "fk", "puma560", "--q", text, "--deg", "--json")
    assert (code, err) == (0, "")
    np.testing.assert_allclose(json.loads(out)["tool"]["matrix"], puma_hand(q_deg), atol=1e-14)
    code, out_eq, _ = run(capsys, "fk", "puma560", f"--q={text}", "--deg", "--json")
    assert out_eq == out
    code, out, _ = run(capsys, "fk", "planar_3r", "--q", "-.5,0,0")
    assert code == 0
    assert out.startswith("planar_3r: q = [-0.5 rad, 0 rad, 0 rad]")


def test_fk_text_prints_no_negative_zero(capsys: pytest.CaptureFixture[str]) -> None:
    # The assignment pose has exact zeros that come out as -0.0 or -1e-17.
    code, out, _ = run(capsys, "fk", "puma560", "--q", "0,30,-90,0,45,0", "--deg")
    assert code == 0
    assert not re.search(r"-0\.0+(?!\d*[1-9])", out), out


def test_fk_into_a_closed_pipe_is_quiet() -> None:
    """A reader that goes away (``| head``) gives no traceback."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "kinsim", "fk", "puma560", "--q", "0,0,0,0,0,0", "--all-frames"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert proc.stdout is not None
    assert proc.stderr is not None
    proc.stdout.close()  # before the child has written anything
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) == 141
    assert err == ""


# ---------------------------------------------------------------------------------------
# Mistakes: one line on stderr, exit 2


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["fk", "puma560", "--q", "0,30"], "--q: expected 6 comma-separated numbers, got 2"),
        (
            ["fk", "puma560", "--q", "0,a,0,0,0,0"],
            "--q: expected comma-separated numbers, got '0,a,0,0,0,0'",
        ),
        (
            ["fk", "puma560", "--q", "0,nan,0,0,0,0"],
            "--q: expected finite numbers, got '0,nan,0,0,0,0'",
        ),
        (
            ["fk", "nosuchbot", "--q", "0"],
            "nosuchbot: no such robot; expected a built-in name (panda, planar_3r, planar_rpr, "
            "puma560, stanford, ur5e) or the path of a model .toml file; looked for "
            f"nosuchbot/nosuchbot.toml in {ROOT / 'models'} (built-in); $KINSIM_MODELS is not set",
        ),
        (
            ["fk", str(BAD / "unknown_joint_type.toml"), "--q", "0,0.5,0,0"],
            f"{BAD / 'unknown_joint_type.toml'}: joints[2].type: expected one of 'R', 'P', got 'S'",
        ),
        (["fk", str(BAD / "missing.toml"), "--q", "0"], f"{BAD / 'missing.toml'}: file not found"),
    ],
)
def test_fk_mistakes_exit_2_with_one_line(
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
    argv: list[str],
    message: str,
) -> None:
    # Run from the checkout (its ./models are the built-in ones) with no $KINSIM_MODELS,
    # so that an unknown name's message lists one folder searched.
    monkeypatch.chdir(ROOT)
    monkeypatch.delenv("KINSIM_MODELS", raising=False)
    code, out, err = run(capsys, *argv)
    assert code == 2
    assert out == ""
    assert err == f"kinsim: error: {message}\n"


def test_console_script_runs_the_assignment() -> None:
    """The installed entry point, in a fresh process, exits 0 and prints the pose."""
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "kinsim",
            "fk",
            "puma560",
            "--q",
            "0,30,-90,0,45,0",
            "--deg",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    np.testing.assert_allclose(
        json.loads(proc.stdout)["tool"]["matrix"], puma_hand(ASSIGNMENT_Q_DEG), atol=1e-14
    )
