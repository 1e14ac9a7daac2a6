#!/usr/bin/env bash
# Renders one set of frames with two `terrell` binaries and checks that the files are
# byte-for-byte the same: the check a refactor of the renderer must pass ("same pixels before
# and after"). The set covers every method, projection, effect, background and face layout at
# beta 0, 0.5, 0.9 and 0.99, PNG and EXR, on the built-in box room and, when present, scenes of
# the conformance corpus (TERRELL_SCENES_DIR).
#
#   tests/tools/same_frames.sh OLD/terrell NEW/terrell [OUTDIR]
set -euo pipefail
old=$1 new=$2 out=${3:-$(mktemp -d)}
scenes_dir=${TERRELL_SCENES_DIR:-$(dirname "$0")/../../../shared/scenes}
mkdir -p "$out/old" "$out/new"
cases=()
for beta in 0 0.5 0.9 0.99; do
  v="--velocity 0,0,-$beta"
  cases+=("$v" "$v --method cubemap" "$v --method exact" "$v --method polygon" "$v --method plain"
          "$v --method polygon --polygon-subdivision 2" "$v --face-size 256 --tessellation 32"
          "$v --tessellation 64" "$v --doppler --searchlight" "$v --format exr"
          "$v --format exr --doppler-channel" "$v --tonemap aces --exposure 1"
          "$v --projection equirect" "$v --projection fisheye"
          "$v --background stars:2000:7" "$v --background color:0.1,0.2,0.3"
          "$v --look-at 1,0,0 --position 0,1,0" "$v --look-at 0,0,5 --position 0,1,0")
done
sideways="--velocity 0.9,0,0"
cases+=("$sideways" "$sideways --method exact --doppler" "$sideways --projection equirect")
extra=()
for s in MetalRoughSpheres OrientationTest BoxTextured; do
  f=$(find "$scenes_dir" \( -iname "$s.glb" -o -iname "$s.gltf" \) 2>/dev/null | head -1 || true)
  if [ -n "$f" ]; then extra+=("$f"); fi
done
n=0 bad=0
run_case() {  # name, args...
  local name=$1; shift
  local ext=png size="--width 256 --height 256"
  [[ " $* " == *" --format exr "* ]] && ext=exr
  [[ " $* " == *" equirect "* ]] && size="--width 512 --height 256"
  # shellcheck disable=SC2086
  "$old" render "$@" $size --out "$out/old/$name.$ext" > /dev/null 2>> "$out/log"
  # shellcheck disable=SC2086
  "$new" render "$@" $size --out "$out/new/$name.$ext" > /dev/null 2>> "$out/log"
  n=$((n + 1))
  if ! cmp -s "$out/old/$name.$ext" "$out/new/$name.$ext"; then
    echo "DIFFERENT: $name ($*)"; bad=$((bad + 1))
  fi
}
i=0
for c in "${cases[@]}"; do
  # shellcheck disable=SC2086
  run_case "box_$i" $c
  i=$((i + 1))
done
for f in "${extra[@]}"; do
  for beta in 0 0.5 0.9 0.99; do
    run_case "$(basename "${f%.*}")_$beta" --scene "$f" --velocity 0,0,-$beta
  done
done
echo "same_frames: $((n - bad)) of $n frames byte-identical ($out)"
[ "$bad" -eq 0 ]
