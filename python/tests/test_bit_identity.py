"""quadl1.run against `bench run --csv`, and quadl1.threshold against `bench threshold --json`:
the same arguments give the same numbers, bit for bit (floats compared by their bits; the CSV
read with Python's float(), which round-trips Rust's shortest form)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import quadl1
from conftest import run_bench


def read_csv(path: Path) -> dict[str, list[str]]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    return {name: [r[i] for r in body] for i, name in enumerate(header)}


def assert_same_log(log: dict[str, np.ndarray], path: Path) -> None:
    """Every column of `log` equals the CSV's, bit for bit, and the columns are the same."""
    want = read_csv(path)
    assert list(log) == list(want) == quadl1.COLUMNS
    for name, column in log.items():
        assert len(column) == len(want[name]), name
        if name == "controller":
            assert column.tolist() == want[name], name
            continue
        expected = np.array([float(v) for v in want[name]], dtype=np.float64)
        assert column.dtype == np.float64, name
        same = column.view(np.uint64) == expected.view(np.uint64)
        if not same.all():
            i = int(np.argmin(same))
            pytest.fail(f"column {name}, row {i}: {column[i]!r} != {expected[i]!r}")


# (bench run arguments, the same as quadl1.run keyword arguments)
CASES = [
    pytest.param(
        ["--controller", "lqr", "--duration", "5"],
        dict(controller="lqr", duration=5.0),
        id="lqr-hover-fault-defaults",
    ),
    pytest.param(
        ["--controller", "lqri", "--scenario", "hover-fault", "--rotor", "3", "--delta", "0.35",
         "--at", "0.5"],
        dict(controller="lqri", scenario="hover-fault", rotor=3, delta=0.35, at=0.5),
        id="lqri-rotor3-fault-20s",
    ),
    pytest.param(
        ["--controller", "l1", "--scenario", "hover-fault", "--rotor", "1", "--delta", "0.3"],
        dict(controller="l1", scenario="hover-fault", rotor=1, delta=0.3),
        id="l1-deep-fault-20s",
    ),
    pytest.param(
        ["--controller", "l1", "--scenario", "intermittent", "--rotor", "2", "--delta", "0.5",
         "--from", "1", "--to", "3", "--duration", "8"],
        dict(controller="l1", scenario="intermittent", rotor=2, delta=0.5, from_=1.0, to=3.0,
             duration=8.0),
        id="l1-intermittent",
    ),
    pytest.param(
        ["--controller", "lqri", "--scenario", "step", "--duration", "6", "--swap", "4:lqr",
         "--swap", "1.5:l1"],
        dict(controller="lqri", scenario="step", duration=6.0, swaps=["4:lqr", (1.5, "l1")]),
        id="swaps-lqri-l1-lqr",
    ),
    pytest.param(
        ["--controller", "l1", "--scenario", "step", "--duration", "4", "--l1-adaptation",
         "gradient", "--l1-k", "15", "--l1-eta2m", "low-pass:30", "--l1-discretisation", "euler"],
        dict(controller="l1", scenario="step", duration=4.0, l1_adaptation="gradient",
             l1_k=15.0, l1_eta2m="low-pass:30", l1_discretisation="euler"),
        id="l1-options",
    ),
    pytest.param(
        ["--controller", "l1", "--rotor", "4", "--delta", "0.5", "--duration", "5",
         "--delay-ticks", "3"],
        dict(controller="l1", rotor=4, delta=0.5, duration=5.0, delay_ticks=3),
        id="l1-delayed-3-ticks",
    ),
    pytest.param(
        ["--controller", "lqri", "--scenario", "hover", "--duration", "0.05",
         "--delay-ticks", "500"],
        dict(controller="lqri", scenario="hover", duration=0.05, delay_ticks=500),
        id="delay-longer-than-the-run",
    ),
    pytest.param(
        ["--controller", "lqr", "--scenario", "hover", "--duration", "1.2345"],
        dict(controller="lqr", scenario="hover", duration=1.2345),
        id="hover-odd-length",
    ),
]


@pytest.mark.parametrize("cli,kwargs", CASES)
def test_run_is_bench_run_bit_for_bit(bench: Path, tmp_path: Path, cli: list[str], kwargs) -> None:
    csv_path = tmp_path / "bench.csv"
    run_bench(bench, "run", *cli, "--csv", str(csv_path))
    assert_same_log(quadl1.run(**kwargs), csv_path)


def test_scenario_file_is_its_preset_bit_for_bit(bench: Path, tmp_path: Path, data: Path) -> None:
    # The file spells out the intermittent preset; bench run's preset log is the reference.
    csv_path = tmp_path / "bench.csv"
    run_bench(bench, "run", "--controller", "l1", "--scenario", "intermittent",
              "--duration", "6", "--csv", str(csv_path))
    assert_same_log(quadl1.run("l1", scenario_file=data / "intermittent.toml"), csv_path)


def test_scenario_file_is_bench_run_scenario_file(bench: Path, tmp_path: Path, data: Path) -> None:
    csv_path = tmp_path / "bench.csv"
    run_bench(bench, "run", "--controller", "lqri", "--scenario-file",
              str(data / "intermittent.toml"), "--delay-ticks", "2", "--swap", "2:l1",
              "--csv", str(csv_path))
    log = quadl1.run("lqri", scenario_file=data / "intermittent.toml", delay_ticks=2,
                     swaps=["2:l1"])
    assert_same_log(log, csv_path)


def test_arrow_table_holds_the_same_columns(bench: Path, tmp_path: Path) -> None:
    csv_path = tmp_path / "bench.csv"
    run_bench(bench, "run", "--controller", "l1", "--duration", "3", "--csv", str(csv_path))
    table = quadl1.run_table("l1", duration=3.0)
    assert table.column_names == quadl1.COLUMNS
    assert_same_log({n: table.column(n).to_numpy() for n in table.column_names}, csv_path)


@pytest.mark.parametrize(
    "controller,delay,l1",
    [("lqri", 0, {}), ("lqri", 4, {}), ("l1", 2, {"l1_adaptation": "gradient"}), ("lqr", 7, {})],
)
def test_threshold_is_bench_threshold(bench: Path, controller: str, delay: int, l1: dict) -> None:
    # Each trial's verdict (its time of divergence, to the tick) comes from a whole delayed
    # run: equal trials mean equal runs under delay_ticks.
    cli = ["threshold", "--controller", controller, "--rotor", "2", "--resolution", "0.01",
           "--duration", "6", "--delay-ticks", str(delay), "--json"]
    cli += [f"--{k.replace('_', '-')}={v}" for k, v in l1.items()]
    want = json.loads(run_bench(bench, *cli).stdout)
    got = quadl1.threshold(controller, rotor=2, resolution=0.01, duration=6.0,
                           delay_ticks=delay, **l1)
    assert got == want
    assert len(got["trials"]) > 3
