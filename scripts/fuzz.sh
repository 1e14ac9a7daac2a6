#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang, ASan+UBSan) in build-asan/ (scripts/sanitized-tree.sh,
# shared with scripts/sanitize.sh) and runs each for
# a fixed number of executions: CI runs the default; by hand, longer:
#   TERRELL_FUZZ_RUNS=2000000 ./scripts/fuzz.sh            # two million executions per target
#                                  (fuzz_image: a tenth, or TERRELL_FUZZ_IMAGE_RUNS)
#   TERRELL_FUZZ_SECONDS=3600 ./scripts/fuzz.sh fuzz_gltf  # an hour on one target
# Seeds: ../shared/scenes (TERRELL_SCENES_DIR) for scenes and images, tests/fuzz/corpus for
# requests; the growing corpus stays in build-asan/fuzz/corpus/<target>. A crash leaves its input in
# build-asan/fuzz/artifacts/ and fails the script: turn it into a regression test in the unit suite
# of the code it reached (tests/unit/scene_test.cpp for fuzz_gltf, api_test.cpp or
# multipart_test.cpp for fuzz_request, image_test.cpp for fuzz_image) and fix it.
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${TERRELL_FUZZ_RUNS:-20000}"
seconds="${TERRELL_FUZZ_SECONDS:-0}"
scenes="${TERRELL_SCENES_DIR:-$PWD/../shared/scenes}"
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(fuzz_gltf fuzz_request fuzz_image)

# The sanitized tree scripts/sanitize.sh uses too (after it, nothing is left to build).
./scripts/sanitized-tree.sh
cmake --build build-asan --parallel "$(nproc)" --target "${targets[@]}"
work=build-asan/fuzz

export ASAN_OPTIONS="detect_leaks=1"
export LSAN_OPTIONS="suppressions=$PWD/tests/sanitizers/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
mkdir -p "$work/artifacts"
for t in "${targets[@]}"; do
  corpus="$work/corpus/$t"
  mkdir -p "$corpus"
  case "$t" in
    fuzz_gltf)
      [ -d "$scenes" ] && find "$scenes" -type f \( -name '*.gltf' -o -name '*.glb' \) -size -1024k -exec cp -n {} "$corpus"/ \;
      max_len=131072 ;;
    fuzz_request)
      cp -n tests/fuzz/corpus/request/* "$corpus"/
      max_len=16384 ;;
    fuzz_image)
      [ -d "$scenes" ] && find "$scenes" -type f \( -name '*.png' -o -name '*.jpg' -o -name '*.jpeg' \) -size -256k -exec cp -n {} "$corpus"/ \;
      cp -n tests/golden/box_room_beta_0.png "$corpus"/
      max_len=65536 ;;
    *) echo "fuzz: unknown target $t" >&2; exit 2 ;;
  esac
  n="$runs"
  # OIIO probes every reader on unknown bytes (~40 executions/s here): a tenth of the runs.
  [ "$t" = fuzz_image ] && n="${TERRELL_FUZZ_IMAGE_RUNS:-$((runs / 10))}"
  limit=(-runs="$n")
  [ "$seconds" != "0" ] && limit=(-max_total_time="$seconds")
  echo "fuzz: $t (${limit[*]}, seeds $(ls "$corpus" | wc -l))"
  log="$work/$t.log"
  rc=0
  "./build-asan/tests/fuzz/$t" "${limit[@]}" -max_len="$max_len" -timeout=20 -rss_limit_mb=2048 \
    -print_final_stats=1 -artifact_prefix="$work/artifacts/$t-" "$corpus" > "$log" 2>&1 || rc=$?
  grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE)|stat::number_of_executed_units|stat::peak_rss_mb|SUMMARY)' "$log" || true
  if [ "$rc" -ne 0 ]; then tail -n 60 "$log"; echo "fuzz: $t failed (rc $rc; input in $work/artifacts/)" >&2; exit 1; fi
done
echo "fuzz: ${targets[*]}: no crash"
