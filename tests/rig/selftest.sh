#!/usr/bin/env bash
# The vcan rig's self-test: proves that real SocketCAN works where tests/rig/vcan-run puts its
# command. Run it there:   tests/rig/vcan-run tests/rig/selftest.sh
# (tests/rig/suites.sh runs this with the other suites in one boot, under tests/rig/check.sh.)
# Checks: vcan0/vcan1 exist and are up, the CAN modules are there, candump/cansend exchange SFF and
# EFF frames, an error frame sent from a raw socket reaches only receivers that asked for it
# (CAN_RAW_ERR_FILTER) and candump -e decodes it, isotpsend/isotprecv exchange a multi-frame PDU
# (checked frame by frame in a candump log), can-gw routes vcan0 to vcan1, the project is writable.
set -euo pipefail

if [ -z "${FLATFLOOR_RIG:-}" ]; then
  echo "selftest: run me inside the rig: tests/rig/vcan-run tests/rig/selftest.sh" >&2
  exit 2
fi
for tool in ip candump cansend isotpsend isotprecv cangw python3; do
  command -v "$tool" >/dev/null || { echo "selftest: '$tool' not found (tools/setup.sh installs can-utils)" >&2; exit 2; }
done

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# Each check runs in a subshell, where set -e does not hold (it is an if's condition): so every
# step that matters ends in "|| fail", and the subshell stops the receivers it started.
pids=()
stop_receivers() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
}
passed=0 failed=0
check() {
  local name=$1 t0 ms
  shift
  t0=$(date +%s%N)
  if (trap stop_receivers EXIT && "$@") >"$work/$name.log" 2>&1; then
    ms=$((($(date +%s%N) - t0) / 1000000))
    echo "ok   $name (${ms} ms)"
    passed=$((passed + 1))
  else
    echo "FAIL $name"
    sed 's/^/     /' "$work/$name.log"
    failed=$((failed + 1))
  fi
}

fail() { echo "$*" >&2; exit 1; }

# Builtins only: under TCG every fork and exec costs tens of milliseconds.
in_rcvlist() {
  local line
  while IFS= read -r line; do [[ $line =~ $2 ]] && return 0; done <"$1"
  return 1
}

# wait_listening PID LIST DEV ID IDENT: polls until receiver PID's socket, filtering DEV for ID (hex
# as /proc prints it: 3 digits SFF, 8 digits EFF), is in the kernel's receive list LIST (all, fil,
# sff, eff, err, inv): from then on a frame sent cannot be missed. Fails if PID ends first.
wait_listening() {
  local pid=$1 list=$2 dev=$3 id=$4 ident=$5 deadline=$((SECONDS + 20))
  until in_rcvlist "/proc/net/can/rcvlist_$list" "^ +$dev +$id +[0-9a-f]+ .* $ident\$"; do
    kill -0 "$pid" 2>/dev/null || fail "the $ident receiver for $dev $id ended before listening"
    ((SECONDS < deadline)) || fail "timed out after 20s waiting for the $ident receiver for $dev $id"
    sleep 0.05
  done
}

# Starts a background receiver and remembers it for cleanup.
bg() {
  "$@" &
  pids+=($!)
}

t_interfaces() {
  local i link
  for i in vcan0 vcan1; do
    link=$(ip -details link show "$i") || fail "no interface $i"
    echo "$link"
    [[ $link == *" vcan "* ]] || fail "$i is not a vcan device"
    [[ $link =~ \<([^>]*,)?UP[,\>] ]] || fail "$i is not up"
  done
}

t_modules() {
  local m loaded builtin
  builtin=/lib/modules/$(uname -r)/modules.builtin
  loaded=" $(cut -d' ' -f1 /proc/modules | tr '\n' ' ')"
  for m in can can_raw can_dev vcan can_isotp can_bcm can_gw; do
    [[ $loaded == *" $m "* ]] || grep -Eqs "/${m//_/[-_]}\.ko\$" "$builtin" || fail "module $m is not loaded"
  done
}

