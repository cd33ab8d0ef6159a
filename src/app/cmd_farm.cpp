// selective farm SCENE [--frames A-B] [--chunk N] --out PATTERN [options] [render options]
//
// Renders an animation on a Slurm cluster: one job array through sbatch, one array task per
// chunk of frames, each task running `selective render --frames A-B --resume` with the same
// render options and one thread per allocated CPU. Everything is checked here first, the way
// render checks it (app/commands.h, check_render): the options, the scene, the frame range, the
// output folder; then sbatch's own answer. Only frames that are not complete on disk (the four
// files of app/output_paths.h; render writes the stats file last) are submitted, so running the
// same command again finishes what a failed or cancelled task left.
//
// The batch script and the tasks' logs go to a folder named after the job beside the outputs
// (<output folder>/<job name>/<job name>.sbatch, <job name>-<job id>_<task>.log), so that a user
// can read them and resubmit the script with sbatch as it is. --wait follows the array with
// squeue and reads the frames' files (the ground truth: sacct needs accounting, which small
// clusters lack), then writes the animation's summary (<job folder>/summary.json).
//
// Nothing below src/app knows about Slurm.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <thread>

#include "app/commands.h"
#include "app/farm_job.h"
#include "app/process.h"
#include "app/progress.h"
#include "app/stats_json.h"
#include "core/image_io.h"
#include "core/timing.h"

