// The 2AFC analysis: the exact binomial test against tail sums worked out by hand, the answer
// and manifest readers, and the tallies per pair and per scene.
#include "eval/two_afc.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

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

// Too few answers for the test to reach alpha whatever they say (fewer than 6 at 0.05: the
// least p of n is 2^(1 - n)) are reported as such, not as "indistinguishable".
TEST(TwoAfc, TooFewAnswersToTestAreSaidSo) {
  EXPECT_EQ(answers_needed(0.05), 6);
  EXPECT_EQ(answers_needed(0.2), 4);
  EXPECT_EQ(answers_needed(0.5), 3);
  const auto manifest = read_manifest(write("m4.json", kManifest).string());
  const Analysis one = analyze(manifest, {{"p1", "cornell-0", 2}});
  EXPECT_EQ(verdict(one.pairs[0], 0.05), "too few answers to test at alpha = 0.05 (6 needed)");
  EXPECT_EQ(verdict(one.scenes[0], 0.05), "too few answers to test at alpha = 0.05 (6 needed)");
  EXPECT_EQ(verdict(one.pairs[1], 0.05), "no answers");
  EXPECT_NE(analysis_markdown(one, 0.05).find("too few answers to test"), std::string::npos);
  EXPECT_NE(analysis_csv(one, 0.05).find("too few answers to test"), std::string::npos);
  std::vector<Answer> five, six;
  for (int i = 0; i < 6; ++i) {
    const Answer a{"p" + std::to_string(i), "cornell-0", 2};
    if (i < 5) five.push_back(a);
    six.push_back(a);
  }
  EXPECT_EQ(verdict(analyze(manifest, five).pairs[0], 0.05),
            "too few answers to test at alpha = 0.05 (6 needed)");
  EXPECT_EQ(verdict(analyze(manifest, six).pairs[0], 0.05), "distinguishable at alpha = 0.05");
}

// An unknown pair and a second answer to a pair name the answer's file and line (and, for the
// second answer, where the first was).
TEST(TwoAfc, AnswersThatDoNotFitTheManifestNameFileAndLine) {
  const auto manifest = read_manifest(write("m5.json", kManifest).string());
  const std::string one = write("one.csv", "participant,pair,picked\np1,cornell-0,1\n").string();
  const std::string two =
      write("two.csv", "participant,pair,picked\np2,tables-12,1\np1,cornell-0,2\n").string();
  const std::string odd =
      write("odd.csv", "participant,pair,picked\np3,tables-12,1\n\np3,nowhere,2\n").string();
  const auto error = [&](const std::vector<std::string>& files) {
    std::vector<Answer> all;
    for (const std::string& f : files) {
      const std::vector<Answer> a = read_answers(f);
      all.insert(all.end(), a.begin(), a.end());
    }
    try {
      analyze(manifest, all);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(error({odd}), odd + ":4: answer of p3 names pair \"nowhere\", which the manifest "
                                "does not have");
  EXPECT_EQ(error({one, two}),
            two + ":3: p1 answered pair cornell-0 twice (first at " + one + ":2)");
}

// The chart's layout, read back from the SVG: every text inside the picture, none across one of
// its lines, whatever the number of scenes and the length of their names. Text boxes are
// estimated as the chart estimates them (0.62 em a character, 0.8 em above the baseline and
// 0.25 em below).
struct SvgBox {
  double x0, x1, y0, y1;
  std::string what;
};

double attribute(const std::string& attrs, const std::string& name, double fallback) {
  std::smatch m;
  if (std::regex_search(attrs, m, std::regex("\\b" + name + "=\"([-0-9.]+)\"")))
    return std::stod(m[1]);
  return fallback;
}

void expect_laid_out(const std::string& svg) {
  std::smatch m;
  ASSERT_TRUE(std::regex_search(svg, m, std::regex("<svg[^>]*>"))) << svg;
  const double W = attribute(m[0], "width", 0), H = attribute(m[0], "height", 0);
  std::vector<SvgBox> texts, lines;
  const std::regex text_re("<text([^>]*)>([^<]*)</text>");
  const std::sregex_iterator end;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), text_re); it != end; ++it) {
    const std::string attrs = (*it)[1];
    // An entity (&amp;) is one character wide.
    const std::string content =
        std::regex_replace(std::string((*it)[2]), std::regex("&[a-z]+;"), "_");
    const double size = attribute(attrs, "font-size", 12), x = attribute(attrs, "x", 0),
                 y = attribute(attrs, "y", 0), w = 0.62 * size * double(content.size());
    const double x0 = attrs.find("\"middle\"") != std::string::npos ? x - w / 2
                      : attrs.find("\"end\"") != std::string::npos  ? x - w
                                                                    : x;
    texts.push_back({x0, x0 + w, y - 0.8 * size, y + 0.25 * size, content});
  }
  const std::regex line_re("<line([^>]*)>");
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), line_re); it != end; ++it) {
    const std::string attrs = (*it)[1];
    const double x1 = attribute(attrs, "x1", 0), x2 = attribute(attrs, "x2", 0);
    const double y1 = attribute(attrs, "y1", 0), y2 = attribute(attrs, "y2", 0);
    lines.push_back({std::min(x1, x2), std::max(x1, x2), std::min(y1, y2), std::max(y1, y2), ""});
  }
  ASSERT_FALSE(texts.empty()) << svg;
  for (const SvgBox& t : texts) {
    EXPECT_TRUE(t.x0 >= 0 && t.x1 <= W && t.y0 >= 0 && t.y1 <= H)
        << "\"" << t.what << "\" spans x " << t.x0 << " to " << t.x1 << ", y " << t.y0 << " to "
        << t.y1 << " in a " << W << " x " << H << " picture";
    for (const SvgBox& l : lines)
      EXPECT_FALSE(t.x0 < l.x1 && l.x0 < t.x1 && t.y0 <= l.y1 && l.y0 <= t.y1)
          << "\"" << t.what << "\" lies across the line at y " << l.y0;
  }
}

