#include "app/progress.h"

#include <cmath>
#include <cstdio>

#include "core/timing.h"

namespace sel::app {

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const auto total = static_cast<long long>(std::llround(seconds));
  const long long h = total / 3600, m = (total / 60) % 60, s = total % 60;
  char buf[48];
  if (h > 0)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", h, m, s);
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", m, s);
  return buf;
}

std::string format_progress(const ProgressState& s) {
  const double fraction =
      s.samples_total > 0 ? double(s.samples_done) / double(s.samples_total) : 0.0;
  const double rate = s.elapsed_s > 0 ? double(s.samples_done) / s.elapsed_s : 0.0;
  char rate_text[32];
  if (rate >= 1e6)
    std::snprintf(rate_text, sizeof rate_text, "%.2fM", rate / 1e6);
  else if (rate >= 1e3)
    std::snprintf(rate_text, sizeof rate_text, "%.1fk", rate / 1e3);
  else
    std::snprintf(rate_text, sizeof rate_text, "%.0f", rate);
  char buf[160];
  std::snprintf(buf, sizeof buf, "%d/%d frames  %5.1f%%  %s samples/s", s.frames_done,
                s.frame_count, 100.0 * fraction, rate_text);
  std::string line = buf;
  if (rate > 0 && s.samples_done < s.samples_total)
    line += "  ETA " + format_duration(double(s.samples_total - s.samples_done) / rate);
  return line;
}

bool ProgressThrottle::due(double elapsed_s) {
  if (elapsed_s < delay_s_ || elapsed_s - last_s_ < interval_s_) return false;
  last_s_ = elapsed_s;
  return true;
}

Progress::Progress(bool enabled, int frame_count, uint64_t samples_per_frame)
    : enabled_(enabled),
      frame_count_(frame_count),
      samples_per_frame_(samples_per_frame),
      start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { clear(); }

void Progress::update(uint64_t samples_done_in_frame) {
  if (!enabled_) return;
  const double elapsed = seconds_since(start_);
  if (!throttle_.due(elapsed)) return;
  ProgressState s;
  s.frames_done = frames_done_;
  s.frame_count = frame_count_;
  s.samples_total = samples_per_frame_ * uint64_t(frame_count_);
  s.samples_done = samples_per_frame_ * uint64_t(frames_done_) + samples_done_in_frame;
  s.elapsed_s = elapsed;
  // \r and erase-to-end redraw in place; a shorter line leaves no stale characters.
  std::fprintf(stderr, "\r%s\033[K", format_progress(s).c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void Progress::frame_finished() {
  ++frames_done_;
  update(0);
}

void Progress::clear() {
  if (!drawn_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace sel::app