namespace sel::app {

namespace fs = std::filesystem;

namespace {

// Frames per array task. Each task pays once for what a frame does not: the process and its
// libraries (~0.5 s), loading the scene, the BVH build, the GL context and shader compiles
// (65 ms to 1.5 s), and in selective mode the replay of the frames before its first one for
// habituation. 8 frames spread a 300-frame animation over 38 tasks, enough for most clusters'
// free nodes, while a failed or pre-empted task loses at most 8 frames.
constexpr int kDefaultChunk = 8;

constexpr OptionSpec kFarmOptions[] = {
    {"--frames", "A-B", "frames to render (default: every frame of the scene)"},
    {"--chunk", "N", "frames per array task, 1 to 100000 (default 8)"},
    {"--out", "PATTERN",
     "output EXR pattern as for render (a run of # is the frame number); required. The job's "
     "script and logs go to <its folder>/<job name>/"},
    {"--job-name", "NAME",
     "Slurm job name, also the folder of the script and logs (default "
     "selective-<scene>)"},
    {"--partition", "P", "sbatch --partition: the partition (queue) to run in"},
    {"--time", "T", "sbatch --time: each task's time limit, e.g. 30, 2:00:00, 1-00:00:00"},
    {"--cpus-per-task", "N",
     "sbatch --cpus-per-task, 1 to 4096; each task renders with one "
     "thread per CPU (default: Slurm's, usually 1)"},
    {"--mem", "M", "sbatch --mem: memory per node, e.g. 4G"},
    {"--account", "A", "sbatch --account: the account charged"},
    {"--array-limit", "N", "at most N tasks at once (the array's % throttle), 1 to 1000000"},
    {"--sbatch-arg", "ARG",
     "one more sbatch option, e.g. --sbatch-arg=--qos=long; may be given "
     "several times"},
    {"--dry-run", "", "print the batch script and submit nothing"},
    {"--wait", "",
     "follow the job until it ends: progress, then the animation's summary; exit "
     "0 only when every frame is complete"},
    {"--poll", "S", "--wait: seconds between looks at the queue and the files (default 5)"},
};

// Render options that the farm sets itself, or that a task must not get.
constexpr std::string_view kNotForwarded[] = {"--frame", "--frames",  "--out",  "--resume",
                                              "--force", "--threads", "--quiet"};

bool forwarded(std::string_view name) {
  return std::find(std::begin(kNotForwarded), std::end(kNotForwarded), name) ==
         std::end(kNotForwarded);
}

// Why farm refuses the render options it sets itself (its own --frames and --out aside): a user
// who gives one is told what farm does instead, not that the option is unknown.
struct SetByFarm {
  std::string_view name;
  std::string_view why;
};
constexpr SetByFarm kSetByFarm[] = {
    {"--threads", "farm sets it from each task's --cpus-per-task; leave it out"},
    {"--resume", "every task resumes (only frames not complete on disk are submitted); leave "
                 "it out"},
    {"--force", "farm renders only the frames not complete on disk; to render frames again, "
                "delete their files first"},
    {"--quiet", "each task's progress goes to its log; leave it out"},
    {"--frame", "farm takes --frames A-B (one frame: --frames N)"},
};

const std::vector<OptionSpec>& farm_options() {
  static const std::vector<OptionSpec> options = [] {
    std::vector<OptionSpec> o(std::begin(kFarmOptions), std::end(kFarmOptions));
    for (const OptionSpec& r : render_option_specs())
      if (forwarded(r.name)) o.push_back(r);
    return o;
  }();
  return options;
}

// The table parse_args reads: farm's options and the render options it sets itself, so that
// those are taken with their values and refused by name (refuse_set_by_farm).
const std::vector<OptionSpec>& parsed_options() {
  static const std::vector<OptionSpec> options = [] {
    std::vector<OptionSpec> o = farm_options();
    for (const OptionSpec& r : render_option_specs())
      for (const SetByFarm& f : kSetByFarm)
        if (r.name == f.name) o.push_back(r);
    return o;
  }();
  return options;
}

void refuse_set_by_farm(const ParsedArgs& args) {
  for (const SetByFarm& f : kSetByFarm)
    if (args.has(f.name)) throw UsageError(std::string(f.name) + ": " + std::string(f.why));
}

const std::string kHelp =
    "usage: selective farm SCENE [--frames A-B] [--chunk N] --out PATTERN [options]\n\n"
    "Renders the frames of SCENE on a Slurm cluster: one job array submitted with sbatch, one\n"
    "task per chunk of frames, each running `selective render --resume` on its frames with the\n"
    "render options given here and one thread per allocated CPU. Only frames whose files are\n"
    "not all there are submitted: run the same command again to finish what failed. The batch\n"
    "script and the logs go to <output folder>/<job name>/. The scene and the outputs must be\n"
    "on a file system every node sees, and the same selective build on every node. Paths may\n"
    "hold spaces and quotes (the script quotes them), not line breaks, and the output folder\n"
    "no backslash. Render's --threads, --resume, --force, --quiet and --frame are farm's to\n"
    "set and refused here.\n\n"
    "options (then render's, passed to every task):\n";


// --sbatch-arg may be given several times: its values are taken out before the table's parser,
// which takes each option once.
std::vector<std::string> take_sbatch_args(std::span<const std::string> argv,
                                          std::vector<std::string>* rest) {
  std::vector<std::string> extra;
  constexpr std::string_view kName = "--sbatch-arg";
  for (size_t i = 0; i < argv.size(); ++i) {
    const std::string& a = argv[i];
    if (a == "--") {
      rest->insert(rest->end(), argv.begin() + std::ptrdiff_t(i), argv.end());
      break;
    }
    if (a == kName) {
      if (i + 1 >= argv.size()) throw UsageError("--sbatch-arg: missing value ARG");
      extra.push_back(argv[++i]);
    } else if (a.rfind(std::string(kName) + "=", 0) == 0) {
      extra.push_back(a.substr(kName.size() + 1));
    } else {
      rest->push_back(a);
      continue;
    }
    const std::string& v = extra.back();
    if (v.empty() || v.find('\n') != std::string::npos || v.rfind("-", 0) != 0)
      throw UsageError("--sbatch-arg: expected one sbatch option starting with -, got \"" + v +
                       "\"");
  }
  return extra;
}

// A farm option's value, non-empty, on one line (it becomes an #SBATCH line).
std::optional<std::string> text_option(const ParsedArgs& args, std::string_view name) {
  auto v = args.get(name);
  if (v && (v->empty() || v->find_first_of("\n\r") != std::string::npos))
    throw UsageError(std::string(name) + ": expected a value on one line, got \"" + *v + "\"");
  return v;
}

std::string self_executable() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("selective") : p.string();
}

std::string trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ' || s.back() == '\r')) s.pop_back();
  return s;
}

// sbatch's lines, joined: its errors come as "sbatch: error: ..." lines.
std::string one_line(const std::string& text) {
  std::string out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    line = trimmed(line);
    if (line.empty()) continue;
    if (!out.empty()) out += "; ";
    out += line;
  }
  return out.empty() ? "(no message)" : out;
}

std::vector<int> missing_frames(const OutputPattern& pattern, const FrameRange& frames) {
  std::vector<int> missing;
  for (int f = frames.first; f <= frames.last; ++f)
    if (!frame_complete(pattern, f)) missing.push_back(f);
  return missing;
}

