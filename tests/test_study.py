"""Robustness studies: spec validation, point expansion, Dask execution, resume, failures."""

from __future__ import annotations

import argparse
import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest

from trimule_mj.errors import InputError
from trimule_mj.experiments import runner
from trimule_mj.experiments import study as st
from trimule_mj.sim.metrics import METRICS

REPO = Path(__file__).resolve().parents[1]
SMALL = REPO / "studies" / "small.toml"
ROBUSTNESS = REPO / "studies" / "robustness.toml"

BASE = """\
name = "t"
controllers = ["pid", "msmc"]
disturbances = ["dis1"]
seeds = [0]
duration_s = 0.3
"""
UNCERTAIN = """
[uncertainty]
mode = "random"
samples = 2
seed = 3
mass_scale = { parts = ["all"], range = [0.8, 1.2] }
"""
DAMPED = """
[uncertainty]
mode = "grid"
levels = 2
motor_damping = { range = [1e-5, 1e-2], spacing = "log", with_zero = true }
"""
LIMP_PID = """
[gains.pid]   # cannot hold the platform: diverges within 0.3 s
kp = [1e-6, 1e-6, 1e-6]
kd = [1e-6, 1e-6, 1e-6]
ki = [0.0, 0.0, 0.0]
"""


def write_spec(tmp_path: Path, text: str, name: str = "spec.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def comparable(row: dict, columns: list[str]) -> dict:
    """The row without the columns that measure wall time."""
    return {c: row.get(c) for c in columns if c not in st.TIME_COLUMNS}


@pytest.fixture(scope="module")
def cluster():
    """One 2-worker loopback cluster shared by the tests that pass its address."""
    from distributed import LocalCluster

    c = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    yield c
    c.close()


# ----------------------------------------------------------------------------- the spec


@pytest.mark.parametrize(
    ("text", "fragments"),
    [
        (BASE + "colour = 'red'\n", ["unknown key colour", "'red'"]),
        (
            BASE + UNCERTAIN.replace("samples = 2", "sampels = 2"),
            ["unknown key uncertainty.sampels", "2"],
        ),
        (BASE.replace("seeds = [0]", "seeds = { count = -3 }"), ["seeds.count", "-3"]),
        (BASE + UNCERTAIN.replace("samples = 2", "samples = 0"), ["uncertainty.samples", "0"]),
        (BASE.replace("seeds = [0]", "seeds = [0, -1]"), ["seeds", "-1"]),
        (
            BASE.replace('controllers = ["pid", "msmc"]', 'controllers = "pid"'),
            ["controllers", "'pid'", "list"],
        ),
        (BASE.replace("duration_s = 0.3", "duration_s = '0.3'"), ["duration_s", "'0.3'"]),
        (BASE.replace('"msmc"', '"lqr"'), ["controllers", "'lqr'", "unknown name"]),
        (BASE.replace('"dis1"', '"dis9"'), ["disturbances", "'dis9'"]),
        (
            BASE + UNCERTAIN.replace("[0.8, 1.2]", "[-0.5, 1.2]"),
            ["uncertainty.mass_scale.range", "-0.5", "mass"],
        ),
        (
            BASE
            + UNCERTAIN.replace(
                'mass_scale = { parts = ["all"], range = [0.8, 1.2] }',
                'inertia_scale = { parts = ["rod"], range = [0.0, 1.0] }',
            ),
            ["uncertainty.inertia_scale.range", "0.0", "inertia"],
        ),
        (
            BASE + UNCERTAIN.replace('["all"]', '["elbow"]'),
            ["uncertainty.mass_scale.parts", "'elbow'"],
        ),
        (
            BASE
            + UNCERTAIN.replace(
                'mass_scale = { parts = ["all"], range = [0.8, 1.2] }',
                'com_offset_m = { parts = ["platform"], range = [0.0, 0.01] }',
            ),
            ["uncertainty.com_offset_m.parts", "'platform'"],
        ),
        (BASE + UNCERTAIN.replace("[0.8, 1.2]", "[1.2, 0.8]"), ["mass_scale.range", "1.2"]),
        (
            BASE + UNCERTAIN.replace('mode = "random"', 'mode = "sobol"'),
            ["uncertainty.mode", "'sobol'"],
        ),
        (BASE + UNCERTAIN.replace("seed = 3", "levels = 3"), ["uncertainty.levels", "3"]),
        (BASE + "[gains.pid]\nkp = [-1.0, 1.0, 1.0]\n", ["gains.pid", "kp", "-1.0", "positive"]),
        (BASE + "[gains.pid]\nkq = [1.0, 1.0, 1.0]\n", ["gains.pid", "kq"]),
        (BASE + "[gains.smc]\nepsilon = [1.0, 1.0, 1.0]\n", ["gains.smc", "not in controllers"]),
        (BASE + "[gains.lqr]\nq = 1.0\n", ["unknown key gains.lqr"]),
        (BASE.replace('name = "t"', 'name = "a b"'), ["name", "'a b'"]),
        (BASE + UNCERTAIN.replace('["all"]', '["all", "osc"]'), ["mass_scale.parts", "all"]),
        (
            BASE + "[uncertainty]\nmode = 'random'\nsamples = 2\nseed = 0\n",
            ["[uncertainty]", "no dimension"],
        ),
        (BASE.replace("duration_s = 0.3", "duration_s = 99.0"), ["duration_s", "99.0"]),
        (
            BASE
            + UNCERTAIN.replace(
                'mass_scale = { parts = ["all"], range = [0.8, 1.2] }',
                "pitch_scale = { range = [0.0, 1.0] }",
            ),
            ["uncertainty.pitch_scale.range = [0.0, 1.0]: a pitch factor lies within 1 +- 10%"],
        ),
        (
            BASE + UNCERTAIN.replace("[0.8, 1.2]", "[0.8, 1e300]"),
            ["uncertainty.mass_scale.range = [0.8, 1e+300]", "lies in (0, 10]"],
        ),
        (
            BASE
            + UNCERTAIN.replace("mass_scale", "inertia_scale").replace("[0.8, 1.2]", "[0.0, 1.2]"),
            ["uncertainty.inertia_scale.range = [0.0, 1.2]", "lies in (0, 10]"],
        ),
        (
            BASE
            + UNCERTAIN.replace(
                'mass_scale = { parts = ["all"], range = [0.8, 1.2] }',
                "pitch_scale = { range = [0.95, 1.2] }",
            ),
            ["uncertainty.pitch_scale.range = [0.95, 1.2]", "within 1 +- 10%"],
        ),
        (
            BASE + DAMPED.replace("[1e-5, 1e-2]", "[-1.0, 1.0]"),
            ["uncertainty.motor_damping.range = [-1.0, 1.0]: a damping cannot be negative"],
        ),
        (
            BASE + DAMPED.replace('"log"', '"cubic"'),
            ["uncertainty.motor_damping.spacing = 'cubic': expected one of ['linear', 'log']"],
        ),
        (
            BASE + DAMPED.replace("true", "1"),
            ["uncertainty.motor_damping.with_zero = 1: expected true or false"],
        ),
        (BASE + UNCERTAIN.replace('mode = "random"\n', ""), ["missing key uncertainty.mode"]),
    ],
)
def test_spec_errors_name_the_key_and_the_value(tmp_path, text, fragments) -> None:
    with pytest.raises(InputError) as info:
        st.load_study(write_spec(tmp_path, text))
    for fragment in fragments:
        assert fragment in str(info.value), (fragment, str(info.value))


def test_missing_file_and_bad_toml(tmp_path) -> None:
    with pytest.raises(InputError, match="not found"):
        st.load_study(tmp_path / "nope.toml")
    with pytest.raises(InputError, match="not valid TOML"):
        st.load_study(write_spec(tmp_path, "name = \n"))


def test_bundled_studies_validate() -> None:
    small = st.load_study("small")
    assert Path(small.source).name == "small.toml"
    assert (len(small.controllers), len(small.disturbances), small.samples) == (2, 1, 3)
    assert small.n_points == 6 and small.duration_s == 0.3
    big = st.load_study(ROBUSTNESS)
    assert big.controllers == ("pid", "smc", "msmc")
    assert set(big.disturbances) == {"dis1", "cut"}
    assert big.samples == 50 and big.n_points == 300
    kinds = {(d.kind, d.low, d.high) for d in big.dimensions}
    assert kinds == {("mass_scale", 0.8, 1.2), ("inertia_scale", 0.8, 1.2)}
    assert len(big.dimensions) == 12  # every part, mass and inertia
    assert big.duration_s == 16.0


def test_seeds_table_and_nominal_study(tmp_path) -> None:
    spec = st.load_study(
        write_spec(tmp_path, BASE.replace("seeds = [0]", "seeds = { count = 3, start = 5 }"))
    )
    assert spec.seeds == (5, 6, 7)
    assert spec.mode == "none" and spec.samples == 1
    points = st.expand_points(spec)
    assert len(points) == 6 and all(p["uncertainty"] == {} for p in points)


# ----------------------------------------------------------------------------- points


def test_points_are_paired_stable_and_inside_their_ranges(tmp_path) -> None:
    spec = st.load_study(SMALL)
    points = st.expand_points(spec)
    assert len(points) == 6
    assert json.loads(json.dumps(points)) == points  # plain JSON data
    assert st.expand_points(st.load_study(SMALL)) == points  # reproducible
    assert len({p["id"] for p in points}) == 6
    for p in points:
        assert p["id"] == st.point_id(p) and len(p["id"]) == 12
        for d in spec.dimensions:
            assert d.low <= p["uncertainty"][d.column] <= d.high
    # Paired: sample i is the same plant for every controller.
    by_sample: dict[int, list[dict]] = {}
    for p in points:
        by_sample.setdefault(p["sample"], []).append(p)
    assert sorted(by_sample) == [0, 1, 2]
    for group in by_sample.values():
        assert {p["controller"] for p in group} == {"pid", "msmc"}
        assert all(p["uncertainty"] == group[0]["uncertainty"] for p in group)
    assert by_sample[0][0]["uncertainty"] != by_sample[1][0]["uncertainty"]
    # More samples keep the earlier plants.
    more = st.load_study(
        write_spec(tmp_path, SMALL.read_text().replace("samples = 3", "samples = 5"))
    )
    ids = {p["id"] for p in st.expand_points(more)}
    assert {p["id"] for p in points} <= ids and len(ids) == 10


def test_grid_mode_takes_every_combination(tmp_path) -> None:
    text = (
        BASE
        + """
[uncertainty]
mode = "grid"
levels = 3
mass_scale = { parts = ["osc", "rod"], range = [0.9, 1.1] }
pitch_scale = { range = [0.999, 1.001] }
"""
    )
    spec = st.load_study(write_spec(tmp_path, text))
    assert spec.samples == 27 and spec.n_points == 54
    plants = st.uncertainty_samples(spec)
    keys = {tuple(sorted(v.items())) for v in plants}
    assert len(keys) == 27
    assert {v["mass_scale.osc"] for v in plants} == {0.9, 1.0, 1.1}
    assert {v["pitch_scale"] for v in plants} == {0.999, 1.0, 1.001}


def test_gain_overrides_reach_their_controller_only(tmp_path) -> None:
    spec = st.load_study(write_spec(tmp_path, BASE + LIMP_PID))
    points = st.expand_points(spec)
    for p in points:
        if p["controller"] == "pid":
            assert p["gains"] == {"kp": [1e-6] * 3, "kd": [1e-6] * 3, "ki": [0.0] * 3}
        else:
            assert p["gains"] == {}


# ----------------------------------------------------------------------------- running


def test_local_cluster_table_equals_the_points_run_here(tmp_path) -> None:
    out = tmp_path / "small"
    table = st.run_study(SMALL, out, workers=2, progress=False)
    assert table == out / "results.parquet"
    rows = st.read_table(table)
    spec = st.load_study(SMALL)
    points = sorted(st.expand_points(spec), key=lambda p: p["id"])
    assert [r["id"] for r in rows] == [p["id"] for p in points]  # one row per point, by id
    columns = list(rows[0])
    for c in (
        "status",
        "error",
        "controller",
        "sample",
        "mass_scale.osc",
        "pitch_scale",
        "rmse_rad_all",
        "max_abs_err_rad.1",
        "wrist_rmse_rad.A",
        "chattering.3",
        "loop_closure_max_m",
        "sim_time_s",
        "wall_time_s",
    ):
        assert c in columns, c
    here = [st.run_point(p) for p in points]
    # The metric columns are the declared metrics (sim.metrics.METRICS) flattened, in order.
    assert [c for c in columns if c in st.METRIC_COLUMNS] == list(st.METRIC_COLUMNS)
    # A 0.3 s run on the ideal drive, written by no recorder, lacks exactly the metrics
    # declared as present only sometimes: the steady ones and the chattering index (their
    # first 0.5 s are skipped: reasons in the undefined column), the screws' ripple and the
    # recording's cost.
    sometimes = {c for m in METRICS if m.when and m.kind != "table" for c in m.columns}
    for local in here:
        assert all(isinstance(local[c], float) for c in st.METRIC_COLUMNS if c in local)
        assert set(st.METRIC_COLUMNS) - set(local) == sometimes
        assert not any(c.startswith("chattering") for c in local)
        assert local["undefined"].startswith("chattering: ")
    for row, local in zip(rows, here, strict=True):
        assert row["status"] == "ok" and row["error"] == ""
        assert comparable(row, columns) == comparable(local, columns)  # bit for bit
    # The CSV holds the same numbers, bit for bit.
    with (out / "results.csv").open() as fh:
        csv_rows = list(csv.DictReader(fh))
    assert [r["id"] for r in csv_rows] == [r["id"] for r in rows]
    for c, r in zip(csv_rows, rows, strict=True):
        assert float(c["rmse_rad_all"]) == r["rmse_rad_all"]
        assert float(c["mass_scale.rod"]) == r["mass_scale.rod"]
    for name in (
        "worst.md",
        "summary.json",
        "study.json",
        "figures/rmse_rad_all.png",
        "figures/max_abs_err_rad.png",
    ):
        assert (out / name).is_file(), name
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["points"], summary["ok"], summary["failed"], summary["ran"]) == (6, 6, 0, 6)


