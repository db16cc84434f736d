"""kinsim sweep: the variants a file describes, their rows, resuming, Ray, the outputs."""

from __future__ import annotations

import json
import math
import os
import warnings
from pathlib import Path

import numpy as np
import pytest
from circle_scenario import puma_circle

from kinsim.cli import main
from kinsim.errors import UsageError
from kinsim.ik.robot import load_mechanism, shared_mechanisms
from kinsim.jobs import sweep as sweep_mod
from kinsim.jobs.sweep import JOURNAL, read_journal, run_sweep
from kinsim.jobs.sweep_file import load_sweep, variant
from kinsim.physics.harness import Simulation
from kinsim.scenario.stream import stream_run

ROOT = Path(__file__).resolve().parents[2]
BASE = puma_circle(0.4, 0.05, tables="[tolerances]\nsettle = 0.1\n")


def write_sweep(folder: Path, body: str, base: str = BASE) -> Path:
    (folder / "base.toml").write_text(base)
    path = folder / "s.toml"
    path.write_text('scenario = "base.toml"\nangle_unit = "deg"\nlength_unit = "mm"\n' + body)
    return path


GRID = """mode = "grid"
[[parameters]]
field = "path.radius"
values = [0.03, 0.06]
[[parameters]]
field = "dh.joints[2].a"
range = [-1.0, 1.0]
steps = 3
"""


def test_grid_is_every_combination_in_order(tmp_path: Path) -> None:
    sw = load_sweep(write_sweep(tmp_path, GRID))
    got = [(v["path.radius"], v["dh.joints[2].a"]) for v in sw.variants()]
    assert got == [(r, a) for r in (0.03, 0.06) for a in (-1e-3, 0.0, 1e-3)]


def test_random_samples_are_seeded(tmp_path: Path) -> None:
    body = """mode = "random"
samples = 50
seed = {seed}
[[parameters]]
field = "path.radius"
range = [0.03, 0.06]
[[parameters]]
field = "sim.integrator"
values = ["implicitfast", "Euler"]
"""
    a = load_sweep(write_sweep(tmp_path, body.format(seed=4))).variants()
    b = load_sweep(write_sweep(tmp_path, body.format(seed=4))).variants()
    c = load_sweep(write_sweep(tmp_path, body.format(seed=5))).variants()
    assert a == b != c
    radii = np.array([v["path.radius"] for v in a])
    assert radii.min() >= 0.03
    assert radii.max() <= 0.06
    assert len(set(radii)) == 50
    assert {v["sim.integrator"] for v in a} == {"implicitfast", "Euler"}


def test_dh_offset_perturbs_the_simulated_robot_only(tmp_path: Path) -> None:
    sw = load_sweep(write_sweep(tmp_path, GRID))
    sc = variant(sw, {"path.radius": 0.03, "dh.joints[2].a": 1e-3})
    nominal = sc.mechanism.table.rows[2].a  # type: ignore[attr-defined]
    assert sc.simulated.table.rows[2].a == pytest.approx(nominal + 1e-3, abs=1e-15)  # type: ignore[attr-defined]
    assert sc.mechanism.table.rows[2].a == nominal  # type: ignore[attr-defined]
    assert sc.motion.radius == 0.03


@pytest.mark.slow
def test_rows_are_the_variants_run_on_their_own_and_the_drift_is_the_offset(
    tmp_path: Path,
) -> None:
    sw = load_sweep(write_sweep(tmp_path, GRID))
    run = run_sweep(sw, tmp_path / "out", jobs=2)
    assert [r["variant"] for r in run.rows] == list(range(6))
    for r, values in zip(run.rows, sw.variants(), strict=True):
        sc = variant(sw, values)
        alone = stream_run(sc, Simulation(sc.simulated, sc.sim, sc.obstacles))
        for key in ("max_consistency", "max_tracking", "rms_tracking", "max_task"):
            assert r[key] == getattr(alone, key), key
        assert r["verdict"] == alone.verdict
        # MuJoCo simulates the perturbed table exactly. A longer a2 translates everything
        # after frame 3 by the offset, so the commanded tool misses its target by exactly
        # |offset|; the servo lag (tracking) adds or takes at most its own size, IK's
        # residual (verified to 1e-9 m) the rest.
        assert r["max_consistency"] <= 1e-12
        offset, lag = abs(values["dh.joints[2].a"]), r["max_tracking"] + 1e-9
        assert offset - lag <= r["max_task"] <= offset + lag


GAINS = """mode = "grid"
[[parameters]]
field = "sim.bandwidth"
values = [70.0, 125.66370614359172, 160.0]
[[parameters]]
field = "sim.dampratio"
values = [0.7, 1.3]
[[parameters]]
field = "sim.timestep"
values = [0.001, 0.0005]
"""


@pytest.mark.slow
def test_variants_of_gains_and_timestep_run_as_they_would_alone(tmp_path: Path) -> None:
    # One worker: the variants share one compiled model, a copy for each, and one
    # loaded robot; each row must be what its scenario gives on a model built for it.
    sw = load_sweep(write_sweep(tmp_path, GAINS))
    run = run_sweep(sw, tmp_path / "out", jobs=1)
    assert len(run.rows) == 12
    seen = set()
    for r, values in zip(run.rows, sw.variants(), strict=True):
        sc = variant(sw, values)
        alone = stream_run(sc, Simulation(sc.simulated, sc.sim, sc.obstacles)).record()
        for key in sweep_mod.METRICS:
            if key in alone:
                assert r[key] == alone[key] or (r[key] != r[key] and alone[key] != alone[key]), key
        seen.add(r["max_tracking"])
    assert len(seen) == 12  # the gains change the runs


