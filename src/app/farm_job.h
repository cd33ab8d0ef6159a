// The pure parts of `selective farm` (app/cmd_farm.cpp): which frames each Slurm array task
// renders, the batch script, what squeue says, and the animation's summary from the per-frame
// stats files. Kept apart from the command so that each rule is unit-tested without Slurm.
#pragma once

#include <cstdint>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "app/cli.h"

namespace sel::app {

// Up to `chunk` frames of `missing` (ascending) per task, in order. A task's range runs from its
// first to its last missing frame; frames in between that are already complete are skipped by
// the task's `render --resume`.
std::vector<FrameRange> chunk_frames(const std::vector<int>& missing, int chunk);

// "A-B", or "A" for a one-frame range.
std::string frame_range_text(const FrameRange& r);
// "3, 5-7, 9": frames as the shortest list of ranges.
std::string frame_list_text(const std::vector<int>& frames);

// `s` as one word for bash: single-quoted unless it is made of safe characters only.
std::string shell_quote(std::string_view s);
// `s` as one word of an #SBATCH line, which sbatch splits by its own rules, not bash's: at
// spaces, with '#' starting a comment, quotes grouping and a backslash escaping the next
// character. Double-quoted with backslashes, '"' and '#' escaped, unless it is made of safe
// characters only.
std::string sbatch_quote(std::string_view s);
// A folder as the start of an sbatch --output pattern: '%' doubled, since "%A" and the like are
// fields there and "%%" is a '%'.
std::string slurm_pattern_folder(std::string_view folder);

// A job name Slurm and file names take: letters, digits, '.', '_' and '-'; others become '_'.
std::string job_name_for(std::string_view scene_name);

struct BatchJob {
  std::string job_name;
  // --output, with %A (job id) and %a (task index); the folder through slurm_pattern_folder
  std::string log_pattern;
  std::vector<FrameRange> ranges;           // one per array task
  int array_limit = 0;                      // 0: no % throttle
  std::vector<std::string> sbatch_options;  // "--partition=gpu", ... one #SBATCH line each
  // The render command of a task without its frames: the script appends `frames_option` and
  // the task's range, and --threads with the task's CPUs.
  std::vector<std::string> render_command;
  std::string frames_option = "--frames";  // "--frame" when the outputs carry no frame number
  std::string header;                      // comment lines (with "# ") describing the job
};

// The batch script: #SBATCH lines (the array, the log, the options), then the task's frames
// looked up by SLURM_ARRAY_TASK_ID and the render command, one thread per allocated CPU.
std::string batch_script(const BatchJob& job);

// Array task indices in `squeue -h -r -j JOB -o %i` output ("123_4" lines); a pending line not
// yet split ("123_[5-7%2]") counts every index in the brackets.
std::set<int> parse_squeue_tasks(std::string_view text);

// Per-frame stats (the keys of app/stats_json.h) added up over an animation.
struct AnimationSummary {
  int frames_total = 0;     // frames asked for
  int frames_complete = 0;  // frames whose stats were read
  std::vector<int> missing;
  double frame_time_s = 0;  // sum over frames of set_frame + snapshot + saliency + allocation +
                            // trace + write (a frame's own work; load and build are per task)
  uint64_t samples = 0;
  uint64_t pixels = 0;  // summed over the frames
  // Summed over the frames: pixels x the most samples a pixel of the frame may get (selective:
  // its max_spp; uniform: its spp), the baseline of samples_saved.
  double baseline_samples = 0;
  std::string mode;     // "uniform", "selective" or "mixed"
  double wall_s = -1;   // of the farm --wait run, when known

  double mean_frame_s() const { return frames_complete ? frame_time_s / frames_complete : 0; }
  double mean_spp() const { return pixels ? double(samples) / double(pixels) : 0; }
  // 1 - samples / baseline: against uniform rendering at each frame's most samples a pixel may
  // get (16 by default), as each frame's samples_saved.
  double samples_saved() const {
    return baseline_samples > 0 ? 1.0 - double(samples) / baseline_samples : 0;
  }
};

// Adds one frame's stats file (its text); throws std::runtime_error on a file that is not one.
void add_frame_stats(AnimationSummary* summary, std::string_view stats_json_text);

std::string summary_json(const AnimationSummary& s, std::string_view scene,
                         std::string_view job_name);
// "8 of 8 frames, 1.92 s of frame time (0.240 s per frame), mean 4.00 spp, 75.0 % fewer
// samples than 16 spp" ("more" when the mean is above 16)
std::string summary_line(const AnimationSummary& s);

}  // namespace sel::app
