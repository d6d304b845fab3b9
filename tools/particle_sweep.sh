#!/usr/bin/env bash
# Particle-count sweep: calibration at N = 8 ... 256 (scenarios/experiments/sweep/), one campaign
# per N into OUT/nN, then one line per N: mean predicted, observed, ECE, Brier, mean endpoint error (from each
# campaign's reliability.csv). Usage: tools/particle_sweep.sh [OUT] (default out/sweep).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-out/sweep}"
cargo build --release --quiet
echo "N,predicted,observed,ece,brier,brier_constant,error_m,seconds"
for n in 8 16 32 64 128 256; do
    start=$(date +%s.%N)
    target/release/prrt experiment calibration --config "scenarios/experiments/sweep/calibration_n$n.ron" \
        --out "$out/n$n" > /dev/null
    end=$(date +%s.%N)
    tail -1 "$out/n$n/reliability.csv" | awk -F, -v n="$n" -v s="$(awk -v a="$start" -v b="$end" 'BEGIN { print b - a }')" \
        '{ sub("ece=", "", $8); sub("brier=", "", $9); sub("brier_constant=", "", $10); sub("error=", "", $11);
           printf "%s,%s,%s,%s,%s,%s,%s,%.1f\n", n, $6, $7, $8, $9, $10, $11, s }'
done
