// terrell_bench's "http" section: requests per second through a real `terrell serve` (a child
// process on 127.0.0.1, default settings but for its log), over one kept-alive connection
// (renewed when the server's per-connection cap closes it) against a new connection per
// request (Connection: close). Rounds alternate the two, and each row is the median over them.
#pragma once

#include <string>
#include <vector>

namespace terrell::bench {

struct HttpRow {
  std::string what;           // e.g. "GET /healthz"
  int requests = 0;           // per round and way
  std::vector<double> kept;   // requests per second, one connection, per round
  std::vector<double> fresh;  // requests per second, a connection each, per round
};

// One client dragging a beta slider: frames of the box room at 512², beta 0.50 to 0.99 in
// steps of 0.01 (50 requests, one kept-alive connection), with render.sky_reuse and without,
// alternating; frames per second per round.
struct DragRow {
  int frames = 0;
  std::vector<double> reuse, fresh;
};

// The service's throughput rows (and the drag's); `error` says why none could be measured
// (the server did not start, a request failed).
std::vector<HttpRow> measure_http(const std::string& terrell_binary, int rounds, DragRow& drag,
                                  std::string& error);

}  // namespace terrell::bench
