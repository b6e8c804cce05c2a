#!/usr/bin/env bash
# The down-counter node driven by can-utils, an independent peer, inside the rig:
#   tests/rig/vcan-run tests/rig/drivers-cansend.sh [BUILD_DIR]     (default BUILD_DIR: build)
# flatfloor-can-devices runs the node on vcan0; cansend loads a channel, sends SYNCs, bad frames
# (a channel out of range, a wrong length, an unknown identifier in the node's range) and a CAN
# error frame reporting bus-off; candump records the node's answers. Checks: the status after the
# load shows channel 1 on and 1 command accepted; after bus-off the node made its outputs safe;
# the bad frames were counted and never acted on (docs/can.md).
set -euo pipefail

name=drivers-cansend
. "$(dirname "${BASH_SOURCE[0]}")/peer-lib.sh"
peer_build_dir "${1:-}"
peer_require flatfloor-can-devices -- candump cansend stdbuf
tool=$build/bin/flatfloor-can-devices

# listening LIST ID: waits (20 s at most) until a raw socket filters vcan0 for ID in the kernel's
# receive list LIST (sff: one 11-bit ID; all: no filter, ID 000).
listening() {
  local deadline=$((SECONDS + 20))
  until grep -Eq "^ +vcan0 +$2 +[0-9a-f]+ .* raw\$" "/proc/net/can/rcvlist_$1"; do
    ((SECONDS < deadline)) || fail "no socket listening on vcan0 $2 within 20 s"
    sleep 0.05
  done
}
# logged PATTERN: waits (10 s at most) until candump has logged a frame matching PATTERN.
logged() {
  local deadline=$((SECONDS + 10))
  until grep -q "$1" "$work/dump.log"; do
    ((SECONDS < deadline)) || { cat "$work/dump.log"; fail "candump did not log $1 within 10 s"; }
    sleep 0.05
  done
}

stdbuf -oL candump -L vcan0 >"$work/dump.log" &
pids+=($!)
listening all 000
# 7 frames reach the node: the load, two SYNCs, three bad frames, the error frame. Its SYNC
# watchdog is set long, so that only the error frame can turn the thruster off (each cansend takes
# a good part of a second in the emulated guest).
"$tool" node --interface vcan0 --kind counters --frames 7 --timeout 30 --tick-us 1000 --sync-timeout-ms 60000 \
  >"$work/node.json" &
node=$!
pids+=($node)
listening sff 080

cansend vcan0 210#01601E               # CTR_LOAD: channel 1 for 0x1E60 = 7776 ticks of 1 ms
cansend vcan0 080#01                   # SYNC 1
logged '190#0100000000010001'          # CTR_STATUS: channel 1 on, 1 accepted, SYNC 1
cansend vcan0 210#290500               # channel 41: out of range
cansend vcan0 210#0105                 # DLC 2: wrong length
cansend vcan0 410#01                   # RPDO3 of node 0x10: an identifier it does not use
cansend vcan0 20000040#0000000000000000  # error frame, class bus-off: the node goes safe
cansend vcan0 080#02                   # SYNC 2
logged '190#0000000000010002'          # all off, still 1 accepted, SYNC 2
wait "$node" || fail "the node failed"
cat "$work/dump.log"
cat "$work/node.json"
want='"received": 7, "accepted": 1, "bad_length": 1, "unknown_id": 1, "out_of_range": 1, "syncs": 2, "sync_timeouts": 0, "error_frames": 1, "bus_off": 1, "remaining": {}'
grep -qF "$want" "$work/node.json" || fail "node counters: expected $want"
grep -q '710#00' "$work/dump.log" || fail "no boot-up heartbeat"
"$tool" decode "$work/dump.log" >"$work/decoded"
cat "$work/decoded"
grep -q 'CTR_STATUS ON_MASK=1 ACCEPTED=1 SYNC_COUNTER=1' "$work/decoded" || fail "decoder: no status after the load"
grep -q 'CTR_LOAD CH_A=1 COUNT_A=7776' "$work/decoded" || fail "decoder: no load"
echo "drivers-cansend: 1 passed, 0 failed"