def test_a_diverging_point_is_recorded_as_failed(tmp_path, cluster) -> None:
    spec = write_spec(tmp_path, BASE + UNCERTAIN + LIMP_PID)
    out = tmp_path / "limp"
    rows = st.read_table(
        st.run_study(spec, out, scheduler=cluster.scheduler_address, progress=False)
    )
    assert len(rows) == 4
    for row in rows:
        if row["controller"] == "pid":
            assert row["status"] == "failed"
            assert "SimulationError" in row["error"] and "diverged" in row["error"]
            assert row["id"] in row["error"]  # the run is named after its point
            assert row["rmse_rad_all"] is None
        else:
            assert row["status"] == "ok" and row["error"] == ""
            assert math.isfinite(row["rmse_rad_all"])
    worst = (out / "worst.md").read_text()
    assert "## Failed points" in worst and "diverged" in worst
    # A failed point is a finished point: a re-run runs nothing.
    summary = st.execute_study(spec, out, scheduler=cluster.scheduler_address, progress=False)
    assert (summary.ran, summary.skipped, summary.failed) == (0, 4, 2)


def test_rerun_runs_only_the_missing_points(tmp_path, cluster) -> None:
    spec = write_spec(tmp_path, BASE + UNCERTAIN)
    out = tmp_path / "resume"
    addr = cluster.scheduler_address
    first = st.read_table(st.run_study(spec, out, scheduler=addr, progress=False))
    files = sorted((out / "points").glob("*.json"))
    assert len(files) == 4
    removed = files[:2]  # as if the study had been interrupted before these finished
    kept = {f: f.stat().st_mtime_ns for f in files[2:]}
    for f in removed:
        f.unlink()
    outcome = st.execute_study(spec, out, scheduler=addr, progress=False)
    assert (outcome.ran, outcome.skipped, outcome.points) == (2, 2, 4)
    assert all(f.is_file() for f in removed)
    assert {f: f.stat().st_mtime_ns for f in kept} == kept  # not run again
    second = st.read_table(outcome.table)
    columns = list(first[0])
    assert [comparable(r, columns) for r in second] == [comparable(r, columns) for r in first]

    # Another spec into the same directory is refused before anything runs.
    other = write_spec(
        tmp_path, (BASE + UNCERTAIN).replace("samples = 2", "samples = 3"), "other.toml"
    )
    with pytest.raises(InputError, match="spec hash"):
        st.run_study(other, out, scheduler=addr, progress=False)
    assert len(list((out / "points").glob("*.json"))) == 4
    # ... and so is a directory that is not a study directory.
    stray = tmp_path / "stray"
    stray.mkdir()
    (stray / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="not a study directory"):
        st.run_study(spec, stray, scheduler=addr, progress=False)


