// selective: see `selective --help` and src/app/commands.h.
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "app/commands.h"

namespace {

// glibc's malloc on transparent huge pages (`glibc.malloc.hugetlb=1`: its heap and large blocks
// madvised MADV_HUGEPAGE, which Debian's default THP mode "madvise" honours). llvmpipe's buffers
// and the G-buffer's first frame then fault 2 MiB pages instead of 4 KiB ones: a still Cornell
// render's snapshot, map and allocation took 0.26 s instead of 0.41 s (40.7 k page faults
// instead of 9.5 k for `snapshot`). glibc reads the tunable when the process starts, so the
// program starts itself once more with it set; SELECTIVE_NO_HUGE_PAGES=1, or a
// GLIBC_TUNABLES that already names it, keeps the process as it is.
void restart_with_huge_pages(char** argv) {
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (std::getenv("SELECTIVE_NO_HUGE_PAGES") ||
      (tunables && std::strstr(tunables, "glibc.malloc.hugetlb")))
    return;
  const std::string before = tunables ? tunables : "";
  const std::string value = (before.empty() ? "" : before + ":") + "glibc.malloc.hugetlb=1";
  if (setenv("GLIBC_TUNABLES", value.c_str(), 1) != 0) return;
  execv("/proc/self/exe", argv);
  // No exec (no /proc): go on as before.
  if (tunables)
    setenv("GLIBC_TUNABLES", before.c_str(), 1);
  else
    unsetenv("GLIBC_TUNABLES");
}

}  // namespace

int main(int argc, char** argv) {
  restart_with_huge_pages(argv);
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
