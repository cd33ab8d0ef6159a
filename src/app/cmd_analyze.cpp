// selective analyze ANSWERS.csv... --manifest FILE [--alpha A] [--out DIR]
//
// The 2AFC experiment's statistics: per pair and per scene, the share of observers who picked
// the reference and a two-sided exact binomial test against 50 %, with a plain verdict. Prints
// the Markdown table and writes analysis.md, analysis.csv and analysis.svg (a bar chart like the
// paper's Figures 5 and 6) into DIR (default: the manifest's folder), naming them on stderr.
#include <cstdio>
#include <filesystem>
#include <string>

#include "app/commands.h"
#include "app/stats_json.h"
#include "eval/two_afc.h"

namespace sel::app {

using namespace sel::eval;  // the 2AFC analysis

namespace {

constexpr OptionSpec kOptions[] = {
    {"--manifest", "FILE", "the manifest.json `selective pairs` wrote (required)"},
    {"--alpha", "A", "significance level of the binomial test, in (0, 1) (default 0.05)"},
    {"--out", "DIR", "folder for analysis.md, analysis.csv and analysis.svg (default: the "
                     "manifest's folder)"},
    kForceOption,
};

const std::string kHelp =
    "usage: selective analyze ANSWERS.csv... --manifest FILE [options]\n\n"
    "Reads the answers of a 2AFC experiment (CSV files with participant, pair and picked\n"
    "columns, as the experiment page saves them) and reports, per pair and per scene, the share\n"
    "of answers that picked the reference, a two-sided exact binomial test against 50 % and the\n"
    "verdict: indistinguishable or distinguishable at alpha, or too few answers to test when\n"
    "no outcome of so few could be distinguishable (fewer than 6 at alpha = 0.05). Prints the\n"
    "table on stdout and the files it wrote on stderr. An unknown pair, or a participant\n"
    "answering a pair twice, is an error naming the answer's file and line.\n\noptions:\n";

}  // namespace

int cmd_analyze(std::span<const std::string> argv) {
  const ParsedArgs args = parse_args(argv, kOptions);
  if (args.help) {
    std::printf("%s%s", kHelp.c_str(), format_options(kOptions).c_str());
    return kExitOk;
  }
  if (args.positionals.empty()) throw UsageError("missing ANSWERS.csv (one or more files)");
  const auto manifest_path = args.get("--manifest");
  if (!manifest_path || manifest_path->empty()) throw UsageError("--manifest FILE is required");
  double alpha = 0.05;
  if (auto a = args.get("--alpha")) {
    alpha = parse_number_open("--alpha", *a, 0.0, 1.0);
  }
  // (Built in one expression: assigning "." to an empty string trips GCC 12's -Wrestrict.)
  const std::filesystem::path parent = std::filesystem::path(*manifest_path).parent_path();
  std::string out = parent.empty() ? std::string(".") : parent.string();
  if (auto o = args.get("--out")) {
    if (o->empty()) throw UsageError("--out: expected a folder, got \"\"");
    out = *o;
  }
  std::vector<ManifestPair> manifest;
  std::vector<Answer> answers;
  try {
    manifest = read_manifest(*manifest_path);
    for (const std::string& file : args.positionals) {
      std::vector<Answer> a = read_answers(file);
      answers.insert(answers.end(), a.begin(), a.end());
    }
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  Analysis a;
  try {
    a = analyze(manifest, answers);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  check_output_folder(out);
  claim_outputs({out + "/analysis.md", out + "/analysis.csv", out + "/analysis.svg"},
                args.has("--force"));
  write_text_file_atomic(out + "/analysis.md", analysis_markdown(a, alpha));
  write_text_file_atomic(out + "/analysis.csv", analysis_csv(a, alpha));
  write_text_file_atomic(out + "/analysis.svg", analysis_svg(a, alpha));
  std::printf("%s", analysis_markdown(a, alpha).c_str());
  std::fflush(stdout);
  std::fprintf(stderr,
               "selective analyze: %d answers from %d participants -> %s/analysis.md, "
               "analysis.csv, analysis.svg\n",
               a.answers, a.participants, out.c_str());
  return kExitOk;
}

}  // namespace sel::app