def test_command_line_exit_codes(tmp_path, cluster, capsys, monkeypatch) -> None:
    parser = argparse.ArgumentParser()
    st.add_arguments(parser)
    bad = write_spec(tmp_path, BASE.replace('"dis1"', '"dis9"'), "bad.toml")
    assert st.main_study(parser.parse_args([str(bad), "--out", str(tmp_path / "b")])) == 2
    assert "dis9" in capsys.readouterr().err
    assert not (tmp_path / "b").exists()
    good = write_spec(tmp_path, BASE + LIMP_PID, "good.toml")
    args = parser.parse_args(
        [
            str(good),
            "--out",
            str(tmp_path / "g"),
            "--scheduler",
            cluster.scheduler_address,
            "--no-progress",
        ]
    )
    assert st.main_study(args) == 0  # some points failed, but the study ran
    printed = capsys.readouterr().out
    assert "1 failed" in printed and "2 points" in printed
    # A study in which no point succeeded did not answer its question: exit 1, with the count
    # and the first error.
    limp = write_spec(tmp_path, BASE.replace('["pid", "msmc"]', '["pid"]') + LIMP_PID, "l.toml")
    args = parser.parse_args(
        [
            str(limp),
            "--out",
            str(tmp_path / "l"),
            "--scheduler",
            cluster.scheduler_address,
            "--no-progress",
        ]
    )
    assert st.main_study(args) == 1
    err = capsys.readouterr().err
    assert "none of the 1 point succeeded; the first error: " in err and "diverged" in err
    monkeypatch.setattr(runner, "CONNECT_TIMEOUT_S", 1)
    args = parser.parse_args(
        [
            str(good),
            "--out",
            str(tmp_path / "u"),
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--no-progress",
        ]
    )
    assert st.main_study(args) == 1  # nothing listens there
    assert "cannot reach the Dask scheduler at tcp://127.0.0.1:9" in capsys.readouterr().err