def test_shared_mechanisms_load_each_model_file_once(tmp_path: Path) -> None:
    folder = tmp_path / "arm"
    folder.mkdir()
    text = (ROOT / "models" / "puma560" / "puma560.toml").read_text()
    (folder / "arm.toml").write_text(text)
    assert load_mechanism("puma560") is not load_mechanism("puma560")
    with shared_mechanisms():
        a = load_mechanism("puma560")
        assert load_mechanism("puma560") is a
        b = load_mechanism(folder / "arm.toml")
        assert load_mechanism(folder) is b
        (folder / "arm.toml").write_text(text.replace('name = "puma560"', 'name = "arm2"'))
        c = load_mechanism(folder / "arm.toml")
        assert c is not b
        assert c.name == "arm2"
    assert load_mechanism("puma560") is not a


def test_resume_runs_each_variant_exactly_once(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    sw = load_sweep(write_sweep(tmp_path, GRID))
    out = tmp_path / "out"
    calls: list[int] = []
    real = sweep_mod.run_batch

    def counted(sweep: object, items: list[tuple[int, dict[str, object]]], record: str) -> object:
        calls.extend(i for i, _ in items)
        return real(sweep, items, record)  # type: ignore[arg-type]

    # Run in this process (jobs=1 still uses a pool: patch the pool away) and stop after 2.
    def local(sweep: object, todo: list[object], record: str, workers: int, ray: object) -> object:
        for item in todo:
            yield counted(sweep, [item], record)  # type: ignore[list-item]

    monkeypatch.setattr(sweep_mod, "_batches", local)
    seen = []

    def stop_after_two(done: int, total: int) -> None:
        seen.append(done)
        if done == 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_sweep(sw, out, progress=stop_after_two)
    assert sorted(read_journal(out / JOURNAL, sweep_mod.columns(sw))) == [0, 1]
    # A kill in the middle of a write leaves a torn line: it is dropped, its variant rerun.
    with (out / JOURNAL).open("ab") as fh:
        fh.write(b"2,0.03,0.001,pass,Tr")
    run = run_sweep(sw, out)
    assert (run.ran, run.resumed) == (4, 2)
    assert calls == [0, 1, 2, 3, 4, 5]
    lines = (out / JOURNAL).read_text().splitlines()
    assert [int(x.split(",")[0]) for x in lines[1:]] == [0, 1, 2, 3, 4, 5]
    again = run_sweep(sw, out)
    assert (again.ran, again.resumed) == (0, 6)
    assert [r["max_task"] for r in again.rows] == [r["max_task"] for r in run.rows]


@pytest.mark.slow
def test_another_sweeps_results_are_not_mixed_in(tmp_path: Path) -> None:
    sw = load_sweep(write_sweep(tmp_path, GRID))
    out = tmp_path / "out"
    (out).mkdir()
    (out / JOURNAL).write_text("variant\n")
    with pytest.raises(UsageError, match="--restart"):
        run_sweep(sw, out, jobs=1)
    run = run_sweep(sw, out, jobs=1, restart=True)
    assert run.ran == 6


@pytest.mark.slow
def test_outputs_table_summary_and_recording(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    out = tmp_path / "out"
    code = main(["sweep", str(write_sweep(tmp_path, GRID)), "--out", str(out), "-j", "2", "--json"])
    assert code == 1  # the 1 mm variants fail their 1 mm task tolerance
    table = pq.read_table(out / "variants.parquet").to_pylist()
    assert [r["variant"] for r in table] == list(range(6))
    assert table[0]["path.radius"] == 0.03
    assert table[0]["dh.joints[2].a"] == -1e-3
    summary = json.loads((out / "summary.json").read_text())
    assert summary["variants"] == 6
    worst = summary["figures"]["max_task"]
    assert abs(worst["worst_parameters"]["dh.joints[2].a"]) == pytest.approx(1e-3)
    import rerun.chunk

    entities = {
        c.entity_path.lstrip("/") for c in rerun.chunk.RrdReader(out / "sweep.rrd").stream()
    }
    assert "sweep/figures/max_task" in entities
    assert "sweep/vs/path.radius/max_task" in entities or any(
        e.startswith("sweep/vs/") and e.endswith("/max_task") for e in entities
    )


@pytest.mark.slow
def test_a_sweep_runs_on_a_local_ray_instance(tmp_path: Path) -> None:
    ray = pytest.importorskip("ray")
    sw = load_sweep(write_sweep(tmp_path, GRID))
    local = run_sweep(sw, tmp_path / "local", jobs=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        os.environ.setdefault("RAY_DEDUP_LOGS", "0")
        ray.init(
            num_cpus=2,
            include_dashboard=False,
            log_to_driver=False,
            logging_level="ERROR",
            runtime_env={"env_vars": {"NUMBA_NUM_THREADS": "1", "RUST_LOG": "off"}},
        )
        try:
            on_ray = run_sweep(sw, tmp_path / "ray", ray_address="")
        finally:
            ray.shutdown()
    for a, b in zip(local.rows, on_ray.rows, strict=True):
        a, b = dict(a), dict(b)
        a.pop("wall_time"), b.pop("wall_time")
        assert a == b or all(
            (isinstance(a[k], float) and math.isnan(a[k]) and math.isnan(b[k])) or a[k] == b[k]
            for k in a
        )


def test_a_variant_that_crosses_a_bound_is_refused_before_any_run(tmp_path: Path) -> None:
    path = write_sweep(
        tmp_path,
        'mode = "grid"\n[[parameters]]\nfield = "sim.timestep"\nvalues = [0.001, 1.0]\n',
    )
    from kinsim.errors import SweepError

    with pytest.raises(SweepError) as info:
        load_sweep(path)
    assert "parameters[0].values" in str(info.value)
    assert "sim.timestep = 1.0" in str(info.value)
    assert not (tmp_path / "logs").exists()
