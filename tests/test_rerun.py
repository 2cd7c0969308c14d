"""Rerun recordings (viz.rerun_log): written without a viewer, read back with rerun's own reader
(rerun.chunk.RrdReader), checked for entity paths, timelines and lengths; bad paths and failures
leave no file."""

from __future__ import annotations

import ast
import csv
from pathlib import Path

import numpy as np
import pytest

rr = pytest.importorskip("rerun")
from rerun.chunk import RrdReader  # noqa: E402

from hps_mujoco.params import ParameterError, StrutParams  # noqa: E402
from hps_mujoco.roads import BumpRoad  # noqa: E402
from hps_mujoco.rollout import RolloutSettings, simulate_batch  # noqa: E402
from viz import rerun_log as rl  # noqa: E402

SETTINGS = RolloutSettings(duration=1.5, settle=0.5, dt=2e-3, integrator="euler")
SERIES = ["sprung_position", "unsprung_position", "sma", "dtl", "srs", "strut_force/total", "strut_force/gas",
          "strut_force/damping", "strut_force/end_stop", "gas_pressure", "valve_open"]


@pytest.fixture(scope="module")
def result():
    struts = [StrutParams(), StrutParams(orifice_diameter=0.010)]
    return simulate_batch(struts, BumpRoad(start_time=0.5), settings=SETTINGS, traces=True)


@pytest.fixture(scope="module")
def sim_rrd(tmp_path_factory, result):
    path = tmp_path_factory.mktemp("rrd") / "sim.rrd"
    rl.record_simulation(path, result, labels=["base", "d0 10mm"])
    return path


def test_simulation_recording_has_every_series_for_both_candidates(sim_rrd, result):
    T = len(result.traces.time)
    s = rl.read_rrd_summary(sim_rrd)
    assert s["application_id"] == "hps-mujoco"
    ents = s["entities"]
    assert ents["/sim/road"]["timelines"] == {"sim_time": T}
    for lab in ("base", "d0_10mm"):  # labels become entity-path safe
        for suffix in SERIES:
            e = ents[f"/sim/{lab}/{suffix}"]
            assert e["timelines"] == {"sim_time": T}, suffix
            assert "Scalars:scalars" in e["components"]
            lo, hi = e["range"]["sim_time"]
            assert lo == 0.0 and hi == pytest.approx(result.traces.time[-1], abs=1e-9)
    # only sim_time (no log_time/log_tick from stateful logging)
    assert set(s["timelines"]) == {"sim_time"}


def test_simulation_recording_has_moving_boxes_and_a_blueprint(sim_rrd, result):
    T = len(result.traces.time)
    step = round(1 / (50.0 * SETTINGS.dt))  # 3-D part at 50 Hz
    n3d = len(range(0, T, step))
    s = rl.read_rrd_summary(sim_rrd)
    for lab in ("base", "d0_10mm"):
        assert "Transform3D:translation" in s["entities"][f"/world/{lab}"]["components"]
        for part in ("plate", "wheel", "body"):
            e = s["entities"][f"/world/{lab}/{part}"]
            assert {"Boxes3D:half_sizes", "Transform3D:translation"} <= set(e["components"])
            assert e["timelines"] == {"sim_time": n3d}
    assert s["blueprint"] and s["blueprint_chunks"] > 0


def test_box_heights_follow_the_traces(sim_rrd, result):
    step = round(1 / (50.0 * SETTINGS.dt))
    chunks = [c for c in RrdReader(sim_rrd).stream() if c.entity_path == "/world/d0_10mm/body" and not c.is_static]
    assert len(chunks) == 1
    rb = chunks[0].to_record_batch()
    z = np.array([v[0][2] for v in rb.column("Transform3D:translation").to_pylist()])
    expect = rl.BODY_CENTRE_Z + result.traces.sprung_position[::step, 1]
    np.testing.assert_allclose(z, expect, atol=1e-6)  # float32 in the file


def test_decimation_and_candidate_limit(tmp_path, result):
    path = tmp_path / "dec.rrd"
    rl.record_simulation(path, result, decimate=4, max_candidates=1, rate_3d_hz=None)
    s = rl.read_rrd_summary(path)
    T = len(result.traces.time)
    assert s["entities"]["/sim/c0/sma"]["timelines"] == {"sim_time": len(range(0, T, 4))}
    assert not any(p.startswith("/sim/c1") for p in s["entities"])
    assert not any(p.startswith("/world/") for p in s["entities"])


def _write_csv(path: Path, header: list[str], rows: list[list]) -> None:
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)