t_candump_cansend() {
  bg candump -L -n 1 -T 20000 vcan0,123:7FF >"$work/sff.log"
  local sff=$!
  bg candump -L -n 1 -T 20000 vcan1,1ABCDEF0:1FFFFFFF >"$work/eff.log"
  local eff=$!
  wait_listening "$sff" fil vcan0 123 raw
  wait_listening "$eff" fil vcan1 1abcdef0 raw
  cansend vcan1 1ABCDEF0#0102030405060708 || fail "cansend on vcan1 failed"
  cansend vcan0 123#DEADBEEF || fail "cansend on vcan0 failed"
  wait "$sff" || fail "candump on vcan0 received nothing"
  wait "$eff" || fail "candump on vcan1 received nothing"
  cat "$work/sff.log" "$work/eff.log"
  grep -Eq '^\([0-9]+\.[0-9]+\) vcan0 123#DEADBEEF$' "$work/sff.log" || fail "vcan0: expected 123#DEADBEEF"
  grep -Eq '^\([0-9]+\.[0-9]+\) vcan1 1ABCDEF0#0102030405060708$' "$work/eff.log" ||
    fail "vcan1: expected 1ABCDEF0#0102030405060708"
}

t_error_frame() {
  # candump as an independent peer: no data frames (0~0 matches none), every error class.
  bg candump -e -n 1 -T 20000 'vcan0,0~0,#1FFFFFFF' >"$work/err.log"
  local dump=$!
  wait_listening "$dump" err vcan0 000 raw
  python3 - <<'EOF' || fail "the raw-socket error frame exchange failed"
import socket, struct

FMT = "=IB3x8s"  # struct can_frame
CAN_RAW_ERR_FILTER = getattr(socket, "CAN_RAW_ERR_FILTER", 2)  # linux/can/raw.h; Python lacks it
CAN_ERR_CRTL, CAN_ERR_BUSOFF = 0x04, 0x40
CAN_ERR_CRTL_RX_PASSIVE, CAN_ERR_CRTL_TX_PASSIVE = 0x10, 0x20

def raw(err_mask=None, filters=True):
    s = socket.socket(socket.AF_CAN, socket.SOCK_RAW, socket.CAN_RAW)
    if err_mask is not None:
        s.setsockopt(socket.SOL_CAN_RAW, CAN_RAW_ERR_FILTER, struct.pack("=I", err_mask))
    if not filters:  # no data frames at all
        s.setsockopt(socket.SOL_CAN_RAW, socket.CAN_RAW_FILTER, b"")
    s.settimeout(10)
    s.bind(("vcan0",))
    return s

err_rx = raw(err_mask=socket.CAN_ERR_MASK, filters=False)
plain_rx = raw()
tx = raw()

err_id = socket.CAN_ERR_FLAG | CAN_ERR_CRTL | CAN_ERR_BUSOFF
data = bytes([0, CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE, 0, 0, 0, 0, 0, 0])
tx.send(struct.pack(FMT, err_id, 8, data))
tx.send(struct.pack(FMT, 0x321, 2, b"\x11\x22"))

can_id, dlc, got = struct.unpack(FMT, err_rx.recv(16))
print(f"error receiver: id {can_id:08x} dlc {dlc} data {got.hex()}")
assert can_id == err_id, f"error frame id {can_id:08x}, sent {err_id:08x}"
assert got == data, "error frame data differs"

# A socket without CAN_RAW_ERR_FILTER must not see the error frame: its first frame is 0x321.
can_id, dlc, got = struct.unpack(FMT, plain_rx.recv(16))
print(f"plain receiver: id {can_id:08x} dlc {dlc}")
assert can_id == 0x321 and got[:dlc] == b"\x11\x22", f"plain receiver got {can_id:08x} first"
EOF
  wait "$dump" || fail "candump -e received no error frame"
  cat "$work/err.log"
  grep -q 'ERRORFRAME' "$work/err.log" || fail "candump did not print an ERRORFRAME"
  grep -q 'bus-off' "$work/err.log" || fail "candump did not decode bus-off"
}

