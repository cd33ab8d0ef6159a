// selective: see `selective --help` and src/app/commands.h.
#include <cstdio>
#include <exception>

#include "app/commands.h"

int main(int argc, char** argv) {
  // run() reports every error itself; this is the last resort for one thrown while reporting.
  try {
    return sel::app::run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "selective: unexpected error: %s\n", e.what());
  } catch (...) {
    std::fprintf(stderr, "selective: unexpected error\n");
  }
  return sel::app::kExitFailure;
}
