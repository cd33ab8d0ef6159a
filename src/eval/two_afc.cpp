#include "eval/two_afc.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>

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
    if (a.participant.empty() || a.pair.empty())
      throw std::runtime_error(path + ":" + std::to_string(line_no) +
                               ": empty participant or pair");
    out.push_back(a);
  }
  if (col_pair < 0) throw std::runtime_error(path + ": empty (no header)");
  return out;
}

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
  std::set<std::pair<std::string, std::string>> seen;
  std::set<std::string> participants;
  for (const Answer& ans : answers) {
    const auto it = pair_index.find(ans.pair);
    if (it == pair_index.end())
      throw std::runtime_error("answer of " + ans.participant + " names pair \"" + ans.pair +
                               "\", which the manifest does not have");
    if (ans.picked != 1 && ans.picked != 2)
      throw std::runtime_error("answer of " + ans.participant + " to " + ans.pair +
                               ": picked must be 1 or 2");
    if (!seen.insert({ans.participant, ans.pair}).second)
      throw std::runtime_error(ans.participant + " answered pair " + ans.pair + " twice");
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

std::string analysis_svg(const Analysis& a, double alpha) {
  const double W = 120 + 90.0 * double(std::max<size_t>(a.scenes.size(), 1)), H = 340;
  const double left = 60, top = 40, bottom = 80, plot_h = H - top - bottom;
  std::ostringstream o;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"%.0f\" height=\"%.0f\" "
                "font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%%\" "
                "height=\"100%%\" fill=\"white\"/>\n<text x=\"%.0f\" y=\"20\" font-size=\"14\">"
                "Share of answers that picked the reference (%d answers)</text>\n",
                W, H, left, a.answers);
  o << buf;
  const auto y_of = [&](double share) { return top + (1.0 - share) * plot_h; };
  for (double s : {0.0, 0.25, 0.5, 0.75, 1.0}) {
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.0f\" y1=\"%.1f\" x2=\"%.0f\" y2=\"%.1f\" stroke=\"%s\"%s/>"
                  "<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"end\">%.0f %%</text>\n",
                  left, y_of(s), W - 20, y_of(s), s == 0.5 ? "#d62728" : "#ccc",
                  s == 0.5 ? " stroke-dasharray=\"6 4\" stroke-width=\"2\"" : "", left - 6,
                  y_of(s) + 4, 100 * s);
    o << buf;
  }
  for (size_t i = 0; i < a.scenes.size(); ++i) {
    const Tally& t = a.scenes[i];
    const double x = left + 30 + 90.0 * double(i);
    const bool same = t.n > 0 && t.indistinguishable(alpha);
    std::snprintf(buf, sizeof buf,
                  "<rect x=\"%.0f\" y=\"%.1f\" width=\"50\" height=\"%.1f\" fill=\"%s\"/>"
                  "<text x=\"%.0f\" y=\"%.1f\" text-anchor=\"middle\">%.0f %%</text>"
                  "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\">%s</text>"
                  "<text x=\"%.0f\" y=\"%.0f\" text-anchor=\"middle\" font-size=\"10\">p = %.3g"
                  "</text>\n",
                  x, y_of(t.share()), plot_h * t.share(), same ? "#1f77b4" : "#ff7f0e", x + 25,
                  y_of(t.share()) - 4, 100 * t.share(), x + 25, H - bottom + 18,
                  t.name.c_str(), x + 25, H - bottom + 34, t.p);
    o << buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.0f\" y=\"%.0f\">blue: indistinguishable at alpha = %g (two-sided "
                "exact binomial test against 50 %%); orange: distinguishable</text>\n</svg>\n",
                left, H - 12, alpha);
  o << buf;
  return o.str();
}

}  // namespace sel::eval
