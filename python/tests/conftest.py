"""Shared fixtures: the repository, and the `bench` binary the bit-identity tests compare with.

Nothing here skips: a missing `bench`, pyarrow or ray makes the tests fail.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DATA = Path(__file__).resolve().parent / "data"


def find_bench() -> Path:
    """`$QUADL1_BENCH`, else the newer of target/release/bench and target/debug/bench, else
    one built now with `cargo build -p bench`."""
    env = os.environ.get("QUADL1_BENCH")
    if env:
        p = Path(env)
        if not p.is_file():
            raise FileNotFoundError(f"QUADL1_BENCH={env} is not a file")
        return p
    found = [p for p in (REPO / "target/release/bench", REPO / "target/debug/bench") if p.is_file()]
    if not found:
        subprocess.run(["cargo", "build", "-p", "bench"], cwd=REPO, check=True)
        found = [REPO / "target/debug/bench"]
    return max(found, key=lambda p: p.stat().st_mtime)


@pytest.fixture(scope="session")
def bench() -> Path:
    return find_bench()


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO


@pytest.fixture(scope="session")
def data() -> Path:
    return DATA


def run_bench(bench: Path, *args: str) -> subprocess.CompletedProcess[str]:
    """Runs `bench ARGS`, failing the test with its output if it fails."""
    p = subprocess.run([str(bench), *args], capture_output=True, text=True, cwd=REPO)
    if p.returncode != 0:
        pytest.fail(f"bench {' '.join(args)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return p


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """A skipped test is a failed one here: nothing this suite needs may be missing."""
    outcome = yield
    rep = outcome.get_result()
    if rep.skipped and not hasattr(rep, "wasxfail"):
        rep.outcome = "failed"
        rep.longrepr = f"skipped, which this suite counts as a failure: {rep.longrepr}"
