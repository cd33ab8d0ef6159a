#include "app/farm_job.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "app/stats_json.h"
#include "core/json.h"

namespace sel::app {

namespace {

// Characters neither bash nor sbatch's #SBATCH parser gives a meaning.
bool safe_word(std::string_view s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) {
    return std::isalnum(c) ||
           std::string_view("/._-+=:,@%").find(char(c)) != std::string_view::npos;
  });
}

}  // namespace

std::vector<FrameRange> chunk_frames(const std::vector<int>& missing, int chunk) {
  std::vector<FrameRange> ranges;
  for (size_t i = 0; i < missing.size(); i += size_t(chunk)) {
    const size_t last = std::min(missing.size(), i + size_t(chunk)) - 1;
    ranges.push_back({missing[i], missing[last]});
  }
  return ranges;
}

std::string frame_range_text(const FrameRange& r) {
  return r.first == r.last ? std::to_string(r.first)
                           : std::to_string(r.first) + "-" + std::to_string(r.last);
}

std::string frame_list_text(const std::vector<int>& frames) {
  std::string out;
  for (size_t i = 0; i < frames.size();) {
    size_t j = i;
    while (j + 1 < frames.size() && frames[j + 1] == frames[j] + 1) ++j;
    if (!out.empty()) out += ", ";
    out += frame_range_text({frames[i], frames[j]});
    i = j + 1;
  }
  return out;
}

