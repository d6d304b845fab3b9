#!/usr/bin/env bash
# Regenerate the terrains shipped in assets/ (deterministic: same seeds, same files).
set -euo pipefail
cd "$(dirname "$0")/.."
run() { cargo run --quiet --release -- "$@"; }
run terrain generate --preset hills --size 12.8x12.8 --resolution 0.1 --seed 3 --out assets/hills_13m.asc
run terrain generate --preset craters --size 12.8x12.8 --resolution 0.1 --seed 4 --out assets/craters_13m.png
run terrain generate --preset very-rough --size 12.8x12.8 --resolution 0.05 --seed 5 --origin -1,-6.4 --out assets/very_rough_13m.tif
