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

# row TITLE NAME ARGS...: one image per beta; ARGS may use BETA.
row() {
  local title=$1 name=$2
  shift 2
  echo "<h2>$title</h2><table><tr>" >> "$html"
  local files=()
  for b in "${betas[@]}"; do
    local f="$name-beta$b.png"
    local args=()
    for a in "$@"; do args+=("${a//BETA/$b}"); done
    "$terrell" render "${args[@]}" --out "$out/$f" 2>/dev/null
    echo "<td><img src=\"$f\" width=$size><br>β = $b</td>" >> "$html"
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
echo "gallery: wrote $html"