// The frames a task's --resume would not skip (check_render refused complete frames made with
// other settings).
std::vector<int> frames_to_render(const RenderPlan& plan) {
  std::vector<int> missing;
  for (int f = plan.frames.first; f <= plan.frames.last; ++f)
    if (!plan.complete[size_t(f - plan.frames.first)]) missing.push_back(f);
  return missing;
}

// The summary from the frames' stats files, printed and written beside the script.
AnimationSummary write_summary(const RenderPlan& plan, const std::string& job_name,
                               const std::string& job_dir, double wall_s) {
  AnimationSummary s;
  s.frames_total = plan.frames.count();
  s.wall_s = wall_s;
  for (int f = plan.frames.first; f <= plan.frames.last; ++f) {
    if (!frame_complete(plan.pattern, f)) {
      s.missing.push_back(f);
      continue;
    }
    const std::string path = plan.pattern.paths(f).stats_json;
    try {
      add_frame_stats(&s, read_text_file(path));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "warning: %s: not a stats file (%s); left out of the summary\n",
                   path.c_str(), e.what());
    }
  }
  std::error_code ec;
  fs::create_directories(job_dir, ec);
  const std::string path = job_dir + "/summary.json";
  write_text_file_atomic(path, summary_json(s, plan.scene_name, job_name));
  std::printf("animation: %s -> %s\n", summary_line(s).c_str(), path.c_str());
  return s;
}

struct Submitted {
  std::string job_id;
  std::vector<FrameRange> ranges;
  std::string job_dir, job_name;  // the logs are <job_dir>/<job_name>-<job id>_<task>.log
  std::string log(int task) const {
    return job_dir + "/" + job_name + "-" + job_id + "_" + std::to_string(task) + ".log";
  }
};

// A path for a one-line message: line breaks shown as \n and \r.
std::string one_line_path(const std::string& path) {
  std::string out;
  for (char c : path) out += c == '\n' ? "\\n" : c == '\r' ? "\\r" : std::string(1, c);
  return out;
}

// Paths go into the batch script: into a comment and #SBATCH --output, which a line break
// would end.
void check_script_paths(const std::string& scene_arg, const std::string& out_arg) {
  for (const auto& [name, path] : {std::pair{"SCENE", &scene_arg}, std::pair{"--out", &out_arg}})
    if (path->find_first_of("\n\r") != std::string::npos)
      throw UsageError(std::string(name) + ": a path with a line break cannot go into the "
                       "batch script, got \"" + one_line_path(*path) + "\"");
}

// The job folder (the logs' folder, also when it is the current one) goes into --output's
// pattern, where a backslash turns off %A and %a (every task would write one log).
void check_log_folder(const std::string& job_dir) {
  if (job_dir.find_first_of("\n\r") != std::string::npos)
    throw UsageError("the folder of the script and logs has a line break, which cannot go into "
                     "the batch script: \"" + one_line_path(job_dir) + "\"");
  if (job_dir.find('\\') != std::string::npos)
    throw UsageError("--out: the folder of the logs cannot hold a backslash (sbatch's --output "
                     "pattern takes it to mean no %A and %a), got \"" + job_dir + "\"");
}

