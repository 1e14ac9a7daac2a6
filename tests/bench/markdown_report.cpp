// terrell_bench's generated markdown document (see markdown_report.h).
#include "tests/bench/markdown_report.h"

#include <sys/utsname.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>
#include <utility>
#include <vector>

namespace terrell::bench {
namespace {

// The value of the first "key : value" line of /proc/cpuinfo or /proc/meminfo with this key.
std::string proc_value(const char* file, const std::string& key) {
  std::ifstream f(file);
  std::string line;
  while (std::getline(f, line)) {
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string k = line.substr(0, colon);
    while (!k.empty() && (k.back() == ' ' || k.back() == '\t')) k.pop_back();
    if (k != key) continue;
    std::string v = line.substr(colon + 1);
    const std::size_t start = v.find_first_not_of(" \t");
    return start == std::string::npos ? std::string() : v.substr(start);
  }
  return {};
}

int cpu_count() {
  std::ifstream f("/proc/cpuinfo");
  std::string line;
  int n = 0;
  while (std::getline(f, line)) n += line.rfind("processor", 0) == 0 ? 1 : 0;
  return n > 0 ? n : static_cast<int>(std::thread::hardware_concurrency());
}

std::string machine_line() {
  std::string cpu = proc_value("/proc/cpuinfo", "model name");
  if (cpu.empty()) cpu = "CPU model unknown";
  std::ostringstream s;
  s << cpu << ", " << cpu_count() << " cores";
  const std::string mem = proc_value("/proc/meminfo", "MemTotal");  // "24683532 kB"
  if (!mem.empty()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.1f", std::atof(mem.c_str()) / (1024.0 * 1024.0));
    s << ", " << buf << " GiB RAM";
  }
  utsname u{};
  if (uname(&u) == 0) s << ", " << u.sysname << ' ' << u.release << ' ' << u.machine;
  return s.str();
}

std::string utc_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%d %H:%M UTC", &tm);
  return buf;
}

std::string shell_quote(const std::string& arg) {
  const bool plain = !arg.empty() && arg.find_first_not_of(
                                         "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
                                         "0123456789_-+=.,/:@%") == std::string::npos;
  if (plain) return arg;
  std::string q = "'";
  for (char ch : arg) q += ch == '\'' ? std::string("'\\''") : std::string(1, ch);
  return q + "'";
}

// The sections of an earlier document, "## title" to the next, each with the line saying when
// and how it ran (documents before those lines: the header's date and command).
std::vector<std::pair<std::string, std::string>> old_sections(const std::string& text) {
  std::vector<std::pair<std::string, std::string>> out;
  std::string date, command;
  if (auto d = text.find("\n- Date: "); d != std::string::npos)
    date = text.substr(d + 9, text.find('\n', d + 1) - d - 9);
  if (auto c = text.find("```sh\n"); c != std::string::npos)
    command = text.substr(c + 6, text.find("\n```", c) - c - 6);
  std::size_t at = text.find("\n## ");
  while (at != std::string::npos) {
    const std::size_t next = text.find("\n## ", at + 1);
    const std::string chunk =
        text.substr(at + 4, next == std::string::npos ? std::string::npos : next - at - 4);
    const std::size_t eol = chunk.find('\n');
    const std::string title = chunk.substr(0, eol);
    std::string body = eol == std::string::npos ? std::string() : chunk.substr(eol + 1);
    if (body.rfind("\n_Run ", 0) != 0) body = "\n_Run " + date + ": `" + command + "`_\n" + body;
    while (!body.empty() && body.back() == '\n') body.pop_back();
    out.emplace_back(title, body + "\n");
    at = next;
  }
  return out;
}

}  // namespace

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string one, five, fifteen;
  f >> one >> five >> fifteen;
  return f ? one + " " + five + " " + fifteen : std::string("unknown");
}

std::string regenerate_command(int argc, char** argv) {
  std::string cmd = "build/tests/terrell_bench";
  for (int i = 1; i < argc; ++i) cmd += " " + shell_quote(argv[i]);
  return cmd;
}

void MarkdownReport::section(const std::string& title, const std::string& note) {
  sections_.push_back(Section{title, note, {}, 0});
}

void MarkdownReport::header_lines(const std::string& text) {
  if (sections_.empty()) return;
  sections_.back().body += text;
}

void MarkdownReport::row(const std::string& text) {
  if (sections_.empty()) return;
  sections_.back().body += text;
  ++sections_.back().rows;
}

bool MarkdownReport::write(const std::string& path, const DocumentHeader& header) const {
  // Every section: title and text, this run's in place of an earlier document's.
  const std::string run = "\n_Run " + utc_now() + ", load average " + header.load_at_start + ": `" +
                          header.command + "`_\n";
  std::vector<std::pair<std::string, std::string>> sections;
  if (header.keep_other_sections) {
    std::ifstream old(path, std::ios::binary);
    std::stringstream text;
    text << old.rdbuf();
    sections = old_sections(text.str());
  }
  for (const Section& s : sections_) {
    if (s.rows == 0) continue;
    const std::string body = run + "\n" + s.note + "\n\n" + s.body;
    auto same = std::find_if(sections.begin(), sections.end(),
                             [&](const auto& kept) { return kept.first == s.title; });
    if (same != sections.end()) {
      same->second = body;
    } else {
      sections.emplace_back(s.title, body);
    }
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return false;
    const context::ContextInfo& gl = header.gl;
    const char* threads = std::getenv("LP_NUM_THREADS");
    f << "# Terrell benchmarks\n\n"
      << "Generated by `terrell_bench` (`tests/bench/terrell_bench.cpp`): do not edit this file "
         "by hand. Each section says when it ran and the command that regenerates it; a run "
         "with `--only` replaces its sections and keeps the others. The last run:\n\n```sh\n"
      << header.command << "\n```\n\n"
      << "- Machine: " << machine_line() << "; load average " << header.load_at_start
      << " when the run started\n"
      << "- GL_RENDERER: `" << gl.renderer << "`; GL_VERSION: `" << gl.version << "`\n"
      << "- Context: " << gl.backend << (gl.device.empty() ? "" : " (" + gl.device + ")")
      << "; `LP_NUM_THREADS` " << (threads ? threads : "unset") << "\n"
      << "- Date: " << utc_now() << "\n\n"
      << header.legend;
    for (const auto& [title, body] : sections) f << "\n## " << title << "\n" << body;
    f.flush();
    if (!f) return false;
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (!ec) return true;
  std::filesystem::remove(tmp, ec);
  return false;
}

}  // namespace terrell::bench
