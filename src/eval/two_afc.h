// Two-alternative forced choice (2AFC): the answers of an experiment on reference/selective
// pairs (`selective pairs` writes the stimuli and the page, the page writes the answers), and
// their analysis: per pair and per scene, the share of observers who picked the reference and
// a two-sided exact binomial test against 50 %.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace sel::eval {

// P(X <= k) for X ~ Binomial(n, 1/2), exactly (sums of binomial coefficients in long double;
// n up to 1000).
double binomial_cdf_half(int k, int n);

// The two-sided exact binomial test of k successes in n trials against p = 1/2: the
// probability, under p = 1/2, of an outcome at most as likely as k (R's binom.test, which for
// p = 1/2 is twice the smaller tail, at most 1). Throws std::invalid_argument unless
// 0 <= k <= n <= 1000.
double binomial_two_sided_p(int k, int n);

// One pair of the manifest: which of its two stimuli (1 or 2, in showing order) is the
// reference.
struct ManifestPair {
  std::string id;
  std::string scene;
  std::string kind;  // "still" or "animation"
  int reference = 1;
};

// The pairs of a manifest.json (`selective pairs`), with file:line:col messages.
std::vector<ManifestPair> read_manifest(const std::string& path);

// One answer: participant, pair id, the stimulus picked as the higher quality (1 or 2), and
// where it was read, for messages (no file: not read from one).
struct Answer {
  Answer() = default;
  // (A constructor, so that {participant, pair, picked} leaves the place out without a warning.)
  Answer(std::string participant_, std::string pair_, int picked_, std::string file_ = {},
         int line_ = 0)
      : participant(std::move(participant_)),
        pair(std::move(pair_)),
        picked(picked_),
        file(std::move(file_)),
        line(line_) {}
  std::string participant;
  std::string pair;
  int picked = 0;
  std::string file;
  int line = 0;
};

// The answers of one CSV file (header `participant,pair,picked` first, in any column order,
// other columns ignored). Throws std::runtime_error naming the file and line of a malformed row.
std::vector<Answer> read_answers(const std::string& path);

struct Tally {
  std::string name;      // the pair id, or the scene
  std::string scene;
  int n = 0;             // answers
  int reference = 0;     // answers that picked the reference
  double share() const { return n ? double(reference) / double(n) : 0.0; }
  double p = 1.0;        // two-sided exact binomial test against 1/2
  // Whether n answers can reach p < alpha at all: the least p of n answers, all alike, is
  // 2^(1 - n), so at 0.05 fewer than 6 answers can never be distinguishable.
  bool testable(double alpha) const;
  bool indistinguishable(double alpha) const { return p >= alpha; }
};

// The fewest answers with which the test can reach p < alpha (6 at 0.05); alpha in (0, 1).
int answers_needed(double alpha);

struct Analysis {
  std::vector<Tally> pairs;   // in manifest order; pairs nobody answered have n = 0
  std::vector<Tally> scenes;  // in order of first appearance in the manifest
  int answers = 0;
  int participants = 0;
};

// Throws std::runtime_error for an answer naming a pair the manifest does not have, a choice
// that is not 1 or 2, or a participant answering the same pair twice; the message starts with
// the answer's "file:line: " when it has one.
Analysis analyze(const std::vector<ManifestPair>& manifest, const std::vector<Answer>& answers);

// The verdict of one tally: "indistinguishable at alpha = 0.05", "distinguishable at ...",
// "too few answers to test at alpha = 0.05 (6 needed)" when no outcome of its n answers could
// be distinguishable, or "no answers".
std::string verdict(const Tally& t, double alpha);

// A Markdown table of the pairs and the scenes.
std::string analysis_markdown(const Analysis& a, double alpha);
// A CSV of the same rows (level = pair or scene).
std::string analysis_csv(const Analysis& a, double alpha);
// A bar chart like the paper's Figures 5 and 6: per scene, the share of answers that picked
// the reference, with the 50 % line and the binomial test's verdict. Its width follows from
// what it holds (the scenes' names, the title, the legend); each scene's share, count and p
// are written under its bar, away from the chart's lines.
std::string analysis_svg(const Analysis& a, double alpha);

}  // namespace sel::eval
