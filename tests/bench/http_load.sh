#!/usr/bin/env bash
# The HTTP service under load. `terrell serve` on a free port, one fixed render request
# (box room, β = 0.9 toward the far wall, 512², PNG) POSTed by wrk (tests/bench/http_load.lua,
# which records every request's latency by response status) with 1, 2, 4 and 8 concurrent
# clients, DURATION seconds each, for each worker setting in WORKERS ("default" = the service's
# default, the machine's cores). Before the load, per worker setting, the service's overhead:
# OVERHEAD_ROUNDS alternating rounds of the CLI (`terrell render --repeat`, median of
# OVERHEAD_FRAMES) and as many sequential curl requests (median). Then, on a fresh default
# service, RSS (VmRSS, VmHWM from /proc/PID/status) idle, after SOAK_WARMUP frames, after
# SOAK_FRAMES more frames at SOAK_SIZE² (β = 0.9, 2 clients, curl), and the peak after
# PEAK_DURATION seconds of 8 clients at PEAK_SIZE². Prints markdown.
#
#   tests/bench/http_load.sh                          # ~12 minutes on 2 cores, llvmpipe
#   WORKERS="default 1 2" DURATION=15 SOAK_FRAMES=1000 SOAK_SIZE=256 tests/bench/http_load.sh
#   TERRELL_BIN=/tmp/build-bench/service/terrell tests/bench/http_load.sh
#
# wrk runs one thread per connection (closed loop: each client sends its next request when the
# previous answer arrives; no think time, no retry delay: a 503 is followed at once by the next
# request, as a client ignoring Retry-After would). A request still in flight when DURATION ends
# is not counted. p99 of a few dozen requests is close to their maximum.
set -euo pipefail
cd "$(dirname "$0")/../.."
root=$(pwd)
bin=${TERRELL_BIN:-$root/build/service/terrell}
size=${SIZE:-512}
beta=${BETA:-0.9}
duration=${DURATION:-15}
workers_list=${WORKERS:-"default 1"}
clients_list=${CLIENTS:-"1 2 4 8"}
soak_size=${SOAK_SIZE:-256}
soak_warmup=${SOAK_WARMUP:-50}
soak_frames=${SOAK_FRAMES:-1000}
peak_size=${PEAK_SIZE:-1024}
overhead_rounds=${OVERHEAD_ROUNDS:-5}
overhead_frames=${OVERHEAD_FRAMES:-5}
peak_duration=${PEAK_DURATION:-30}
lua="$root/tests/bench/http_load.lua"

if [ ! -x "$bin" ]; then
  echo "http_load: no terrell binary at $bin (build it, or set TERRELL_BIN)" >&2
  exit 1