// Follows the array until no task is queued or running. Returns the tasks that ended without
// their frames.
std::vector<int> follow(const Submitted& job, const RenderPlan& plan, double poll_s) {
  const auto t0 = Clock::now();
  const bool tty = ::isatty(STDERR_FILENO);
  const int total = plan.frames.count();
  const int done_at_start = total - int(missing_frames(plan.pattern, plan.frames).size());
  std::string last_counts;
  std::set<int> failed;
  int squeue_errors = 0;
  while (true) {
    // The queue first, then the files: a task that has left the queue wrote its frames before.
    const ProcessResult q = run_process({"squeue", "-h", "-r", "-j", job.job_id, "-o", "%i"});
    std::set<int> active;
    bool queue_known = true;
    if (q.exit_code == 0) {
      active = parse_squeue_tasks(q.out);
      squeue_errors = 0;
    } else if (q.err.find("Invalid job id") != std::string::npos) {
      // The job has left slurmctld's memory (MinJobAge): it ended.
    } else {
      queue_known = false;  // slurmctld busy or restarting: look again
      if (++squeue_errors == 1)
        std::fprintf(stderr, "%swarning: squeue: %s (trying again)\n", tty ? "\r\033[K" : "",
                     one_line(q.err).c_str());
      // Ten minutes without an answer: stop following, and report from the files alone.
      if (double(squeue_errors) * poll_s > 600) {
        std::fprintf(stderr,
                     "%swarning: squeue has not answered for 10 minutes; the job may "
                     "still run (squeue -j %s)\n",
                     tty ? "\r\033[K" : "", job.job_id.c_str());
        break;
      }
    }
    const std::vector<int> missing = missing_frames(plan.pattern, plan.frames);
    for (size_t t = 0; t < job.ranges.size() && queue_known; ++t) {
      if (active.count(int(t))) continue;
      for (int f : missing)
        if (f >= job.ranges[t].first && f <= job.ranges[t].last) failed.insert(int(t));
    }
    const int done = total - int(missing.size());
    const double elapsed = seconds_since(t0);
    const int new_frames = done - done_at_start;
    std::string eta = "ETA -";
    if (new_frames > 0 && done < total)
      eta = "ETA " + format_duration(elapsed / new_frames * double(total - done));
    else if (done == total)
      eta = "done";
    const std::string counts = "farm: job " + job.job_id + ": " + std::to_string(done) + "/" +
                               std::to_string(total) + " frames, " + std::to_string(active.size()) +
                               (active.size() == 1 ? " task" : " tasks") + " queued or running, " +
                               std::to_string(failed.size()) + " failed";
    const std::string line = counts + ", " + format_duration(elapsed) + " elapsed, " + eta;
    // On a terminal the line is redrawn; in a log, written again only when a count changes.
    if (tty)
      std::fprintf(stderr, "\r\033[K%s", line.c_str());
    else if (counts != last_counts)
      std::fprintf(stderr, "%s\n", line.c_str());
    last_counts = counts;
    if (queue_known && active.empty()) break;
    std::this_thread::sleep_for(std::chrono::duration<double>(poll_s));
  }
  if (tty) std::fprintf(stderr, "\n");
  return {failed.begin(), failed.end()};
}

// State of each task from sacct, where accounting is on (empty otherwise).
std::map<int, std::string> task_states(const std::string& job_id) {
  std::map<int, std::string> states;
  if (!find_on_path("sacct")) return states;
  const ProcessResult r =
      run_process({"sacct", "-n", "-P", "-X", "-j", job_id, "-o", "JobID,State,ExitCode"});
  if (r.exit_code != 0) return states;
  std::istringstream in(r.out);
  for (std::string line; std::getline(in, line);) {
    const size_t us = line.find('_'), bar = line.find('|');
    if (us == std::string::npos || bar == std::string::npos || us > bar) continue;
    try {
      states[std::stoi(line.substr(us + 1, bar - us - 1))] = line.substr(bar + 1);
    } catch (const std::exception&) {
    }
  }
  return states;
}

// Every task's render command: absolute paths (a task starts in the submission folder, but a
// resubmitted script need not), the render options as given, --resume.
std::vector<std::string> task_render_command(const ParsedArgs& args, const std::string& scene_arg,
                                             const std::string& out_arg) {
  std::vector<std::string> render = {self_executable(), "render",
                                     fs::absolute(scene_arg).lexically_normal().string(), "--out",
                                     fs::absolute(out_arg).string()};
  for (const OptionSpec& o : render_option_specs()) {
    if (!forwarded(o.name) || !args.has(o.name)) continue;
    render.emplace_back(o.name);
    if (o.value_name.empty()) continue;
    const std::string v = *args.get(o.name);
    // A file (the --map pattern) is named absolutely too, like the scene and the outputs.
    render.push_back(o.name == "--map" && !v.empty() ? fs::absolute(v).string() : v);
  }
  render.emplace_back("--resume");
  return render;
}

// --job-name, or selective-<scene>. It names a folder and is part of sbatch's --output pattern
// (where % is a field): the characters job_name_for keeps, and not "." or "..".
std::string job_name_of(const ParsedArgs& args, const std::string& scene_name) {
  const std::string job_name =
      args.has("--job-name") ? *text_option(args, "--job-name") : job_name_for(scene_name);
  if (job_name != job_name_for(job_name).substr(std::string_view("selective-").size()) ||
      job_name == "." || job_name == "..")
    throw UsageError(
        "--job-name: expected letters, digits, '.', '_' and '-' (it names the "
        "folder of the script and logs), got \"" +
        job_name + "\"");
  return job_name;
}

