"""Tunes, Monte Carlo studies and models from Python: the command line's
files and documents byte for byte; a Monte Carlo study split over an
executor (a thread pool, a Dask cluster) merged into the single-process
bytes; bad input raising with the command's message."""

from __future__ import annotations

import concurrent.futures
import json
from pathlib import Path

import numpy as np
import pytest

import esosmc
from conftest import cli, cli_error

TUNE = "scenarios/study/case2_tune.toml"
UNCERTAIN = "scenarios/study/case2_uncertain.toml"
SAMPLES, SEED = 7, 3


def run_ok(args) -> bytes:
    out = cli(args)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def mc_files(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("mc") / "study"
    run_ok(["montecarlo", UNCERTAIN, "--samples", str(SAMPLES), "--seed", str(SEED), "--out", str(out)])
    return out


@pytest.fixture(scope="module")
def mc_local() -> esosmc.MonteCarloResult:
    return esosmc.montecarlo(UNCERTAIN, samples=SAMPLES, seed=SEED)


def test_montecarlo_equals_the_cli_files(mc_files: Path, mc_local: esosmc.MonteCarloResult) -> None:
    assert mc_local.samples_csv.encode() == (mc_files / "samples.csv").read_bytes()
    assert (mc_local.to_json() + "\n").encode() == (mc_files / "summary.json").read_bytes()
    assert len(mc_local.rows) == SAMPLES * len(mc_local.controllers)
    assert mc_local.percentiles == [5.0, 50.0, 95.0, 99.0]


@pytest.mark.parametrize("shards", [1, 2, 3, 7, 10])
def test_montecarlo_on_a_thread_pool_equals_the_local_run(
    mc_local: esosmc.MonteCarloResult, shards: int
) -> None:
    with concurrent.futures.ThreadPoolExecutor(max_workers=2) as ex:
        got = esosmc.montecarlo(UNCERTAIN, samples=SAMPLES, seed=SEED, executor=ex, shards=shards)
    assert got.samples_csv == mc_local.samples_csv
    assert got.to_json() == mc_local.to_json()


def test_montecarlo_shards_are_the_cli_shards(tmp_path: Path) -> None:
    text = esosmc.Scenario.load(UNCERTAIN).to_toml()
    for i in range(3):
        out = tmp_path / f"part{i}"
        run_ok(["montecarlo", UNCERTAIN, "--samples", str(SAMPLES), "--seed", str(SEED),
                "--shard", f"{i}/3", "--out", str(out)])
        got = esosmc._native.montecarlo_shard(text, UNCERTAIN, SAMPLES, SEED, False, i, 3)
        assert got.encode() == (out / "samples.csv").read_bytes()


def test_montecarlo_full_and_to_pandas(tmp_path: Path) -> None:
    out = tmp_path / "full"
    run_ok(["montecarlo", UNCERTAIN, "--samples", "3", "--full", "--out", str(out)])
    got = esosmc.montecarlo(esosmc.Scenario.load(UNCERTAIN), samples=3, full=True)
    assert got.samples_csv.encode() == (out / "samples.csv").read_bytes()
    pd = pytest.importorskip("pandas")
    df = got.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 3 * len(got.controllers)


def test_montecarlo_bad_input_raises_before_any_work_with_the_cli_message() -> None:
    class NoWork(concurrent.futures.Executor):
        def submit(self, *a, **k):  # type: ignore[override]
            raise AssertionError("work was sent")

    for path, samples in [(UNCERTAIN, 0), (TUNE, 2)]:
        code, message = cli_error(["montecarlo", path, "--samples", str(samples)])
        assert code == 2
        with pytest.raises(esosmc.InputError) as e:
            esosmc.montecarlo(path, samples=samples, executor=NoWork())
        assert str(e.value) == message


def test_montecarlo_dask_cluster_equals_the_local_run(mc_local: esosmc.MonteCarloResult) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        got = esosmc.montecarlo(UNCERTAIN, samples=SAMPLES, seed=SEED, executor=client.get_executor(), shards=3)
        assert len(client.scheduler_info()["workers"]) == 2
    assert got.samples_csv == mc_local.samples_csv
    assert got.to_json() == mc_local.to_json()


@pytest.mark.parametrize("extra", [[], ["--rule", "bandwidth", "--omega-c", "4", "--ratio", "3"]])
def test_tune_equals_the_cli_document(tmp_path: Path, extra) -> None:
    out = tmp_path / "tune"
    run_ok(["tune", TUNE, "--budget", "6", "--seed", "2", *extra, "--out", str(out)])
    kw = {"omega_c": 4.0, "ratio": 3.0} if extra else {}
    got = esosmc.tune(TUNE, budget=6, seed=2, **kw)
    assert (got.to_json() + "\n").encode() == (out / "tune.json").read_bytes()
    assert got.document["budget"] == 6 and got.document["seed"] == 2
    first = got.controllers[0]
    assert got.best[first["controller"]] == dict(zip(first["keys"], first["best"]))
    assert got.history(0).shape == (len(first["history"]), 2)


def test_tune_to_pandas_is_gains_csv(tmp_path: Path) -> None:
    pd = pytest.importorskip("pandas")
    out = tmp_path / "tune"
    run_ok(["tune", TUNE, "--budget", "4", "--out", str(out)])
    want = pd.read_csv(out / "gains.csv")
    got = esosmc.tune(esosmc.Scenario.load(TUNE), budget=4).to_pandas()
    pd.testing.assert_frame_equal(got, want)


def test_tune_bad_input_raises_with_the_cli_message() -> None:
    code, message = cli_error(["tune", UNCERTAIN.replace("uncertain", "four_controllers")])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.tune(UNCERTAIN.replace("uncertain", "four_controllers"))
    assert str(e.value) == message
    code, message = cli_error(["tune", TUNE, "--rule", "bandwidth", "--omega-c=0"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.tune(TUNE, omega_c=0.0)
    assert str(e.value) == message


STATES = [
    ("robots/panda.urdf", {"q": [0.1, -0.3, 0.2, -1.5, 0.0, 1.2, 0.4, 0.01, 0.02], "dq": [0.5] * 9, "tau": [1.0] * 9}),
    ("robots/double_pendulum.urdf", {"q": [0.3, -0.2]}),
    ("scenarios/hardware/arm.toml", {"q": [0.2, 0.4], "dq": [0.1, -0.3], "tau": [1.0, 0.5]}),
    ("scenarios/paper/case2.toml", {"q": [0.5], "dq": [1.0], "tau": [2.0]}),
]


@pytest.mark.parametrize("path,state", STATES)
def test_model_equals_the_cli_document(path: str, state) -> None:
    if not Path(path).exists():
        pytest.skip(f"{path} is not in this checkout")
    args = ["model", path, "--json"]
    for k, v in state.items():
        args.append(f"--{k}=" + ",".join(repr(x) for x in v))
    want = run_ok(args)
    got = esosmc.model(path, **state)
    assert (got.to_json() + "\n").encode() == want
    doc = json.loads(want)
    assert got.names == doc.get("joints", doc.get("channels"))
    np.testing.assert_array_equal(got.acceleration, doc["acceleration"])
    if "mass_matrix" in doc:
        assert got.mass_matrix is not None and got.mass_matrix.shape == (len(got.names),) * 2
    if path.endswith(".toml"):
        again = esosmc.model(esosmc.Scenario.load(path), **{k: np.asarray(v) for k, v in state.items()})
        assert again.to_json() == got.to_json()


def test_model_bad_state_raises_with_the_cli_message() -> None:
    code, message = cli_error(["model", "robots/double_pendulum.urdf", "--q", "1,2,3"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.model("robots/double_pendulum.urdf", q=[1, 2, 3])
    assert str(e.value) == message
    code, message = cli_error(["model", "robots/no_such.urdf"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.model("robots/no_such.urdf")
    assert str(e.value) == message


def test_an_infeasible_tune_is_a_run_error_with_the_cli_message(tmp_path: Path) -> None:
    text = Path(TUNE).read_text().replace("max_abs_control = 30.0", "max_abs_control = 1e-6")
    path = tmp_path / "infeasible.toml"
    path.write_text(text)
    code, message = cli_error(["tune", str(path), "--budget", "3"])
    assert code == 1
    with pytest.raises(esosmc.RunError) as e:
        esosmc.tune(str(path), budget=3)
    assert str(e.value) == message