def test_cluster_is_loopback_only(cluster) -> None:
    assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
    assert all(w.startswith("tcp://127.0.0.1:") for w in cluster.scheduler_info["workers"])


USER_LAW = '''
import numpy as np


class GravityPD:
    """tau = G_J - diag(M_J) (w^2 e + 2 w e_dot), w = 100 1/s."""

    name = "gravity_pd"
    uses_model = True

    def reset(self) -> None:
        pass

    def __call__(self, obs):
        return obs.G_J - np.diag(obs.M_J) * (1e4 * obs.e + 200.0 * obs.e_dot)
'''


def test_a_study_runs_baselines_a_user_law_and_the_cad_plant(tmp_path: Path) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "gpd.py").write_text(USER_LAW)
    text = BASE.replace('controllers = ["pid", "msmc"]', 'controllers = ["st_smc"]')
    spec_path = write_spec(tmp_path, text + 'law = "laws/gpd.py:GravityPD"\nplant = "cad"\n')
    spec = st.load_study(spec_path)
    assert spec.controllers == ("st_smc", "laws/gpd.py:GravityPD") and spec.plant == "cad"
    rows = st.read_table(st.run_study(spec_path, tmp_path / "out", workers=1, progress=False))
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["error"] for r in rows]
    assert {r["controller"] for r in rows} == set(spec.controllers)
    assert {r["plant"] for r in rows} == {"cad"}
    # The same point run here, on the cad plant, gives the same numbers.
    here = {r["controller"]: r for r in (st.run_point(p) for p in st.expand_points(spec))}
    for r in rows:
        assert r["rmse_rad_all"] == here[r["controller"]]["rmse_rad_all"]
    # A nominal-plant spec keeps the hash it had before plants and user laws existed.
    assert "plant" not in st.load_study(write_spec(tmp_path, BASE, "b.toml")).canonical()


@pytest.mark.parametrize(
    ("extra", "fragments"),
    [
        ('law = "missing.py:X"\n', ["law = 'missing.py:X'", "cannot be loaded", "not found"]),
        ('law = "laws/gpd.py:1x"\n', ["law = 'laws/gpd.py:1x'", "NAME a Python name"]),
        ("law = 3\n", ["law = 3", "FILE.py:NAME"]),
        ('plant = "steel"\n', ["plant = 'steel'", "nominal"]),
    ],
)
def test_bad_law_or_plant_in_a_spec_is_named(
    tmp_path: Path, extra: str, fragments: list[str]
) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "gpd.py").write_text(USER_LAW)
    with pytest.raises(InputError) as info:
        st.load_study(write_spec(tmp_path, BASE + extra))
    for fragment in fragments:
        assert fragment in str(info.value), (fragment, str(info.value))


BOOBY_TRAPPED_LAW = """
from pathlib import Path
Path(__file__).with_name("ran").write_text("the law file ran")
raise RuntimeError("this law does not import")
"""


@pytest.mark.parametrize(
    ("law", "fragments"),
    [
        ("laws/trap.py:Law", ["RuntimeError", "this law does not import"]),
        ("laws/gpd.py:Nope", ["defines no 'Nope'"]),
    ],
)
def test_a_user_law_is_loaded_when_the_study_starts_not_while_parsing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], law: str, fragments: list[str]
) -> None:
    (tmp_path / "laws").mkdir()
    (tmp_path / "laws" / "gpd.py").write_text(USER_LAW)
    (tmp_path / "laws" / "trap.py").write_text(BOOBY_TRAPPED_LAW)
    spec_path = write_spec(tmp_path, BASE + f'law = "{law}"\n')
    spec = st.load_study(spec_path)  # the form and the file only: no user code ran
    assert not (tmp_path / "laws" / "ran").exists()
    assert spec.laws == {law: f"{(tmp_path / law.split(':')[0]).resolve()}:{law.split(':')[1]}"}
    out = tmp_path / "out"
    with pytest.raises(InputError) as info:
        st.run_study(spec_path, out, workers=1, progress=False)
    message = str(info.value)
    assert message.startswith(f"{spec_path}: law = {law!r}: cannot be loaded: "), message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["laws", "spec.toml"]
    # The command line: exit 2, the same one-line message, nothing run or written.
    parser = argparse.ArgumentParser()
    st.add_arguments(parser)
    args = parser.parse_args([str(spec_path), "--out", str(out), "--no-progress"])
    assert st.main_study(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"trimule study: error: {message}") and not out.exists()


