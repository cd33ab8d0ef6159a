#include "eval/fixation_report.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>

#include "core/json_write.h"
#include "core/timing.h"

namespace sel::eval {

using json::json_number;
using json::json_string;

namespace {

struct Column {
  const char* key;    // JSON
  const char* title;  // table and Markdown
  double MapScores::*field;
};

constexpr Column kColumns[] = {
    {"auc_judd", "AUC-Judd", &MapScores::auc_judd},
    {"sauc", "sAUC", &MapScores::sauc},
    {"nss", "NSS", &MapScores::nss},
    {"cc", "CC", &MapScores::cc},
    {"kl", "KL", &MapScores::kl},
    {"sim", "SIM", &MapScores::sim},
    {"f", "f", &MapScores::f_map},
    {"gain_linear", "gain lin", &MapScores::gain_linear},
    {"gain_sqrt", "gain sqrt", &MapScores::gain_sqrt},
};

std::string fixed(double v, int decimals = 3) {
  if (!std::isfinite(v)) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string pad_left(const std::string& s, size_t width) {
  return s.size() >= width ? s : std::string(width - s.size(), ' ') + s;
}
std::string pad_right(const std::string& s, size_t width) {
  return s.size() >= width ? s : s + std::string(width - s.size(), ' ');
}

std::string scores_json(const MapScores& s, const std::string& indent) {
  std::string j = "{";
  bool first = true;
  for (const Column& c : kColumns) {
    j += first ? "" : ", ";
    first = false;
    j += json_string(c.key) + ": " + json_number(s.*c.field);
  }
  (void)indent;
  return j + "}";
}

}  // namespace

FixationScorer::FixationScorer(const FixationScoringOptions& options,
                               std::vector<ScoredPicture> pictures)
    : options_(options), pictures_(std::move(pictures)) {
  fixations_ = read_fixations(options_.csv_path, {.skip_first = options_.skip_first});
  outside_.resize(pictures_.size());
  for (size_t i = 0; i < pictures_.size(); ++i)
    if (has_fixations(pictures_[i].stem)) {
      pool_.push_back(i);
      outside_[i] = sel::fixations_outside(fixations_.find(pictures_[i].stem)->second,
                                           pictures_[i].width, pictures_[i].height);
    }
}

std::vector<std::string> FixationScorer::outside_warnings() const {
  std::vector<std::string> lines;
  for (size_t i = 0; i < pictures_.size(); ++i) {
    const OutsideFixations& o = outside_[i];
    if (o.count == 0) continue;
    const ScoredPicture& p = pictures_[i];
    char b[512];
    std::snprintf(b, sizeof b,
                  ": %llu of its %zu fixations in %s are outside its %dx%d pixels, the first at "
                  "x=%g, y=%g (subject %d, index %d); they count at the nearest edge pixel",
                  static_cast<unsigned long long>(o.count), fixations_.find(p.stem)->second.size(),
                  options_.csv_path.c_str(), p.width, p.height, o.first.x, o.first.y,
                  o.first.subject, o.first.index);
    lines.push_back((p.path.empty() ? p.stem : p.path) + b);
  }
  return lines;
}

bool FixationScorer::has_fixations(const std::string& stem) const {
  auto it = fixations_.find(stem);
  return it != fixations_.end() && !it->second.empty();
}

std::vector<std::string> FixationScorer::stems_without_fixations() const {
  std::vector<std::string> out;
  for (const ScoredPicture& p : pictures_)
    if (!has_fixations(p.stem)) out.push_back(p.stem);
  return out;
}

void FixationScorer::score(size_t index,
                           const std::vector<std::pair<std::string, const ImageF*>>& maps) {
  const auto t0 = std::chrono::steady_clock::now();
  const ScoredPicture& pic = pictures_.at(index);
  const std::vector<Fixation>& list = fixations_.find(pic.stem)->second;
  const int w = pic.width, h = pic.height;
  const double sigma = options_.sigma_px > 0 ? options_.sigma_px : default_density_sigma_px(w, h);
  const uint64_t seed = seed_from_name(pic.stem);

  // sAUC's negatives: the fixations of other_images other pictures of the run, each scaled from
  // its size to this one's (as fixation_eval.py: drawn among the images scored).
  const size_t self = size_t(std::find(pool_.begin(), pool_.end(), index) - pool_.begin());
  std::vector<SizedFixations> others;
  for (size_t o : pick_others(pool_.size(), self, size_t(options_.other_images), seed)) {
    const ScoredPicture& other = pictures_[pool_[o]];
    others.push_back({&fixations_.find(other.stem)->second, other.width, other.height});
  }
  const ImageFixations f = image_fixations(list, w, h, sigma, negative_pixels(others, w, h), seed);

  auto centre_it = centre_.find({w, h});
  if (centre_it == centre_.end())
    centre_it = centre_.emplace(std::pair{w, h}, centre_prior(w, h)).first;
  const ImageD& centre = centre_it->second;

  ImageScores row;
  row.stem = pic.stem;
  row.width = w;
  row.height = h;
  row.fixations = f.points.fixations;
  row.fixations_outside = outside_[index].count;
  {
    std::vector<int> subjects;
    for (const Fixation& x : list) subjects.push_back(x.subject);
    std::sort(subjects.begin(), subjects.end());
    row.observers = int(std::unique(subjects.begin(), subjects.end()) - subjects.begin());
    observers_max_ = std::max(observers_max_, row.observers);
  }
  // One task per map, and one for each baseline: the two cores score two maps at a time.
  std::vector<std::string> names;
  for (const auto& [name, map] : maps) names.push_back(name);
  names.push_back("centre-baseline");
  names.push_back("humans");
  std::vector<MapScores> results(names.size());
  tbb::parallel_for(size_t(0), names.size(), [&](size_t i) {
    if (i < maps.size()) {
      const ImageF& m = *maps[i].second;
      if (m.width != w || m.height != h)
        throw std::logic_error("map " + names[i] + " is not the picture's size");
      results[i] = score_map(to_double(m), f, options_.score);
    } else if (names[i] == "centre-baseline") {
      results[i] = score_map(centre, f, options_.score);
    } else {
      results[i] = score_humans(list, f, options_.score);
    }
  });
  for (size_t i = 0; i < names.size(); ++i) {
    row.maps[names[i]] = results[i];
    if (std::find(map_order_.begin(), map_order_.end(), names[i]) == map_order_.end() &&
        i < maps.size())
      map_order_.push_back(names[i]);
  }
  scored_.push_back(std::move(row));
  scoring_s_ += seconds_since(t0);
}

uint64_t FixationScorer::fixations_outside() const {
  uint64_t n = 0;
  for (const ImageScores& r : scored_) n += r.fixations_outside;
  return n;
}

std::vector<std::pair<std::string, MeanScores>> FixationScorer::means() const {
  std::vector<std::string> order = map_order_;
  order.push_back("centre-baseline");
  order.push_back("humans");
  std::vector<std::pair<std::string, MeanScores>> out;
  for (const std::string& name : order) {
    std::vector<MapScores> per_image;
    for (const ImageScores& r : scored_) {
      auto it = r.maps.find(name);
      if (it != r.maps.end()) per_image.push_back(it->second);
    }
    out.emplace_back(name, mean_scores(per_image));
  }
  return out;
}

namespace {

std::string sigma_text(double sigma_px) {
  return sigma_px > 0 ? fixed(sigma_px, 1) + " px" : "24 px x long side / 800";
}

std::string describe_role(const std::string& name) {
  if (name == "centre-baseline") return "floor: centred Gaussian, sigma 0.25 W x 0.25 H";
  if (name == "humans")
    return "ceiling: NSS of each observer from the others' density; f and gain of the density "
           "itself";
  return "";
}

}  // namespace

std::string FixationScorer::table() const {
  std::string s;
  char b[512];
  std::snprintf(b, sizeof b,
                "fixations: %s, %zu images scored, %zu without fixations; first fixations %s; "
                "density sigma %s; gain at mean %.3g spp, %.3g to %.3g\n",
                options_.csv_path.c_str(), scored_.size(), stems_without_fixations().size(),
                options_.skip_first ? "dropped" : "kept", sigma_text(options_.sigma_px).c_str(),
                options_.score.mean_spp, options_.score.min_spp, options_.score.max_spp);
  s += b;
  if (const uint64_t outside = fixations_outside())
    s += "fixations outside their pictures: " + std::to_string(outside) +
         ", counted at the nearest edge pixel\n";
  s += pad_right("map", 12) + pad_left("images", 7);
  for (const Column& c : kColumns) s += pad_left(c.title, 10);
  s += "\n";
  for (const auto& [name, m] : means()) {
    s += pad_right(name, 12) + pad_left(std::to_string(m.images), 7);
    for (const Column& c : kColumns) s += pad_left(fixed(m.mean.*c.field), 10);
    s += "\n";
  }
  return s;
}

std::string FixationScorer::json() const {
  std::string j = "{\n";
  j += "  \"fixations\": " + json_string(options_.csv_path) + ",\n";
  j += "  \"images_scored\": " + std::to_string(scored_.size()) + ",\n";
  j += "  \"fixations_outside\": " + std::to_string(fixations_outside()) + ",\n";
  j += "  \"images_without_fixations\": [";
  {
    bool first = true;
    for (const std::string& stem : stems_without_fixations()) {
      j += (first ? "" : ", ") + json_string(stem);
      first = false;
    }
  }
  j += "],\n";
  j += "  \"first_fixations\": " + json_string(options_.skip_first ? "dropped" : "kept") + ",\n";
  j += "  \"density_sigma_px\": " +
       (options_.sigma_px > 0 ? json_number(options_.sigma_px)
                              : json_string("24 x long side / 800")) +
       ",\n";
  j += "  \"gain_mean_spp\": " + json_number(options_.score.mean_spp) + ",\n";
  j += "  \"gain_min_spp\": " + json_number(options_.score.min_spp) + ",\n";
  j += "  \"gain_max_spp\": " + json_number(options_.score.max_spp) + ",\n";
  j += "  \"sauc_splits\": " + std::to_string(options_.score.sauc_splits) + ",\n";
  j += "  \"sauc_other_images\": " + std::to_string(options_.other_images) + ",\n";
  j += "  \"means\": {\n";
  {
    const auto m = means();
    for (size_t i = 0; i < m.size(); ++i) {
      std::string scores = scores_json(m[i].second.mean, "");
      scores.insert(1, "\"images\": " + std::to_string(m[i].second.images) + ", ");
      j += "    " + json_string(m[i].first) + ": " + scores + (i + 1 < m.size() ? ",\n" : "\n");
    }
  }
  j += "  },\n";
  j += "  \"images\": [\n";
  for (size_t i = 0; i < scored_.size(); ++i) {
    const ImageScores& r = scored_[i];
    j += "    {\"image\": " + json_string(r.stem) + ", \"width\": " + std::to_string(r.width) +
         ", \"height\": " + std::to_string(r.height) +
         ", \"fixations\": " + std::to_string(r.fixations) +
         ", \"fixations_outside\": " + std::to_string(r.fixations_outside) +
         ", \"observers\": " + std::to_string(r.observers) + ",\n";
    size_t k = 0;
    for (const auto& [name, s] : r.maps)
      j += "      " + json_string(name) + ": " + scores_json(s, "") +
           (++k < r.maps.size() ? ",\n" : "\n");
    j += std::string("    }") + (i + 1 < scored_.size() ? ",\n" : "\n");
  }
  j += "  ]\n}\n";
  return j;
}

std::string FixationScorer::markdown() const {
  std::string md = "# Saliency maps against human fixations\n\n";
  char b[512];
  std::snprintf(b, sizeof b,
                "Fixations `%s`: %zu images scored, %zu without fixations. First fixations %s. "
                "Density: the fixated pixels blurred by a Gaussian of %s. Gain at a mean of "
                "%.3g samples per pixel, %.3g to %.3g. Means over images (gains: geometric).\n\n",
                options_.csv_path.c_str(), scored_.size(), stems_without_fixations().size(),
                options_.skip_first ? "dropped" : "kept", sigma_text(options_.sigma_px).c_str(),
                options_.score.mean_spp, options_.score.min_spp, options_.score.max_spp);
  md += b;
  if (const uint64_t outside = fixations_outside())
    md += std::to_string(outside) +
          " fixations outside their pictures count at the nearest edge pixel.\n\n";
  md += "| map | images |";
  for (const Column& c : kColumns) {
    md += ' ';
    md += c.title;
    md += " |";
  }
  md += "\n|---|---:|";
  for (size_t i = 0; i < std::size(kColumns); ++i) md += "---:|";
  md += "\n";
  for (const auto& [name, m] : means()) {
    const std::string role = describe_role(name);
    md += "| " + name + (role.empty() ? "" : " (" + role + ")") + " | " + std::to_string(m.images) +
          " |";
    for (const Column& c : kColumns) {
      md += ' ';
      md += fixed(m.mean.*c.field);
      md += " |";
    }
    md += '\n';
  }
  md += "\nAUC-Judd: ROC area with every fixated value as a threshold. sAUC: negatives from " +
        std::to_string(options_.other_images) +
        " other images' fixations, thresholds in steps of 0.1, mean of " +
        std::to_string(options_.score.sauc_splits) +
        " draws. NSS: the map's z-score at fixated pixels. CC: Pearson's r with the density. KL: "
        "of the density from the map (lower is better). SIM: histogram intersection. f: (sum "
        "sqrt m)^2 / (N sum m), the least share of samples the map could save. Gain: uniform's "
        "Monte Carlo variance over that of samples shared out by the map (n = clamp(1 + k m, 1, "
        "16), or by sqrt m), weighted by the fixation density.\n";
  const std::vector<std::string> missing = stems_without_fixations();
  if (!missing.empty()) {
    md += "\nWithout fixations:";
    for (const std::string& s : missing) md += " " + s;
    md += "\n";
  }
  return md;
}

}  // namespace sel::eval
