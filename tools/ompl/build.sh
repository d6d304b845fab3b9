#!/usr/bin/env bash
# Build the OMPL harness: tools/ompl/build.sh OUT (needs g++ and libompl-dev).
set -euo pipefail
here="$(dirname "$0")"
inc=$(ls -d /usr/include/ompl-* 2>/dev/null | sort -V | tail -1)
[ -n "$inc" ] || { echo "OMPL's headers are missing (Debian: apt-get install libompl-dev)" >&2; exit 2; }
g++ -O2 -std=c++17 -I"$inc" -I/usr/include/eigen3 "$here/six_discs.cpp" -o "$1" -lompl