def test_the_schema_is_the_documented_format() -> None:
    from trimule_mj.experiments.study import schema

    docs = (REPO / "docs" / "studies.md").read_text()
    tables = [
        schema.STUDY,
        schema.UNCERTAINTY,
        schema.SEEDS_TABLE,
        schema.PART_DIMENSION,
        schema.UNCERTAINTY["motor_damping"].fields,
    ]
    for table in tables:
        assert table is not None
        for key, field in table.items():
            assert f"{key} " in docs or f"{key} =" in docs or f"`{key}`" in docs, key
            assert field.doc, key
    assert set(schema.UNCERTAINTY) - {"mode", "samples", "seed", "levels"} == set(
        st.uncertainty.UNCERTAINTY_KINDS
    )


def test_damping_study_runs_from_its_bundled_spec(tmp_path) -> None:
    from trimule_mj.experiments.damping import damping_ratios
    from trimule_mj.names import LAWS
    from trimule_mj.tomlfile import read_toml

    spec = st.load_study("damping")
    assert set(spec.controllers) == set(LAWS) and len(spec.seeds) >= 8
    (dim,) = spec.dimensions
    axis = dim.axis(spec.levels)
    assert axis[0] == 0.0 and len(axis) - 1 >= 7
    assert axis[1] <= 1e-5 and axis[-1] >= 1e-2
    np.testing.assert_allclose(np.diff(np.log(axis[1:])), np.log(10) / 2, rtol=1e-12)
    # A tiny override of the bundled spec: two laws, one seed, two levels, 0.3 s.
    data = read_toml(st.resolve_spec_path("damping"), "study spec")
    data.update(controllers=["msmc", "ctc"], seeds=[0], duration_s=0.3)
    data["uncertainty"] = {**data["uncertainty"], "levels": 2}
    lines = [f"{k} = {json.dumps(v)}" for k, v in data.items() if k != "uncertainty"]
    u = data["uncertainty"]
    md = u["motor_damping"]
    lines += [
        "[uncertainty]",
        f'mode = "{u["mode"]}"',
        f"levels = {u['levels']}",
        f'motor_damping = {{ range = {md["range"]}, spacing = "{md["spacing"]}", '
        f"with_zero = {str(md['with_zero']).lower()} }}",
    ]
    path = tmp_path / "tiny.toml"
    path.write_text("\n".join(lines) + "\n")
    table = st.run_study(path, tmp_path / "out", workers=2, progress=False)
    rows = st.read_table(table)
    assert len(rows) == 2 * 3 and all(r["status"] == "ok" for r in rows)
    assert sorted({r["motor_damping"] for r in rows}) == [0.0, 1e-5, 1e-2]
    # The damping reaches the plant: the damped run differs from the undamped one, and the
    # run at 0.01 N m s/rad equals a hand-built plant with that damping on the motors.
    here = {(r["controller"], r["motor_damping"]): r["rmse_rad_all"] for r in rows}
    assert here[("ctc", 1e-2)] != here[("ctc", 0.0)]
    from trimule_mj.experiments.study.execution import damped_robot
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    robot = runner.process_robot()
    damped = damped_robot(robot, 1e-2)
    extra = damped.model.dof_damping - robot.model.dof_damping
    s = robot.params.screw_ratio
    np.testing.assert_allclose(extra[robot.actuated_dof[:3]], 1e-2 * s**2, rtol=1e-12)
    assert np.count_nonzero(extra) == 3
    direct = run_closed_loop(
        damped, runner.process_s_path(), RunSpec("ctc", "dis1", 0, duration=0.3)
    )
    assert direct.metrics["rmse_rad_all"] == here[("ctc", 1e-2)]
    ratios = damping_ratios(rows)
    assert ratios["ctc"]["damping"] == [1e-5, 1e-2]
    np.testing.assert_allclose(
        ratios["ctc"]["ratio"][1], here[("ctc", 1e-2)] / here[("ctc", 0.0)], rtol=1e-12
    )


# ----------------------------------------------------------------------------- undefined metrics


def test_a_study_of_short_runs_shows_no_chattering_and_says_why(tmp_path, cluster) -> None:
    """0.3 s runs leave the chattering index undefined (it skips the first 0.5 s): the table's
    cells are empty (null), never 0.0, the undefined column and worst.md say why."""
    from trimule_mj.sim.run_metrics import CHATTERING_UNDEFINED, STEADY_UNDEFINED

    spec = write_spec(tmp_path, BASE + UNCERTAIN)
    out = tmp_path / "short"
    rows = st.read_table(
        st.run_study(spec, out, scheduler=cluster.scheduler_address, progress=False)
    )
    chatter = [f"chattering.{i}" for i in (1, 2, 3)]
    assert len(rows) == 4 and all(r["status"] == "ok" for r in rows)
    for row in rows:
        assert all(row[c] is None for c in chatter), row
        assert row["undefined"] == (
            f"chattering: {CHATTERING_UNDEFINED}; steady metrics: {STEADY_UNDEFINED}"
        )
        assert math.isfinite(row["rmse_rad_all"])  # the defined metrics are there
    with (out / "results.csv").open() as fh:
        cells = list(csv.DictReader(fh))
    assert [c[k] for c in cells for k in chatter] == [""] * 12
    worst = (out / "worst.md").read_text()
    assert "chattering: undefined for 4 of the 4 ok points, so absent from results.csv" in worst
    assert f"says why): {CHATTERING_UNDEFINED}." in worst
    # A point long enough for the index has it, as floats, and nothing undefined.
    long = dict(st.expand_points(st.load_study(spec))[0], duration_s=0.6)
    row = st.run_point(long)
    assert all(isinstance(row[c], float) and row[c] > 0 for c in chatter)
    assert row["undefined"] == ""


