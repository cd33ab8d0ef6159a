#include "eval/bench_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace sel::eval {

// The metrics the CSV has a column of and the report plots.
const Metric kMetrics[6] = {
    {"weighted_rmse", "saliency-weighted RMSE (display luma)", true,
     [](const Row& r) { return r.e.weighted; }},
    {"salient_rmse", "RMSE over the most salient quarter (display luma)", true,
     [](const Row& r) { return r.salient; }},
    {"rmse", "RMSE (linear RGB)", true, [](const Row& r) { return r.e.rmse; }},
    {"relmse", "relMSE (linear RGB, epsilon 0.01)", true, [](const Row& r) { return r.e.relmse; }},
    {"psnr", "PSNR, dB (display RGB)", false, [](const Row& r) { return r.e.psnr; }},
    {"dssim", "1 - SSIM (display luma)", true, [](const Row& r) { return 1.0 - r.e.ssim; }},
};

// The row `strategy` of `scene`, or null.
const Row* find_row(const std::vector<Row>& rows, const std::string& scene,
                    const std::string& strategy) {
  for (const Row& r : rows)
    if (r.scene == scene && r.strategy == strategy) return &r;
  return nullptr;
}

// A budget's weighted RMSE over uniform's at the same mean spp (equal work: the same seed and
// the same samples in all), NaN for rows without a budget or without that uniform row.
double weighted_vs_uniform(const std::vector<Row>& rows, const Row& r) {
  if (!(r.budget > 0)) return std::nan("");
  // A denoised budget against denoised uniform.
  const bool dn = r.family.ends_with("+dn");
  const Row* u =
      find_row(rows, r.scene, "uniform " + std::to_string(int(r.budget)) + (dn ? " +dn" : ""));
  return u && u->e.weighted > 0 ? r.e.weighted / u->e.weighted : std::nan("");
}

std::string csv(const std::vector<Row>& rows) {
  std::ostringstream o;
  o << "scene,strategy,family,budget_spp,mean_spp,snapshot_s,map_s,allocation_s,pilot_s,trace_s,"
       "denoise_s,total_s,rmse,relmse,psnr_db,ssim,weighted_rmse,salient_rmse,weighted_rmse_vs_"
       "uniform\n";
  char buf[512];
  for (const Row& r : rows) {
    const double vs = weighted_vs_uniform(rows, r);
    std::snprintf(buf, sizeof buf,
                  "%s,%s,%s,%g,%.4f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.7g,%.7g,%.5f,%.7f,%.7g,"
                  "%.7g,",
                  r.scene.c_str(), r.strategy.c_str(), r.family.c_str(), r.budget, r.mean_spp,
                  r.snapshot_s, r.map_s, r.allocation_s, r.pilot_s, r.trace_s, r.denoise_s,
                  r.total_s(), r.e.rmse, r.e.relmse, r.e.psnr, r.e.ssim, r.e.weighted, r.salient);
    o << buf;
    // Empty where there is no budget (uniform itself, the paper's mapping).
    if (std::isfinite(vs)) {
      std::snprintf(buf, sizeof buf, "%.5f", vs);
      o << buf;
    }
    o << "\n";
  }
  return o.str();
}

namespace {

// Uniform's time to reach `error` (log-log interpolation between its points), or NaN outside
// their range.
double uniform_time_at(const std::vector<const Row*>& uniform, double error) {
  for (size_t i = 0; i + 1 < uniform.size(); ++i) {
    const double e0 = uniform[i]->e.weighted, e1 = uniform[i + 1]->e.weighted;
    if ((error <= e0 && error >= e1) || (error >= e0 && error <= e1)) {
      if (e0 == e1) return uniform[i]->total_s();
      const double t = (std::log(error) - std::log(e0)) / (std::log(e1) - std::log(e0));
      return std::exp(std::log(uniform[i]->total_s()) +
                      t * (std::log(uniform[i + 1]->total_s()) - std::log(uniform[i]->total_s())));
    }
  }
  return std::nan("");
}

// A family's weighted error at time `t` (log-log between its points), or NaN outside them.
double error_at_time(const std::vector<const Row*>& line, double t) {
  for (size_t i = 0; i + 1 < line.size(); ++i) {
    const double t0 = line[i]->total_s(), t1 = line[i + 1]->total_s();
    if (t >= std::min(t0, t1) && t <= std::max(t0, t1)) {
      if (t0 == t1) return line[i]->e.weighted;
      const double u = (std::log(t) - std::log(t0)) / (std::log(t1) - std::log(t0));
      return std::exp(std::log(line[i]->e.weighted) +
                      u * (std::log(line[i + 1]->e.weighted) - std::log(line[i]->e.weighted)));
    }
  }
  return std::nan("");
}

}  // namespace

