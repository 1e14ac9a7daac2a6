// terrell_bench against a baseline binary (`--baseline OLD_BENCH`): the baseline (an older
// terrell_bench) runs as a child process with `--csv`, alternating with this binary's own runs;
// each run's per-row render ms is read back from its CSV; the table gives per row the median of
// each binary's per-run medians and the ratio new / old. The baseline is a fresh process each
// round, this binary one process for all its rounds (its shaders compiled in the first): each
// row's warm-up frames are what keeps the compiles out of both sides' medians.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace terrell::bench {

// One run's rows: row name -> render ms (the run's median over its frames), in the run's order.
struct RunTimes {
  std::vector<std::string> order;
  std::map<std::string, double> ms;
};

// Reads terrell_bench's CSV text (columns found by name, so older binaries' files read too) and
// adds its rows to `out`; false with `error` set when a column is missing or a line malformed.
bool parse_run_csv(const std::string& text, RunTimes& out, std::string& error);

// Runs argv[0] (looked up in PATH when it has no slash) with `argv`, its stdout written to
// `log`, in this process's environment with `env` ("KEY=VALUE" each) set over it; false with
// `error` set unless it exits with status 0.
bool run_child(const std::vector<std::string>& argv, const std::string& log, std::string& error,
               const std::vector<std::string>& env = {});

// The KEY=VALUE lines of an environment file (tests/tools/mesa-folder.sh writes one); false
// with `error` set when it cannot be read or a line is not KEY=VALUE.
bool read_env_file(const std::string& path, std::vector<std::string>& out, std::string& error);

// The markdown table: row, old ms, new ms, ratio; rows in the new runs' order, then the rows
// only the old runs have; a last row with the geometric mean of the ratios.
struct SideBySideTable {
  std::string header;             // the header and separator lines
  std::vector<std::string> rows;  // one line each, newline-terminated
};
SideBySideTable side_by_side_table(const std::vector<RunTimes>& old_runs,
                                   const std::vector<RunTimes>& new_runs);

}  // namespace terrell::bench