def _markdown_tables(text: str) -> list[tuple[list[str], list[list[str]]]]:
    """The tables of a markdown text: (header cells, body rows of cells); "\\|" is a cell's."""
    import re

    tables, block = [], []
    for line in [*text.splitlines(), ""]:
        if line.startswith("|"):
            block.append([c.strip() for c in re.split(r"(?<!\\)\|", line.strip()[1:-1])])
        elif block:
            tables.append((block[0], block[2:]))
            block = []
    return tables


def test_every_column_of_worst_md_holds_its_headers_kind(tmp_path, cluster) -> None:
    """Each column of worst.md holds what its header names: a sample index under "sample",
    a plant name under "plant", a number of the header's unit under a metric, and the same
    value as the point's row of the table."""
    from trimule_mj.experiments.study import worst
    from trimule_mj.names import DISTURBANCES, PLANTS

    spec_path = write_spec(tmp_path, BASE + UNCERTAIN + LIMP_PID)
    out = tmp_path / "worst"
    rows = st.read_table(
        st.run_study(spec_path, out, scheduler=cluster.scheduler_address, progress=False)
    )
    spec = st.load_study(spec_path)
    by_id = {r["id"]: r for r in rows}
    assert {r["status"] for r in rows} == {"ok", "failed"}

    def number(text: str) -> float:
        value = float(text)
        assert math.isfinite(value) and value >= 0, text
        return value

    def count(text: str) -> int:
        assert text.isdigit(), text
        return int(text)

    kinds = {
        "id": lambda v: v in by_id,
        "controller": lambda v: v in spec.controllers,
        "disturbance": lambda v: v in DISTURBANCES,
        "plant": lambda v: v in PLANTS,
        "seed": lambda v: count(v) in spec.seeds,
        "sample": lambda v: count(v) < spec.samples,
        "ok": lambda v: count(v) <= len(rows),
        "failed": lambda v: count(v) <= len(rows),
        "error": lambda v: "Error" in v,
    }
    dims = {worst.dimension_header(d): d for d in spec.dimensions}
    point_keys = {"id", "controller", "disturbance", "seed", "sample", "plant", "error"}
    tables = _markdown_tables((out / "worst.md").read_text())
    headers = [h for h, _ in tables]
    assert ["sample", *dims] in headers  # the plants' table, by sample index
    checked = 0
    for header, body in tables:
        assert body, header
        for cells in body:
            assert len(cells) == len(header), (header, cells)
            for name, cell in zip(header, cells, strict=True):
                if name in kinds:
                    assert kinds[name](cell), (name, cell)
                elif name in dims:
                    d = dims[name]
                    assert d.low <= float(cell) <= d.high, (name, cell)
                else:
                    assert name.endswith("(rad)"), f"worst.md header {name!r} has no kind"
                    if cell != "-":
                        number(cell)
                checked += 1
            if header[0] == "id":  # a point's row: its cells are the table's values
                row = by_id[cells[0]]
                for name, cell in zip(header, cells, strict=True):
                    if name in point_keys and name != "error":
                        assert cell == str(row[name]), (name, cell, row[name])
                if "rmse_rad_all (rad)" in header:
                    value = float(cells[header.index("rmse_rad_all (rad)")])
                    assert value == pytest.approx(row["rmse_rad_all"], rel=1e-4)
            if header[0] == "sample":
                first = next(r for r in rows if r["sample"] == int(cells[0]))
                for name, cell in zip(header[1:], cells[1:], strict=True):
                    assert float(cell) == pytest.approx(first[dims[name].column], rel=1e-5)
    assert checked > 20


def test_the_papers_dis_3_in_a_spec_is_named_as_our_dis2(tmp_path) -> None:
    for spelled in ("dis3", "dis 3", "DIS_3"):
        spec = write_spec(tmp_path, BASE.replace('"dis1"', f'"{spelled}"'))
        with pytest.raises(InputError) as caught:
            st.load_study(spec)
        message = str(caught.value)
        assert f"{spelled!r}" in message and "disturbances" in message
        assert message.endswith('the paper\'s "dis 3" is our dis2')
        assert "\n" not in message


def test_a_study_runs_with_a_settled_start(tmp_path: Path) -> None:
    text = BASE.replace('controllers = ["pid", "msmc"]', 'controllers = ["pid"]')
    spec = st.load_study(write_spec(tmp_path, text + "settle_s = 0.2\n"))
    assert spec.settle_s == 0.2 and spec.canonical()["settle_s"] == 0.2
    (point,) = st.expand_points(spec)
    row = st.run_point(point)
    assert row["status"] == "ok" and row["settle_s"] == 0.2
    # The same run from tm.simulate: the hold is the point's, and it changes the numbers.
    import trimule_mj as tm

    direct = tm.simulate(
        "pid", disturbance=point["disturbance"], seed=point["seed"],
        duration=point["duration_s"], settle=0.2, progress=False,
    )  # fmt: skip
    assert row["rmse_rad_all"] == direct.metrics["rmse_rad_all"]
    rest = st.run_point(st.expand_points(st.load_study(write_spec(tmp_path, text, "b.toml")))[0])
    assert rest["rmse_rad_all"] > 2 * row["rmse_rad_all"]  # PID's start transient, left out
    assert "settle_s" not in st.load_study(write_spec(tmp_path, BASE, "c.toml")).canonical()


