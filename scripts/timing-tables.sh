#!/usr/bin/env bash
# Prints the README's "Measured here" timing tables, each produced by the bench itself with the
# command line, CPU model (/proc/cpuinfo "model name"), CPU count, date and load average above
# it: `bench step`, `bench loop` and `bench lockstep`, each with the README's recommended settings.
#
#   cargo build --release -p bench -p plant -p controller -p fault-injector
#   scripts/timing-tables.sh [LOOP_SECONDS]     # default 15
#
# Run as root (SCHED_FIFO, mlockall) on an otherwise idle machine: the load average printed
# with each table says how idle it was.
set -euo pipefail
cd "$(dirname "$0")/.."
bench=${BENCH:-target/release/bench}
seconds=${1:-15}
if [[ ! -x $bench ]]; then
    echo "timing-tables.sh: no $bench; build it first: cargo build --release -p bench -p plant -p controller -p fault-injector" >&2
    exit 1
fi
if ! [[ $seconds =~ ^[0-9]+([.][0-9]+)?$ ]]; then
    echo "timing-tables.sh: LOOP_SECONDS must be a number of seconds, got '$seconds'" >&2
    exit 2
fi
echo "### Measured here"
echo
echo "Produced by \`scripts/timing-tables.sh $seconds\`; each table names the command that printed it."
echo
"$bench" step --cpu 1
echo
"$bench" loop --seconds "$seconds" --fifo 80 --mlockall --plant-cpu 1 --controller-cpu 1
echo
"$bench" lockstep --duration 20 --runs 3 --blocking-cpu 1 --plant-cpu 0 --controller-cpu 1
