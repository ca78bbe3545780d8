#!/usr/bin/env bash
# A picture of what the Rerun viewer shows when it opens a recording: the real
# viewer (rerun-sdk 0.36.3 from PyPI, the version larson writes), headless, on
# the software Vulkan driver (Mesa's llvmpipe), so no display or GPU is needed.
#
#   bash scripts/viewer-screenshot.sh FILE.rrd|FILE.mcap OUT.png [WIDTHxHEIGHT]
#
# The viewer takes the picture about a second after it starts, so a long file
# has not finished loading: keep the file short (`--t-end`, or a branch near
# the moment to look at, as docs/recordings.md does). The viewer's own log goes
# to OUT.log. The first use installs the viewer in a venv (RERUN_VIEWER_VENV,
# default ~/.cache/larson-rerun-viewer) and, with apt, mesa-vulkan-drivers.
set -eu
[ $# -ge 2 ] || { echo "usage: $0 FILE OUT.png [WIDTHxHEIGHT]" >&2; exit 2; }
[ -f "$1" ] || { echo "$0: no such recording: $1" >&2; exit 2; }
venv=${RERUN_VIEWER_VENV:-$HOME/.cache/larson-rerun-viewer}
if [ ! -x "$venv/bin/rerun" ]; then
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q 'rerun-sdk==0.36.3'
  "$venv/bin/rerun" analytics disable >/dev/null 2>&1 || true
fi
if command -v dpkg >/dev/null && ! dpkg -s mesa-vulkan-drivers >/dev/null 2>&1; then
  { apt-get update -qq && apt-get install -y -qq mesa-vulkan-drivers; } >/dev/null 2>&1 ||
    echo "$0: could not install mesa-vulkan-drivers; the viewer may find no Vulkan device" >&2
fi
log="${2%.png}.log"
timeout 180 "$venv/bin/rerun" "$1" --headless --screenshot-to "$2" \
  --window-size "${3:-1600x900}" > "$log" 2>&1
echo "saved $2; the viewer's log is $log"
