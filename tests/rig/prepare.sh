#!/usr/bin/env bash
# Prepares the vcan rig's guest: a Debian kernel and an initramfs (busybox-static, the CAN and 9p
# modules, tests/rig/guest-init as /init), cached under build/rig/ (or $FLATFLOOR_RIG_CACHE).
# Prints two lines on stdout: the kernel image and the initramfs. Rebuilds only what is missing.
#
# The kernel comes from Debian's linux-image-amd64 (6.1): from /boot and /lib/modules when that
# package is installed on the host, otherwise from the .deb fetched with `apt-get download` and
# unpacked into the cache. It is only a file for qemu; nothing is installed on the host.
set -euo pipefail

here=$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")
project=$(cd "$here/../.." && pwd -P)
cache=${FLATFLOOR_RIG_CACHE:-$project/build/rig}
export PATH=$PATH:/usr/sbin:/sbin  # modprobe, depmod

# modprobe resolves their dependencies (can-dev, virtio, virtio_ring, 9pnet, netfs, fscache, ...).
modules=(virtio_pci 9pnet_virtio 9p can can-raw can-dev vcan vxcan can-isotp can-bcm can-gw sch_tbf)

die() { echo "vcan-rig prepare: $*" >&2; exit 1; }

for tool in busybox modprobe depmod cpio gzip dpkg-deb sha256sum flock; do
  command -v "$tool" >/dev/null || die "'$tool' not found; run tools/setup.sh (it installs busybox-static, kmod, cpio)"
done
busybox=$(command -v busybox)
"$busybox" --list >/dev/null || die "$busybox does not run"
# A dynamically linked busybox would need the host's libc inside the initramfs.
if command -v ldd >/dev/null && ldd "$busybox" 2>&1 | grep -q '=>'; then
  die "$busybox is dynamically linked; the initramfs needs busybox-static"
fi

kernel_version() {
  if [ -n "${FLATFLOOR_RIG_KERNEL:-}" ]; then echo "$FLATFLOOR_RIG_KERNEL"; return; fi
  local pkg cached
  # The host's installed linux-image-amd64 wins; then the newest cached kernel, so that runs stay
  # the same until the cache is removed (and asking apt costs a second); then apt's candidate.
  pkg=$(dpkg-query -W -f='${Depends}' linux-image-amd64 2>/dev/null | grep -o 'linux-image-[0-9][^ ,]*' | head -n1 || true)
  if [ -n "$pkg" ]; then echo "${pkg#linux-image-}"; return; fi
  cached=$(find "$cache" -maxdepth 2 -path "$cache/kernel-*/complete" 2>/dev/null | sed 's|.*/kernel-||; s|/complete$||' | sort -V | tail -n1)
  if [ -n "$cached" ]; then echo "$cached"; return; fi
  pkg=$(apt-cache depends linux-image-amd64 2>/dev/null | awk '$1 == "Depends:" && $2 ~ /^linux-image-[0-9]/ { print $2; exit }' || true)
  [ -n "$pkg" ] || die "cannot tell which kernel to use: apt knows no linux-image-amd64 (run apt-get update)"
  echo "${pkg#linux-image-}"
}

# Linux boot protocol: setup_sects at 0x1f1; the protected-mode part starts at (setup_sects+1)*512
# and its header holds payload_offset and payload_length at 0x248 and 0x24c (little-endian).
elf_from_bzimage() {
  local bz=$1 out=$2 sects start poff plen
  le() { od -An -t u"$2" -j "$1" -N "$2" --endian=little "$bz" | tr -d ' '; }
  sects=$(le $((0x1f1)) 1)
  start=$(((sects + 1) * 512))
  poff=$(le $((0x248)) 4) plen=$(le $((0x24c)) 4)
  dd if="$bz" iflag=skip_bytes,count_bytes skip=$((start + poff)) count="$plen" bs=1M status=none |
    xz -dc --single-stream >"$out" 2>/dev/null || return 1
  [ "$(head -c 4 "$out")" = $'\x7fELF' ]
}

kver=$(kernel_version)
kdir=$cache/kernel-$kver
mkdir -p "$cache"
temps=()
trap 'rm -rf "${temps[@]}"' EXIT
exec 9>"$cache/.lock"
flock 9  # several vcan-run at once must not build the same cache entry twice