// A job of the same name still queued or running would render the same frames twice.
void refuse_duplicate_job(const std::string& job_name) {
  if (!find_on_path("squeue")) return;
  const ProcessResult q = run_process({"squeue", "-h", "--me", "--name=" + job_name, "-o", "%A"});
  if (q.exit_code == 0 && !trimmed(q.out).empty()) {
    const std::string id = trimmed(q.out.substr(0, q.out.find('\n')));
    throw UsageError("job " + id + " (\"" + job_name +
                     "\") is still queued or running; wait "
                     "for it (squeue -j " +
                     id + ") or cancel it (scancel " + id +
                     ") before submitting these frames again");
  }
}

// Each task that ended without its frames: which frames, its state and its log.
void report_failed_tasks(const Submitted& sub, const AnimationSummary& summary,
                         const std::vector<int>& failed) {
  const std::map<int, std::string> states = task_states(sub.job_id);
  for (int t : failed) {
    std::vector<int> lost;
    for (int f : summary.missing)
      if (f >= sub.ranges[size_t(t)].first && f <= sub.ranges[size_t(t)].last) lost.push_back(f);
    const auto st = states.find(t);
    const std::string state = st == states.end() ? "" : " (" + st->second + ")";
    std::fprintf(stderr, "farm: task %d (frames %s) ended without frames %s%s; read %s\n", t,
                 frame_range_text(sub.ranges[size_t(t)]).c_str(), frame_list_text(lost).c_str(),
                 state.c_str(), sub.log(t).c_str());
  }
}

}  // namespace

