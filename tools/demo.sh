#!/usr/bin/env bash
# The main job on built-in defaults: installs what is missing, builds, and runs OMM and SVX over
# the demo hand-controller script with the report's own data files (config/report), printing a
# summary and writing out/demo.csv.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh --no-rig
cmake -S . -B build -G Ninja -DFLATFLOOR_WERROR=ON >/dev/null
cmake --build build -j"$(nproc)" --target flatfloor-mainframe
mkdir -p out
build/bin/flatfloor-mainframe simulate --dat config/report --hand config/hand/demo.dat \
  --csv out/demo.csv
