#include <cstdio>
#include <exception>
#include <new>

#include "app/commands.h"
#include "app/version.h"
#include "core/image_io.h"

namespace sel::app {

namespace {

struct CommandInfo {
  std::string_view name;
  std::string_view summary;
  int (*run)(std::span<const std::string>);
};

constexpr CommandInfo kCommands[] = {
    {"render", "path-trace a scene and write EXR, PNG, sample map and stats", cmd_render},
    {"info", "describe a scene: triangles, objects, lights, materials, frames, bounds", cmd_info},
    {"snapshot", "rasterized preview buffers of a frame: ids, depth, motion, visibility",
     cmd_snapshot},
    {"saliency", "saliency maps of frames or a picture: every channel and the composite",
     cmd_saliency},
    {"compare", "error metrics of an image against a reference", cmd_compare},
    {"bench", "run time against error over sampling strategies", cmd_bench},
    {"pairs", "reference/selective image pairs for a 2AFC experiment", cmd_pairs},
    {"analyze", "proportion correct and binomial test of 2AFC answers", cmd_analyze},
    {"farm", "render an animation's frames on a Slurm cluster (one job array)", cmd_farm},
};

std::string usage() {
  std::string s = std::string(version_string()) +
                  ": a saliency-guided selective path tracer\n\n"
                  "usage: selective COMMAND [ARGS...]\n"
                  "       selective COMMAND --help   options of one command\n"
                  "       selective --version\n\ncommands:\n";
  for (const CommandInfo& c : kCommands) {
    std::string line = "  " + std::string(c.name);
    line.append(12 - line.size(), ' ');
    line += c.summary;
    s += line + "\n";
  }
  s += "\nexit status: 0 done, 1 the work failed (e.g. an image could not be written),\n"
       "             2 bad command line or scene file\n";
  return s;
}

int report(std::string_view command, const std::string& message, int code) {
  std::fprintf(stderr, "selective %.*s: %s\n", int(command.size()), command.data(),
               message.c_str());
  return code;
}

}  // namespace

int run(int argc, const char* const* argv) {
  if (argc < 2) {
    std::fputs(usage().c_str(), stderr);
    return kExitUsage;
  }
  const std::string_view first = argv[1];
  if (first == "--help" || first == "-h" || first == "help") {
    std::fputs(usage().c_str(), stdout);
    return kExitOk;
  }
  if (first == "--version") {
    std::printf("%s\n", version_string());
    return kExitOk;
  }
  const CommandInfo* command = nullptr;
  for (const CommandInfo& c : kCommands)
    if (c.name == first) command = &c;
  if (!command) {
    std::fprintf(stderr, "selective: unknown command \"%s\" (see selective --help)\n", argv[1]);
    return kExitUsage;
  }
  const std::vector<std::string> args(argv + 2, argv + argc);
  // scancel, kill or Ctrl-C while a file is being written leaves no temporary behind.
  remove_temporaries_on_termination();
  try {
    return command->run(args);
  } catch (const UsageError& e) {
    return report(first, e.what(), kExitUsage);
  } catch (const SceneError& e) {
    // Already "file:line:col: message"; a prefix would hide the location at the line start.
    std::fprintf(stderr, "%s\n", e.what());
    return kExitUsage;
  } catch (const IoError& e) {
    return report(first, e.what(), kExitFailure);
  } catch (const std::bad_alloc&) {
    return report(first, "out of memory", kExitFailure);
  } catch (const std::exception& e) {
    return report(first, std::string("failed: ") + e.what(), kExitFailure);
  }
}

}  // namespace sel::app
