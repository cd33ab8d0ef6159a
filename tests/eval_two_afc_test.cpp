// The 2AFC analysis: the exact binomial test against tail sums worked out by hand, the answer
// and manifest readers, and the tallies per pair and per scene.
#include "eval/two_afc.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace sel::eval {
namespace {

namespace fs = std::filesystem;

fs::path write(const std::string& name, const std::string& text) {
  const fs::path p = fs::temp_directory_path() / ("sel_two_afc_" + std::to_string(::getpid()) + "_" + name);
  std::ofstream(p) << text;
  return p;
}

// Tails by hand: C(10, 0..2) = 1, 10, 45 over 2^10; C(20, 15..20) = 15504, 4845, 1140, 190, 20,
// 1 over 2^20.
TEST(Binomial, TailSumsWorkedOutByHand) {
  EXPECT_DOUBLE_EQ(binomial_cdf_half(2, 10), 56.0 / 1024.0);
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(2, 10), 112.0 / 1024.0);
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(8, 10), 112.0 / 1024.0);  // symmetric
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(0, 10), 2.0 / 1024.0);
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(5, 10), 1.0);
  EXPECT_NEAR(binomial_two_sided_p(15, 20), 2.0 * 21700.0 / 1048576.0, 1e-15);
  EXPECT_NEAR(binomial_two_sided_p(5, 20), 2.0 * 21700.0 / 1048576.0, 1e-15);
  // Odd n: the two middle outcomes are the likeliest, so either gives p = 1.
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(3, 7), 1.0);
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(0, 1), 1.0);
  EXPECT_DOUBLE_EQ(binomial_two_sided_p(0, 0), 1.0);
  EXPECT_DOUBLE_EQ(binomial_cdf_half(-1, 10), 0.0);
  EXPECT_DOUBLE_EQ(binomial_cdf_half(10, 10), 1.0);
  // Large n stays finite and symmetric: 2^-1000 underflows a double's normal range only just.
  EXPECT_NEAR(binomial_two_sided_p(500, 1000), 1.0, 1e-12);
  EXPECT_GT(binomial_two_sided_p(440, 1000), 0.0);
  EXPECT_LT(binomial_two_sided_p(440, 1000), 1e-3);
  EXPECT_NEAR(binomial_two_sided_p(440, 1000), binomial_two_sided_p(560, 1000), 1e-15);
  EXPECT_THROW(binomial_two_sided_p(11, 10), std::invalid_argument);
  EXPECT_THROW(binomial_two_sided_p(-1, 10), std::invalid_argument);
  EXPECT_THROW(binomial_two_sided_p(0, 1001), std::invalid_argument);
}

// The usual 2AFC criterion: with 20 observers, 15 or more (or 5 or fewer) choosing the
// reference is significant at 0.05, 14 is not.
TEST(Binomial, TwentyObserversCriterion) {
  EXPECT_LT(binomial_two_sided_p(15, 20), 0.05);
  EXPECT_GT(binomial_two_sided_p(14, 20), 0.05);
  EXPECT_NEAR(binomial_two_sided_p(14, 20), 2.0 * (21700.0 + 38760.0) / 1048576.0, 1e-15);
}

const char* kManifest = R"({
  "seed": 7,
  "pairs": [
    { "id": "cornell-0", "scene": "cornell", "kind": "still", "reference": 2 },
    { "id": "tables-12", "scene": "tables", "kind": "still", "reference": 1 },
    { "id": "tables-36", "scene": "tables", "kind": "animation", "reference": 2 }
  ]
})";

TEST(TwoAfc, TalliesPerPairAndScene) {
  const auto manifest = read_manifest(write("m.json", kManifest).string());
  ASSERT_EQ(manifest.size(), 3u);
  EXPECT_EQ(manifest[0].reference, 2);
  // Columns in another order, an extra column, quoted fields.
  std::string csv = "pair,\"participant\",picked,response_ms\n";
  for (int i = 0; i < 10; ++i) {
    const std::string who = "\"p" + std::to_string(i) + "\"";
    csv += "cornell-0," + who + "," + (i < 8 ? "2" : "1") + ",900\n";  // 8 of 10 the reference
    csv += "tables-12," + who + "," + (i < 5 ? "1" : "2") + ",1200\n";  // 5 of 10
    csv += "tables-36," + who + "," + (i < 6 ? "2" : "1") + ",800\n";   // 6 of 10
  }
  const auto answers = read_answers(write("a.csv", csv).string());
  ASSERT_EQ(answers.size(), 30u);
  const Analysis a = analyze(manifest, answers);
  EXPECT_EQ(a.answers, 30);
  EXPECT_EQ(a.participants, 10);
  ASSERT_EQ(a.pairs.size(), 3u);
  EXPECT_EQ(a.pairs[0].reference, 8);
  EXPECT_DOUBLE_EQ(a.pairs[0].p, 112.0 / 1024.0);
  EXPECT_EQ(a.pairs[1].reference, 5);
  EXPECT_EQ(a.pairs[2].reference, 6);
  ASSERT_EQ(a.scenes.size(), 2u);
  EXPECT_EQ(a.scenes[1].name, "tables");
  EXPECT_EQ(a.scenes[1].n, 20);
  EXPECT_EQ(a.scenes[1].reference, 11);
  EXPECT_DOUBLE_EQ(a.scenes[1].p, binomial_two_sided_p(11, 20));
  EXPECT_EQ(verdict(a.pairs[0], 0.05), "indistinguishable at alpha = 0.05");
  EXPECT_EQ(verdict(a.pairs[0], 0.2), "distinguishable at alpha = 0.2");
  const std::string md = analysis_markdown(a, 0.05);
  EXPECT_NE(md.find("| cornell-0 | cornell | 10 | 8 | 0.80 |"), std::string::npos) << md;
  const std::string svg = analysis_svg(a, 0.05);
  EXPECT_NE(svg.find("<svg"), std::string::npos);
  EXPECT_NE(svg.find(">tables<"), std::string::npos);
  EXPECT_NE(analysis_csv(a, 0.05).find("scene,tables,tables,20,11,"), std::string::npos);
}

TEST(TwoAfc, BadInputNamesFileAndLine) {
  const auto manifest = read_manifest(write("m2.json", kManifest).string());
  const auto fails = [](const std::string& text, const std::string& expected) {
    const std::string path = write("bad.csv", text).string();
    try {
      read_answers(path);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find(expected), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    }
  };
  fails("who,pair,picked\n", ":1: expected a header");
  fails("participant,pair,picked\np1,cornell-0,3\n", ":2: picked must be 1 or 2, got \"3\"");
  fails("participant,pair,picked\np1,cornell-0\n", ":2: expected 3 fields");
  fails("", "empty");
  EXPECT_THROW(read_answers("/nonexistent/answers.csv"), std::runtime_error);
  EXPECT_THROW(analyze(manifest, {{"p1", "nowhere", 1}}), std::runtime_error);
  EXPECT_THROW(analyze(manifest, {{"p1", "cornell-0", 1}, {"p1", "cornell-0", 2}}),
               std::runtime_error);
  try {
    read_manifest(write("m3.json", "{\n  \"pairs\": [ { \"id\": \"a\", \"scene\": \"s\",\n"
                                   "    \"kind\": \"still\", \"reference\": 3 } ]\n}\n")
                      .string());
    ADD_FAILURE() << "no error for reference 3";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(":3:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("\"reference\" must be 1 or 2"), std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace sel::eval
