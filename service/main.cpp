// Terrell: entry point of the `terrell` program (CLI; the HTTP service comes with `serve`).
#include <exception>
#include <iostream>

#include "service/cli.h"

int main(int argc, char** argv) {
  try {
    return terrell::service::run_cli(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "terrell: internal error: " << e.what() << "\n";
  } catch (...) {
    std::cerr << "terrell: internal error\n";
  }
  return 70;
}
