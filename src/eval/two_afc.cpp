#include "eval/two_afc.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string_view>

#include "core/files.h"
#include "core/json.h"

namespace sel::eval {

namespace {

// P(X = i) for i = 0..n, X ~ Binomial(n, 1/2): 2^-n C(n, i) by the recurrence
// C(n, i + 1) = C(n, i) (n - i) / (i + 1), in long double (2^-1000 is about 1e-301).
std::vector<long double> pmf_half(int n) {
  std::vector<long double> p(size_t(n) + 1);
  p[0] = std::ldexp(1.0L, -n);
  for (int i = 0; i < n; ++i) p[size_t(i) + 1] = p[size_t(i)] * (n - i) / (i + 1);
  return p;
}

void check(int k, int n) {
  if (n < 0 || n > 1000 || k < 0 || k > n)
    throw std::invalid_argument("binomial test: expected 0 <= k <= n <= 1000, got k = " +
                                std::to_string(k) + ", n = " + std::to_string(n));
}

std::vector<std::string> split_csv_line(const std::string& line) {
  // Fields as the experiment page writes them: plain, or quoted with "" for a quote.
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  out.push_back(field);
  return out;
}

std::string trim(std::string s) {
  const auto first = s.find_first_not_of(" \t");
  const auto last = s.find_last_not_of(" \t");
  return first == std::string::npos ? std::string() : s.substr(first, last - first + 1);
}

}  // namespace

double binomial_cdf_half(int k, int n) {
  check(std::clamp(k, 0, std::max(n, 0)), n);
  if (k < 0) return 0.0;
  if (k >= n) return 1.0;
  const std::vector<long double> p = pmf_half(n);
  long double s = 0;
  for (int i = 0; i <= k; ++i) s += p[size_t(i)];
  return double(std::min(s, 1.0L));
}

double binomial_two_sided_p(int k, int n) {
  check(k, n);
  const std::vector<long double> p = pmf_half(n);
  // Outcomes at most as likely as the one seen, with R's relative tolerance for ties.
  const long double limit = p[size_t(k)] * (1.0L + 1e-7L);
  long double s = 0;
  for (int i = 0; i <= n; ++i)
    if (p[size_t(i)] <= limit) s += p[size_t(i)];
  return double(std::min(s, 1.0L));
}

std::vector<ManifestPair> read_manifest(const std::string& path) {
  const std::string text = read_text_file(path);
  std::vector<ManifestPair> pairs;
  try {
    const json::Value root = json::parse(text);
    const json::Value* list = root.as_object().find("pairs");
    if (!list) root.fail("the manifest has no \"pairs\"");
    std::set<std::string> ids;
    for (const json::Value& v : list->as_array()) {
      v.as_object();
      ManifestPair p;
      const auto field = [&](const char* key) -> const json::Value& {
        const json::Value* f = v.find(key);
        if (!f) v.fail(std::string("a pair without \"") + key + "\"");
        return *f;
      };
      p.id = field("id").as_string();
      p.scene = field("scene").as_string();
      p.kind = field("kind").as_string();
      const json::Value& ref = field("reference");
      p.reference = int(ref.as_integer());
      if (p.reference != 1 && p.reference != 2) ref.fail("\"reference\" must be 1 or 2");
      if (!ids.insert(p.id).second) v.fail("pair \"" + p.id + "\" appears twice");
      pairs.push_back(p);
    }
  } catch (const json::Error& e) {
    throw std::runtime_error(path + ":" + e.what());
  }
  return pairs;
}

std::vector<Answer> read_answers(const std::string& path) {
  std::istringstream in(read_text_file(path));
  std::string line;
  int line_no = 0;
  int col_participant = -1, col_pair = -1, col_picked = -1;
  std::vector<Answer> out;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;
    const std::vector<std::string> f = split_csv_line(line);
    if (col_pair < 0) {
      for (int i = 0; i < int(f.size()); ++i) {
        const std::string h = trim(f[size_t(i)]);
        if (h == "participant") col_participant = i;
        if (h == "pair") col_pair = i;
        if (h == "picked") col_picked = i;
      }
      if (col_participant < 0 || col_pair < 0 || col_picked < 0)
        throw std::runtime_error(path + ":" + std::to_string(line_no) +
                                 ": expected a header with participant, pair and picked");
      continue;
    }
    const int need = std::max({col_participant, col_pair, col_picked});
    if (int(f.size()) <= need)
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": expected " +
                               std::to_string(need + 1) + " fields, got " +
                               std::to_string(f.size()));
    Answer a;
    a.participant = trim(f[size_t(col_participant)]);
    a.pair = trim(f[size_t(col_pair)]);
    const std::string picked = trim(f[size_t(col_picked)]);
    if (picked != "1" && picked != "2")
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": picked must be 1 or 2, got \"" + picked + "\"");
    a.picked = picked[0] - '0';
    a.file = path;
    a.line = line_no;
    if (a.participant.empty() || a.pair.empty())
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": empty participant or pair");
    out.push_back(a);
  }
  if (col_pair < 0)
    throw std::runtime_error(path + ":1: empty file (expected a header with participant, pair "
                             "and picked)");
  return out;
}

