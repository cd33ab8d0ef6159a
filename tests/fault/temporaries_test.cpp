// The clean-up of leftover temporaries (remove_stale_temporaries, run by render --resume) takes
// only those whose writer is gone: a temporary of a live process, as a concurrent --resume run
// on the same folder has while it writes, stays; one of a process that has exited goes.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/image_io.h"

namespace {

namespace fs = std::filesystem;

// temporary_path_for's name with this process's pid replaced by `pid`: the temporary that
// process would have made.
std::string temporary_of(const std::string& target, pid_t pid) {
  std::string name = sel::temporary_path_for(target);
  // Built by appending: GCC 12 warns (-Wrestrict, a false positive) on "-" + ... + "-".
  const auto dashed = [](pid_t p) {
    std::string s = "-";
    s += std::to_string(p);
    s += "-";
    return s;
  };
  const std::string mine = dashed(getpid());
  const size_t at = name.rfind(mine);
  EXPECT_NE(at, std::string::npos) << name << " does not carry the writer's pid";
  if (at != std::string::npos) name.replace(at, mine.size(), dashed(pid));
  std::ofstream(name) << "partial";
  return name;
}

TEST(StaleTemporaries, ALiveWritersTemporaryStaysADeadOnesGoes) {
  const fs::path dir = fs::temp_directory_path() / ("selective-tmp-" + std::to_string(getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string target = (dir / "frame.0001.exr").string();

  const pid_t live = fork();  // sleeps until killed: the writer of a concurrent run
  if (live == 0) {
    pause();
    _exit(0);
  }
  const pid_t dead = fork();  // exits at once and is reaped: a writer killed earlier
  if (dead == 0) _exit(0);
  waitpid(dead, nullptr, 0);

  const std::string live_tmp = temporary_of(target, live);
  const std::string dead_tmp = temporary_of(target, dead);
  const std::string own_tmp = temporary_of(target, getpid());  // another thread's, mid-write
  const std::string other = (dir / ".frame.0001.tmp-notes.exr").string();  // not a temporary
  std::ofstream(other) << "keep";

  sel::remove_stale_temporaries(target);
  EXPECT_TRUE(fs::exists(live_tmp)) << "removed the live process's " << live_tmp;
  EXPECT_FALSE(fs::exists(dead_tmp)) << "kept the dead process's " << dead_tmp;
  EXPECT_TRUE(fs::exists(own_tmp)) << "removed this process's own " << own_tmp;
  EXPECT_TRUE(fs::exists(other)) << "removed " << other;

  kill(live, SIGKILL);
  waitpid(live, nullptr, 0);
  sel::remove_stale_temporaries(target);  // its writer is gone now
  EXPECT_FALSE(fs::exists(live_tmp)) << "kept " << live_tmp << " after its process ended";
  fs::remove_all(dir);
}

TEST(StaleTemporaries, TwoTemporariesOfOneTargetDiffer) {
  // The random part: two writers with the same pid (threads, containers) never share a name.
  EXPECT_NE(sel::temporary_path_for("/x/a.png"), sel::temporary_path_for("/x/a.png"));
}

}  // namespace