TEST(TwoAfcChart, LaysOutForAnyNumberOfScenes) {
  // Two scenes (the title and legend once overflowed 300 px), a 45 % share just under the 50 %
  // line, a long name, a scene nobody answered, one answer only; then twelve scenes.
  std::vector<ManifestPair> manifest = {{"a-0", "cornell", "still", 1},
                                        {"b-0", "a rather long scene name & more", "still", 1}};
  std::vector<Answer> answers;
  for (int i = 0; i < 20; ++i)
    answers.push_back({"p" + std::to_string(i), "a-0", i < 9 ? 1 : 2});
  answers.push_back({"p0", "b-0", 1});
  Analysis a = analyze(manifest, answers);
  std::string svg = analysis_svg(a, 0.05);
  expect_laid_out(svg);
  EXPECT_NE(svg.find(">45 % (9 of 20)<"), std::string::npos) << svg;
  EXPECT_NE(svg.find("a rather long scene name &amp; more"), std::string::npos) << svg;
  EXPECT_NE(svg.find("too few answers to test"), std::string::npos) << svg;
  expect_laid_out(analysis_svg(analyze({{"a-0", "x", "still", 1}}, {}), 0.05));
  expect_laid_out(analysis_svg(analyze({}, {}), 0.05));
  // Twelve scenes, scene s with s + 1 answers. (Names appended, not "q" + to_string(i): GCC 12
  // warns falsely on that, -Wrestrict.)
  std::vector<ManifestPair> twelve;
  std::vector<Answer> theirs;
  for (int s = 0; s < 12; ++s) {
    std::string id = "s", scene = "scene-";
    id += std::to_string(s);
    scene += std::to_string(s);
    twelve.push_back({id, scene, "still", 1});
    for (int i = 0; i < s + 1; ++i) {
      std::string who = "q";
      who += std::to_string(i);
      theirs.push_back({who, id, 1 + (i % 2)});
    }
  }
  expect_laid_out(analysis_svg(analyze(twelve, theirs), 0.05));
}

}  // namespace
}  // namespace sel::eval
