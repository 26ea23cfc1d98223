"""quadl1's engine functions: what they return, how they refuse, and that they release the GIL."""

from __future__ import annotations

import threading
import time

import numpy as np
import pyarrow as pa
import pytest

import quadl1


def test_design_matrices_are_numpy_arrays() -> None:
    d = quadl1.design()
    assert d["K1"].shape == (4, 12) and d["K1"].dtype == np.float64
    assert d["Kp"].shape == (4, 12) and d["Ki"].shape == (4, 4) and d["A"].shape == (12, 12)
    assert d["L1"]["P"].shape == (12, 12)
    assert d["L1"]["predictor_Phi"].shape == (12, 12)
    assert d["L1"]["params"]["k"] == quadl1.L1_DEFAULTS["l1_k"] == 20.0
    assert isinstance(d["units"], str) and isinstance(d["v_hover"], float)
    # The L1 options change the L1 design, not the LQR gains.
    g = quadl1.design(l1_k=10.0, l1_eta2m="off", l1_adaptation="gradient")
    assert g["L1"]["params"]["k"] == 10.0 and g["L1"]["params"]["eta2m"] == "off"
    assert g["L1"]["params"]["adaptation"] == "gradient"
    assert np.array_equal(g["K1"], d["K1"])


def test_run_returns_the_plant_log_columns() -> None:
    log = quadl1.run("l1", "hover-fault", rotor=2, delta=0.5, at=0.5, duration=2.0)
    assert list(log) == quadl1.COLUMNS
    assert all(len(c) == 2000 for c in log.values())
    assert log["t"][0] == 0.0 and log["t"][-1] == 1.999
    assert log["controller"].dtype.kind == "U" and set(log["controller"]) == {"l1"}
    assert log["delta2"][499] == 1.0 and log["delta2"][500] == 0.5
    assert np.all(log["delta1"] == 1.0)


def test_swaps_and_delay_take_effect() -> None:
    log = quadl1.run("lqri", "step", duration=3.0, swaps=["2:lqr", (1.0, "l1")])
    c = log["controller"]
    assert c[999] == "lqri" and c[1000] == "l1" and c[1999] == "l1" and c[2000] == "lqr"
    base = quadl1.run("lqri", "step", duration=1.0)
    late = quadl1.run("lqri", "step", duration=1.0, delay_ticks=5)
    u_hover = quadl1.design()["u_hover"]
    # The first 5 ticks hold the hover voltage; then the commands come 5 ticks late: ticks 5
    # and 6 apply the commands of ticks 0 and 1, computed on the undelayed run's states (the
    # vehicle has not moved yet in either).
    assert np.all(late["U1"][:5] == u_hover) and base["U1"][1] != u_hover
    assert late["U1"][5:7].tolist() == base["U1"][0:2].tolist()
    assert not np.array_equal(late["X"], base["X"])
    # A delay of the whole run (or more) holds the hover voltage throughout.
    whole = quadl1.run("lqri", "step", duration=1.0, delay_ticks=10**15)
    assert np.all(whole["U1"] == u_hover)
    assert np.array_equal(whole["X"], quadl1.run("lqri", "step", duration=1.0, delay_ticks=1000)["X"])


def test_run_table_is_a_pyarrow_table() -> None:
    t = quadl1.run_table("lqr", "step", duration=0.5)
    assert isinstance(t, pa.Table) and t.num_rows == 500 and t.column_names == quadl1.COLUMNS
    assert t.schema.field("controller").type == pa.string()
    assert t.schema.field("X").type == pa.float64()
    assert isinstance(quadl1.run("lqr", duration=0.5, as_arrow=True), pa.Table)


def test_threshold_brackets_the_boundary() -> None:
    r = quadl1.threshold("lqri", rotor=1, resolution=0.02, duration=5.0)
    assert r["controller"] == "lqri" and r["rotor"] == 1
    assert r["unstable"] is not None and r["unstable"] < r["stable"]
    assert r["stable"] - r["unstable"] <= 0.02
    assert r["trials"][0] == {"delta": 1.0, "stable": True, "verdict": "Stable"}