@pytest.mark.parametrize("value", ["-0.1", "0.0005", "11.0", '"long"'])
def test_a_bad_settle_in_a_spec_is_named(tmp_path: Path, value: str) -> None:
    with pytest.raises(InputError) as info:
        st.load_study(write_spec(tmp_path, BASE + f"settle_s = {value}\n"))
    assert "settle_s = " in str(info.value) and "expected" in str(info.value)


def test_a_study_runs_on_a_drive_file(tmp_path: Path) -> None:
    from trimule_mj.plant.drive import bundled_drive_path

    text = BASE.replace('controllers = ["pid", "msmc"]', 'controllers = ["pid"]')
    text = text.replace("duration_s = 0.3", "duration_s = 0.05")
    drive = tmp_path / "drives" / "soft.toml"
    drive.parent.mkdir()
    # softer screws: the bundled timestep still resolves their modes (stiffer ones would be
    # refused for it, which test_drive.py tests)
    drive.write_text(bundled_drive_path("servo").read_text().replace("1.5e8", "1.0e8"))
    spec = st.load_study(write_spec(tmp_path, text + 'drive = "drives/soft.toml"\n'))
    assert spec.drive == str(drive.resolve()) and spec.canonical()["drive"] == spec.drive
    (point,) = st.expand_points(spec)
    row = st.run_point(point)
    assert row["status"] == "ok" and row["drive"] == str(drive.resolve())
    import trimule_mj as tm

    direct = tm.simulate("pid", duration=0.05, drive=drive, progress=False)
    assert row["rmse_rad_all"] == direct.metrics["rmse_rad_all"]
    assert "drive" not in st.load_study(write_spec(tmp_path, BASE, "b.toml")).canonical()


def test_a_study_runs_on_an_identified_model_with_friction_feedforward(tmp_path: Path) -> None:
    """``model`` and ``friction_ff`` reach every point's run: the row is the run
    tm.simulate makes with them; they change the study's hash; a bad file is named."""
    import numpy as np

    import trimule_mj as tm
    from trimule_mj.experiments import identify as idm
    from trimule_mj.experiments.identify_outputs import write_identification

    folder = tmp_path / "identified"
    folder.mkdir()
    write_identification(idm.identify(drive="servo", validation=False), folder)
    text = BASE.replace('controllers = ["pid", "msmc"]', 'controllers = ["msmc"]')
    text = text.replace("duration_s = 0.3", "duration_s = 0.2")
    text += 'drive = "servo"\nmodel = "identified/identified.toml"\nfriction_ff = true\n'
    spec = st.load_study(write_spec(tmp_path, text))
    assert spec.model == str((folder / "identified.toml").resolve()) and spec.friction_ff
    (point,) = st.expand_points(spec)
    row = st.run_point(point)
    direct = tm.simulate(
        "msmc", duration=0.2, drive="servo", model=folder, friction_ff=True, progress=False
    )
    plain = tm.simulate("msmc", duration=0.2, drive="servo", progress=False)
    assert row["status"] == "ok" and row["rmse_rad_all"] == direct.metrics["rmse_rad_all"]
    assert not np.isclose(row["rmse_rad_all"], plain.metrics["rmse_rad_all"])
    plain_spec = text.split("model =")[0]
    assert st.load_study(write_spec(tmp_path, plain_spec, "b.toml")).hash() != spec.hash()
    bad = text.replace("identified/identified.toml", "nosuch.toml")
    with pytest.raises(InputError, match="model.*nosuch.toml.*not found"):
        st.load_study(write_spec(tmp_path, bad, "c.toml"))
    lone = text.split("model =")[0] + "friction_ff = true\n"
    with pytest.raises(InputError, match="friction_ff"):
        st.load_study(write_spec(tmp_path, lone, "d.toml"))


@pytest.mark.parametrize(
    ("value", "fragment"),
    [('"stepper"', "expected one of ['ideal', 'servo']"), ('"none.toml"', "drive file not found")],
)
def test_a_bad_drive_in_a_spec_is_named(tmp_path: Path, value: str, fragment: str) -> None:
    with pytest.raises(InputError) as info:
        st.load_study(write_spec(tmp_path, BASE + f"drive = {value}\n"))
    assert f"drive = {value.strip(chr(34))!r}" in str(info.value) and fragment in str(info.value)


def test_a_list_of_drives_is_a_dimension_with_its_gain_set(tmp_path: Path) -> None:
    text = BASE.replace('controllers = ["pid", "msmc"]', 'controllers = ["pid"]')
    text = text.replace("duration_s = 0.3", "duration_s = 0.05")
    spec = st.load_study(
        write_spec(tmp_path, text + 'drive = ["ideal", "servo"]\ngain_set = "servo"\n')
    )
    assert spec.drives == ("ideal", "servo") and spec.n_points == 2 * len(spec.seeds)
    assert spec.canonical()["drive"] == ["ideal", "servo"]
    assert spec.canonical()["gain_set"] == "servo"
    points = st.expand_points(spec)
    assert [p.get("drive", "ideal") for p in points] == ["ideal", "servo"]
    rows = [st.run_point(p) for p in points]
    assert [r["status"] for r in rows] == ["ok", "ok"]
    assert [r["gain_set"] for r in rows] == ["servo", "servo"]
    import trimule_mj as tm
    from trimule_mj.control import bundled_gains
    from trimule_mj.plant.drive import load_drive
    from trimule_mj.sim.closed_loop import RunSpec, run_closed_loop

    # the ideal drive's row ran the servo gains, as the spec asked; the servo row too
    servo_gains = bundled_gains("pid", "servo")
    for row, drive in zip(rows, (None, load_drive("servo")), strict=True):
        spec_ = RunSpec("pid", "dis1", 0, "exact", 0.05, gains=servo_gains, drive=drive)
        direct = run_closed_loop(tm.load_robot(), tm.s_path(), spec_, progress=False)
        assert row["rmse_rad_all"] == direct.metrics["rmse_rad_all"]
    default = st.load_study(write_spec(tmp_path, text + 'drive = ["ideal", "servo"]\n', "d.toml"))
    assert [st.point_gain_set(p) for p in st.expand_points(default)] == ["ideal", "servo"]