static std::map<std::string, std::vector<const Row*>> families(const std::vector<Row>& rows,
                                                        const std::string& scene) {
  std::map<std::string, std::vector<const Row*>> f;
  for (const Row& r : rows)
    if (r.scene == scene && r.strategy != "selective" && r.strategy != "selective +dn")
      f[r.family].push_back(&r);
  for (auto& [name, line] : f)
    std::sort(line.begin(), line.end(),
              [](const Row* a, const Row* b) { return a->total_s() < b->total_s(); });
  return f;
}

std::string markdown(const std::vector<Row>& rows, const std::vector<std::string>& scenes,
                     const ReportSetup& s) {
  std::ostringstream o;
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "# selective bench\n\n%dx%d, reference %d spp; times in seconds (snapshot + map "
                "+ allocation + pilot + trace); errors against the reference, the weighted one "
                "by the reference's own saliency, the salient quarter's over the quarter of the "
                "pixels that saliency rates highest (display luma, unweighted there). The budget "
                "renders selective@M: the %s curve, 1 to %d spp.\n\n",
                s.width, s.height, s.reference_spp,
                s.sqrt_curve ? "square-root" : "linear",
                s.budget_max_spp);
  o << buf;
  o << "| scene | strategy | mean spp | time | weighted RMSE | salient quarter's RMSE | RMSE | "
       "relMSE | PSNR | SSIM |\n"
       "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    std::snprintf(buf, sizeof buf,
                  "| %s | %s | %.2f | %.2f | %.5f | %.5f | %.5f | %.5f | %.2f | %.4f |\n",
                  r.scene.c_str(), r.strategy.c_str(), r.mean_spp, r.total_s(), r.e.weighted,
                  r.salient, r.e.rmse, r.e.relmse, r.e.psnr, r.e.ssim);
    o << buf;
  }
  o << "\n| scene | selective / uniform time at equal weighted error | lowest weighted error at "
       "uniform 4's time | at uniform 8's time | fewest samples for uniform 16's weighted "
       "error if errors fell as 1/n: weights alone | each pixel's 16 spp error as its "
       "variance |\n"
       "|---|---|---|---|---|---|\n";
  for (const std::string& scene : scenes) {
    auto f = families(rows, scene);
    const Row* sel = nullptr;
    for (const Row& r : rows)
      if (r.scene == scene && r.strategy == "selective") sel = &r;
    const auto& uniform = f["uniform"];
    if (!sel || uniform.size() < 5) continue;
    const double tu = uniform_time_at(uniform, sel->e.weighted);
    std::string ratio = "-";
    if (std::isfinite(tu)) {
      std::snprintf(buf, sizeof buf, "%.2f", sel->total_s() / tu);
      ratio = buf;
    } else {
      ratio = sel->e.weighted > uniform.front()->e.weighted ? "worse than uniform 1"
                                                        : "better than uniform 16";
    }
    std::string best[2];
    for (int k = 0; k < 2; ++k) {
      const double t = uniform[k == 0 ? 2 : 3]->total_s();
      double lowest = INFINITY;
      for (const auto& [name, line] : f) {
        const double e = error_at_time(line, t);
        if (std::isfinite(e) && e < lowest) {
          lowest = e;
          std::snprintf(buf, sizeof buf, "%s (%.5f)", name.c_str(), e);
          best[k] = buf;
        }
      }
      if (best[k].empty()) best[k] = "-";
    }
    EqualErrorFraction equal{std::nan(""), std::nan("")};
    for (const Row* u : uniform)
      if (u->strategy == "uniform 16") equal = u->equal;
    std::snprintf(buf, sizeof buf, " %.2f | %.2f |", equal.flat, equal.oracle);
    o << "| " << scene << " | " << ratio << " | " << best[0] << " | " << best[1] << " |" << buf
      << "\n";
  }

  // Equal work: each budget against uniform at its mean spp (the same seed, the same number of
  // samples); the paper's mapping against uniform 16, by time and by the salient quarter.
  o << "\n| scene | weighted RMSE, selective@2 / uniform 2 | selective@4 / uniform 4 | "
       "selective@8 / uniform 8 | hybrid@4 / uniform 4 | hybrid@8 / uniform 8 | "
       "selective: mean spp | selective's time / uniform 16's | "
       "salient quarter's RMSE, selective | uniform 16 |\n"
       "|---|---|---|---|---|---|---|---|---|---|\n";
  const auto cell = [&](double v, const char* format) {
    if (!std::isfinite(v)) return std::string("-");
    std::snprintf(buf, sizeof buf, format, v);
    return std::string(buf);
  };
  for (const std::string& scene : scenes) {
    const Row* sel = find_row(rows, scene, "selective");
    const Row* u16 = find_row(rows, scene, "uniform 16");
    if (!sel || !u16) continue;
    o << "| " << scene << " |";
    for (const char* strategy : {"selective@2", "selective@4", "selective@8", "hybrid@4", "hybrid@8"}) {
      const Row* r = find_row(rows, scene, strategy);
      o << " " << cell(r ? weighted_vs_uniform(rows, *r) : std::nan(""), "%.3f") << " |";
    }
    const double time_ratio = u16->total_s() > 0 ? sel->total_s() / u16->total_s() : std::nan("");
    o << " " << cell(sel->mean_spp, "%.2f") << " | " << cell(time_ratio, "%.3f") << " | "
      << cell(sel->salient, "%.5f") << " | " << cell(u16->salient, "%.5f") << " |\n";
  }

  // Denoised: the default render at 4 mean spp (hybrid@4 +dn) against raw uniform renders of
  // 16, 64 and 256 spp, each metric's ratio (SSIM: the default's minus uniform's; under 1, or
  // for SSIM over 0, the default is better).
  o << "\n## Denoised\n\nThe default render at 4 mean spp, denoised (`hybrid@4 +dn`), against "
       "raw uniform renders: relMSE and weighted RMSE as ratios (default / uniform, under 1 is "
       "better), SSIM as the difference (default - uniform, over 0 is better).\n\n"
       "| scene | default: relMSE, SSIM, weighted RMSE, time | vs uniform 16 | vs uniform 64 | "
       "vs uniform 256 |\n|---|---|---|---|---|\n";
  for (const std::string& scene : scenes) {
    const Row* d = find_row(rows, scene, "hybrid@4 +dn");
    if (!d) continue;
    std::snprintf(buf, sizeof buf, "| %s | %.5f, %.4f, %.5f, %.2f s |", scene.c_str(), d->e.relmse,
                  d->e.ssim, d->e.weighted, d->total_s());
    o << buf;
    for (int n : {16, 64, 256}) {
      const Row* u = find_row(rows, scene, "uniform " + std::to_string(n));
      if (!u) {
        o << " - |";
        continue;
      }
      std::snprintf(buf, sizeof buf, " %.3f, %+.4f, %.3f |", d->e.relmse / u->e.relmse,
                    d->e.ssim - u->e.ssim, d->e.weighted / u->e.weighted);
      o << buf;
    }
    o << "\n";
  }
  o << "\nEqual samples after denoising: weighted RMSE of each denoised budget over denoised "
       "uniform's at the same mean spp.\n\n"
       "| scene | hybrid@4 +dn / uniform 4 +dn | hybrid@8 +dn / uniform 8 +dn | "
       "selective@4 +dn / uniform 4 +dn | selective@8 +dn / uniform 8 +dn | "
       "adaptive@4 +dn / uniform 4 +dn | denoise time / uniform 4's trace |\n"
       "|---|---|---|---|---|---|---|\n";
  for (const std::string& scene : scenes) {
    o << "| " << scene << " |";
    for (const char* strategy :
         {"hybrid@4", "hybrid@8", "selective@4", "selective@8", "adaptive@4"}) {
      const std::string st = strategy;
      const Row* r = find_row(rows, scene, st + " +dn");
      const Row* u = find_row(rows, scene, "uniform " + st.substr(st.find('@') + 1) + " +dn");
      o << " "
        << cell(r && u && u->e.weighted > 0 ? r->e.weighted / u->e.weighted : std::nan(""), "%.3f")
        << " |";
    }
    const Row* u4 = find_row(rows, scene, "uniform 4 +dn");
    o << " " << cell(u4 && u4->trace_s > 0 ? u4->denoise_s / u4->trace_s : std::nan(""), "%.3f")
      << " |\n";
  }
  return o.str();
}