namespace {

// "file:line: " of an answer read from a file, "" otherwise.
std::string where(const Answer& a) {
  return a.file.empty() ? "" : a.file + ":" + std::to_string(a.line) + ": ";
}

}  // namespace

int answers_needed(double alpha) {
  int n = 1;
  // The least p of n answers is 2^(1 - n); 1100 answers reach any alpha a double holds.
  while (n < 1100 && std::ldexp(1.0, 1 - n) >= alpha) ++n;
  return n;
}

bool Tally::testable(double alpha) const { return n > 0 && std::ldexp(1.0, 1 - n) < alpha; }

Analysis analyze(const std::vector<ManifestPair>& manifest, const std::vector<Answer>& answers) {
  Analysis a;
  std::map<std::string, size_t> pair_index;
  std::map<std::string, size_t> scene_index;
  for (const ManifestPair& p : manifest) {
    pair_index[p.id] = a.pairs.size();
    a.pairs.push_back({p.id, p.scene});
    if (!scene_index.count(p.scene)) {
      scene_index[p.scene] = a.scenes.size();
      a.scenes.push_back({p.scene, p.scene});
    }
  }
  std::map<std::pair<std::string, std::string>, const Answer*> seen;  // the first answer
  std::set<std::string> participants;
  for (const Answer& ans : answers) {
    const auto it = pair_index.find(ans.pair);
    if (it == pair_index.end())
      throw std::runtime_error(where(ans) + "answer of " + ans.participant + " names pair \"" +
                               ans.pair + "\", which the manifest does not have");
    if (ans.picked != 1 && ans.picked != 2)
      throw std::runtime_error(where(ans) + "answer of " + ans.participant + " to " + ans.pair +
                               ": picked must be 1 or 2");
    const auto [first, fresh] = seen.emplace(std::pair{ans.participant, ans.pair}, &ans);
    if (!fresh) {
      const std::string before = where(*first->second);
      throw std::runtime_error(
          where(ans) + ans.participant + " answered pair " + ans.pair + " twice" +
          (before.empty() ? "" : " (first at " + before.substr(0, before.size() - 2) + ")"));
    }
    participants.insert(ans.participant);
    const ManifestPair& p = manifest[it->second];
    const int hit = ans.picked == p.reference ? 1 : 0;
    Tally& t = a.pairs[it->second];
    ++t.n;
    t.reference += hit;
    Tally& s = a.scenes[scene_index[p.scene]];
    ++s.n;
    s.reference += hit;
    ++a.answers;
  }
  a.participants = int(participants.size());
  for (std::vector<Tally>* list : {&a.pairs, &a.scenes})
    for (Tally& t : *list)
      t.p = t.n > 0 && t.n <= 1000 ? binomial_two_sided_p(t.reference, t.n) : 1.0;
  return a;
}

std::string verdict(const Tally& t, double alpha) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", alpha);
  if (t.n == 0) return "no answers";
  if (!t.testable(alpha))
    return std::string("too few answers to test at alpha = ") + buf + " (" +
           std::to_string(answers_needed(alpha)) + " needed)";
  return std::string(t.indistinguishable(alpha) ? "indistinguishable" : "distinguishable") +
         " at alpha = " + buf;
}

