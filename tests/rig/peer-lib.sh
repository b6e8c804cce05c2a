# Sourced by the scripts that run inside tests/rig/vcan-run with can-utils as the peer
# (isotp-interop.sh, drivers-cansend.sh, drivers-candump.sh): what each needs before it starts.
# The caller sets `name` (its name in messages) and calls these in order.

project=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd -P)

# peer_build_dir [ARG]: the build folder, absolute (ARG, else $FLATFLOOR_BUILD_DIR, else build).
peer_build_dir() {
  build=${1:-${FLATFLOOR_BUILD_DIR:-build}}
  [[ $build = /* ]] || build=$project/$build
}

# peer_require BINARY... then -- TOOL...: built binaries in $build/bin, tools on PATH, kernel CAN.
peer_require() {
  while [ $# -gt 0 ] && [ "$1" != -- ]; do
    [ -x "$build/bin/$1" ] || { echo "$name: $build/bin/$1 not built (cmake --build $build --target $1)" >&2; exit 2; }
    shift
  done
  [ $# -eq 0 ] || shift
  local t
  for t in "$@"; do
    command -v "$t" >/dev/null || { echo "$name: '$t' not found (tools/setup.sh installs can-utils)" >&2; exit 2; }
  done
  [ -e /proc/net/can/rcvlist_sff ] || { echo "$name: no kernel CAN here: run me in tests/rig/vcan-run" >&2; exit 2; }
}

# A scratch folder, and background processes ($pids) that are stopped at exit.
work=$(mktemp -d)
pids=()
peer_cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  rm -rf "$work"
}
trap peer_cleanup EXIT
fail() { echo "$name: $*" >&2; exit 1; }
