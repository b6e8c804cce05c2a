#!/usr/bin/env bash
# flatfloor-link encode piped into flatfloor-link decode, for each transport, plus garbage, a
# frame of an unknown type and an unreadable file. Usage: cli_roundtrip.sh PATH/TO/flatfloor-link
set -euo pipefail
link=$1
failed=0
expect() {  # expect NAME WANT GOT
  if [ "$2" != "$3" ]; then
    echo "FAIL $1"
    echo "  want: $2"
    echo "  got:  $3"
    failed=1
  else
    echo "ok   $1"
  fi
}
# Raw bytes from encode's hex: what a serial line would carry.
unhex() { local b; for b in $(cat); do printf "\\x$b"; done; }

words=5000,12345,6789,300,-1000,500,1
json='{"type": "command", "seq": 42, "words": [5000, 12345, 6789, 300, -1000, 500, 1]}'

hex=$("$link" encode --transport serial --type command --seq 42 --words "$words")
expect serial-hex "00 03 10 07 0E 2A 13 88 30 39 1A 85 01 2C FC 18 01 F4 06 01 BA DE B5 70 00" "$hex"
out=$(echo "$hex" | "$link" decode --transport serial --hex)
expect serial-hex-decode "$json" "$(sed -n 1p <<<"$out")"
expect serial-hex-counters 1 "$(grep -c '"counters": {"accepted": 1, "bad_crc": 0' <<<"$out")"

out=$(echo "$hex" | unhex | "$link" decode --transport serial)
expect serial-raw-decode "$json" "$(sed -n 1p <<<"$out")"

# Garbage before, a bit flip inside a second copy, then a good frame: one bad CRC, two frames in.
bad=$(sed 's/^00 03 10 07 0E 2A/00 03 10 07 0E 2B/' <<<"$hex")
next=$("$link" encode --transport serial --type stop --seq 43)
out=$( { printf '\x11\x22\x33'; echo "$hex" | unhex; echo "$bad" | unhex; echo "$next" | unhex; } |
  "$link" decode --transport serial)
expect garbage-frames 2 "$(grep -c '"type"' <<<"$out")"
expect garbage-stop '{"type": "stop", "seq": 43, "words": []}' "$(sed -n 2p <<<"$out")"
expect garbage-counters 1 "$(grep -c '"accepted": 2, "bad_crc": 1, "framing": 1,' <<<"$out")"

log=$("$link" encode --transport can --type command --seq 42 --words "$words")
expect can-log "(0.000000) vcan0 100#10161007002A1388" "$(sed -n 1p <<<"$log")"
out=$("$link" decode --transport can <<<"$log")
expect can-decode "$json" "$(sed -n 1p <<<"$out")"
tele=$("$link" encode --transport can --type telemetry --seq 1 --words 1,2,3,4,5,6,0,0,9,0,0,0,0,0,0,0,0,0,1,2)
expect can-telemetry-id 7 "$(grep -c ' 101#' <<<"$tele")"
out=$("$link" decode --transport can <<<"$tele
not a candump line")
expect can-telemetry '{"type": "telemetry", "seq": 1, "words": [1, 2, 3, 4, 5, 6, 0, 0, 9, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 2]}' "$(sed -n 1p <<<"$out")"
expect can-bad-line 1 "$(grep -c '"bad_lines": 1}' <<<"$out")"

pdu=$("$link" encode --transport isotp --type command --seq 42 --words "$words")
expect isotp-decode "$json" "$("$link" decode --transport isotp <<<"$pdu" | sed -n 1p)"

# Protocol version 1's telemetry (18 words, without the limit flags and the hold cause).
out=$("$link" encode --transport serial --type telemetry --seq 1 --words 1,2,3,4,5,6,0,0,9,0,0,0,0,0,0,0,0,0 | "$link" decode --hex)
expect version-1-telemetry 1 "$(grep -c '^{"counters": {"accepted": 0, .*"reject": 1,' <<<"$out")"

out=$("$link" encode --transport serial --type 0x7e --seq 1 --words 1 | "$link" decode --hex)
expect unknown-type 1 "$(grep -c '^{"counters": {"accepted": 0, .*"reject": 1,' <<<"$out")"

rc=0
"$link" decode /nonexistent/capture 2>/dev/null || rc=$?
expect unreadable-file 1 "$rc"
rc=0
"$link" encode --type command --words 1,x 2>/dev/null || rc=$?
expect bad-words 2 "$rc"
rc=0
"$link" encode --transport x --type command --words 1 2>/dev/null || rc=$?
expect bad-transport-is-2-not-cli11s-105 2 "$rc"

# Frames on a stdout that cannot take them are a failure, not exit 0. Only the character device:
# the shell opens it for writing, which leaves a device as it is.
if [ -c /dev/full ]; then
  rc=0
  "$link" encode --type command --seq 1 --words "$words" >/dev/full 2>/dev/null || rc=$?
  expect encode-to-full-stdout 1 "$rc"
  rc=0
  echo "$hex" | "$link" decode --hex >/dev/full 2>/dev/null || rc=$?
  expect decode-to-full-stdout 1 "$rc"
fi
exit $failed