std::string analysis_markdown(const Analysis& a, double alpha) {
  std::ostringstream o;
  char buf[256];
  o << a.answers << " answers from " << a.participants << " participants.\n\n";
  o << "| pair | scene | answers | picked the reference | share | p (two-sided exact binomial) "
       "| verdict |\n|---|---|---|---|---|---|---|\n";
  for (const Tally& t : a.pairs) {
    std::snprintf(buf, sizeof buf, "| %s | %s | %d | %d | %.2f | %.4g | %s |\n", t.name.c_str(),
                  t.scene.c_str(), t.n, t.reference, t.share(), t.p, verdict(t, alpha).c_str());
    o << buf;
  }
  o << "\n| scene | answers | picked the reference | share | p | verdict |\n"
       "|---|---|---|---|---|---|\n";
  for (const Tally& t : a.scenes) {
    std::snprintf(buf, sizeof buf, "| %s | %d | %d | %.2f | %.4g | %s |\n", t.name.c_str(), t.n,
                  t.reference, t.share(), t.p, verdict(t, alpha).c_str());
    o << buf;
  }
  return o.str();
}

std::string analysis_csv(const Analysis& a, double alpha) {
  std::ostringstream o;
  o << "level,name,scene,answers,picked_reference,share,p,verdict\n";
  char buf[256];
  for (const auto& [level, list] : {std::pair{"pair", &a.pairs}, std::pair{"scene", &a.scenes}})
    for (const Tally& t : *list) {
      std::snprintf(buf, sizeof buf, "%s,%s,%s,%d,%d,%.6f,%.6g,%s\n", level, t.name.c_str(),
                    t.scene.c_str(), t.n, t.reference, t.share(), t.p,
                    verdict(t, alpha).c_str());
      o << buf;
    }
  return o.str();
}

namespace {

std::string xml_escape(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A line's width in a sans-serif font of `size` px, estimated without font metrics: 0.62 em a
// character, more than Helvetica's digits (0.56) or its average lowercase letter (about 0.5),
// so that what is laid out by it fits.
double text_width(std::string_view s, double size) {
  size_t chars = 0;
  for (unsigned char c : s) chars += (c & 0xC0) != 0x80;  // UTF-8: count the lead bytes
  return 0.62 * size * double(chars);
}

std::string svg_text(double x, double y, std::string_view text, double size = 12,
                     const char* anchor = "start") {
  char buf[128];
  std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" font-size=\"%g\" text-anchor=\"%s\">",
                x, y, size, anchor);
  return buf + xml_escape(text) + "</text>\n";
}

std::string svg_line(double x1, double y1, double x2, double y2, const char* style) {
  char buf[192];
  std::snprintf(buf, sizeof buf, "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" %s/>\n",
                x1, y1, x2, y2, style);
  return buf;
}

std::string svg_rect(double x, double y, double w, double h, const char* fill) {
  char buf[160];
  std::snprintf(buf, sizeof buf,
                "<rect x=\"%.1f\" y=\"%.1f\" width=\"%.1f\" height=\"%.1f\" fill=\"%s\"/>\n", x, y,
                w, h, fill);
  return buf;
}

constexpr const char* kBlue = "#1f77b4";
constexpr const char* kOrange = "#ff7f0e";
constexpr const char* kGrey = "#999";
constexpr const char* kChanceLine =
    "stroke=\"#d62728\" stroke-dasharray=\"6 4\" stroke-width=\"2\"";

// What goes under a scene's bar: its name, share and p.
struct BarLabels {
  std::string name, share, p;
  const char* fill;
};

BarLabels bar_labels(const Tally& t, double alpha) {
  char buf[96];
  BarLabels b{t.name, "no answers", "", kGrey};
  if (t.n == 0) return b;
  std::snprintf(buf, sizeof buf, "%.0f %% (%d of %d)", 100 * t.share(), t.reference, t.n);
  b.share = buf;
  std::snprintf(buf, sizeof buf, "p = %.3g", t.p);
  b.p = buf;
  b.fill = !t.testable(alpha) ? kGrey : t.indistinguishable(alpha) ? kBlue : kOrange;
  return b;
}

}  // namespace

