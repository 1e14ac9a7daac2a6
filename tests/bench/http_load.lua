-- wrk script for tests/bench/http_load.sh: POSTs the JSON body in $TERRELL_BODY and records,
-- per response status, each request's latency (LuaJIT ffi clock_gettime, monotonic). Run with
-- as many threads as connections (-t N -c N), so each thread has one connection and its
-- request() -> response() pairs are sequential. done() prints one line:
--   RESULT {"duration_s":…, "wrk_p50_ms":…, "wrk_p99_ms":…, "errors":{…}, "status":{"200":{"n":…,"p50_ms":…,"p99_ms":…}, …}}
-- wrk's own percentiles (wrk_p50_ms, wrk_p99_ms) mix every status; the per-status ones do not.
local ffi = require("ffi")
ffi.cdef [[
  typedef struct { long tv_sec; long tv_nsec; } terrell_timespec;
  int clock_gettime(int clk_id, terrell_timespec* tp);
]]
local ts = ffi.new("terrell_timespec")
local function now_ms()
  ffi.C.clock_gettime(1, ts) -- CLOCK_MONOTONIC
  return tonumber(ts.tv_sec) * 1e3 + tonumber(ts.tv_nsec) / 1e6
end

wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
wrk.body = os.getenv("TERRELL_BODY") or "{}"

local threads = {}
function setup(thread)
  table.insert(threads, thread)
end

local started = 0
local count = 0
-- Flat, parallel arrays (thread:get copies them into the main state): status and latency (ms)
-- of each response.
statuses = {}
latencies = {}

function request()
  started = now_ms()
  return wrk.format()
end

function response(status, headers, body)
  count = count + 1
  statuses[count] = status
  latencies[count] = now_ms() - started
end

local function percentile(sorted, p)
  -- nearest rank
  if #sorted == 0 then return 0 end
  local rank = math.ceil(p / 100 * #sorted)
  if rank < 1 then rank = 1 end
  return sorted[rank]
end

function done(summary, latency, requests)
  local by_status = {}
  for _, t in ipairs(threads) do
    local s, l = t:get("statuses"), t:get("latencies")
    for i = 1, #s do
      local key = tostring(s[i])
      local all = by_status[key] or {}
      all[#all + 1] = l[i]
      by_status[key] = all
    end
  end
  local parts = {}
  for status, all in pairs(by_status) do
    table.sort(all)
    parts[#parts + 1] = string.format('"%s":{"n":%d,"p50_ms":%.3f,"p99_ms":%.3f,"max_ms":%.3f}',
      status, #all, percentile(all, 50), percentile(all, 99), all[#all])
  end
  local e = summary.errors
  io.write(string.format(
    'RESULT {"duration_s":%.3f,"requests":%d,"wrk_p50_ms":%.3f,"wrk_p99_ms":%.3f,' ..
    '"errors":{"connect":%d,"read":%d,"write":%d,"timeout":%d,"status":%d},"status":{%s}}\n',
    summary.duration / 1e6, summary.requests, latency:percentile(50) / 1e3,
    latency:percentile(99) / 1e3, e.connect, e.read, e.write, e.timeout, e.status,
    table.concat(parts, ",")))
end
