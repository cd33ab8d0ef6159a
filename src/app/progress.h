// Progress of a long render on stderr. On a terminal, a one-line bar: silent for the first
// second (short renders and tests print nothing), redrawn at most ten times a second (a terminal
// that scrolls costs real time), and erased at the end so the summary line stands alone. In a
// log (stderr not a terminal: nohup, a farm task, CI), one line per finished frame with the
// elapsed time and an ETA, as Blender prints one per saved frame.
#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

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

// "selective render: frame 3 (2/10) -> out/a.0003.exr in 1.20 s, elapsed 0:05, ETA 0:20";
// frame_s < 0 (a skipped frame) and eta_s < 0 (nothing to estimate from, or nothing left) are
// left out.
std::string format_frame_line(int frame, int done, int count, std::string_view note,
                              double frame_s, double elapsed_s, double eta_s);

class Progress {
 public:
  enum class Style { kNone, kBar, kLines };
  Progress(Style style, int frame_count, uint64_t samples_per_frame);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void update(uint64_t samples_done_in_frame);  // from the tracer's ProgressFn
  // The current frame's sample count, once known (selective frames differ); the ETA takes the
  // frames still to come as this size.
  void set_samples_per_frame(uint64_t samples) { samples_per_frame_ = samples; }
  // `note` is what a line says of the frame: where it went, or that it was skipped (a skipped
  // frame does not count towards the ETA's mean).
  void frame_finished(int frame, std::string_view note, bool rendered);
  void clear();  // erases the bar if one was drawn

 private:
  Style style_;
  int frame_count_;
  uint64_t samples_per_frame_;
  int frames_done_ = 0;
  int frames_rendered_ = 0;
  double rendered_s_ = 0;  // wall time of the rendered frames
  bool drawn_ = false;
  ProgressThrottle throttle_;
  std::chrono::steady_clock::time_point start_, frame_start_;
};

}  // namespace sel::app
