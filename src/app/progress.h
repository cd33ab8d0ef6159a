// A one-line progress bar on stderr for long renders. It stays silent for the first second (short
// renders and tests print nothing), redraws at most ten times a second (a terminal that scrolls
// costs real time), and erases itself at the end so the summary line stands alone.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>

namespace sel::app {

struct ProgressState {
  int frames_done = 0;
  int frame_count = 1;
  uint64_t samples_done = 0;   // over the whole run
  uint64_t samples_total = 0;  // over the whole run
  double elapsed_s = 0;        // since rendering started
};

// "2/10 frames  42.0%  1.25M samples/s  ETA 0:17": frames done, share of all samples done,
// rate, time left (no ETA before anything is done).
std::string format_progress(const ProgressState& s);
// "0:07", "12:34", "1:02:03".
std::string format_duration(double seconds);

// When to draw: not before `delay_s`, then no more often than every `interval_s`.
class ProgressThrottle {
 public:
  explicit ProgressThrottle(double delay_s = 1.0, double interval_s = 0.1)
      : delay_s_(delay_s), interval_s_(interval_s) {}
  bool due(double elapsed_s);

 private:
  double delay_s_;
  double interval_s_;
  double last_s_ = -1e300;
};

class Progress {
 public:
  // `enabled` is false for --quiet and when stderr is not a terminal; then nothing is printed.
  Progress(bool enabled, int frame_count, uint64_t samples_per_frame);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(uint64_t samples_done_in_frame);  // from the tracer's ProgressFn
  // The current frame's sample count, once known (selective frames differ); the ETA takes the
  // frames still to come as this size.
  void set_samples_per_frame(uint64_t samples) { samples_per_frame_ = samples; }
  void frame_finished();
  void clear();  // erases the line if one was drawn

 private:
  bool enabled_;
  int frame_count_;
  uint64_t samples_per_frame_;
  int frames_done_ = 0;
  bool drawn_ = false;
  ProgressThrottle throttle_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace sel::app
