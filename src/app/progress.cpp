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

std::string format_frame_line(int frame, int done, int count, std::string_view note,
                              double frame_s, double elapsed_s, double eta_s) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "selective render: frame %d (%d/%d) ", frame, done, count);
  std::string line = buf;
  line += note;
  if (frame_s >= 0) {
    std::snprintf(buf, sizeof buf, " in %.2f s", frame_s);
    line += buf;
  }
  line += ", elapsed " + format_duration(elapsed_s);
  if (eta_s >= 0) line += ", ETA " + format_duration(eta_s);
  return line;
}

Progress::Progress(Style style, int frame_count, uint64_t samples_per_frame)
    : style_(style),
      frame_count_(frame_count),
      samples_per_frame_(samples_per_frame),
      start_(std::chrono::steady_clock::now()),
      frame_start_(start_) {}

Progress::~Progress() { clear(); }

void Progress::update(uint64_t samples_done_in_frame) {
  if (style_ != Style::kBar) return;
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

void Progress::frame_finished(int frame, std::string_view note, bool rendered) {
  ++frames_done_;
  const double frame_s = seconds_since(frame_start_);
  frame_start_ = std::chrono::steady_clock::now();
  if (rendered) {
    ++frames_rendered_;
    rendered_s_ += frame_s;
  }
  if (style_ == Style::kLines) {
    // The ETA from the rendered frames' mean: skipped frames took no time.
    const int to_come = frame_count_ - frames_done_;
    const double eta =
        frames_rendered_ > 0 && to_come > 0 ? rendered_s_ / frames_rendered_ * to_come : -1.0;
    const std::string line = format_frame_line(frame, frames_done_, frame_count_, note,
                                               rendered ? frame_s : -1.0, seconds_since(start_),
                                               eta);
    std::fprintf(stderr, "%s\n", line.c_str());
    std::fflush(stderr);
    return;
  }
  update(0);
}

void Progress::clear() {
  if (!drawn_) return;
  std::fputs("\r\033[K", stderr);
  std::fflush(stderr);
  drawn_ = false;
}

}  // namespace sel::app
