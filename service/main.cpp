// Terrell: entry point of the `terrell` program (CLI; the HTTP service comes with `serve`).
#include <exception>
#include <iostream>

#include "service/allocator.h"
#include "service/cli.h"
#include "service/crash_report.h"

int main(int argc, char** argv) {
  terrell::service::tune_allocator();
  terrell::service::install_crash_report();
  try {
    return terrell::service::run_cli(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "terrell: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "terrell: internal error\n";
  }
  return 70;
}
