#!/usr/bin/env bash
# Times the README's first command as a new user meets it: in a fresh Debian 12 (minbase,
# debootstrap) root folder, on a clone of this repository's HEAD, with nothing installed and an
# empty compiler cache, `scripts/setup.sh` then `build/blobflow run` on the default scene.
# Prints the seconds of each and in all. Needs root, debootstrap and the Debian mirror.
#   scripts/fresh_machine.sh DIR     DIR must not exist; it is left for a look (remove it after)
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -ne 1 ]; then echo "usage: scripts/fresh_machine.sh DIR" >&2; exit 2; fi
root=$1
if [ -e "$root" ]; then echo "fresh_machine: $root exists" >&2; exit 2; fi
if [ "$(id -u)" -ne 0 ]; then echo "fresh_machine: needs root (debootstrap, chroot)" >&2; exit 2; fi

debootstrap --variant=minbase bookworm "$root" http://deb.debian.org/debian >/dev/null
# The suites a Debian 12 installation has, as on this machine.
cat >"$root/etc/apt/sources.list" <<'EOF'
deb http://deb.debian.org/debian bookworm main
deb http://deb.debian.org/debian bookworm-updates main
deb http://deb.debian.org/debian-security bookworm-security main
EOF
cp /etc/resolv.conf "$root/etc/resolv.conf"
git clone -q . "$root/root/blobflow"
mount -t proc proc "$root/proc"
mount -t sysfs sys "$root/sys"
mount --bind /dev "$root/dev"
mount --bind /dev/pts "$root/dev/pts"
trap 'umount "$root/dev/pts" "$root/dev" "$root/sys" "$root/proc"' EXIT

# The clock is read outside the root: a minbase system has no python3 or bc to subtract with.
inside() {
  chroot "$root" /usr/bin/env -i HOME=/root PATH=/usr/sbin:/usr/bin:/sbin:/bin LANG=C.UTF-8 \
    bash -c "cd /root/blobflow && $1"
}
start=$(date +%s.%N)
inside "scripts/setup.sh"
built=$(date +%s.%N)
inside "build/blobflow run configs/stomphia_escape.json --out out"
done=$(date +%s.%N)
awk -v s="$start" -v b="$built" -v d="$done" 'BEGIN {
  printf "fresh_machine: setup %.1f s, run %.1f s, in all %.1f s\n", b - s, d - b, d - s }'
