#!/usr/bin/env bash
# Unpacks one Mesa version's runtime packages into a folder, beside the system's Mesa, and
# writes DIR/env: the variables that make a process load that Mesa instead (EGL through
# libglvnd's vendor file, the DRI drivers, OSMesa). The same binary can then run on two Mesa
# versions side by side (tests/tools/crash-repro.sh, terrell_bench --baseline-env).
#
#   tests/tools/mesa-folder.sh VERSION DIR     e.g. 22.3.6-1+deb12u2 /tmp/mesa-22
#   env $(cat /tmp/mesa-22/env) build/service/terrell info
#
# VERSION must be in apt's lists (bookworm's 22.3.6, or bookworm-backports' 25.0.7 once
# scripts/mesa-apt.sh has added that suite). Needs no root: apt-get download into DIR.
set -euo pipefail
version="${1:?usage: mesa-folder.sh VERSION DIR}"
dir="${2:?usage: mesa-folder.sh VERSION DIR}"
mkdir -p "$dir/debs" "$dir/root"
dir=$(cd "$dir" && pwd)
packages=(libgl1-mesa-dri libegl-mesa0 libgbm1 libosmesa6)
# 22.3.x ships libglapi apart; 25.0.x has mesa-libgallium instead.
for extra in libglapi-mesa mesa-libgallium; do
  if apt-cache madison "$extra" | grep -qF " $version "; then packages+=("$extra"); fi
done
(cd "$dir/debs" && apt-get download -qq "${packages[@]/%/=$version}")
for deb in "$dir"/debs/*.deb; do dpkg-deb -x "$deb" "$dir/root"; done
lib="$dir/root/usr/lib/x86_64-linux-gnu"
[ -f "$lib/libEGL_mesa.so.0" ] || { echo "mesa-folder: no libEGL_mesa.so.0 in $lib" >&2; exit 1; }
printf '{\n  "file_format_version": "1.0.0",\n  "ICD": {"library_path": "%s"}\n}\n' \
  "$lib/libEGL_mesa.so.0" > "$dir/egl_vendor.json"
cat > "$dir/env" <<ENV
LD_LIBRARY_PATH=$lib
LIBGL_DRIVERS_PATH=$lib/dri
__EGL_VENDOR_LIBRARY_FILENAMES=$dir/egl_vendor.json
ENV
echo "mesa-folder: Mesa $version in $dir (variables: $dir/env)"
