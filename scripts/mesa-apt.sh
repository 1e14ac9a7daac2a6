#!/usr/bin/env bash
# Chooses where apt takes Mesa from, on Debian 12 (bookworm): `backports` (the default) adds the
# bookworm-backports suite and pins Mesa's packages and the libdrm they need to it (Mesa 25.0.7,
# whose llvmpipe takes the scene lock that 22.3.6 lacks); `bookworm` pins them to bookworm's own
# 22.3.6. Nothing else is taken from bookworm-backports (apt's default priority for it, 100,
# never wins over bookworm's). Used by scripts/setup.sh and docker/Dockerfile; needs root.
#
#   scripts/mesa-apt.sh [backports|bookworm]     (default: $TERRELL_MESA, else backports)
#
# Prints "changed" when it wrote or removed an apt file (the caller must run apt-get update).
set -euo pipefail

mode="${1:-${TERRELL_MESA:-backports}}"
case "$mode" in
  backports | bookworm) ;;
  *) echo "mesa-apt: TERRELL_MESA must be 'backports' or 'bookworm', not '$mode'" >&2; exit 2 ;;
esac

sources=/etc/apt/sources.list.d/terrell-bookworm-backports.sources
pins=/etc/apt/preferences.d/terrell-mesa
# Mesa's binary packages and the libdrm ones Mesa 25.0.7 needs (2.4.123, same suite).
packages="libgl1-mesa-dri libegl-mesa0 libgbm1 libglx-mesa0 mesa-libgallium libglapi-mesa
  libosmesa6 libosmesa6-dev mesa-common-dev libgl1-mesa-dev mesa-vulkan-drivers
  libdrm2 libdrm-common libdrm-amdgpu1 libdrm-intel1 libdrm-nouveau2 libdrm-radeon1 libdrm-dev"

# The archive the host already uses (a mirror or a snapshot), else Debian's.
mirror=$(sed -n 's/^URIs: *\([^ ]*debian\)\/\?$/\1/p' /etc/apt/sources.list.d/debian.sources \
  2>/dev/null | head -n 1)
mirror="${mirror:-http://deb.debian.org/debian}"

changed=""
write_if_different() {  # path content
  if [ ! -f "$1" ] || [ "$(cat "$1")" != "$2" ]; then
    printf '%s\n' "$2" > "$1"
    changed=1
  fi
}

if [ "$mode" = backports ]; then
  write_if_different "$sources" "Types: deb
URIs: $mirror
Suites: bookworm-backports
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg"
  suite=bookworm-backports
  priority=990
else
  if [ -f "$sources" ]; then rm -f "$sources"; changed=1; fi
  suite=bookworm
  priority=1001  # above 1000: apt downgrades a Mesa taken from backports before
fi
mkdir -p /etc/apt/preferences.d
write_if_different "$pins" "# Written by Terrell's scripts/mesa-apt.sh ($mode).
Package: $(echo $packages)
Pin: release n=$suite
Pin-Priority: $priority"

if [ -n "$changed" ]; then echo changed; fi
exit 0
