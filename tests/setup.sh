#!/usr/bin/env bash
# Install everything the test suite needs on a fresh Debian/Ubuntu machine:
# system packages (JACK, liblo's oscdump, Mesa EGL, Xvfb, ffmpeg, fluidsynth,
# Chromium), the package itself with its test extras, and the three-vrm test
# peer's npm packages. Safe to run again.
set -euo pipefail
cd "$(dirname "$0")/.."

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

PACKAGES=(jackd2 liblo-tools libegl1 libegl-mesa0 libgl1-mesa-dri libgbm1 xvfb xauth
          ffmpeg fluidsynth timgm6mb-soundfont chromium)
# node and npm for the three-vrm test peer; Debian's unless the machine has them
command -v npm >/dev/null || PACKAGES+=(nodejs npm)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "jackd2 jackd/tweak_rt_limits boolean false" | $SUDO debconf-set-selections
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -qq
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

python3 -m pip install -q --disable-pip-version-check -e ".[test]"

# The three-vrm test peer (tests/test_three_vrm.py): three.js and @pixiv/three-vrm
# at the versions pinned in its package-lock.json.
if [ ! -d tests/support/three_vrm/node_modules/@pixiv/three-vrm ]; then
  (cd tests/support/three_vrm && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error)
fi

# The kernels compiled once, into numba's cache beside their modules
# (live/jit.py), so that parallel test workers and the daemons they start
# load them instead of each compiling them (tens of seconds each).
warm=$(mktemp -d)
python3 -m live bench render --minutes 0.1 --repeats 1 --frames 20 --out "$warm/render.json" >/dev/null
python3 -m live render demo --rig live/data/avatar.vrm -o "$warm/avatar.bvh" --json "$warm/avatar.json" >/dev/null
# and the daemon's own first calls (its loader's rehearsal, live/runtime/warm_up.py: the face layer's too)
python3 - <<'PY'
from live.config.loader import load_config
from live.config.sections import LiveSection
from live.runtime.band import PerformerSetup, build_performers
from live.runtime.warm_up import rehearse
config = load_config(None)
for performer in build_performers(config, PerformerSetup(), None, LiveSection().lookahead_s, None):
    rehearse(performer, config)
PY
rm -rf "$warm"
