"""Cases per second of quadl1.campaign.run_ray with 1 Ray worker CPU against 2 (and of the
Rust campaign's own pool, run_local, on 1 and 2 threads, for how the machine itself scales).

    python python/scripts/ray_scaling.py [FILE] [--cases N] [--chunk C] [--repeat R]

Each Ray measurement starts a fresh local Ray with num_cpus = 1 or 2, warms its workers up
(one small chunk per CPU, not timed), then times the whole campaign: R repetitions,
alternating 1 and 2, the best of each reported (the machine is shared).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import ray

import quadl1.campaign as qc

REPO = Path(__file__).resolve().parents[2]


def cpu_model() -> str:
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def ray_rate(c: qc.Campaign, cpus: int, cases: int, chunk: int, seed: int) -> float:
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
    try:
        qc.run_ray(c, cases=cpus * 2, seed=seed + 1, chunk=1)  # start every worker
        t0 = time.perf_counter()
        table = qc.run_ray(c, cases=cases, seed=seed, chunk=chunk)
        dt = time.perf_counter() - t0
        assert table.num_rows == cases
        return cases / dt
    finally:
        ray.shutdown()


def local_rate(c: qc.Campaign, threads: int, cases: int, seed: int) -> float:
    t0 = time.perf_counter()
    qc.run_local(c, cases, seed, threads=threads)
    return cases / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("file", nargs="?", default=str(REPO / "campaign/examples/rotor-faults.toml"))
    p.add_argument("--cases", type=int, default=1000)
    p.add_argument("--chunk", type=int, default=25)
    p.add_argument("--repeat", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    c = qc.Campaign.load(a.file)
    print(f"CPU: {cpu_model()} ({os.cpu_count()} CPUs), load average {os.getloadavg()}")
    print(f"campaign {c.name}: {a.cases} cases, chunks of {a.chunk}")
    best: dict[str, float] = {}
    for r in range(a.repeat):
        for label, f in [
            ("local 1 thread", lambda: local_rate(c, 1, a.cases, a.seed)),
            ("local 2 threads", lambda: local_rate(c, 2, a.cases, a.seed)),
            ("ray 1 worker", lambda: ray_rate(c, 1, a.cases, a.chunk, a.seed)),
            ("ray 2 workers", lambda: ray_rate(c, 2, a.cases, a.chunk, a.seed)),
        ]:
            rate = f()
            best[label] = max(best.get(label, 0.0), rate)
            print(f"  run {r + 1}: {label}: {rate:.1f} cases/s (load {os.getloadavg()[0]:.2f})",
                  flush=True)
    for label, rate in best.items():
        print(f"best {label}: {rate:.1f} cases/s")
    print(f"local scaling 2/1: {best['local 2 threads'] / best['local 1 thread']:.2f}x")
    print(f"ray scaling 2/1: {best['ray 2 workers'] / best['ray 1 worker']:.2f}x")


if __name__ == "__main__":
    main()