fi
need=()
for p in wrk curl python3; do command -v "$p" > /dev/null || need+=("$p"); done
if [ ${#need[@]} -gt 0 ]; then
  sudo=""; [ "$(id -u)" -ne 0 ] && sudo=sudo
  $sudo apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/terrell-http-load.XXXXXX")
srv_pid=""
stop_server() {
  if [ -n "$srv_pid" ]; then
    kill -TERM "$srv_pid" 2> /dev/null || true
    wait "$srv_pid" 2> /dev/null || true
    srv_pid=""
  fi
}
trap 'stop_server; rm -rf "$work"' EXIT

start_server() {  # args: extra flags for `terrell serve`; sets srv_pid, port, url
  local dir
  dir=$(mktemp -d "$work/serve.XXXX")
  "$bin" serve --host 127.0.0.1 --port 0 --data-dir "$dir/data" "$@" > "$dir/log" 2>&1 &
  srv_pid=$!
  port=""
  for _ in $(seq 1 300); do
    port=$(sed -n 's/.*listening on [^:]*:\([0-9]*\).*/\1/p' "$dir/log" | head -1)
    [ -n "$port" ] && curl -sf "127.0.0.1:$port/readyz" > /dev/null && break
    port=""
    sleep 0.1
  done
  if [ -z "$port" ]; then echo "http_load: terrell serve did not become ready:" >&2; cat "$dir/log" >&2; exit 1; fi
  url="http://127.0.0.1:$port/v1/render"
  echo "http_load: $(head -1 "$dir/log")" >&2
}

body_for() {  # size
  echo "{\"observer\":{\"velocity\":[0,0,-$beta]},\"image\":{\"width\":$1,\"height\":$1,\"format\":\"png\"}}"
}
post() {  # body file -> prints the status code
  curl -s -o /dev/null -w '%{http_code}\n' -X POST -H 'Content-Type: application/json' --data-binary @"$1" "$url"
}
mem() {  # VmRSS or VmHWM of the service in MiB
  awk -v k="$1:" '$1 == k {printf "%.1f", $2 / 1024}' "/proc/$srv_pid/status"
}
soak() {  # n, body file, parallel -> prints "count code" lines
  seq "$1" | xargs -P "$3" -I{} curl -s -o /dev/null -w '%{http_code}\n' -X POST \
    -H 'Content-Type: application/json' --data-binary @"$2" "$url" | sort | uniq -c
}
idle_wait() {  # until the service has no queued or running render (a client wrk dropped at the end)
  for _ in $(seq 1 600); do
    curl -s "127.0.0.1:$port/metrics" | awk '$1 == "terrell_render_queue_depth" || $1 == "terrell_render_workers_busy" {s += $2} END {exit s > 0}' && return 0
    sleep 0.1
  done
}
cli_ms() {  # median of frames 2..N of `terrell render --repeat N`: render + encode, in process
  "$bin" render --width "$size" --height "$size" --velocity "0,0,-$beta" --repeat "$((overhead_frames + 1))" \
    --timings --out "$work/cli.png" | python3 -c 'import json,sys; print(json.load(sys.stdin)["total"])'
}
http_ms() {  # median end-to-end time of N sequential curl requests (after one warm-up request)
  post "$body" > /dev/null
  for _ in $(seq 1 "$overhead_frames"); do
    curl -s -o /dev/null -w '%{time_total}\n' -X POST -H 'Content-Type: application/json' --data-binary @"$body" "$url"
  done | awk '{print $1 * 1000}' | sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'
}

body="$work/body.json"
body_for "$size" > "$body"
echo "http_load: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg); body $(cat "$body")" >&2

rows="$work/rows"
overhead="$work/overhead"
: > "$rows"
: > "$overhead"
for w in $workers_list; do
  if [ "$w" = default ]; then start_server; else start_server --workers "$w"; fi
  wlabel=$(curl -s "127.0.0.1:$port/v1/info" | python3 -c 'import json,sys; r=json.load(sys.stdin)["renderer"]; print(r["workers"], r["queue_capacity"])')
  for _ in 1 2; do post "$body" > /dev/null; done  # warm-up: contexts, shaders, sphere caches
  # The service's overhead: the CLI and sequential HTTP requests in alternating rounds.
  for r in $(seq 1 "$overhead_rounds"); do
    c_ms=$(cli_ms)
    h_ms=$(http_ms)
    echo "http_load: workers $w, overhead round $r: CLI $c_ms ms, HTTP $h_ms ms" >&2
    echo "$w|$wlabel|$c_ms|$h_ms" >> "$overhead"
  done
  for c in $clients_list; do
    res=$(TERRELL_BODY=$(cat "$body") wrk -t "$c" -c "$c" -d "${duration}s" --timeout 60s -s "$lua" "$url" | sed -n 's/^RESULT //p')
    echo "http_load: workers $w ($wlabel), $c clients: $res" >&2
    echo "$w|$wlabel|$c|$res" >> "$rows"
    idle_wait
  done
  stop_server
done

# RSS: a fresh service with the default workers.
start_server
rss_idle=$(mem VmRSS)
soak_body="$work/soak.json"
body_for "$soak_size" > "$soak_body"
soak "$soak_warmup" "$soak_body" 2 > "$work/warm_codes"
rss_before=$(mem VmRSS)
hwm_before=$(mem VmHWM)
t0=$(date +%s.%N)
soak "$soak_frames" "$soak_body" 2 > "$work/soak_codes"
t1=$(date +%s.%N)
rss_after=$(mem VmRSS)
hwm_soak=$(mem VmHWM)
echo "http_load: soak codes: $(tr -s ' \n' ' ' < "$work/soak_codes")" >&2
peak_body="$work/peak.json"
body_for "$peak_size" > "$peak_body"
peak=$(TERRELL_BODY=$(cat "$peak_body") wrk -t 8 -c 8 -d "${peak_duration}s" --timeout 60s -s "$lua" "$url" | sed -n 's/^RESULT //p')
echo "http_load: peak phase ${peak_size}², 8 clients: $peak" >&2
rss_peak=$(mem VmRSS)
hwm_peak=$(mem VmHWM)
stop_server
echo "http_load: done, load average $(cut -d' ' -f1-3 /proc/loadavg)" >&2

python3 - "$rows" "$size" "$beta" "$duration" "$overhead" "$overhead_frames" <<'PY'
import json, statistics, sys
rows_file, size, beta, duration, overhead_file, overhead_frames = sys.argv[1:7]
print(f"\n### Load: box room, β = {beta} toward the far wall, {size}², PNG; wrk, {duration} s per row\n")
print("| workers (queue) | clients | 2xx/s | p50 ms (2xx) | p99 ms (2xx) | 2xx | 503 | other non-2xx | socket errors | p50 / p99 ms, all answers (wrk) |")
print("|---|---|---|---|---|---|---|---|---|---|")
for line in open(rows_file):
    w, wlabel, c, res = line.rstrip("\n").split("|", 3)
    r = json.loads(res)
    n_workers, queue = wlabel.split()
    st = r["status"]
    ok = {k: v for k, v in st.items() if k.startswith("2")}
    n_ok = sum(v["n"] for v in ok.values())
    ok200 = st.get("200", {"p50_ms": float("nan"), "p99_ms": float("nan")})
    n503 = st.get("503", {}).get("n", 0)
    other = sum(v["n"] for k, v in st.items() if not k.startswith("2") and k != "503")
    e = r["errors"]
    sock = e["connect"] + e["read"] + e["write"] + e["timeout"]
    label = f"{n_workers} ({queue})" + (" default" if w == "default" else "")
    print(f"| {label} | {c} | {n_ok / r['duration_s']:.2f} | {ok200['p50_ms']:.1f} | {ok200['p99_ms']:.1f} | {n_ok} | {n503} | {other} | {sock} | {r['wrk_p50_ms']:.1f} / {r['wrk_p99_ms']:.1f} |")
print(f"\n### Service overhead: the same frame through HTTP (curl, sequential, end to end) and in the CLI (`terrell render --repeat`, render + encode in process), alternating rounds of {overhead_frames} frames, medians\n")
print("| workers (queue) | rounds | HTTP ms | CLI ms | HTTP / CLI (median of rounds) | HTTP − CLI ms (median of rounds) |")
print("|---|---|---|---|---|---|")
by = {}
for line in open(overhead_file):
    w, wlabel, c_ms, h_ms = line.rstrip("\n").split("|")
    n_workers, queue = wlabel.split()
    label = f"{n_workers} ({queue})" + (" default" if w == "default" else "")
    by.setdefault(label, []).append((float(c_ms), float(h_ms)))
for label, v in by.items():
    c = statistics.median(x[0] for x in v)
    h = statistics.median(x[1] for x in v)
    ratios = sorted(x[1] / x[0] for x in v)  # paired: each round's HTTP over the same round's CLI
    diffs = [x[1] - x[0] for x in v]
    print(f"| {label} | {len(v)} | {h:.1f} | {c:.1f} | {statistics.median(ratios):.3f} (rounds {ratios[0]:.3f}–{ratios[-1]:.3f}) | {statistics.median(diffs):+.1f} |")
PY

python3 - "$soak_size" "$soak_warmup" "$soak_frames" "$peak_size" "$peak_duration" "$rss_idle" "$rss_before" "$hwm_before" "$rss_after" "$hwm_soak" "$rss_peak" "$hwm_peak" "$t0" "$t1" "$work/soak_codes" "$peak" <<'PY'
import json, sys
(soak_size, warm, frames, peak_size, duration, idle, before, hwm_before, after, hwm_soak,
 rss_peak, hwm_peak, t0, t1, codes_file, peak) = sys.argv[1:17]
codes = " ".join(f"{c}×{n}" for n, c in (l.split() for l in open(codes_file)))
p = json.loads(peak)
p200 = p["status"].get("200", {"n": 0})
growth = 100.0 * (float(after) - float(before)) / float(before)
print(f"\n### Memory (default workers, fresh service; /proc/PID/status)\n")
print("| when | VmRSS MiB | VmHWM MiB |")
print("|---|---|---|")
print(f"| idle, after start | {float(idle):.1f} | |")
print(f"| after {warm} warm-up frames at {soak_size}² | {float(before):.1f} | {float(hwm_before):.1f} |")
print(f"| after {frames} more frames at {soak_size}² (2 clients, {float(t1) - float(t0):.0f} s; answers {codes}) | {float(after):.1f} | {float(hwm_soak):.1f} |")
print(f"| after {duration} s of 8 clients at {peak_size}² ({p200['n']} frames finished) | {float(rss_peak):.1f} | **{float(hwm_peak):.1f}** (peak) |")
print(f"\nRSS growth over the {frames} frames: {growth:+.2f} % ({float(before):.1f} → {float(after):.1f} MiB).")
PY
