#!/usr/bin/env bash
# Configures and builds one build tree. Usage: tools/build.sh DIR [cmake -D options...]
# Warnings are errors here, as in CI.
set -euo pipefail
cd "$(dirname "$0")/.."
dir=$1
shift
cmake -S . -B "$dir" -G Ninja -DFLATFLOOR_WERROR=ON "$@" >/dev/null
cmake --build "$dir" -j"$(nproc)"