// Error against time, log-log (PSNR: linear in dB), one polyline per family, the paper's
// mapping as a single marker.
std::string svg(const std::vector<Row>& rows, const std::string& scene, const Metric& m) {
  const double W = 640, H = 420, left = 70, right = 150, top = 30, bottom = 50;
  double tmin = INFINITY, tmax = 0, vmin = INFINITY, vmax = -INFINITY;
  for (const Row& r : rows) {
    if (r.scene != scene) continue;
    const double v = m.value(r);
    if (!std::isfinite(v) || (m.log_scale && v <= 0) || r.total_s() <= 0) continue;
    tmin = std::min(tmin, r.total_s());
    tmax = std::max(tmax, r.total_s());
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" "
       "fill=\"white\"/>\n";
  o << "<text x=\"" << left << "\" y=\"18\" font-size=\"14\">" << scene << ": " << m.label
    << " against time</text>\n";
  if (!(tmax > 0) || !std::isfinite(vmin)) {
    o << "<text x=\"" << left << "\" y=\"60\">no finite values</text>\n</svg>\n";
    return o.str();
  }
  if (tmax <= tmin) tmax = tmin * 1.1;
  if (vmax <= vmin) vmax = m.log_scale ? vmin * 1.1 : vmin + 1;
  const auto fx = [&](double t) {
    return left + (std::log(t) - std::log(tmin)) / (std::log(tmax) - std::log(tmin)) *
                      (W - left - right);
  };
  const auto fy = [&](double v) {
    const double u = m.log_scale ? (std::log(v) - std::log(vmin)) / (std::log(vmax) - std::log(vmin))
                                 : (v - vmin) / (vmax - vmin);
    return H - bottom - u * (H - top - bottom);
  };
  o << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << W - left - right
    << "\" height=\"" << H - top - bottom << "\" fill=\"none\" stroke=\"#888\"/>\n";
  char buf[256];
  for (double t : {tmin, std::sqrt(tmin * tmax), tmax}) {
    std::snprintf(buf, sizeof buf,
                  "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">%.3g s</text>\n", fx(t),
                  H - bottom + 16, t);
    o << buf;
  }
  for (double v : {vmin, m.log_scale ? std::sqrt(vmin * vmax) : 0.5 * (vmin + vmax), vmax}) {
    std::snprintf(buf, sizeof buf, "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"end\">%.3g</text>\n",
                  left - 6, fy(v) + 4, v);
    o << buf;
  }
  std::snprintf(buf, sizeof buf,
                "<text x=\"%.1f\" y=\"%.1f\" text-anchor=\"middle\">time (s, log)</text>\n",
                left + 0.5 * (W - left - right), H - 12);
  o << buf;
  // Each family's denoised line is its raw line's colour, dashed.
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd",
                           "#1f77b4", "#d62728", "#2ca02c", "#9467bd"};
  const char* names[] = {"uniform",    "selective",    "adaptive",    "hybrid",
                         "uniform+dn", "selective+dn", "adaptive+dn", "hybrid+dn"};
  auto f = families(rows, scene);
  for (int k = 0; k < 8; ++k) {
    const char* dash = k >= 4 ? " stroke-dasharray=\"6 3\"" : "";
    const auto& line = f[names[k]];
    std::string points;
    for (const Row* r : line) {
      const double v = m.value(*r);
      if (!std::isfinite(v) || (m.log_scale && v <= 0)) continue;
      std::snprintf(buf, sizeof buf, "%.1f,%.1f ", fx(r->total_s()), fy(v));
      points += buf;
      std::snprintf(buf, sizeof buf, "<circle cx=\"%.1f\" cy=\"%.1f\" r=\"3\" fill=\"%s\"/>\n",
                    fx(r->total_s()), fy(v), colours[k]);
      o << buf;
    }
    o << "<polyline fill=\"none\" stroke=\"" << colours[k] << "\" stroke-width=\"2\"" << dash
      << " points=\"" << points << "\"/>\n";
    std::snprintf(buf, sizeof buf,
                  "<line x1=\"%.1f\" y1=\"%.1f\" x2=\"%.1f\" y2=\"%.1f\" stroke=\"%s\" "
                  "stroke-width=\"2\"%s/><text x=\"%.1f\" y=\"%.1f\">%s</text>\n",
                  W - right + 12, top + 14 + 18 * k, W - right + 32, top + 14 + 18 * k, colours[k],
                  dash, W - right + 38, top + 18 + 18 * k, names[k]);
    o << buf;
  }
  for (const Row& r : rows)
    if (r.scene == scene && r.strategy == "selective" && std::isfinite(m.value(r)) &&
        (!m.log_scale || m.value(r) > 0)) {
      std::snprintf(buf, sizeof buf,
                    "<rect x=\"%.1f\" y=\"%.1f\" width=\"8\" height=\"8\" fill=\"%s\"/>"
                    "<text x=\"%.1f\" y=\"%.1f\">paper's mapping</text>\n",
                    fx(r.total_s()) - 4, fy(m.value(r)) - 4, colours[1], fx(r.total_s()) + 7,
                    fy(m.value(r)) - 6);
      o << buf;
    }
  o << "</svg>\n";
  return o.str();
}

}  // namespace sel::eval