int cmd_farm(std::span<const std::string> argv) {
  std::vector<std::string> rest;
  const std::vector<std::string> sbatch_extra = take_sbatch_args(argv, &rest);
  const ParsedArgs args = parse_args(rest, parsed_options());
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(farm_options()).c_str());
    return kExitOk;
  }
  refuse_set_by_farm(args);

  // What needs no scene.
  const std::string& scene_arg = scene_argument(args);
  const int chunk = int_option(args, "--chunk", 1, 100000).value_or(kDefaultChunk);
  const int array_limit = int_option(args, "--array-limit", 1, 1000000).value_or(0);
  const std::optional<int> cpus = int_option(args, "--cpus-per-task", 1, 4096);
  const double poll_s =
      args.has("--poll") ? parse_number_open("--poll", *args.get("--poll"), 0.0, 3600.0) : 5.0;
  if (args.has("--poll") && !args.has("--wait")) throw UsageError("--poll: applies to --wait");
  const bool dry_run = args.has("--dry-run"), wait = args.has("--wait");
  if (dry_run && wait) throw UsageError("--dry-run and --wait cannot be used together");
  if (!args.has("--out"))
    throw UsageError(
        "--out: required (the output pattern every task writes to, on a file "
        "system all nodes share, e.g. --out /shared/shots/anim.####.exr)");
  const std::string out_arg = *args.get("--out");
  if (out_arg.empty()) throw UsageError("--out: expected a path, got \"\"");
  check_script_paths(scene_arg, out_arg);
  std::optional<FrameRange> frames_arg;
  if (auto v = args.get("--frames")) frames_arg = parse_frame_range("--frames", *v);
  std::vector<std::string> sbatch_options;
  for (const char* name : {"--partition", "--time", "--mem", "--account"})
    if (auto v = text_option(args, name)) sbatch_options.push_back(std::string(name) + "=" + *v);
  if (cpus) sbatch_options.push_back("--cpus-per-task=" + std::to_string(*cpus));
  sbatch_options.insert(sbatch_options.end(), sbatch_extra.begin(), sbatch_extra.end());

  const std::vector<std::string> render = task_render_command(args, scene_arg, out_arg);
  auto command_text = [](const std::vector<std::string>& words) {
    std::string s;
    for (const std::string& w : words) s += (s.empty() ? "" : " ") + shell_quote(w);
    return s;
  };

  if (!dry_run && !find_on_path("sbatch")) {
    std::vector<std::string> local = render;
    local[0] = "selective";
    if (frames_arg) local.insert(local.begin() + 3, {"--frames", frame_range_text(*frames_arg)});
    throw UsageError(
        "sbatch not found on PATH: farm submits to a Slurm cluster (Debian: "
        "slurm-wlm; run it where Slurm's client commands are); to render on this "
        "machine instead, run: " +
        command_text(local));
  }
  if (wait && !find_on_path("squeue"))
    throw UsageError(
        "--wait: squeue not found on PATH (it comes with sbatch in Slurm's client "
        "commands)");

  // Everything render checks: options, scene, frames, output folder.
  RenderPlan plan;
  {
    std::vector<std::string> check = render;
    check.erase(check.begin(), check.begin() + 2);  // the command line after "render"
    if (frames_arg) check.insert(check.end(), {"--frames", frame_range_text(*frames_arg)});
    check_render(check, &plan);
  }
  const std::string job_name = job_name_of(args, plan.scene_name);
  const std::string out_dir =
      plan.pattern.directory().empty() ? fs::current_path().string() : plan.pattern.directory();
  const std::string job_dir = out_dir + "/" + job_name;
  check_log_folder(job_dir);
  const std::string script_path = job_dir + "/" + job_name + ".sbatch";

  const std::vector<int> missing = frames_to_render(plan);
  const std::string frames_text = frame_range_text(plan.frames);
  if (missing.empty()) {
    std::printf("farm: all %d frames (%s) of %s are complete; nothing to submit\n",
                plan.frames.count(), frames_text.c_str(), plan.pattern.describe().c_str());
    if (!dry_run) write_summary(plan, job_name, job_dir, -1);
    return kExitOk;
  }

  BatchJob job;
  job.job_name = job_name;
  job.log_pattern = slurm_pattern_folder(job_dir) + "/" + job_name + "-%A_%a.log";
  job.ranges = chunk_frames(missing, chunk);
  job.array_limit = array_limit;
  job.sbatch_options = sbatch_options;
  job.render_command = render;
  if (!plan.frame_range) job.frames_option = "--frame";  // one frame, no frame number in names
  job.header = "# Written by selective farm: frames " + frames_text + " of " + render[2] + ",\n" +
               "# " + std::to_string(missing.size()) + " missing when written, " +
               std::to_string(job.ranges.size()) + " array tasks of up to " +
               std::to_string(chunk) + " frames.\n" + "# Resubmit with: sbatch " +
               shell_quote(script_path) + " (complete frames are skipped)\n";
  const std::string script = batch_script(job);
  if (dry_run) {
    std::fputs(script.c_str(), stdout);
    std::fprintf(stderr,
                 "farm: dry run, nothing submitted: %zu of %d frames missing, %zu tasks; the "
                 "script would be %s\n",
                 missing.size(), plan.frames.count(), job.ranges.size(), script_path.c_str());
    return kExitOk;
  }

  refuse_duplicate_job(job_name);

  std::error_code ec;
  fs::create_directories(job_dir, ec);
  if (ec) throw UsageError("cannot create the job folder \"" + job_dir + "\": " + ec.message());
  set_overwrite_allowed(true);  // a re-run replaces its script
  write_text_file_atomic(script_path, script);
  ::chmod(script_path.c_str(), 0755);

  const ProcessResult r = run_process({"sbatch", "--parsable", script_path});
  if (!r.started) throw UsageError("could not run sbatch");
  if (r.exit_code != 0)
    throw UsageError("sbatch refused the job (exit code " + std::to_string(r.exit_code) +
                     "): " + one_line(r.err + r.out));
  Submitted sub;
  sub.job_id = trimmed(r.out.substr(0, r.out.find_first_of(";\n")));
  sub.ranges = job.ranges;
  sub.job_dir = job_dir;
  sub.job_name = job_name;
  std::printf(
      "farm: submitted job %s: %zu tasks for %zu frames (%s of %s, chunks of %d); "
      "script and logs in %s\n",
      sub.job_id.c_str(), job.ranges.size(), missing.size(), frame_list_text(missing).c_str(),
      frames_text.c_str(), chunk, job_dir.c_str());
  std::fflush(stdout);
  if (!wait) return kExitOk;

  const auto t0 = Clock::now();
  const std::vector<int> failed = follow(sub, plan, poll_s);
  const AnimationSummary summary = write_summary(plan, job_name, job_dir, seconds_since(t0));
  if (summary.missing.empty()) return kExitOk;

  report_failed_tasks(sub, summary, failed);
  throw IoError(std::to_string(summary.missing.size()) + " of " +
                std::to_string(summary.frames_total) + " frames are missing (" +
                frame_list_text(summary.missing) +
                "); run the same command again to render only those");
}

}  // namespace sel::app
