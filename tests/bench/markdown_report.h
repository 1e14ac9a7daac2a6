// terrell_bench's generated markdown document (`--markdown FILE`, docs/benchmarks.md): a header
// naming the machine, the GL context, the date and the command that regenerates it, then each
// section that ran with the line saying what its numbers are and its tables.
#pragma once

#include <string>
#include <vector>

#include "renderer/context/context.h"

namespace terrell::bench {

// What the document says about the run, besides its tables.
struct DocumentHeader {
  context::ContextInfo gl;    // GL_RENDERER, GL_VERSION, the backend it rendered with
  std::string command;        // the command line that regenerates the document
  std::string legend;         // what the tables' configurations mean (markdown)
  std::string load_at_start;  // load_average() when the run started
  // A run of some sections (--only): the sections it ran replace theirs in the existing
  // document, the others are kept as they were.
  bool keep_other_sections = false;
};

// /proc/loadavg's 1, 5 and 15 minute load averages ("unknown" without it).
std::string load_average();

// argv joined, shell-quoted where needed, with the binary named as the build tree has it.
std::string regenerate_command(int argc, char** argv);

class MarkdownReport {
 public:
  // Starts a section: its title and one line saying what its numbers are.
  void section(const std::string& title, const std::string& note);
  // Appends a table's header lines, or one of its rows, to the current section.
  void header_lines(const std::string& text);
  void row(const std::string& text);
  // Forgets every section (the next round of a side-by-side run starts afresh).
  void clear() { sections_.clear(); }

  // Writes the document to `path` through `path`.tmp and a rename; sections without a row are
  // left out, and each section says when and with which command it ran. With
  // header.keep_other_sections, the sections of the document already at `path` that this run
  // did not make stay, in their place. False when the file cannot be written.
  bool write(const std::string& path, const DocumentHeader& header) const;

 private:
  struct Section {
    std::string title, note, body;
    int rows = 0;
  };
  std::vector<Section> sections_;
};

}  // namespace terrell::bench
