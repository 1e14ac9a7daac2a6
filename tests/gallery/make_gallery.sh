#!/usr/bin/env bash
# The gallery: every method, effect, projection and background at several speeds, as
# PNGs and one HTML page to look at, rendered with the CLI from the built-in box room (no files
# needed). With oiiotool (Debian: openimageio-tools) it also writes one contact sheet per row.
#
#   tests/gallery/make_gallery.sh [BUILD_DIR] [OUT_DIR]      # default: build, build/gallery
set -euo pipefail
cd "$(dirname "$0")/../.."
build="${1:-build}"
out="${2:-$build/gallery}"
terrell="$build/service/terrell"
[ -x "$terrell" ] || { echo "gallery: $terrell not found (build first: ./scripts/build.sh)"; exit 2; }
mkdir -p "$out"
size=320
betas=(0 0.5 0.9 0.99)
html="$out/index.html"
{
  echo "<!doctype html><meta charset=utf-8><title>Terrell gallery</title>"
  echo "<style>body{font-family:sans-serif;background:#222;color:#ddd}td{padding:4px;text-align:center;font-size:12px}img{display:block}</style>"
  echo "<h1>Terrell gallery</h1><p>The built-in box room; motion along -Z toward its far wall unless noted. $(date -u +%Y-%m-%dT%H:%MZ), $("$terrell" info 2>/dev/null | grep -m1 '^renderer' || true)</p>"
} > "$html"

# row TITLE NAME ARGS...: one image per value of `values` (default: the betas), labelled
# "$label = value"; ARGS may use BETA for the value.
values=("${betas[@]}")
label="β"
row() {
  local title=$1 name=$2
  shift 2
  echo "<h2>$title</h2><table><tr>" >> "$html"
  local files=()
  for b in "${values[@]}"; do
    local f="$name-$([ "$label" = "β" ] && echo beta || echo v)$b.png"
    local args=()
    for a in "$@"; do args+=("${a//BETA/$b}"); done
    "$terrell" render "${args[@]}" --out "$out/$f" 2>/dev/null
    echo "<td><img src=\"$f\" width=$size><br>$label = $b</td>" >> "$html"
    files+=("$out/$f")
  done
  echo "</tr></table>" >> "$html"
  if command -v oiiotool > /dev/null; then
    oiiotool "${files[@]}" --mosaic "${#files[@]}x1" -o "$out/$name-sheet.png" 2>/dev/null || true
  fi
  echo "gallery: $title"
}

common=(--width $size --height $size --velocity 0,0,-BETA)
for m in sphere cubemap exact polygon; do
  row "Method $m" "method-$m" "${common[@]}" --method $m
done
row "Method plain (no relativity; β ignored)" "method-plain" --width $size --height $size --method plain
row "Doppler (illuminant 6500 K)" "doppler" "${common[@]}" --doppler
row "Searchlight (D⁴), ACES, exposure -4 EV" "searchlight" "${common[@]}" --searchlight --tonemap aces --exposure -4
row "Doppler + searchlight, ACES, exposure -4 EV" "doppler-searchlight" "${common[@]}" --doppler --searchlight --tonemap aces --exposure -4
row "Equirect panorama (exact)" "equirect" --width $((2 * size)) --velocity 0,0,-BETA --projection equirect --method exact
row "Fisheye 180° (sphere)" "fisheye" "${common[@]}" --projection fisheye
outside=(--position 0,1.6,40 --look-at 0,1.6,0 --velocity 0,0,-BETA --width $size --height $size --method exact)
row "Star field outside the room, Doppler + searchlight, Reinhard" "stars" "${outside[@]}" --background stars:20000 --doppler --searchlight --tonemap reinhard
# An environment image: the room's own interior as an equirect panorama at rest, put around the
# room seen from outside (image-based relativistic rendering of a panorama).
"$terrell" render --width 1024 --projection equirect --velocity 0,0,0 --method exact --out "$out/environment.png" 2>/dev/null
row "Environment image (the interior panorama) around the room" "environment" "${outside[@]}" --background "env:$out/environment.png"

# Moving bodies: a cube (each face its colour) and a striped sphere flying along +X at u, 6 m
# ahead, seen by an observer at rest where each was at time 0 (t = 6.18 m): the Terrell
# rotation turns the cube's trailing (green) face into view; the sphere stays round.
python3 tests/gallery/flyby_scene.py "$out/flyby.gltf"
flyby=(--scene "$out/flyby.gltf" --position 0,1.6,0 --look-at 0,1,-6 --fov-y 45 --width $size
       --height $size --time 6.18)
values=(0 0.5 0.9 0.99)
label="u"
row "Fly-by: a cube and a sphere moving along +X at u, observer at rest" "flyby" "${flyby[@]}" \
  --velocity 0,0,0 --motion cube=BETA,0,0 --motion sphere=BETA,0,0
row "Fly-by with Doppler + searchlight (ACES, -2 EV): seen across their motion, both redden by 1 / (gamma (1 + u.n))" \
  "flyby-doppler" "${flyby[@]}" --velocity 0,0,0 --motion cube=BETA,0,0 --motion sphere=BETA,0,0 \
  --doppler --searchlight --tonemap aces --exposure -2
values=("${betas[@]}")
label="β"
row "Velocity sweep: the observer toward -Z at β, the bodies along +X at u = 0.9" "flyby-sweep" \
  "${flyby[@]}" --velocity 0,0,-BETA --motion cube=0.9,0,0 --motion sphere=0.9,0,0
values=(7 9 11 13)
label="t (m)"
row "The box room, its red box flying across at u = 0.9, observer at rest" "room-flyby" \
  --width $size --height $size --velocity 0,0,0 --motion box-red=0.9,0,0 --time BETA
echo "gallery: wrote $html"
