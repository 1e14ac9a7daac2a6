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

// The service's throughput rows; `error` says why none could be measured (the server did not
// start, a request failed).
std::vector<HttpRow> measure_http(const std::string& terrell_binary, int rounds,
                                  std::string& error);

}  // namespace terrell::bench
