// The README's headline claims as tests that fail when the claim stops being true, run as a user
// runs them (the selective binary):
//   - the attention map against human fixations on OSIE's held-out photographs 1351-1500, read
//     in place from ../shared (skipped, saying so, when it is absent): each score at least the
//     README's number less a stated margin;
//   - selective at equal work: on the test room and the tables room at 192x192, three seeds
//     each, the default render has at most kEqualWorkRatio of uniform's saliency-weighted RMSE
//     at the same samples per pixel, raw (--no-denoise) and denoised (the default).
// docs/testing.md, "Headline claims", gives the margins, what was measured and how each test
// was shown to fail on a model or an allocation made worse on purpose (tests/tools/mutations.sh).
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iomanip>
#include <ostream>
#include <regex>
#include <string>
#include <vector>

#include "cli_harness.h"
#include "core/json.h"

namespace {

using namespace sel::test;
namespace fs = std::filesystem;

const fs::path kSource = SELECTIVE_SOURCE_DIR;

// ---- the attention map against human fixations ------------------------------------------------

// One score of the README's results table: its name there, its key in fixations.json, and how
// far below the README's number the model may fall before the test fails. The margins are about
// ten times the scores' change between builds and machines (the maps are deterministic; the
// last digits move with float order) and small against what a broken channel or prior costs
// (docs/testing.md: the centre prior dropped costs 0.05 AUC-Judd and 0.3 NSS).
struct Score {
  const char* readme;  // as the README's row names it
  const char* key;     // in fixations.json's means
  double margin;
};
constexpr Score kScores[] = {{"AUC-Judd", "auc_judd", 0.012},
                             {"sAUC", "sauc", 0.01},
                             {"NSS", "nss", 0.06},
                             {"CC", "cc", 0.02},
                             {"gain", "gain_linear", 0.05}};

// The number that follows `name` in the README's row of the attention map's scores, or NaN.
double readme_score(const std::string& row, const std::string& name) {
  std::smatch m;
  return std::regex_search(row, m, std::regex("[|,] " + name + " ([0-9.]+)")) ? std::stod(m[1])
                                                                              : NAN;
}

// means.<map>.<key> of fixations.json (read with the project's JSON reader), or NaN.
double mean_score(const sel::json::Value& report, const std::string& map, const std::string& key) {
  const sel::json::Value* means = report.find("means");
  const sel::json::Value* scores = means ? means->find(map) : nullptr;
  const sel::json::Value* v = scores ? scores->find(key) : nullptr;
  return v && v->is(sel::json::Type::Number) ? v->number : NAN;
}

TEST(Headline, AttentionMapPredictsHeldOutFixationsAsTheReadmeSays) {
  const fs::path osie = kSource / ".." / "shared" / "fixations" / "osie";
  if (!fs::is_regular_file(osie / "fixations.csv"))
    GTEST_SKIP() << "needs the OSIE fixations (Xu et al. 2014) in " << osie.string()
                 << ": CI puts shared/ beside the clone";
  const std::string readme = slurp(kSource / "README.md");
  const size_t row_at = readme.find("| The attention map against human fixations");
  ASSERT_NE(row_at, std::string::npos) << "README.md has no row for the attention map's scores";
  const std::string row = readme.substr(row_at, readme.find('\n', row_at) - row_at);

  TempDir dir("headline");
  const RunResult r = run_selective(
      {"saliency", "--image", (osie / "images").string(), "--fixations",
       (osie / "fixations.csv").string(), "--stems", "1351-1500", "--out",
       (dir / "scores").string(), "--quiet"},
      dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const sel::json::Value report = sel::json::parse(slurp(dir / "scores" / "fixations.json"));
  const sel::json::Value* scored = report.find("images_scored");
  ASSERT_TRUE(scored && scored->is(sel::json::Type::Number));
  EXPECT_EQ(scored->number, 150.0);
  for (const Score& s : kScores) {
    const double claimed = readme_score(row, s.readme);
    ASSERT_TRUE(std::isfinite(claimed)) << "README's row gives no " << s.readme << ": " << row;
    const double got = mean_score(report, "saliency", s.key);
    const double floor = mean_score(report, "centre-baseline", s.key);
    EXPECT_GE(got, claimed - s.margin)
        << std::setprecision(4) << s.readme << ": the README says " << claimed << ", measured " << got << " (margin "
        << s.margin << ")";
    // And above the centred Gaussian, the floor any model must clear.
    EXPECT_GT(got, floor) << s.readme;
  }
}

// ---- selective at equal work -----------------------------------------------------------------

// The most of uniform's weighted RMSE the default render may have at equal samples, as the mean
// ratio over the seeds. Measured 0.83 to 0.89 raw and 0.79 to 0.83 denoised (docs/testing.md);
// one seed's ratio moves by about 0.01.
constexpr double kEqualWorkRatio = 0.95;
constexpr int kSize = 192;
constexpr int kReferenceSpp = 512;  // its noise adds ~1 % to a 4-spp raw frame's squared error

struct EqualWorkCase {
  const char* scene;
  int frame;  // the middle one, as bench takes
};

// For ctest's listing: the case, not its bytes.
void PrintTo(const EqualWorkCase& c, std::ostream* os) { *os << c.scene << ", frame " << c.frame; }

class EqualWork : public ::testing::TestWithParam<EqualWorkCase> {};

std::string frame_file(const fs::path& base, int frame, const std::string& ext) {
  char n[16];
  std::snprintf(n, sizeof n, ".%04d", frame);
  return base.string() + n + ext;
}

TEST_P(EqualWork, DefaultRenderHasLessWeightedErrorThanUniformAtEqualSamples) {
  const EqualWorkCase& c = GetParam();
  TempDir dir("equal-work");
  const std::string scene = (kSource / "scenes" / (std::string(c.scene) + ".json")).string();
  const std::vector<std::string> frame = {"--frame", std::to_string(c.frame), "--width",
                                          std::to_string(kSize), "--height", std::to_string(kSize),
                                          "--quiet"};
  const auto render = [&](const std::string& name, std::vector<std::string> args) {
    args.insert(args.begin(), {"render", scene});
    args.insert(args.end(), frame.begin(), frame.end());
    args.insert(args.end(), {"--out", (dir / (name + ".exr")).string()});
    const RunResult r = run_selective(args, dir.path());
    EXPECT_EQ(r.exit_code, 0) << name << ": " << r.err;
    return dir / name;
  };
  // The judge: compare's weighted RMSE, weighted by the reference's own saliency (not by the
  // map that guided the render).
  const fs::path reference = render("reference", {"--mode", "uniform", "--spp",
                                                  std::to_string(kReferenceSpp), "--no-denoise",
                                                  "--seed", "1000"});
  const auto weighted = [&](const std::string& image) {
    const fs::path json = dir / "compare.json";
    const RunResult r =
        run_selective({"compare", image, frame_file(reference, c.frame, ".exr"), "--json",
                       json.string(), "--force"},
                      dir.path());
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json_value(slurp(json), "weighted_rmse");
  };
  double raw_ratio = 0, denoised_ratio = 0;
  const int seeds[] = {1, 2, 3};
  for (int seed : seeds) {
    const std::string s = std::to_string(seed);
    // Uniform at 4 spp, the default's mean: its .exr denoised, its .noisy.exr the same samples raw.
    const fs::path uniform = render("uniform" + s, {"--mode", "uniform", "--spp", "4", "--seed", s});
    const fs::path selective = render("selective" + s, {"--seed", s});
    // Raw, the selective render traces as when it is not denoised (its top-ups then follow the
    // noise itself, not what the denoiser leaves of it).
    const fs::path raw = render("raw" + s, {"--seed", s, "--no-denoise"});
    const double u_raw = weighted(frame_file(uniform, c.frame, ".noisy.exr"));
    const double u_dn = weighted(frame_file(uniform, c.frame, ".exr"));
    const double s_raw = weighted(frame_file(raw, c.frame, ".exr"));
    const double s_dn = weighted(frame_file(selective, c.frame, ".exr"));
    ASSERT_TRUE(u_raw > 0 && u_dn > 0 && s_raw > 0 && s_dn > 0)
        << u_raw << " " << u_dn << " " << s_raw << " " << s_dn;
    // Equal work: the default's mean is 4 spp, as uniform's.
    const std::string stats = slurp(frame_file(selective, c.frame, ".stats.json"));
    EXPECT_NEAR(json_value(stats, "mean_spp"), 4.0, 0.02) << stats;
    std::printf("%s seed %d: weighted RMSE raw %.5f vs uniform %.5f (%.3f), denoised %.5f vs "
                "%.5f (%.3f)\n",
                c.scene, seed, s_raw, u_raw, s_raw / u_raw, s_dn, u_dn, s_dn / u_dn);
    raw_ratio += s_raw / u_raw / std::size(seeds);
    denoised_ratio += s_dn / u_dn / std::size(seeds);
  }
  EXPECT_LE(raw_ratio, kEqualWorkRatio) << c.scene << ": raw selective over raw uniform";
  EXPECT_LE(denoised_ratio, kEqualWorkRatio) << c.scene << ": the default over uniform, denoised";
}

INSTANTIATE_TEST_SUITE_P(Scenes, EqualWork,
                         ::testing::Values(EqualWorkCase{"test_room", 24},
                                           EqualWorkCase{"tables", 36}),
                         [](const auto& info) { return std::string(info.param.scene); });

}  // namespace
