#!/usr/bin/env bash
# The benchmark's peer: Terrell's relativistic frame (β = 0.9 forward) and its plain frame against
# pyrender's plain frame (PyPI `pyrender-maintained`), the same glTF, pose, field of view, size
# and GL backend, PNG encode included, side by side in one run. Prints a markdown table.
#
#   tests/bench/pyrender_peer.sh                      # 1024², 3 rounds of 7 timed frames, EGL
#   BACKENDS="egl osmesa" ROUNDS=5 FRAMES=9 SIZE=1024 tests/bench/pyrender_peer.sh
#   TERRELL_BIN=/tmp/build-bench/service/terrell tests/bench/pyrender_peer.sh
#
# Each round runs, per scene: `terrell render --repeat FRAMES+1` relativistic, then plain, then
# pyrender_frame.py for FRAMES+1 frames; every one drops its first frame and takes the median of
# the rest; the table gives the median over rounds. "incl. PNG" = render + PNG encode into
# memory (Terrell: OpenImageIO, zlib level 1; pyrender: Pillow, compress_level PNG_LEVEL = 1);
# pyrender also writes the file every frame (its `write` column, not in the total).
# The camera: pyrender_frame.py computes Terrell's default pose (api/render_request.cpp) from
# trimesh's bounds and passes it to Terrell as --position/--look-at/--fov-y, so both get the
# same explicit pose. β = 0.9 along the viewing direction.
# The venv (TERRELL_BENCH_VENV, default $TMPDIR/terrell-pyrender-venv) is created once and
# reused; python3-venv and the GL runtime libraries are apt-installed when missing.
# Without ../shared/scenes (or TERRELL_SCENES_DIR) it says so and exits 0.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
bin=${TERRELL_BIN:-$root/build/service/terrell}
scenes_dir=${TERRELL_SCENES_DIR:-$root/../shared/scenes}
size=${SIZE:-1024}
frames=${FRAMES:-7}
rounds=${ROUNDS:-3}
backends=${BACKENDS:-egl}
png_level=${PNG_LEVEL:-1}
beta=${BETA:-0.9}
# scene name = path under the scenes folder
scenes=${SCENES:-"BoxTextured/BoxTextured.gltf AlphaBlendModeTest/AlphaBlendModeTest.gltf MetalRoughSpheresNoTextures/MetalRoughSpheresNoTextures.glb"}
venv=${TERRELL_BENCH_VENV:-${TMPDIR:-/tmp}/terrell-pyrender-venv}
pip_spec=${PYRENDER_PIP_SPEC:-"pyrender-maintained==1.0.1 trimesh==5.2.4 PyOpenGL==3.1.10 Pillow==13.0.0 numpy==2.4.6"}
out=${OUT_DIR:-${TMPDIR:-/tmp}/terrell-pyrender-peer}

if [ ! -d "$scenes_dir" ]; then
  echo "pyrender_peer: skipped: no scenes folder at $scenes_dir (set TERRELL_SCENES_DIR)"
  exit 0
fi
if [ ! -x "$bin" ]; then
  echo "pyrender_peer: no terrell binary at $bin (build it, or set TERRELL_BIN)" >&2
  exit 1
fi

# System packages the venv and pyrender's EGL/OSMesa platforms need (idempotent).
need=()
for p in python3 python3-venv libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv"
fi
# shellcheck disable=SC2086
"$venv/bin/python" -m pip install -q --disable-pip-version-check $pip_spec
py="$venv/bin/python"
frame_py="$root/tests/bench/pyrender_frame.py"
mkdir -p "$out"

