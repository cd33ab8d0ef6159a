// One lock per frame, so that runs sharing an output folder never write the same frame at once:
// a byte-range lock (fcntl, advisory) on byte `frame` of a hidden lock file beside the frames,
// named after their pattern (".<scene>.####.exr.lock"). The kernel drops a process's locks when
// it dies, however it dies, so a killed run never leaves a frame locked. The file is removed by
// the last run to let go of it.
#pragma once

#include <sys/types.h>

#include <string>

#include "app/output_paths.h"

namespace sel::app {

class FrameLocks {
 public:
  explicit FrameLocks(const OutputPattern& pattern);
  ~FrameLocks();
  FrameLocks(const FrameLocks&) = delete;
  FrameLocks& operator=(const FrameLocks&) = delete;

  // Takes frame's lock without waiting; false, with *holder set to the pid holding it, when
  // another process holds it.
  bool try_lock(int frame, pid_t* holder);
  void lock(int frame);  // waits for it
  void unlock(int frame);
  const std::string& path() const { return path_; }

 private:
  bool acquire(int frame, bool wait, pid_t* holder);
  void open_file();
  std::string path_;
  int fd_ = -1;
};

}  // namespace sel::app
