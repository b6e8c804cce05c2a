#!/usr/bin/env bash
# The main job on built-in defaults: installs what is missing, builds, and flies the "hold"
# scenario (report ch. 4.5: +5 cm along x and a 30 degree yaw, then hold, through the link with a
# 0.5 s one-way delay): mainframe, link emulator, on-board executive and plant as separate
# processes in lockstep on the userspace CAN bus. Prints the summary (settling time, final error,
# firings, propellant used) and writes the logs, CSVs and plots to out/hold/.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh --no-rig
cmake -S . -B build -G Ninja -DFLATFLOOR_WERROR=ON >/dev/null
cmake --build build -j"$(nproc)" --target flatfloor flatfloor-mainframe flatfloor-link-emu \
  flatfloor-onboard flatfloor-plant
build/bin/flatfloor run config/scenarios/hold.toml --summary-json out/hold.json
