"""Scenarios from Python: the metrics equal the command line's JSON byte for
byte, and bad input raises with the command line's message."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import esosmc
from conftest import ROOT, cli, cli_error

SCENARIOS = sorted(
    str(p.relative_to(ROOT)) for p in (ROOT / "scenarios").glob("*/*.toml")
)



def test_there_are_scenarios() -> None:
    assert len(SCENARIOS) >= 8, SCENARIOS


@pytest.mark.parametrize("path", SCENARIOS)
def test_metrics_equal_the_cli_json(path: str) -> None:
    out = cli(["run", path, "--json"])
    assert out.returncode == 0, out.stderr
    got = esosmc.Scenario.load(path).run(metrics_only=True)
    assert (got.to_json() + "\n").encode() == out.stdout
    # tests/golden.rs pins every shipped scenario.
    name = path.removeprefix("scenarios/").removesuffix(".toml").replace("/", "-")
    golden = (ROOT / "tests" / "golden" / f"run-{name}.json").read_bytes()
    assert out.stdout == golden


def test_tracking_only_equals_the_cli() -> None:
    path = "scenarios/paper/case2.toml"
    out = cli(["run", path, "--json", "--tracking-only"])
    assert out.returncode == 0, out.stderr
    got = esosmc.Scenario.load(path).run(tracking_only=True).to_json() + "\n"
    assert got.encode() == out.stdout


def test_time_series_equal_the_cli_csv(tmp_path: Path) -> None:
    path = "scenarios/paper/case3.toml"
    out = cli(["run", path, "--out", str(tmp_path / "out")])
    assert out.returncode == 0, out.stderr
    header = (tmp_path / "out" / "timeseries.csv").read_text().splitlines()[0].split(",")
    csv = np.loadtxt(tmp_path / "out" / "timeseries.csv", delimiter=",", skiprows=1)
    r = esosmc.Scenario.load(path).run()
    assert list(r.timeseries) == header
    assert r.timeseries_array is not None
    assert r.timeseries_array.shape == (len(header), csv.shape[0])
    for i, name in enumerate(header):
        np.testing.assert_array_equal(r.timeseries[name], csv[:, i], err_msg=name)
    # The metrics with the time series kept are the metrics-only ones.
    assert r.to_json() == esosmc.Scenario.load(path).run(metrics_only=True).to_json()


def test_metrics_rows_and_dataframe() -> None:
    r = esosmc.Scenario.load("scenarios/paper/case1.toml").run(metrics_only=True)
    rows = r.metrics
    assert [row["controller"] for row in rows] == ["ESO-based SMC", "ESO-based PIDSMC"]
    first = r.document["results"][0]["channels"][0]
    assert rows[0]["mean_abs_error_deg"] == first["mean_abs_error_deg"]
    pd = pytest.importorskip("pandas")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame)
    assert df["mean_abs_error_deg"].tolist() == [row["mean_abs_error_deg"] for row in rows]


def test_from_toml_and_from_dict_equal_load() -> None:
    path = "scenarios/paper/case2.toml"
    text = (ROOT / path).read_text()
    want = esosmc.Scenario.load(path).run(metrics_only=True).to_json()
    assert esosmc.Scenario.from_toml(text, path).run(metrics_only=True).to_json() == want
    if sys.version_info >= (3, 11):
        import tomllib

        d = tomllib.loads(text)
        assert esosmc.Scenario.from_dict(d).run(metrics_only=True).to_json() == want


def test_set_equals_the_edited_file(tmp_path: Path) -> None:
    path = "scenarios/paper/case1.toml"
    s = esosmc.Scenario.load(path)
    s.set("controller[*].channel[0].k", 30)
    edited = (ROOT / path).read_text().replace("k = 50.0", "k = 30.0")
    assert edited != (ROOT / path).read_text()
    (tmp_path / "case1.toml").write_text(edited)
    want = cli(["run", str(tmp_path / "case1.toml"), "--json"])
    assert want.returncode == 0, want.stderr
    assert (s.run(metrics_only=True).to_json() + "\n").encode() == want.stdout


def test_set_refuses_with_the_sweep_message() -> None:
    path = "scenarios/paper/case1.toml"
    s = esosmc.Scenario.load(path)
    code, message = cli_error(["sweep", path, "--set", "controller[5].channel[0].k=1"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        s.set("controller[5].channel[0].k", 1)
    assert str(e.value) == message
    # Nothing changed.
    assert s.to_toml() == (ROOT / path).read_text()


def test_set_of_a_bad_value_names_the_key() -> None:
    s = esosmc.Scenario.load("scenarios/paper/case1.toml")
    with pytest.raises(esosmc.InputError) as e:
        s.set("controller[0].channel[0].k", -1.0)
    assert "controller[0].channel[0].k" in str(e.value)


def test_bad_file_raises_the_cli_message(tmp_path: Path) -> None:
    text = (ROOT / "scenarios/paper/case1.toml").read_text().replace("k = 50.0", "k = \"x\"", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    code, message = cli_error(["run", str(bad)])
    assert code == 2
    assert ":" in message and "k" in message
    with pytest.raises(esosmc.InputError) as e:
        esosmc.Scenario.load(bad)
    assert str(e.value) == message
    with pytest.raises(esosmc.InputError) as e:
        esosmc.Scenario.from_toml(text, str(bad))
    assert str(e.value) == message


def test_missing_file_raises_the_cli_message() -> None:
    code, message = cli_error(["run", "no/such/file.toml"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.Scenario.load("no/such/file.toml")
    assert str(e.value) == message


def test_a_diverging_run_raises_the_cli_message(tmp_path: Path) -> None:
    text = (ROOT / "scenarios/paper/case1.toml").read_text().replace("b0 = 1.0", "b0 = -1.0")
    bad = tmp_path / "diverges.toml"
    bad.write_text(text)
    code, message = cli_error(["run", str(bad)])
    assert code == 1
    with pytest.raises(esosmc.RunError) as e:
        esosmc.Scenario.load(bad).run()
    assert str(e.value) == message
    assert "diverged" in message or "not finite" in message or "bound" in message


def test_bode_equals_the_cli_json() -> None:
    path = "scenarios/paper/case1.toml"
    out = cli(["bode", path, "--json", "--omega", "0.5,2,10", "--at", "0.2"])
    assert out.returncode == 0, out.stderr
    b = esosmc.bode(path, omega=[0.5, 2, 10], at=[0.2])
    assert (b.to_json() + "\n").encode() == out.stdout
    np.testing.assert_array_equal(b.omega, [0.5, 2.0, 10.0])
    default = cli(["bode", path, "--json"])
    assert (esosmc.Scenario.load(path).bode().to_json() + "\n").encode() == default.stdout


def test_bode_refuses_a_bad_frequency_as_the_cli() -> None:
    code, message = cli_error(["bode", "scenarios/paper/case1.toml", "--omega", "1,0"])
    assert code == 2
    with pytest.raises(esosmc.InputError) as e:
        esosmc.bode("scenarios/paper/case1.toml", omega=[1, 0])
    assert str(e.value) == message.replace("--omega", "omega")
