"""Sweeps from Python: the command line's CSV byte for byte, in one process,
in shards on an executor, and on a Dask cluster of two worker processes."""

from __future__ import annotations

import concurrent.futures

import pytest

import esosmc
from conftest import cli, cli_error

PATH = "scenarios/paper/case1.toml"
SPECS = [
    "controller[*].channel[0].k=20:100:4",
    "controller[*].channel[0].observer_bandwidth=5,15,45",
    "simulation.integrator=dopri5",
]
AXES = {
    "controller[*].channel[0].k": "20:100:4",
    "controller[*].channel[0].observer_bandwidth": [5, 15.0, 45],
    "simulation.integrator": ["dopri5"],
}


def cli_csv(specs, full=False) -> bytes:
    args = ["sweep", PATH]
    for s in specs:
        args += ["--set", s]
    if full:
        args.append("--full")
    out = cli(args)
    assert out.returncode == 0, out.stderr
    return out.stdout


@pytest.fixture(scope="module")
def want() -> bytes:
    return cli_csv(SPECS)


def test_sweep_equals_the_cli_csv(want: bytes) -> None:
    assert esosmc.sweep(PATH, SPECS).csv.encode() == want
    assert esosmc.sweep(esosmc.Scenario.load(PATH), AXES).csv.encode() == want


def test_full_sweep_equals_the_cli_csv() -> None:
    specs = ["simulation.integrator=rk4,dopri5"]
    assert esosmc.sweep(PATH, specs, full=True).csv.encode() == cli_csv(specs, full=True)


@pytest.mark.parametrize("shards", [1, 2, 5, 12, 30])
def test_shards_merge_to_the_single_process_bytes(want: bytes, shards: int) -> None:
    with concurrent.futures.ThreadPoolExecutor(max_workers=3) as ex:
        got = esosmc.sweep(PATH, SPECS, executor=ex, shards=shards)
    assert got.csv.encode() == want


def test_shards_are_contiguous_blocks() -> None:
    text = esosmc.Scenario.load(PATH).to_toml()
    points = []
    for i in range(5):
        rows = esosmc.SweepResult(esosmc._native.sweep_shard(text, PATH, SPECS, False, i, 5)).rows
        points.append(sorted({int(r["point"]) for r in rows}))
    # 12 points in 5 shards: floor(i*12/5) .. floor((i+1)*12/5) - 1.
    assert points == [[0, 1], [2, 3], [4, 5, 6], [7, 8], [9, 10, 11]]


def test_a_diverging_point_is_a_row_not_an_error() -> None:
    specs = ["controller[*].channel[0].b0=1,-1", "simulation.integrator=dopri5"]
    got = esosmc.sweep(PATH, specs)
    assert got.csv.encode() == cli_csv(specs)
    statuses = {r["status"] for r in got.rows}
    assert "ok" in statuses and statuses - {"ok"}


def test_bad_spec_raises_before_any_work_with_the_cli_message() -> None:
    code, message = cli_error(["sweep", PATH, "--set", "controller[*].channel[0].k=1:2"])
    assert code == 2

    class NoWork(concurrent.futures.Executor):
        def submit(self, *a, **k):  # type: ignore[override]
            raise AssertionError("work was sent")

    with pytest.raises(esosmc.InputError) as e:
        esosmc.sweep(PATH, ["controller[*].channel[0].k=1:2"], executor=NoWork())
    assert str(e.value) == message


def test_to_pandas() -> None:
    pd = pytest.importorskip("pandas")
    df = esosmc.sweep(PATH, {"controller[*].channel[0].k": [20, 40], "simulation.integrator": ["dopri5"]}).to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert len(df) == 4
    assert set(df["status"]) == {"ok"}


def test_dask_cluster_equals_the_local_run(want: bytes) -> None:
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        got = esosmc.sweep(PATH, SPECS, executor=client.get_executor(), shards=4)
        info = client.scheduler_info()
    assert len(info["workers"]) == 2
    assert got.csv.encode() == want
