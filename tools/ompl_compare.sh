#!/usr/bin/env bash
# prrt against OMPL 1.5's control::RRT on six_discs, on this host, interleaved: ROUNDS rounds,
# each running `prrt bench --only six-discs --seeds RUNS` and then the OMPL harness
# (tools/ompl/six_discs.cpp: first solution and 1 s growth, RUNS runs each), so every ratio
# comes from runs taken minutes apart on the same machine. Every run has its own seed (prrt:
# seeds (r-1)*RUNS+1.., OMPL: seed r). Prints each round's medians and ratios, then the median
# ratio over rounds with its range. A round takes about 2 x RUNS seconds (the 1 s growth runs).
# Usage: tools/ompl_compare.sh [ROUNDS] [RUNS] [OUT]   (default 3 40 out/ompl_compare)
# Needs g++ and OMPL's headers (Debian: apt-get install g++ libompl-dev; ompl-demos pulls it).
set -euo pipefail
cd "$(dirname "$0")/.."
rounds="${1:-3}"
runs="${2:-40}"
out="${3:-out/ompl_compare}"
mkdir -p "$out"
cargo build --release --quiet
tools/ompl/build.sh "$out/ompl_six_discs"
for r in $(seq 1 "$rounds"); do
    target/release/prrt bench --only six-discs --seeds "$runs" --first-seed $(((r - 1) * runs + 1)) \
        --threads 1 --runs-csv "$out/prrt_$r.csv" > /dev/null
    "$out/ompl_six_discs" first "$runs" "$r" > "$out/ompl_first_$r.csv"
    "$out/ompl_six_discs" growth "$runs" 1.0 "$r" > "$out/ompl_growth_$r.csv"
done
python3 tools/ompl/summary.py "$out" "$rounds"
