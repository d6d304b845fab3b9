#!/usr/bin/env bash
# Open a recording in the Rerun viewer that matches the rerun crate prrt is built with.
#   tools/view.sh FILE.rrd [viewer args...]
# Installs rerun-sdk into tools/.venv on first use (needs python3 with venv and pip).
# Headless screenshot, without a GPU (needs Debian's mesa-vulkan-drivers libvulkan1):
#   tools/view.sh --shot FILE.rrd shot.png [1280x720] [SECONDS]
# (--shot waits for the whole file and the notifications to fade; tools/screenshot.py)
set -euo pipefail
VERSION=0.36.3
if [ $# -lt 1 ]; then
  echo "usage: $0 FILE.rrd [rerun viewer args...]" >&2
  exit 2
fi
shot=""
if [ "$1" = "--shot" ]; then
  shot=1
  shift
fi
file=${1:-}
shift || true
if [ ! -f "$file" ]; then
  echo "error: $file: no such recording" >&2
  exit 2
fi
venv="$(cd "$(dirname "$0")" && pwd)/.venv"
viewer="$venv/bin/rerun"
# (the version into a variable first: `grep -q` closing the pipe early fails it under pipefail)
have=$([ -x "$viewer" ] && "$viewer" --version 2>/dev/null | head -1 || true)
if [[ "$have" != *"$VERSION"* ]]; then
  echo "installing rerun-sdk==$VERSION into $venv ..." >&2
  python3 -m venv "$venv"
  "$venv/bin/pip" install --quiet "rerun-sdk==$VERSION"
fi
if [ -n "$shot" ]; then
  exec "$venv/bin/python" "$(dirname "$0")/screenshot.py" "$file" "$@"
fi
exec "$viewer" "$file" "$@"