std::string shell_quote(std::string_view s) {
  if (safe_word(s)) return std::string(s);
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string sbatch_quote(std::string_view s) {
  if (safe_word(s)) return std::string(s);
  // Old sbatch versions end the line at '#' even between quotes; an escaped one is kept by all.
  std::string q = "\"";
  for (char c : s) {
    if (c == '\\' || c == '"' || c == '#') q += '\\';
    q += c;
  }
  return q + "\"";
}

std::string slurm_pattern_folder(std::string_view folder) {
  std::string out;
  for (char c : folder) {
    out += c;
    if (c == '%') out += '%';
  }
  return out;
}

std::string job_name_for(std::string_view scene_name) {
  std::string name = "selective-";
  for (unsigned char c : scene_name)
    name += std::isalnum(c) || c == '.' || c == '_' || c == '-' ? char(c) : '_';
  return name;
}

std::string batch_script(const BatchJob& job) {
  // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on long chains of +.
  std::string s = "#!/bin/bash\n";
  s += job.header;
  auto line = [&s](std::string_view a, std::string_view b = {}) {
    s += a;
    s += b;
    s += '\n';
  };
  line("#SBATCH --job-name=", job.job_name);
  std::string array = std::to_string(job.ranges.size() - 1);
  if (job.array_limit > 0) {
    array += '%';
    array += std::to_string(job.array_limit);
  }
  line("#SBATCH --array=0-", array);
  line("#SBATCH --output=", sbatch_quote(job.log_pattern));
  for (const std::string& o : job.sbatch_options) line("#SBATCH ", sbatch_quote(o));
  s += "set -euo pipefail\n\n# The frames of each array task.\nranges=(";
  for (size_t i = 0; i < job.ranges.size(); ++i) {
    if (i) s += ' ';
    s += frame_range_text(job.ranges[i]);
  }
  s += ")\nframes=\"${ranges[$SLURM_ARRAY_TASK_ID]}\"\n";
  s += "echo \"selective farm: task $SLURM_ARRAY_TASK_ID of job ${SLURM_ARRAY_JOB_ID:-?}, "
       "frames $frames, ${SLURM_CPUS_PER_TASK:-1} CPUs on $(hostname)\"\n\n";
  s += "# One render thread per allocated CPU; --resume skips frames that are complete.\nexec";
  for (const std::string& a : job.render_command) {
    s += ' ';
    s += shell_quote(a);
  }
  s += ' ';
  s += job.frames_option;
  s += " \"$frames\" --threads \"${SLURM_CPUS_PER_TASK:-1}\"\n";
  return s;
}

std::set<int> parse_squeue_tasks(std::string_view text) {
  std::set<int> tasks;
  auto number = [](std::string_view t, int* v) {
    const auto r = std::from_chars(t.data(), t.data() + t.size(), *v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
  };
  while (!text.empty()) {
    const size_t nl = text.find('\n');
    std::string_view line = text.substr(0, nl);
    text = nl == std::string_view::npos ? std::string_view() : text.substr(nl + 1);
    while (!line.empty() && std::isspace((unsigned char)line.back())) line.remove_suffix(1);
    const size_t us = line.find('_');
    if (us == std::string_view::npos) continue;
    std::string_view idx = line.substr(us + 1);
    int v = 0;
    if (number(idx, &v)) {
      tasks.insert(v);
      continue;
    }
    if (idx.size() < 2 || idx.front() != '[' || idx.back() != ']') continue;
    idx = idx.substr(1, idx.size() - 2);
    if (const size_t pct = idx.find('%'); pct != std::string_view::npos) idx = idx.substr(0, pct);
    while (!idx.empty()) {  // "1,3-5"
      const size_t comma = idx.find(',');
      const std::string_view part = idx.substr(0, comma);
      idx = comma == std::string_view::npos ? std::string_view() : idx.substr(comma + 1);
      const size_t dash = part.find('-');
      int a = 0, b = 0;
      if (dash == std::string_view::npos
              ? number(part, &a) && (b = a, true)
              : number(part.substr(0, dash), &a) && number(part.substr(dash + 1), &b))
        for (int k = a; k <= b && k - a < 1000000; ++k) tasks.insert(k);
    }
  }
  return tasks;
}

void add_frame_stats(AnimationSummary* s, std::string_view text) {
  const json::Value v = json::parse(text);
  if (!v.is(json::Type::Object)) throw std::runtime_error("not a stats object");
  auto num = [&](std::string_view key) {
    const json::Value* x = v.find(key);
    return x ? x->as_number() : 0.0;
  };
  const json::Value* mode = v.find("mode");
  const std::string m = mode ? mode->as_string() : "uniform";
  s->mode = s->mode.empty() || s->mode == m ? m : "mixed";
  s->frame_time_s += num("set_frame_s") + num("snapshot_s") + num("saliency_s") +
                     num("allocation_s") + num("trace_s") + num("write_s");
  s->samples += uint64_t(num("samples"));
  const uint64_t pixels = uint64_t(num("width")) * uint64_t(num("height"));
  s->pixels += pixels;
  // Selective frames record their max_spp; a uniform frame's own spp is its most.
  const double most = m == "selective" && v.find("max_spp") ? num("max_spp") : num("spp");
  s->baseline_samples += double(pixels) * (most > 0 ? most : 16.0);
  ++s->frames_complete;
}

std::string summary_json(const AnimationSummary& s, std::string_view scene,
                         std::string_view job_name) {
  JsonObject j;
  j.add_string("scene", scene)
      .add_string("job_name", job_name)
      .add_string("mode", s.mode)
      .add_int("frames", s.frames_total)
      .add_int("frames_complete", s.frames_complete)
      .add_string("frames_missing", frame_list_text(s.missing))
      .add_number("frame_time_s", s.frame_time_s)
      .add_number("mean_frame_s", s.mean_frame_s())
      .add_uint("samples", s.samples)
      .add_number("mean_spp", s.mean_spp())
      .add_number("samples_saved", s.samples_saved());
  if (s.wall_s >= 0) j.add_number("wall_s", s.wall_s);
  return j.str();
}

std::string summary_line(const AnimationSummary& s) {
  const double saved = s.samples_saved();
  // The baseline in spp: one number when every frame had the same most (the usual case).
  const double base = s.pixels ? s.baseline_samples / double(s.pixels) : 16.0;
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%d of %d frames, %.2f s of frame time (%.3f s per frame), mean %.2f spp, "
                "%.1f %% %s samples than %g spp",
                s.frames_complete, s.frames_total, s.frame_time_s, s.mean_frame_s(), s.mean_spp(),
                100.0 * std::abs(saved), saved >= 0 ? "fewer" : "more", base);
  return buf;
}

}  // namespace sel::app
