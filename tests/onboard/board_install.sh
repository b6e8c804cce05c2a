#!/usr/bin/env bash
# The board's install (docs/onboard.md, "The board"), staged with DESTDIR from BUILD_DIR:
# - systemd-analyze verify has nothing to say about the installed unit (it exits 0 after an
#   unknown key or a bad value, so its words are checked too);
# - the installed flatfloor-onboard, run with the unit's own ExecStart options (their /etc and
#   /usr/local paths taken in the staged tree) plus --check-config, accepts the installed files and
#   says what would run, exit 0; a bad vehicle file is exit 2 naming the file and line.
# board_install.sh BUILD_DIR [EMULATOR...]: the emulator runs the program (the aarch64 build's
# qemu-aarch64 -L /usr/aarch64-linux-gnu, CMAKE_CROSSCOMPILING_EMULATOR).
set -euo pipefail
build=$1
shift
tree=$(mktemp -d "${TMPDIR:-/tmp}/flatfloor-board.XXXXXX")
trap 'rm -rf "$tree"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

DESTDIR=$tree cmake --install "$build" --prefix /usr/local >"$tree.log" 2>&1 ||
  { cat "$tree.log"; rm -f "$tree.log"; fail "cmake --install"; }
rm -f "$tree.log"
unit=/etc/systemd/system/flatfloor-onboard.service
for f in /usr/local/bin/flatfloor-onboard /etc/flatfloor/vehicle.toml /etc/flatfloor/link.toml "$unit"; do
  [ -e "$tree$f" ] || fail "the install has no $f"
done

# The unit's dependencies (sysinit.target, network.target, ...) resolve inside the root: the
# host's own units stand in for the board's.
mkdir -p "$tree/usr/lib/systemd"
cp -r /usr/lib/systemd/system "$tree/usr/lib/systemd/"
status=0
said=$(systemd-analyze verify --root="$tree" --man=no "$unit" 2>&1) || status=$?
[ "$status" = 0 ] && [ -z "$said" ] || fail "systemd-analyze verify (exit $status): $said"
echo "systemd-analyze verify $unit: clean"

# ExecStart's words, continuation lines joined; paths into the tree.
args=()
for word in $(sed -n '/^ExecStart=/,/[^\\]$/p' "$tree$unit" | sed 's/^ExecStart=//; s/\\$//'); do
  case $word in /etc/* | /usr/local/*) word=$tree$word ;; esac
  args+=("$word")
done
[ "${args[0]}" = "$tree/usr/local/bin/flatfloor-onboard" ] || fail "ExecStart runs ${args[0]}"
out=$("$@" "${args[@]}" --check-config 2>&1) || fail "--check-config on the unit's command line: $out"
echo "$out"
for expected in "it would run" "serial /dev/ttyS1" "can on can0" "CPU 1, mlockall, SCHED_FIFO 80"; do
  [[ $out == *"$expected"* ]] || fail "--check-config did not say '$expected'"
done

# A broken vehicle file: exit 2, its name and line.
vehicle=$tree/etc/flatfloor/vehicle.toml
sed -i 's/^major_cycle = .*/major_cycle = "fast"/' "$vehicle"
line=$(grep -n '^major_cycle = "fast"' "$vehicle" | cut -d: -f1)
[ -n "$line" ] || fail "no major_cycle line to break in vehicle.toml"
status=0
out=$("$@" "${args[@]}" --check-config 2>&1) || status=$?
[ "$status" = 2 ] || fail "a bad vehicle file: exit $status, expected 2: $out"
[[ $out == *"vehicle.toml:$line"* ]] || fail "a bad vehicle file: '$out' does not name vehicle.toml:$line"
echo "bad vehicle file: exit 2: $out"