@pytest.mark.parametrize("value", ["[]", '["servo", "servo"]', "[1]", '"nope"'])
def test_a_bad_drive_list_is_named(tmp_path: Path, value: str) -> None:
    with pytest.raises(InputError) as info:
        st.load_study(write_spec(tmp_path, BASE + f"drive = {value}\n"))
    assert "drive = " in str(info.value) and "expected" in str(info.value)


def _ablation_row(law: str, drive: str, seed: int, rmse: float, ok: bool = True) -> dict:
    row = {"controller": law, "drive": drive, "seed": seed, "status": "ok" if ok else "failed"}
    if ok:
        row.update({"rmse_rad_all": rmse, "tip_rmse_um": 10 * rmse, "chattering.1": 1.0})
        row.update({"chattering.2": 2.0, "chattering.3": 3.0})
    return row


def test_the_ablation_table_names_what_moves_each_law_most() -> None:
    from trimule_mj.experiments.ablation import ablation_table

    rmse = {
        "ideal": 1.0,
        "/x/ablation/compliant.toml": 2.0,
        "/x/ablation/compliant-friction.toml": 8.0,  # x4: the largest move added alone
        "/x/ablation/compliant-delay.toml": 0.75,  # x0.375: |log| smaller than x4
        "/x/ablation/servo-no-friction.toml": 3.0,  # x0.5 of the servo drive's
        "/x/ablation/servo-no-delay.toml": 24.0,  # x4: the largest move taken away
        "servo": 6.0,
    }
    rows = [
        _ablation_row("smc", d, s, 0.01 * r * (1 + 0.1 * s))
        for d, r in rmse.items()
        for s in (0, 1)
    ]
    # a limit cycle (RMSE above 1 rad) on one drive: it wins the plain answer, not the tracking
    rows += [_ablation_row("smc", "/x/ablation/compliant-rates.toml", s, 5.0) for s in (0, 1)]
    rows.append(_ablation_row("smc", "servo", 2, 0.0, ok=False))
    table = ablation_table(rows[::-1])  # the table's order is its own, not the rows'
    assert table["drives"] == [
        "ideal",
        "compliant",
        "compliant-delay",
        "compliant-friction",
        "compliant-rates",
        "servo-no-delay",
        "servo-no-friction",
        "servo",
    ]
    cell = table["laws"]["smc"]["servo"]
    assert (cell["seeds"], cell["failed"]) == (2, 1)
    assert cell["rmse_rad_all"] == pytest.approx(0.06 * 1.05)
    assert cell["chattering"] == pytest.approx(2.0) and cell["screw_ripple_N"] is None
    added, removed = table["added_tracking"]["smc"], table["removed_tracking"]["smc"]
    assert (added["what"], removed["what"]) == ("friction", "delay")
    assert added["ratio"] == pytest.approx(4.0) and removed["ratio"] == pytest.approx(4.0)
    assert added["servo_over_compliant"] == pytest.approx(3.0)
    assert table["added"]["smc"]["what"] == "rates" and table["removed"]["smc"] == removed
    assert table["limit_cycles"]["smc"] == ["compliant-rates"]


def test_the_report_reads_a_drives_study_from_its_table(tmp_path: Path) -> None:
    from trimule_mj.experiments.ablation import ablation_table, read_drive_study
    from trimule_mj.experiments.report.drive import ablation_section

    assert read_drive_study(tmp_path) is None  # no table
    rows = []
    for law, scale in (("smc", 1.0), ("msmc", 0.5)):
        for d, r in (("ideal", 0.002), ("/a/compliant.toml", 0.004), ("servo", 0.02)):
            for s in (0, 1):
                row = _ablation_row(law, d, s, scale * r)
                row.update({"id": f"{law}{d}{s}", "disturbance": "dis1", "sample": 0})
                rows.append(row)
    cols = ["id", "controller", "disturbance", "seed", "sample", "drive"]
    st.write_table(tmp_path, rows, cols)
    read = read_drive_study(tmp_path)
    assert read is not None and len(read) == len(rows)
    table = ablation_table(read)
    text = "\n".join(ablation_section({"drive_study": {"folder": "F", "table": table}}))
    assert "| smc | compliant | 0.004 |" in text and "| msmc | servo | 0.01 |" in text
    # against the paper's 0.039 / 0.011 rad from the ideal drive's 0.002 / 0.001 rad: closer
    # on the same side; no share of a gap, which would score a move past the paper as progress
    assert f"| servo | 0.02 | {0.039 / 0.02:.3g} times below: closer | 0.01 | " in text
    assert f"| ideal | 0.002 | {0.039 / 0.002:.3g} times below | 0.001 |" in text
    assert "% |" not in text and "|log(ours / paper)|" in text
    assert "No finished drives study" in "\n".join(ablation_section({"drive_study": None}))
