#!/usr/bin/env bash
# Fit the planning model to the physics plant and measure calibration before and after
# (docs/FITTING.md). Generates the training and held-out logs (out/training, out/heldout), fits
# the 4WB model to them (scenarios/vehicles/fitted/4wb_physics.ron), then runs the physics
# calibration with the paper's model and with the fitted one (out/cal_before, out/cal_after).
# Usage: tools/fit_physics.sh [--fit-only]
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet
prrt=target/release/prrt
for set in training heldout; do
    cfg=scenarios/experiments/${set}_logs.ron
    rm -rf "out/$set"
    $prrt experiment calibration --config "$cfg" --out "out/$set" --logs "out/$set/logs" | tail -2
done
mkdir -p scenarios/vehicles/fitted
$prrt fit out/training/logs --held-out out/heldout/logs --evals 400 \
    --out scenarios/vehicles/fitted/4wb_physics.ron --csv out/fit_residuals.csv
[ "${1:-}" = "--fit-only" ] && exit 0
for run in before:calibration_physics after:calibration_physics_fitted; do
    rm -rf "out/cal_${run%%:*}"
    /usr/bin/time -f "${run%%:*}: %e s" $prrt experiment calibration \
        --config "scenarios/experiments/${run##*:}.ron" --out "out/cal_${run%%:*}" | tail -2
done
