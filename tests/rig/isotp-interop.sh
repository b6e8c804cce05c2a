#!/usr/bin/env bash
# The link's userspace ISO-TP (src/link/isotp.cpp) against the kernel's, with can-utils as the
# independent peer. Run inside the rig:
#   tests/rig/vcan-run tests/rig/isotp-interop.sh [BUILD_DIR]       (default BUILD_DIR: build)
# Checks, on vcan0 with the default identifiers of config/link.toml (uplink 0x100, downlink 0x101):
#   up-to-isotprecv    flatfloor-link send (mainframe) -> isotprecv: the PDU is the link frame
#                      that flatfloor-link encode prints, byte for byte;
#   down-to-isotprecv  the same for a 48-byte telemetry frame from TOM-B's side;
#   isotpsend-to-link  isotpsend -> flatfloor-link receive (TOM-B): the frame is accepted;
#   padded-frames      isotpsend with padding (-p AA:AA) -> flatfloor-link receive: accepted;
#   candump-decode     a candump log of a real exchange, decoded by flatfloor-link decode.
set -euo pipefail

name=isotp-interop
. "$(dirname "${BASH_SOURCE[0]}")/peer-lib.sh"
peer_build_dir "${1:-}"
peer_require flatfloor-link -- candump isotpsend isotprecv
link=$build/bin/flatfloor-link

command_words=5000,12345,6789,300,-1000,500,1
command_json='{"type": "command", "seq": 7, "words": [5000, 12345, 6789, 300, -1000, 500, 1]}'
telemetry_words=5000,12345,6789,300,-1000,500,0,0,1234,0,0,1233,0,0,0,1,0,0,0,0

normal() { tr -s ' \n' ' ' | sed 's/^ //; s/ $//'; }
start() {
  "$@" &
  pids+=($!)
}
# listening LIST ID IDENT: waits (20 s at most) until a socket of kind IDENT (raw, isotp) filters
# vcan0 for ID in the kernel's receive list LIST (sff: one 11-bit ID; all: no filter, ID 000): a
# frame sent after that cannot be missed.
listening() {
  local deadline=$((SECONDS + 20))
  until grep -Eq "^ +vcan0 +$2 +[0-9a-f]+ .* $3\$" "/proc/net/can/rcvlist_$1"; do
    ((SECONDS < deadline)) || fail "no $3 socket listening on vcan0 $2 within 20 s"
    sleep 0.05
  done
}

passed=0 failed=0
check() {
  local name=$1
  shift
  if ("$@") >"$work/$name.log" 2>&1; then
    echo "ok   $name"
    passed=$((passed + 1))
  else
    echo "FAIL $name"
    sed 's/^/     /' "$work/$name.log"
    failed=$((failed + 1))
  fi
}

# to_isotprecv ROLE TX RX TYPE WORDS: flatfloor-link sends as ROLE; isotprecv, bound the other way
# round, must print exactly the frame's bytes.
to_isotprecv() {
  local role=$1 tx=$2 rx=$3 type=$4 words=$5
  start isotprecv -s "$rx" -d "$tx" vcan0 >"$work/rx"
  local recv=$!
  listening sff "$tx" isotp
  "$link" send --transport can --interface vcan0 --role "$role" --type "$type" --seq 7 \
    --words "$words" --timeout 10 || fail "flatfloor-link send failed"
  wait "$recv" || fail "isotprecv failed"
  local want got
  want=$("$link" encode --transport isotp --type "$type" --seq 7 --words "$words" | normal)
  got=$(normal <"$work/rx")
  echo "isotprecv: $got"
  [ "$got" = "$want" ] || fail "isotprecv got '$got', expected '$want'"
  "$link" decode --transport isotp "$work/rx" >"$work/decoded"
  grep -q "^{\"type\": \"$type\", \"seq\": 7" "$work/decoded" ||
    fail "flatfloor-link decode does not accept what isotprecv received: $(cat "$work/decoded")"
}

# from_isotpsend [ISOTPSEND OPTIONS]: isotpsend sends a command frame; flatfloor-link receives it.
from_isotpsend() {
  start "$link" receive --transport can --interface vcan0 --role tom-b --count 1 --timeout 20 \
    >"$work/received"
  local recv=$!
  listening sff 100 raw
  "$link" encode --transport isotp --type command --seq 7 --words "$command_words" |
    isotpsend -b "$@" -s 100 -d 101 vcan0 || fail "isotpsend failed"
  wait "$recv" || fail "flatfloor-link receive failed"
  cat "$work/received"
  [ "$(head -1 "$work/received")" = "$command_json" ] || fail "flatfloor-link did not accept the frame"
  grep -q '"accepted": 1,' "$work/received" || fail "counters do not show one accepted frame"
}

t_up() { to_isotprecv mainframe 100 101 command "$command_words"; }
t_down() { to_isotprecv tom-b 101 100 telemetry "$telemetry_words"; }
t_from() { from_isotpsend; }
t_padded() { from_isotpsend -p AA:AA; }

t_candump() {
  start candump -L -n 5 -T 20000 vcan0 >"$work/exchange.log"
  local dump=$!
  listening all 000 raw
  start isotprecv -s 101 -d 100 vcan0 >/dev/null
  listening sff 100 isotp
  "$link" send --transport can --interface vcan0 --type command --seq 7 --words "$command_words" \
    --timeout 10 || fail "flatfloor-link send failed"
  wait "$dump" || fail "candump did not log the 5 frames (FF, FC, 3 CF)"
  cat "$work/exchange.log"
  "$link" decode --transport can "$work/exchange.log" >"$work/decoded"
  cat "$work/decoded"
  [ "$(head -1 "$work/decoded")" = "$command_json" ] || fail "the capture does not decode to the command"
  grep -q '"accepted": 1, "bad_crc": 0, "framing": 0' "$work/decoded" || fail "unexpected counters"
  grep -q '"isotp_malformed": 0' "$work/decoded" || fail "the dissector found malformed ISO-TP"
}

check up-to-isotprecv t_up
check down-to-isotprecv t_down
check isotpsend-to-link t_from
check padded-frames t_padded
check candump-decode t_candump
echo "isotp-interop: $passed passed, $failed failed"
((failed == 0))