@pytest.mark.parametrize(
    "call,message",
    [
        (lambda: quadl1.run("pid"), "unknown controller 'pid'"),
        (lambda: quadl1.run("lqr", "spin"), "unknown scenario preset 'spin'"),
        (lambda: quadl1.run("lqr", rotor=5), "rotor"),
        (lambda: quadl1.run("lqr", rotor=-1), "rotor must be >= 0"),
        (lambda: quadl1.run("lqr", delta=1.5), "delta"),
        (lambda: quadl1.run("lqr", delta=float("nan")), "delta"),
        (lambda: quadl1.run("lqr", duration=0.0), "duration must be at least one tick"),
        (lambda: quadl1.run("lqr", duration=float("inf")), "time must be a finite number"),
        (lambda: quadl1.run("lqr", at=-1.0), "time must be a finite number"),
        (lambda: quadl1.run("lqr", "intermittent", from_=3.0, to=1.0), "must end after"),
        (lambda: quadl1.run("lqr", swaps=["5"]), "swap must be SECONDS:ALGORITHM"),
        (lambda: quadl1.run("lqr", swaps=["5:lqr", "5:l1"]), "two swaps at tick 5000"),
        (lambda: quadl1.run("lqr", swaps=[(-1.0, "l1")]), "swap time"),
        (lambda: quadl1.run("lqr", delay_ticks=-3), "delay_ticks must be >= 0"),
        (lambda: quadl1.run("lqr", scenario_file="/nonexistent.toml"), "cannot read scenario file"),
        (lambda: quadl1.run("lqr", "hover", scenario_file="x.toml"), "not both"),
        (lambda: quadl1.run("l1", l1_k=1e6), "l1_k: is too high for a 1 ms step"),
        (lambda: quadl1.design(l1_epsilon=0.0), "l1_epsilon: must be a positive number"),
        (lambda: quadl1.run("l1", l1_eta2m="bogus"), "l1_eta2m: unknown eta_2m realisation"),
        (lambda: quadl1.design(l1_delta_min=1.5), "delta_min"),
        (lambda: quadl1.design(l1_gamma=float("nan")), "gamma"),
        (lambda: quadl1.threshold("lqr", rotor=0), "rotor"),
        (lambda: quadl1.threshold("lqr", resolution=0.7), "resolution must be in (0, 0.5)"),
        (lambda: quadl1.threshold("lqr", duration=-1.0), "time must be a finite number"),
    ],
)
def test_refusals_are_value_errors_with_the_rust_message(call, message: str) -> None:
    with pytest.raises(ValueError, match=None) as e:
        call()
    assert message in str(e.value)


def test_scenario_file_errors_name_line_and_field(tmp_path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text("duration = 5.0\n[[fault]]\nat = 1.0\nrotor = 1\ndelta = 1.5\n")
    with pytest.raises(ValueError) as e:
        quadl1.run("lqr", scenario_file=f)
    assert "bad.toml" in str(e.value) and "line 5" in str(e.value) and "delta" in str(e.value)


def test_wrong_types_and_keywords_are_type_errors() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'l1_kk'") as e:
        quadl1.design(l1_kk=3.0)
    assert all(key in str(e.value) for key in quadl1.L1_DEFAULTS)
    with pytest.raises(TypeError, match="l1_k must be a number"):
        quadl1.design(l1_k="fast")
    with pytest.raises(TypeError):
        quadl1.run("lqr", duration="long")
    with pytest.raises(TypeError, match="not one string"):
        quadl1.run("lqr", swaps="5:lqr")
    with pytest.raises(TypeError):
        quadl1.run("lqr", swaps=[5])
    with pytest.raises(TypeError):
        quadl1.run("lqr", bogus=1)


def test_an_impossible_run_is_a_memory_error_not_an_abort() -> None:
    with pytest.raises(MemoryError):
        quadl1.run("lqr", "hover", duration=9e8)
    with pytest.raises(MemoryError):
        quadl1.threshold("lqr", duration=9e8)


def test_runs_release_the_gil() -> None:
    # While a long run holds no GIL, this thread keeps counting; with the GIL held it could
    # not count at all until the run returned.
    done = threading.Event()
    result: dict = {}

    def work() -> None:
        result["log"] = quadl1.run("l1", "hover", duration=400.0)
        done.set()

    counted = 0
    t = threading.Thread(target=work)
    started = time.perf_counter()
    t.start()
    while not done.is_set():
        counted += 1
        time.sleep(0)
    t.join()
    elapsed = time.perf_counter() - started
    assert len(result["log"]["t"]) == 400_000
    assert elapsed > 0.05, "the run was too short to tell"
    assert counted > 100, f"the main thread counted only {counted} times in {elapsed:.2f} s"


def test_module_constants() -> None:
    assert quadl1.PRESETS == ["hover", "hover-fault", "step", "intermittent"]
    assert quadl1.CONTROLLERS == ["lqr", "lqri", "l1"]
    assert quadl1.COLUMNS[0] == "t" and quadl1.COLUMNS[21] == "controller"
    assert list(quadl1.L1_DEFAULTS) == [
        "l1_k", "l1_gamma", "l1_epsilon", "l1_theta1_max", "l1_sigma1_max", "l1_theta2_max",
        "l1_sigma2_max", "l1_delta_min", "l1_lyapunov_q", "l1_eta2m", "l1_discretisation",
        "l1_adaptation",
    ]
    # Every default is what the design reports for it.
    params = quadl1.design()["L1"]["params"]
    assert {f"l1_{k}": v for k, v in params.items()} == quadl1.L1_DEFAULTS
    assert quadl1.run.__doc__ and "bench run" in quadl1.run.__doc__
