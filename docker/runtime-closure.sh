#!/bin/sh
# Copies into DEST what the runtime image needs and its base image lacks: the given programs and
# libraries with every shared library they load (ldd), symlinks and their targets alike, and the
# given data files or folders as they are. Files listed in BASE (the base image's own files, one
# path a line) are left out: the base image has them already.
#
#   runtime-closure.sh DEST BASE ELF... [-- FILE...]
#
# The Debian packages installed in the build stage pull in far more than the binary loads
# (OpenImageIO's codec and GIS dependencies bring data, tools and docs; Mesa the Vulkan loader):
# copying only the load closure is what keeps the image small. docker/README.md has the sizes.
set -eu
dest=$1
base=$2
shift 2

list=$(mktemp)
# A path with its folder resolved (/lib is /usr/lib here), then every link on the way to the
# file it names (liblapack.so.3 -> /etc/alternatives/... -> lapack/liblapack.so.3), each a line.
add() {
  p="$(readlink -f "$(dirname "$1")")/$(basename "$1")"
  while :; do
    printf '%s\n' "$p" >> "$list"
    [ -L "$p" ] || break
    t=$(readlink "$p")
    case "$t" in /*) ;; *) t="$(dirname "$p")/$t" ;; esac
    p="$(readlink -f "$(dirname "$t")")/$(basename "$t")"
  done
}
while [ $# -gt 0 ] && [ "$1" != -- ]; do
  [ -e "$1" ] || { echo "runtime-closure: $1 does not exist" >&2; exit 1; }
  add "$1"
  libs=$(ldd "$1")
  if printf '%s\n' "$libs" | grep 'not found' >&2; then
    echo "runtime-closure: $1 needs the libraries above, which are not installed" >&2
    exit 1
  fi
  # "libX.so => /path (0x...)" and the loader's own "/lib64/ld-linux-x86-64.so.2 (0x...)".
  for lib in $(printf '%s\n' "$libs" | awk '$2 == "=>" && $3 ~ /^\// {print $3} $1 ~ /^\// {print $1}'); do
    add "$lib"
  done
  shift
done
[ "${1:-}" = -- ] && shift
for f in "$@"; do
  [ -e "$f" ] || { echo "runtime-closure: $f does not exist" >&2; exit 1; }
  find "$f" \( -type f -o -type l \) >> "$list"
done

mkdir -p "$dest"
# tar keeps symlinks, modes and owners; the folders it makes on the way get 0755.
sort -u "$list" | grep -vxF -f "$base" | sed 's|^/||' \
  | tar -C / --no-recursion -cf - -T - | tar -C "$dest" -xf -
rm -f "$list"
echo "runtime-closure: $(find "$dest" -type f | wc -l) files, $(du -sm "$dest" | cut -f1) MB in $dest"
