#!/usr/bin/env bash
# A candump capture of a real exchange between the drivers and the node emulators, checked against
# the DBC, inside the rig:
#   tests/rig/vcan-run tests/rig/drivers-candump.sh [BUILD_DIR]     (default BUILD_DIR: build)
# candump records vcan0 while test_drivers_vcan runs its conversations (the executive's major
# cycles on CAN among them); flatfloor-can-devices decode names every frame; drivers-candump-check
# decodes each device frame again with an independent DBC reader (tests/drivers/dbc.hpp) and
# requires the two to agree, and every message of the device set to have been seen.
set -euo pipefail

name=drivers-candump
. "$(dirname "${BASH_SOURCE[0]}")/peer-lib.sh"
peer_build_dir "${1:-}"
peer_require test_drivers_vcan flatfloor-can-devices drivers-candump-check -- candump

candump -L vcan0 >"$work/exchange.log" &
dump=$!
pids+=("$dump")
deadline=$((SECONDS + 20))
until grep -Eq '^ +vcan0 +000 +[0-9a-f]+ .* raw$' /proc/net/can/rcvlist_all; do
  ((SECONDS < deadline)) || fail "candump not listening within 20 s"
  sleep 0.05
done
"$build/bin/test_drivers_vcan" \
  --gtest_filter='VcanConversation.AFullCycle*:VcanConversation.DownCounters*:VcanConversation.Dacs*:VcanConversation.Resolvers*:VcanExecutiveOnCan.*' \
  >"$work/test.log" || { cat "$work/test.log"; fail "test_drivers_vcan failed"; }
kill -TERM "$dump"
wait "$dump" || true
dump=
echo "captured $(wc -l <"$work/exchange.log") frames"
"$build/bin/flatfloor-can-devices" decode "$work/exchange.log" >"$work/decoded"
head -40 "$work/decoded"
tail -1 "$work/decoded"
"$build/bin/drivers-candump-check" "$project/config/flatfloor.dbc" "$work/exchange.log" | tee "$work/check"
for m in SYNC CTR_LOAD CTR_CONTROL CTR_STATUS CTR_READBACK DAC_SET DAC_OUTPUT RES_ANGLE IMU_SAMPLE \
  NAV_FIX EMCY_CTR HEARTBEAT_CTR HEARTBEAT_DAC HEARTBEAT_RES HEARTBEAT_IMU HEARTBEAT_NAV; do
  grep -Eq "messages seen:.* $m( |\$)|messages seen: $m( |\$)" "$work/check" || fail "no $m in the capture"
done
echo "drivers-candump: 1 passed, 0 failed"
