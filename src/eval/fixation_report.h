// `selective saliency --image ... --fixations FILE.csv`: scores each picture's maps against the
// fixations on it (eval/fixations.h), with the benchmark's floor (a centred Gaussian) and
// ceiling (each observer from the others), and reports the means as a table, JSON and Markdown.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/image.h"
#include "eval/fixations.h"

namespace sel::eval {

struct FixationScoringOptions {
  std::string csv_path;
  bool skip_first = false;
  double sigma_px = 0;  // 0: 24 px x long side / 800
  ScoreOptions score;
  int other_images = 10;  // whose fixations are sAUC's negatives (fixation_eval.py's 10)
};

// One picture of the run: its stem and size (read from its header before the work, so that
// every image's sAUC negatives can be scaled from any other).
struct ScoredPicture {
  std::string stem;
  int width = 0, height = 0;
  std::string path;  // the file, for messages (the stem when empty)
};

struct ImageScores {
  std::string stem;
  int width = 0, height = 0;
  uint64_t fixations = 0;
  uint64_t fixations_outside = 0;  // of those, outside the picture (counted at its edge)
  int observers = 0;
  std::map<std::string, MapScores> maps;  // model maps, "centre", "humans"
};

class FixationScorer {
 public:
  // Throws FixationError for a malformed file.
  FixationScorer(const FixationScoringOptions& options, std::vector<ScoredPicture> pictures);

  bool has_fixations(const std::string& stem) const;
  // The stems of `pictures` without fixations, in order.
  std::vector<std::string> stems_without_fixations() const;
  // One line per picture with fixations outside it (they count at its nearest edge pixel, as in
  // the reference scripts): the picture, how many, the first one's x, y. Without "warning: ".
  std::vector<std::string> outside_warnings() const;

  // Scores `maps` (name, map at the picture's size) of picture `index`, and the centre and humans
  // baselines; maps in parallel.
  void score(size_t index, const std::vector<std::pair<std::string, const ImageF*>>& maps);

  // Means over the images scored: arithmetic, gains geometric.
  std::vector<std::pair<std::string, MeanScores>> means() const;

  std::string table() const;     // for stdout
  std::string json() const;      // fixations.json
  std::string markdown() const;  // fixations.md
  size_t images_scored() const { return scored_.size(); }
  uint64_t fixations_outside() const;  // over the images scored
  double scoring_s() const { return scoring_s_; }

 private:
  FixationScoringOptions options_;
  std::vector<ScoredPicture> pictures_;
  FixationSet fixations_;
  std::vector<size_t> pool_;  // pictures with fixations: sAUC's other images come from these
  std::vector<OutsideFixations> outside_;  // per picture
  std::vector<std::string> map_order_;
  std::vector<ImageScores> scored_;
  std::map<std::pair<int, int>, ImageD> centre_;  // by size
  double scoring_s_ = 0;
  int observers_max_ = 0;
};

}  // namespace sel::eval
