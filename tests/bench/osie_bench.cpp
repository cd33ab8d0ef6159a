// The benchmark against human eye tracking: the attention model (the default map) and
// the classic one scored on OSIE's fitting split (1001-1350) and its held-out split
// (1351-1500), with the centre-Gaussian floor, the humans ceiling and the targets set for the model.
//
//   ./build/bench/osie_bench [--data DIR] [--split train|test|both]
//
// DIR (default: ../shared/fixations/osie beside the source tree) holds images/<stem>.jpg and
// fixations.csv (OSIE: Xu, Jiang, Wang, Kankanhalli and Zhao 2014, "Predicting human gaze
// beyond pixels", Journal of Vision 14(1):28; MIT licence). Without it the program says so and
// exits 0. The same numbers come from `selective saliency --image DIR/images --fixations
// DIR/fixations.csv --stems 1351-1500`; this program adds the classic model, the targets and
// the map's own time. Exit status 1 when the attention map misses a target on a split scored
// (or a split has no images), 0 when it meets them all or the data is absent.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "eval/fixation_report.h"
#include "core/image_io.h"
#include "saliency/saliency.h"

namespace fs = std::filesystem;
using namespace sel;

namespace {

struct Target {
  const char* name;
  double value;
};

int run_split(const fs::path& data, int first, int last, const char* label) {
  std::vector<eval::ScoredPicture> pictures;
  std::vector<std::string> paths;
  for (int stem = first; stem <= last; ++stem) {
    const fs::path p = data / "images" / (std::to_string(stem) + ".jpg");
    if (!fs::exists(p)) continue;
    const ImageSize size = read_image_size(p.string());
    pictures.push_back({std::to_string(stem), size.width, size.height, p.string()});
    paths.push_back(p.string());
  }
  if (pictures.empty()) {
    std::printf("%s: no images %d-%d in %s\n", label, first, last, (data / "images").c_str());
    return 1;
  }
  eval::FixationScoringOptions fo;
  fo.csv_path = (data / "fixations.csv").string();
  eval::FixationScorer scorer(fo, pictures);
  saliency::Options attention, classic = saliency::Options::classic();
  attention.channel_maps = classic.channel_maps = false;
  saliency::Engine engine;
  saliency::Maps a, c;
  double map_s = 0;
  for (size_t i = 0; i < pictures.size(); ++i) {
    const ImageRGB image = read_rgb(paths[i]);
    saliency::Input in;
    in.width = image.width;
    in.height = image.height;
    in.rgb = image.pixels;
    in.still = true;
    const auto t0 = std::chrono::steady_clock::now();
    engine.compute(in, attention, &a);
    map_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    engine.compute(in, classic, &c);
    scorer.score(i, {{"attention", &a.composite}, {"classic", &c.composite}});
    std::fprintf(stderr, "\r%s: %zu/%zu", label, i + 1, pictures.size());
  }
  std::fprintf(stderr, "\n");
  std::printf("## %s split (%d-%d), %zu images, first fixations kept\n\n", label, first, last,
              pictures.size());
  std::printf("| map | AUC-Judd | sAUC | NSS | CC | KL | SIM | f | gain lin | gain sqrt |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|\n");
  MapScores model{};
  for (const auto& [name, m] : scorer.means()) {
    const MapScores& s = m.mean;
    if (name == "attention") model = s;
    std::printf("| %s | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f | %.3f |\n",
                name.c_str(), s.auc_judd, s.sauc, s.nss, s.cc, s.kl, s.sim, s.f_map,
                s.gain_linear, s.gain_sqrt);
  }
  const Target targets[] = {{"AUC-Judd", 0.80}, {"sAUC", 0.66}, {"NSS", 1.3}, {"CC", 0.42},
                            {"gain", 1.5}};
  const double got[] = {model.auc_judd, model.sauc, model.nss, model.cc, model.gain_linear};
  std::printf("\nthe targets for the attention map:");
  int missed = 0;
  for (int k = 0; k < 5; ++k) {
    const bool met = got[k] >= targets[k].value;
    missed += !met;
    std::printf(" %s %.3f %s %.2f%s", targets[k].name, got[k], met ? ">=" : "<", targets[k].value,
                k < 4 ? "," : "");
  }
  std::printf("\nattention map: %.1f ms per picture on average (composite only)\n\n",
              1e3 * map_s / double(pictures.size()));
  // A missed target is a failed run, as the ctest gate (app_headline_test) fails on the README's
  // numbers less a margin: a script that runs the bench sees it in the exit status.
  if (missed) std::printf("%s split: %d of 5 targets missed\n", label, missed);
  return missed ? 1 : 0;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path data = fs::path(SELECTIVE_SOURCE_DIR) / ".." / "shared" / "fixations" / "osie";
  std::string split = "both";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) {
      data = argv[++i];
    } else if (a == "--split" && i + 1 < argc) {
      split = argv[++i];
    } else {
      std::fprintf(stderr, "usage: osie_bench [--data DIR] [--split train|test|both]\n");
      return 2;
    }
  }
  if (split != "train" && split != "test" && split != "both") {
    std::fprintf(stderr, "osie_bench: --split: expected train, test or both, got \"%s\"\n",
                 split.c_str());
    return 2;
  }
  if (!fs::exists(data / "fixations.csv")) {
    std::printf("osie_bench: needs the OSIE fixations (Xu et al. 2014, images/ and "
                "fixations.csv) in %s, as the project's shared/ folder holds them; skipped\n",
                data.c_str());
    return 0;
  }
  try {
    int rc = 0;
    if (split != "test") rc |= run_split(data, 1001, 1350, "fitting");
    if (split != "train") rc |= run_split(data, 1351, 1500, "held-out");
    return rc;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "osie_bench: %s\n", e.what());
    return 1;
  }
}
