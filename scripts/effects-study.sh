#!/usr/bin/env bash
# The plant-effects study (docs/plant-effects.md): runs every campaign of
# campaign/examples/effects/ with CASES cases each (seed 1), then one report of all of them:
# loss of control against fault depth for LQR+I, the paper's printed L1 law and the default L1
# law, without effects and with each effect, and against the noise level and the rotor time
# constant at a fixed fault.
#
#   cargo build --release -p bench -p quad-report
#   scripts/effects-study.sh [CASES] [OUT]     # default 4200 cases each, out/effects-study
#
# Prints each campaign's summary; the report is OUT/report/campaign-report.md.
set -euo pipefail
cd "$(dirname "$0")/.."
bench=${BENCH:-target/release/bench}
cases=${1:-4200}
out=${2:-out/effects-study}
if [[ ! -x $bench ]]; then
    echo "effects-study.sh: no $bench; build it first: cargo build --release -p bench -p quad-report" >&2
    exit 1
fi
if ! [[ $cases =~ ^[1-9][0-9]*$ ]]; then
    echo "effects-study.sh: CASES must be a whole number >= 1, got '$cases'" >&2
    exit 2
fi
mkdir -p "$out"
echo "effects study: $cases cases per campaign; $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) CPUs, $(date -u +%FT%TZ)"
results=()
for name in none noise noise-white rotor wind all noise-sweep noise-sweep-white rotor-sweep; do
    file=campaign/examples/effects/$name.toml
    "$bench" campaign "$file" --cases "$cases" --seed 1 --out "$out/$name.parquet"
    results+=("$out/$name.parquet")
done
"$bench" campaign --report "${results[@]}" --out "$out/report"