t_isotp() {
  # 100 bytes: a first frame, 14 consecutive frames and one flow control frame.
  local payload
  payload=$(for ((i = 0; i < 100; i++)); do printf '%02X ' $(((i * 37 + 11) % 256)); done)
  bg candump -L -n 16 -T 20000 vcan0 >"$work/isotp.log"
  local dump=$!
  bg isotprecv -s 7E8 -d 7E0 vcan0 >"$work/isotp.rx"
  local recv=$!
  wait_listening "$dump" all vcan0 000 raw
  wait_listening "$recv" sff vcan0 7e0 isotp
  echo "$payload" | isotpsend -b -s 7E0 -d 7E8 vcan0 || fail "isotpsend failed"
  wait "$recv" || fail "isotprecv failed"
  wait "$dump" || fail "candump did not log 16 frames"
  cat "$work/isotp.log"
  [ "$(tr -s ' \n' ' ' <"$work/isotp.rx" | sed 's/ $//')" = "${payload% }" ] ||
    fail "isotprecv got '$(cat "$work/isotp.rx")', sent '$payload'"
  # On the wire: first frame (PCI 1, length 0x064, 6 bytes), flow control (PCI 3) from the
  # receiver, then consecutive frames (PCI 2, sequence 1..F,0..) carrying the other 94 bytes.
  local hex frames cf seq=1 rest=""
  hex=$(tr -d ' ' <<<"$payload")
  frames=$(sed -E 's/^\([0-9.]+\) vcan0 //' "$work/isotp.log")
  [ "$(sed -n 1p <<<"$frames")" = "7E0#1064${hex:0:12}" ] || fail "frame 1 is not the first frame 7E0#1064${hex:0:12}"
  grep -Eq '^7E8#30' <<<"$(sed -n 2p <<<"$frames")" || fail "frame 2 is not a flow control frame 7E8#30..."
  while read -r cf; do
    [ "${cf:0:6}" = "7E0#2$(printf '%X' $((seq % 16)))" ] || fail "consecutive frame $seq is '$cf'"
    rest+=${cf:6}
    seq=$((seq + 1))
  done < <(sed -n '3,$p' <<<"$frames")
  ((seq == 15)) || fail "expected 14 consecutive frames, got $((seq - 1))"
  [ "$rest" = "${hex:12}" ] || fail "consecutive frames carry '$rest', expected '${hex:12}'"
}

t_can_gw() {
  # Only this rule is added and deleted: natively, the host may have rules of its own.
  cangw -A -s vcan0 -d vcan1 -e -f 555:7FF || fail "cangw could not add a vcan0 -> vcan1 rule"
  bg candump -L -n 1 -T 20000 vcan1,555:7FF >"$work/gw.log"
  local dump=$!
  wait_listening "$dump" fil vcan1 555 raw
  cansend vcan0 555#AA55 || fail "cansend on vcan0 failed"
  local rc=0
  wait "$dump" || rc=$?
  cangw -D -s vcan0 -d vcan1 -e -f 555:7FF
  ((rc == 0)) || fail "nothing routed from vcan0 to vcan1"
  cat "$work/gw.log"
  grep -Eq ' vcan1 555#AA55$' "$work/gw.log" || fail "vcan1: expected 555#AA55 routed by can-gw"
}

t_project_writable() {
  local f
  f=$(mktemp -p . .rig-selftest.XXXXXX) || fail "cannot create a file in the project $PWD"
  echo written >"$f" || fail "cannot write $PWD/$f"
  rm -f "$f" || fail "cannot remove $PWD/$f"
}

echo "selftest: in the rig ($FLATFLOOR_RIG), kernel $(uname -r), project $PWD"
check interfaces t_interfaces
check modules t_modules
check candump-cansend t_candump_cansend
check error-frame t_error_frame
check isotp-multiframe t_isotp
check can-gw t_can_gw
check project-writable t_project_writable
echo "selftest: $passed passed, $failed failed"
((failed == 0))
