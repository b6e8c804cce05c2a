#!/usr/bin/env bash
# Installs exactly what flatfloor's build and tests need, from Debian 12's packages. Idempotent:
# packages already present are left as they are, and apt-get update runs only when something is missing.
#   tools/setup.sh            everything
#   tools/setup.sh --no-rig   without fetching the vcan rig's guest kernel (the demo needs none)
set -euo pipefail

packages=(
  build-essential cmake ninja-build
  libeigen3-dev libcli11-dev libtomlplusplus-dev libfmt-dev
  libceres-dev nlohmann-json3-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  clang libclang-rt-14-dev
  qemu-system-x86 busybox-static can-utils kmod cpio xz-utils iproute2 python3 python3-matplotlib
  g++-aarch64-linux-gnu qemu-user googletest
  systemd  # systemd-analyze verify, for the board's unit (tests/onboard/board_install.sh)
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done

if ((${#missing[@]})); then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# The vcan rig's guest kernel (Debian's linux-image-amd64) is fetched and unpacked into build/rig
# rather than installed: installing it would pull a systemd/udev upgrade onto the host, and qemu
# needs only the files (docs/vcan-rig.md).
[ "${1:-}" = --no-rig ] || "$(dirname "$0")/../tests/rig/prepare.sh" >/dev/null