std::string analysis_svg(const Analysis& a, double alpha) {
  constexpr double margin = 16, left = 56, top = 44, plot_h = 220, row = 16, legend_row = 18;
  std::vector<BarLabels> labels;
  std::vector<double> column;  // each scene's width, from its labels
  double plot_w = 0;
  bool grey = false;
  for (const Tally& t : a.scenes) {
    labels.push_back(bar_labels(t, alpha));
    const BarLabels& b = labels.back();
    grey = grey || b.fill == kGrey;
    column.push_back(std::max({64.0, text_width(b.name, 12) + 16, text_width(b.share, 12) + 16,
                               text_width(b.p, 11) + 16}));
    plot_w += column.back();
  }
  plot_w = std::max(plot_w, 64.0);
  char buf[160];
  std::snprintf(buf, sizeof buf, "Share of answers that picked the reference (%d answers)",
                a.answers);
  const std::string title = buf;
  std::vector<std::pair<const char*, std::string>> legend;  // swatch (nullptr: the line), text
  std::snprintf(buf, sizeof buf, "indistinguishable at alpha = %g (p >= alpha)", alpha);
  legend.emplace_back(kBlue, buf);
  legend.emplace_back(kOrange, "distinguishable (p < alpha)");
  if (grey) {
    std::snprintf(buf, sizeof buf, "too few answers to test at alpha = %g (%d needed), or none",
                  alpha, answers_needed(alpha));
    legend.emplace_back(kGrey, buf);
  }
  legend.emplace_back(nullptr, "50 %: chance; p from the two-sided exact binomial test against it");
  double legend_w = 0;
  for (const auto& [swatch, text] : legend) legend_w = std::max(legend_w, text_width(text, 12));

  const double base = top + plot_h;  // the 0 % line
  const double legend_top = base + 3 * row + 24;
  const double W = std::ceil(std::max({left + plot_w + margin, 2 * margin + text_width(title, 14),
                                       2 * margin + 24 + legend_w}));
  const double H = std::ceil(legend_top + double(legend.size()) * legend_row + 8);
  const auto y_of = [&](double share) { return top + (1.0 - share) * plot_h; };

  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\">\n<rect width=\"100%%\" height=\"100%%\" "
                "fill=\"white\"/>\n",
                W, H);
  std::string o = buf;
  o += svg_text(margin, 24, title, 14);
  // The grid, then the bars, then the 50 % line over them; the axis labels left of the lines.
  for (double s : {0.0, 0.25, 0.75, 1.0})
    o += svg_line(left, y_of(s), left + plot_w, y_of(s), "stroke=\"#ccc\"");
  for (double s : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    std::snprintf(buf, sizeof buf, "%.0f %%", 100 * s);
    o += svg_text(left - 6, y_of(s) + 4, buf, 12, "end");
  }
  double x = left;
  for (size_t i = 0; i < a.scenes.size(); ++i) {
    const Tally& t = a.scenes[i];
    const double centre = x + column[i] / 2, bar = std::min(48.0, column[i] - 16);
    if (t.n > 0) o += svg_rect(centre - bar / 2, y_of(t.share()), bar, plot_h * t.share(),
                               labels[i].fill);
    o += svg_text(centre, base + row, labels[i].name, 12, "middle");
    o += svg_text(centre, base + 2 * row, labels[i].share, 12, "middle");
    if (!labels[i].p.empty()) o += svg_text(centre, base + 3 * row, labels[i].p, 11, "middle");
    x += column[i];
  }
  o += svg_line(left, y_of(0.5), left + plot_w, y_of(0.5), kChanceLine);
  for (size_t i = 0; i < legend.size(); ++i) {
    const double y = legend_top + double(i) * legend_row;
    if (legend[i].first)
      o += svg_rect(margin, y - 10, 16, 10, legend[i].first);
    else
      o += svg_line(margin, y - 5, margin + 16, y - 5, kChanceLine);
    o += svg_text(margin + 24, y, legend[i].second);
  }
  return o + "</svg>\n";
}

}  // namespace sel::eval