def test_archive_has_one_entry_per_generation(tmp_path):
    # synthetic study outputs: generation 2 has an empty front
    _write_csv(tmp_path / "archive.csv", ["generation", "d0_mm", "dv1_mm", "h0_mm", "rms_sma", "rms_dtl"],
               [[1, 12, 8, 80, 0.9, 9000], [1, 11, 7, 70, 1.0, 8000], [3, 10, 6, 60, 0.8, 8500]])
    _write_csv(tmp_path / "log.csv", ["generation", "evaluations", "hypervolume", "archive_size", "feasible_fraction"],
               [[1, 6, 0.2, 2, 1.0], [2, 12, 0.2, 0, 0.5], [3, 18, 0.3, 1, 1.0]])
    path = tmp_path / "arc.rrd"
    rl.save_recording(path, lambda rec: rl.log_archive(rec, tmp_path, reference=(1.0, 10000.0)),
                      blueprint=rl.default_blueprint([], has_optimisation=True))
    s = rl.read_rrd_summary(path)
    for p in ("archive/front", "hypervolume", "archive_size", "feasible_fraction", "evaluations",
              "front/min_rms_sma", "front/min_rms_dtl"):
        e = s["entities"][f"/optimise/{p}"]
        assert e["timelines"] == {"generation": 3}, p
        assert e["range"]["generation"] == (1, 3)
    # the points per generation are the archive rows, normalised by the reference
    chunk = next(c for c in RrdReader(path).stream() if c.entity_path == "/optimise/archive/front" and not c.is_static)
    pos = chunk.to_record_batch().column("Points2D:positions").to_pylist()
    assert [len(p) for p in pos] == [2, 0, 1]
    np.testing.assert_allclose(pos[0], [[0.9, 0.9], [1.0, 0.8]], rtol=1e-6)


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    from optimise.problem import StudySettings
    from optimise.study import StudyConfig, run_study

    cfg = StudyConfig(algorithm="nsga2", pop=6, gens=2, seed=1,
                      search=StudySettings(duration=2, settle=0.5, dt=2e-3, integrator="euler"),
                      final=StudySettings(duration=2, settle=0.5, dt=2e-3, integrator="euler"))
    out = tmp_path_factory.mktemp("study") / "study"
    run_study(cfg, out, workers=1)
    return out


def test_study_recording(tmp_path, study_dir):
    path = rl.record_optimisation(tmp_path / "study.rrd", study_dir)
    s = rl.read_rrd_summary(path)
    assert s["entities"]["/optimise/hypervolume"]["timelines"] == {"generation": 2}
    assert s["entities"]["/optimise/archive/front"]["timelines"] == {"generation": 2}
    T = round(2 / 2e-3)
    labels, _ = rl.selected_designs(study_dir)
    assert labels[0] == "initial" and len(labels) >= 1
    for lab in labels:
        assert s["entities"][f"/sim/{lab}/sma"]["timelines"] == {"sim_time": T}
        assert f"/world/{lab}/body" in s["entities"]
    assert s["blueprint"]


def test_reproduction_recording(tmp_path, result, study_dir):
    data = {"results": {"class_c": result, "bump": result, "names": ["initial", "imopso"]},
            "studies": {"nsga2": {"dir": str(study_dir)}},
            "designs_mm": {"initial": [12.0, 8.0, 80.0], "imopso": [10.0, 8.0, 80.0]}}
    path = rl.record_reproduction(tmp_path / "rep.rrd", data)
    s = rl.read_rrd_summary(path)
    T = len(result.traces.time)
    for run in ("class_c", "bump"):
        assert s["entities"][f"/sim/{run}/road"]["timelines"] == {"sim_time": T}
        for lab in ("initial", "imopso"):
            assert s["entities"][f"/sim/{run}/{lab}/strut_force/gas"]["timelines"] == {"sim_time": T}
            assert f"/world/{run}/{lab}/wheel" in s["entities"]
    assert s["entities"]["/optimise/nsga2/archive/front"]["timelines"] == {"generation": 2}
    assert s["blueprint"]
    with pytest.raises(ParameterError):
        rl.record_reproduction(tmp_path / "bad.rrd", {})
    assert not (tmp_path / "bad.rrd").exists()


def test_blueprint_builds_for_every_combination():
    import rerun.blueprint as rrb

    for labels, opt in ((["c0", "c1"], False), (["c0"], True), ([], True), ([], False)):
        assert isinstance(rl.default_blueprint(labels, opt), rrb.Blueprint)
    bp = rl.blueprint_for([("sim/a", "world/a", ["x"], "A"), ("sim/b", "world/b", ["x"], "B")],
                          [("optimise/nsga2", "N")], simulation_first=True)
    assert isinstance(bp, rrb.Blueprint)


@pytest.mark.parametrize("bad", ["out.npz", "missing_dir/out.rrd", "."])
def test_bad_path_is_a_parameter_error(tmp_path, result, bad, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "adir.rrd").mkdir()
    for p in (bad, "adir.rrd"):
        with pytest.raises(ParameterError):
            rl.record_simulation(p, result)
    assert list(tmp_path.iterdir()) == [tmp_path / "adir.rrd"]


def test_result_without_traces_is_a_parameter_error(tmp_path):
    res = simulate_batch([StrutParams()], BumpRoad(start_time=0.5), settings=SETTINGS)
    with pytest.raises(ParameterError, match="traces"):
        rl.record_simulation(tmp_path / "x.rrd", res)
    assert not any(tmp_path.iterdir())


def test_failure_while_logging_leaves_no_file(tmp_path, result):
    path = tmp_path / "fail.rrd"

    def build(rec):
        rl.log_traces(rec, result.traces)
        raise RuntimeError("boom")

    with pytest.raises(RuntimeError, match="boom"):
        rl.save_recording(path, build)
    assert not any(tmp_path.iterdir())  # neither fail.rrd nor a temporary file
    # an existing recording is left as it was
    path.write_bytes(b"old")
    with pytest.raises(RuntimeError):
        rl.save_recording(path, build)
    assert path.read_bytes() == b"old" and list(tmp_path.iterdir()) == [path]


def test_labels_are_checked(result):
    with pytest.raises(ParameterError):
        rl.entity_labels(["only one"], 2)
    assert rl.entity_labels(["a/b", "a/b", ""], 3) == ["a_b", "a_b_2", "c2"]


def test_core_never_imports_rerun():
    core = Path(__file__).resolve().parents[1] / "hps_mujoco"
    for f in core.glob("*.py"):
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            names = [a.name for a in node.names] if isinstance(node, ast.Import) else \
                [node.module or ""] if isinstance(node, ast.ImportFrom) else []
            assert not any(n == "rerun" or n.startswith("rerun.") for n in names), f.name