median() { sort -n | awk '{a[NR]=$1} END {if (NR == 0) print "nan"; else print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
field() { python3 -c "import json,sys; print(json.loads(sys.argv[1])[sys.argv[2]])" "$1" "$2"; }

echo "pyrender_peer: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg), size ${size}², $rounds rounds x $frames frames, backends: $backends" >&2
results=$(mktemp "${TMPDIR:-/tmp}/terrell-pyrender-peer.XXXXXX")
trap 'rm -f "$results"' EXIT
for backend in $backends; do
  for s in $scenes; do
    file="$scenes_dir/$s"
    name=$(basename "${s%.*}")
    if [ ! -f "$file" ]; then echo "pyrender_peer: $file missing, skipped" >&2; continue; fi
    pose=$("$py" "$frame_py" pose "$file" --fov-y 90)
    pos=$(python3 -c "import json,sys; print(','.join(repr(x) for x in json.loads(sys.argv[1])['position']))" "$pose")
    at=$(python3 -c "import json,sys; print(','.join(repr(x) for x in json.loads(sys.argv[1])['look_at']))" "$pose")
    vel=$(python3 -c "import json,sys; print(','.join(repr($beta*x) for x in json.loads(sys.argv[1])['forward']))" "$pose")
    echo "pyrender_peer: $name pose: --position $pos --look-at $at --fov-y 90, β = $beta along the view: --velocity $vel" >&2
    common=(--scene "$file" --position "$pos" --look-at "$at" --fov-y 90 --width "$size" --height "$size"
            --backend "$backend" --repeat "$((frames + 1))" --timings)
    for r in $(seq 1 "$rounds"); do
      rel=$("$bin" render "${common[@]}" --velocity "$vel" --out "$out/${name}_${backend}_terrell_beta$beta.png")
      plain=$("$bin" render "${common[@]}" --method plain --out "$out/${name}_${backend}_terrell_plain.png")
      peer=$(PYOPENGL_PLATFORM=$backend "$py" "$frame_py" render "$file" --fov-y 90 --size "$size" \
               --frames "$((frames + 1))" --png-level "$png_level" --out "$out/${name}_${backend}_pyrender.png")
      echo "pyrender_peer: $name $backend round $r: terrell β=$beta $(field "$rel" total) ms, terrell plain $(field "$plain" total) ms, pyrender $(field "$peer" total) ms" >&2
      stages() { python3 -c "import json,sys; t=json.loads(sys.argv[1]); print(*(t[k] for k in ('total','encode','faces_render','faces_transfer','sphere','readback')))" "$1"; }
      echo "$name $backend rel $(stages "$rel")" >> "$results"
      echo "$name $backend plain $(stages "$plain")" >> "$results"
      echo "$name $backend pyrender $(field "$peer" total) $(field "$peer" encode) $(field "$peer" render) 0 0 0 $(field "$peer" write)" >> "$results"
    done
    if [ "$backend" = egl ]; then gl=$(python3 -c "import json,sys; g=json.loads(sys.argv[1])['gl']; print(g['renderer'], '/', g['version'])" "$peer"); fi
  done
done

echo "pyrender_peer: done, load average $(cut -d' ' -f1-3 /proc/loadavg); frames in $out" >&2
echo
echo "| scene | size | backend | renderer | median ms/frame incl. PNG | of which PNG | stages (ms) | pyrender / this |"
echo "|---|---|---|---|---|---|---|---|"
for backend in $backends; do
  for s in $scenes; do
    name=$(basename "${s%.*}")
    grep -q "^$name $backend " "$results" || continue
    m() { awk -v n="$name" -v b="$backend" -v k="$1" -v c="$2" '$1==n && $2==b && $3==k {print $c}' "$results" | median; }
    peer=$(m pyrender 4)
    for kind in rel plain pyrender; do
      case $kind in
        rel) label="Terrell, relativistic β = $beta forward (default method)";;
        plain) label="Terrell, plain (--method plain)";;
        pyrender) label="pyrender $("$py" -c 'import pyrender; print(pyrender.__version__)' 2>/dev/null), plain (4x MSAA, colour+depth readback)";;
      esac
      if [ $kind = pyrender ]; then
        st="render $(printf '%.1f' "$(m $kind 6)")"
      else
        st=$(printf 'faces_render %.1f, faces_transfer %.1f, sphere %.1f, readback %.1f' "$(m $kind 6)" "$(m $kind 7)" "$(m $kind 8)" "$(m $kind 9)")
      fi
      python3 -c "import sys; t, e, p = map(float, sys.argv[1:4]); print(f'| {sys.argv[4]} | {sys.argv[5]}² | {sys.argv[6]} | {sys.argv[7]} | {t:.1f} | {e:.1f} | {sys.argv[8]} | {p/t:.2f} |')" \
        "$(m $kind 4)" "$(m $kind 5)" "$peer" "$name" "$size" "$backend" "$label" "$st"
    done
  done
done
echo
echo "Medians over $rounds rounds of the median of $frames frames (first frame of each run dropped). Goal: pyrender / Terrell relativistic ≥ 2."
write=$(awk '$3 == "pyrender" {print $10}' "$results" | median)
echo "pyrender also wrote each PNG to disk: median $(printf '%.1f' "$write") ms a frame, not in its total (Terrell's CLI writes once, untimed)."
[ -n "${gl:-}" ] && echo "GL (pyrender, EGL): $gl"
echo
echo "Framing check, Terrell plain against pyrender (last round's PNGs in $out; pixels brighter than black):"
echo
echo "| scene | backend | bounding box Terrell (x0 y0 x1 y1) | bounding box pyrender | coverage IoU | mean abs diff (0-255) |"
echo "|---|---|---|---|---|---|"
for backend in $backends; do
  for s in $scenes; do
    name=$(basename "${s%.*}")
    [ -f "$out/${name}_${backend}_pyrender.png" ] || continue
    "$py" "$frame_py" compare "$out/${name}_${backend}_terrell_plain.png" "$out/${name}_${backend}_pyrender.png" |
      python3 -c "import json,sys; c=json.load(sys.stdin); print(f'| {sys.argv[1]} | {sys.argv[2]} | {c[\"bbox_a\"]} | {c[\"bbox_b\"]} | {c[\"iou\"]:.3f} | {c[\"mean_abs_diff\"]:.1f} |')" "$name" "$backend"
  done
done
exit 0
