#include "app/frame_lock.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "core/image_io.h"

namespace sel::app {

namespace fs = std::filesystem;

namespace {

struct flock range(short type, int frame) {
  struct flock l {};
  l.l_type = type;
  l.l_whence = SEEK_SET;
  l.l_start = frame < 0 ? 0 : frame;
  l.l_len = frame < 0 ? 0 : 1;  // frame -1: the whole file (length 0 runs to its end)
  return l;
}

}  // namespace

FrameLocks::FrameLocks(const OutputPattern& pattern) {
  const fs::path described(pattern.describe());
  const std::string dir = pattern.directory();
  path_ = (dir.empty() ? "" : dir + "/") + "." + described.filename().string() + ".lock";
  open_file();
}

void FrameLocks::open_file() {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw IoError("cannot open the frames' lock file \"" + path_ + "\": " + std::strerror(errno));
}

bool FrameLocks::acquire(int frame, bool wait, pid_t* holder) {
  for (;;) {
    struct flock l = range(F_WRLCK, frame);
    if (::fcntl(fd_, wait ? F_SETLKW : F_SETLK, &l) != 0) {
      if (errno == EINTR) continue;
      if (!wait && (errno == EACCES || errno == EAGAIN)) {
        struct flock q = range(F_WRLCK, frame);
        if (holder) *holder = ::fcntl(fd_, F_GETLK, &q) == 0 ? q.l_pid : 0;
        return false;
      }
      throw IoError("cannot lock frame " + std::to_string(frame) + " in \"" + path_ +
                    "\": " + std::strerror(errno));
    }
    // The last run out removes the file: a lock on a file no longer at the path guards nothing,
    // so take it again on the one there now.
    struct stat here {}, mine {};
    if (::stat(path_.c_str(), &here) == 0 && ::fstat(fd_, &mine) == 0 &&
        here.st_ino == mine.st_ino && here.st_dev == mine.st_dev)
      return true;
    ::close(fd_);
    open_file();
  }
}

bool FrameLocks::try_lock(int frame, pid_t* holder) { return acquire(frame, false, holder); }

void FrameLocks::lock(int frame) { acquire(frame, true, nullptr); }

void FrameLocks::unlock(int frame) {
  struct flock l = range(F_UNLCK, frame);
  ::fcntl(fd_, F_SETLK, &l);
}

FrameLocks::~FrameLocks() {
  if (fd_ < 0) return;
  // When no other run holds a frame, the file goes: the whole-file lock succeeds only then.
  struct flock all = range(F_WRLCK, -1);
  if (::fcntl(fd_, F_SETLK, &all) == 0) ::unlink(path_.c_str());
  ::close(fd_);
}

}  // namespace sel::app