# The entry records the module list it was built with, so adding a module rebuilds it.
if [ "$(cat "$kdir/complete" 2>/dev/null)" != "${modules[*]}" ]; then
  tmp=$(mktemp -d "$cache/.kernel-$kver.XXXXXX")
  temps+=("$tmp")
  if [ -f "/boot/vmlinuz-$kver" ] && [ -f "/lib/modules/$kver/modules.dep" ]; then
    root=/
  else
    echo "vcan-rig prepare: fetching linux-image-$kver with apt-get download" >&2
    sandbox=()
    [ "$(id -u)" -ne 0 ] || sandbox=(-o APT::Sandbox::User=root)  # _apt cannot write into our dir
    (cd "$tmp" && apt-get download -qq "${sandbox[@]}" "linux-image-$kver" >&2) ||
      die "apt-get download linux-image-$kver failed (is the Debian package registry reachable? apt-get update done?)"
    root=$tmp/root
    dpkg-deb -x "$tmp"/linux-image-"$kver"_*.deb "$root" || die "cannot unpack linux-image-$kver"
    depmod -b "$root" "$kver" || die "depmod for $kver failed"
  fi
  [ -f "$root/boot/vmlinuz-$kver" ] || die "no $root/boot/vmlinuz-$kver in linux-image-$kver"
  mkdir -p "$tmp/kernel/modules"
  # Under TCG, the bzImage spends ~4 s in BIOS, real mode and xz decompression. A kernel built with
  # PVH (Debian's is) boots straight from its uncompressed ELF image: unpack the bzImage's payload.
  bz=$root/boot/vmlinuz-$kver
  if grep -qx 'CONFIG_PVH=y' "$root/boot/config-$kver" 2>/dev/null && command -v xz >/dev/null &&
    elf_from_bzimage "$bz" "$tmp/kernel/vmlinux"; then
    ln -s vmlinux "$tmp/kernel/image"
  else
    echo "vcan-rig prepare: booting the compressed bzImage (no PVH or no xz): about 4 s slower" >&2
    cp "$bz" "$tmp/kernel/vmlinuz"
    ln -s vmlinuz "$tmp/kernel/image"
  fi
  deps=$(modprobe -a -d "$root" -S "$kver" --show-depends "${modules[@]}") ||
    die "modprobe cannot resolve ${modules[*]} in $kver"
  # --show-depends prints each module after its dependencies: that order is the load order.
  while read -r verb path _; do
    [ "$verb" = insmod ] || continue
    name=$(basename "$path")
    grep -qxF "$name" "$tmp/kernel/load-order" 2>/dev/null && continue
    cp "$path" "$tmp/kernel/modules/$name"
    echo "$name" >>"$tmp/kernel/load-order"
  done <<<"$deps"
  echo "${modules[*]}" >"$tmp/kernel/complete"
  rm -rf "$kdir"
  mv "$tmp/kernel" "$kdir"
fi

# The initramfs is keyed by the kernel and by everything that goes into it, so editing the guest's
# init or this script rebuilds it.
key=$( { sha256sum "$here/guest-init" "$here/prepare.sh" "$busybox" | cut -d' ' -f1; cat "$kdir/load-order"; } |
  sha256sum | cut -c1-12)
initrd=$cache/initramfs-$kver-$key.cpio.gz
if [ ! -f "$initrd" ]; then
  tmp=$(mktemp -d "$cache/.initramfs.XXXXXX")
  temps+=("$tmp")
  tree=$tmp/tree
  mkdir -p "$tree"/{bin,dev,etc,proc,sys,newroot,lib/modules}
  cp "$busybox" "$tree/bin/busybox"
  cp "$kdir"/modules/*.ko "$tree/lib/modules/"
  cp "$kdir/load-order" "$tree/etc/modules"
  cp "$here/guest-init" "$tree/init"
  chmod 755 "$tree/init" "$tree/bin/busybox"
  (cd "$tree" && find . | LC_ALL=C sort | cpio -o -H newc -R 0:0 --quiet) | gzip -n -1 >"$tmp/initramfs"
  rm -f "$cache"/initramfs-"$kver"-*.cpio.gz  # stale keys of the same kernel
  mv "$tmp/initramfs" "$initrd"
fi

echo "$kdir/image"
echo "$initrd"
