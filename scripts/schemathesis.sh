#!/usr/bin/env bash
# Property-based tests of the HTTP API from its own OpenAPI file: a pinned schemathesis (in a
# virtual environment under build/) against a live `terrell serve` on 127.0.0.1, every check,
# the examples, coverage, fuzzing and stateful phases, bounded in time (TERRELL_SCHEMATHESIS_S,
# default 180 s) and in request cost (tests/schemathesis/hooks.py caps image sizes and frame
# counts inside the documented ranges). The server has API tokens (--auth-tokens-file), so the
# documented security is what it enforces: schemathesis sends the token, and its ignored_auth
# check tries every operation without it. TERRELL_SCHEMATHESIS_SERVE_ARGS adds server settings
# (a --recycle-rss-bytes to measure, say). Prints the server's RSS before, after and once idle.
# Reports: build/test-output/schemathesis/. Exits non-zero on any failure.
set -euo pipefail
cd "$(dirname "$0")/.."
version=4.32.5
venv=build/venv-schemathesis
seconds=${TERRELL_SCHEMATHESIS_S:-180}
out=build/test-output/schemathesis
mkdir -p "$out"
if [ "$("$venv/bin/schemathesis" --version 2>/dev/null)" != "schemathesis, version $version" ]; then
  echo "schemathesis: installing schemathesis $version into $venv"
  python3 -m venv "$venv"
  "$venv/bin/pip" install -q "schemathesis==$version"
fi
data=$(mktemp -d)
token="schemathesis-$(od -An -N16 -tx1 /dev/urandom | tr -d ' \n')"
echo "$token" > "$data/tokens"
./build/service/terrell serve --host 127.0.0.1 --port 0 --workers 2 --data-dir "$data/batches" \
  --auth-tokens-file "$data/tokens" --log-format off ${TERRELL_SCHEMATHESIS_SERVE_ARGS:-} \
  > "$out/serve.log" 2>&1 &
pid=$!
cleanup() { kill "$pid" 2>/dev/null || true; wait "$pid" 2>/dev/null || true; rm -rf "$data"; }
trap cleanup EXIT
port=""
for _ in $(seq 1 300); do
  port=$(sed -n 's/.*listening on [^ ]*:\([0-9][0-9]*\).*/\1/p' "$out/serve.log" | head -1)
  if [ -n "$port" ] && curl -sf "127.0.0.1:$port/readyz" > /dev/null; then break; fi
  kill -0 "$pid" 2>/dev/null || { cat "$out/serve.log"; echo "schemathesis: the server died"; exit 1; }
  sleep 0.2
done
rss() { awk '/^VmRSS/ {print $2 " kB"}' "/proc/$pid/status"; }
echo "schemathesis: terrell serve on port $port, RSS $(rss) before"
# Excluded, with the reason:
# - positive_data_acceptance: it expects every schema-valid request to succeed, but a schema
#   cannot say which bytes are a glTF or a PNG, that a quaternion is of unit length, or which
#   combinations of image options go together; such requests are refused with a 422 that names
#   the member, as the API documents (the examples phase still renders the documented ones).
excluded=positive_data_acceptance
status=0
PYTHONPATH=tests/schemathesis SCHEMATHESIS_HOOKS=hooks "$venv/bin/schemathesis" run api/openapi.yaml \
  --url "http://127.0.0.1:$port" --header "Authorization: Bearer $token" --checks all --exclude-checks "$excluded" \
  --phases examples,coverage,fuzzing,stateful --max-time "$seconds" --request-timeout 60 \
  --seed 1 --no-color --report junit --report-dir "$out" || status=$?
echo "schemathesis: RSS $(rss) after"
sleep 4  # idle workers give back what they can (docs/design/memory.md)
echo "schemathesis: RSS $(rss) idle 4 s later; what the service holds (/metrics):"
curl -sf "127.0.0.1:$port/metrics" | grep -E '^terrell_(scene_cache_bytes|gpu_scene_cache_bytes|memory_budget_bytes|gl_objects|batch_disk_bytes|gl_contexts_recycled|process_resident_bytes)' \
  | sed 's/^/schemathesis:   /' || true
exit $status
