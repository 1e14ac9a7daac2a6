// terrell_bench against a baseline binary (see side_by_side.h).
#include "tests/bench/side_by_side.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string_view>

#include "tests/bench/median.h"

extern char** environ;

namespace terrell::bench {
namespace {

// One CSV line's fields (RFC 4180 quoting; terrell_bench writes no newlines inside fields).
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> out(1);
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char ch = line[i];
    if (quoted) {
      if (ch == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (ch == '"') {
        quoted = false;
      } else {
        out.back() += ch;
      }
    } else if (ch == '"') {
      quoted = true;
    } else if (ch == ',') {
      out.emplace_back();
    } else if (ch != '\r') {
      out.back() += ch;
    }
  }
  return out;
}

// "table1; box_room; sphere, default; 512²; β = 0.9; forward" (no β for the plain frame).
std::string row_name(const std::vector<std::string>& f, const std::vector<std::size_t>& col) {
  const std::string& config = f[col[2]];
  std::string name = f[col[0]] + "; " + f[col[1]] + "; " + config + "; " + f[col[3]] + "²; ";
  if (config != "plain") name += "β = " + f[col[4]] + "; ";
  return name + f[col[5]];
}

std::string fixed(double x, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, x);
  return buf;
}

// Each row's median over the runs that have it.
std::map<std::string, double> medians(const std::vector<RunTimes>& runs) {
  std::map<std::string, std::vector<double>> all;
  for (const RunTimes& r : runs) {
    for (const auto& [name, ms] : r.ms) all[name].push_back(ms);
  }
  std::map<std::string, double> out;
  for (auto& [name, v] : all) out[name] = median(std::move(v));
  return out;
}

}  // namespace

bool parse_run_csv(const std::string& text, RunTimes& out, std::string& error) {
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) {
    error = "empty CSV";
    return false;
  }
  const std::vector<std::string> header = csv_fields(line);
  const char* names[] = {"section", "scene", "config", "output", "beta", "look", "render_ms"};
  std::vector<std::size_t> col;
  for (const char* n : names) {
    std::size_t i = 0;
    while (i < header.size() && header[i] != n) ++i;
    if (i == header.size()) {
      error = std::string("CSV has no column ") + n;
      return false;
    }
    col.push_back(i);
  }
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::vector<std::string> f = csv_fields(line);
    if (f.size() != header.size()) {
      error = "CSV line " + std::to_string(number) + " has " + std::to_string(f.size()) +
              " fields, the header " + std::to_string(header.size());
      return false;
    }
    const std::string name = row_name(f, col);
    if (out.ms.count(name) == 0) out.order.push_back(name);
    out.ms[name] = std::atof(f[col[6]].c_str());
  }
  return true;
}

bool read_env_file(const std::string& path, std::vector<std::string>& out, std::string& error) {
  std::ifstream in(path);
  if (!in) {
    error = "cannot read " + path;
    return false;
  }
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line.find('=') == std::string::npos || line.front() == '=') {
      error = path + ": not KEY=VALUE: " + line;
      return false;
    }
    out.push_back(line);
  }
  return true;
}

bool run_child(const std::vector<std::string>& argv, const std::string& log, std::string& error,
               const std::vector<std::string>& env) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  // The environment: ours, less the keys `env` sets, then `env`.
  std::vector<char*> envp;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string_view kv(*e);
    const bool replaced = std::any_of(env.begin(), env.end(), [&](const std::string& v) {
      return kv.substr(0, kv.find('=') + 1) == std::string_view(v).substr(0, v.find('=') + 1);
    });
    if (!replaced) envp.push_back(*e);
  }
  for (const std::string& v : env) envp.push_back(const_cast<char*>(v.c_str()));
  envp.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    error = "cannot run " + argv[0] + ": " + std::strerror(rc);
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      error = "waiting for " + argv[0] + ": " + std::strerror(errno);
      return false;
    }
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  error =
      argv[0] + (WIFEXITED(status) ? " exited with status " + std::to_string(WEXITSTATUS(status))
                                   : " was killed by signal " + std::to_string(WTERMSIG(status)));
  return false;
}

SideBySideTable side_by_side_table(const std::vector<RunTimes>& old_runs,
                                   const std::vector<RunTimes>& new_runs) {
  SideBySideTable t;
  t.header = "| row | old ms | new ms | new / old |\n|---|---|---|---|\n";
  const std::map<std::string, double> old_ms = medians(old_runs);
  const std::map<std::string, double> new_ms = medians(new_runs);
  std::vector<std::string> order;
  for (const RunTimes& r : new_runs) {
    for (const std::string& n : r.order) {
      if (std::find(order.begin(), order.end(), n) == order.end()) order.push_back(n);
    }
  }
  for (const RunTimes& r : old_runs) {
    for (const std::string& n : r.order) {
      if (new_ms.count(n) == 0 && std::find(order.begin(), order.end(), n) == order.end()) {
        order.push_back(n);
      }
    }
  }
  double log_sum = 0.0;
  int both = 0;
  for (const std::string& n : order) {
    const auto o = old_ms.find(n);
    const auto w = new_ms.find(n);
    const bool has_old = o != old_ms.end(), has_new = w != new_ms.end();
    std::string ratio = "-";
    if (has_old && has_new && o->second > 0 && w->second > 0) {
      ratio = fixed(w->second / o->second, 2);
      log_sum += std::log(w->second / o->second);
      ++both;
    }
    t.rows.push_back("| " + n + " | " + (has_old ? fixed(o->second, 1) : "-") + " | " +
                     (has_new ? fixed(w->second, 1) : "-") + " | " + ratio + " |\n");
  }
  if (both > 0) {
    t.rows.push_back("| geometric mean over the " + std::to_string(both) + " rows both ran | | | " +
                     fixed(std::exp(log_sum / both), 2) + " |\n");
  }
  return t;
}

}  // namespace terrell::bench
