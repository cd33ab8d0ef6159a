// What any allocation of samples could reach if it knew each pixel's expected error curve, for
// issue 17's equal-work target (docs/benchmarks.md, "Run time against error"). For a bundled
// scene's bench frame at 900x900 (the middle frame, as `selective bench` renders it):
//   1. K independent uniform renders at each of 2, 8 and 32 spp give each pixel's mean squared
//      display-luma error against the reference, 3x3-pooled;
//   2. a power law e_i(n) = c_i n^-a_i is fitted per pixel (least squares in log-log), and, as
//      the old bound assumed, a 1/n model with c_i from 8 spp;
//   3. the allocation of 1 to --max-spp samples minimising sum w_i e_i(n_i) at mean M (M = 4, 8;
//      w the bench's judge, SelectivePipeline::judging_map) is found (KKT: n_i ~ (w c a /
//      lambda)^(1 / (1 + a)), lambda by bisection), its predicted ratio sqrt(sum w e(n) /
//      sum w e(M)) printed, and the allocation rendered (seed 300) and measured against uniform
//      M (seed 0) as the bench measures hybrid@M.
// The prediction is optimistic (the fit's noise is allocated to); the rendered ratio is what such
// an oracle gets. An adaptive render can beat it, because it also sees where its own samples
// fell off. Usage:
//   oracle_bench SCENE --reference EXR [--renders K] [--max-spp N]
// with the reference `selective bench` cached (DIR/references/<scene>.<frame>.<key>.exr).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "bundled_scenes.h"
#include "core/image_io.h"
#include "eval/image_metrics.h"
#include "selective/pipeline.h"
#include "tracer/tracer.h"

using namespace sel;
using namespace sel::selective;

namespace {

// Mean of the 3x3 neighbourhood (clipped at the borders).
std::vector<double> box3(const std::vector<double>& a, int w, int h) {
  std::vector<double> out(a.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      double s = 0;
      int c = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          if (u < 0 || v < 0 || u >= w || v >= h) continue;
          s += a[size_t(v) * size_t(w) + size_t(u)];
          ++c;
        }
      out[size_t(y) * size_t(w) + size_t(x)] = s / c;
    }
  return out;
}

int usage() {
  std::fprintf(stderr, "usage: oracle_bench SCENE --reference EXR [--renders K] [--max-spp N]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string name = argv[1];
  std::string reference_path;
  int renders = 6, max_spp = 64;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage();
    if (a == "--reference") reference_path = argv[++i];
    else if (a == "--renders") renders = std::atoi(argv[++i]);
    else if (a == "--max-spp") max_spp = std::atoi(argv[++i]);
    else return usage();
  }
  if (reference_path.empty() || renders < 1 || max_spp < 8 || max_spp > 255) return usage();
  const int W = 900, H = 900;
  const Scene scene = bench::load_bundled_scene(name);
  const int frame = scene.frame_count / 2;
  Tracer tracer(scene);
  tracer.set_frame(scene.frame_view(frame));
  TraceOptions options;
  options.max_depth = scene.settings.max_depth;
  const ImageRGB reference = read_rgb(reference_path);
  if (reference.width != W || reference.height != H) {
    std::fprintf(stderr, "%s: the reference must be 900x900\n", reference_path.c_str());
    return 2;
  }
  saliency::Options model;
  model.fps = scene.fps;
  model.channel_maps = false;
  selective::SelectivePipeline pipeline(scene, W, H, model, selective::AllocationOptions{});
  const int warm = frame > 0 ? frame - 1 : 0;
  pipeline.start(warm);
  selective::SelectiveFrame sf;
  pipeline.frame(warm, &sf, nullptr, false);
  pipeline.frame(frame, &sf, nullptr, false);
  const ImageF judge = pipeline.judging_map(reference.pixels);

  const size_t N = size_t(W) * size_t(H);
  const ImageF yr = display_luminance(reference);
  const int counts[3] = {2, 8, 32};
  std::vector<double> e[3];
  for (int j = 0; j < 3; ++j) {
    e[j].assign(N, 0.0);
    for (int k = 0; k < renders; ++k) {
      TraceOptions o = options;
      o.seed = uint32_t(5000 + 17 * k + j);  // independent of the bench's seeds (0, 200, 300)
      const ImageF y = display_luminance(tracer.render_uniform(W, H, counts[j], o));
      for (size_t i = 0; i < N; ++i) {
        const double d = double(y.pixels[i]) - double(yr.pixels[i]);
        e[j][i] += d * d / renders;
      }
    }
    e[j] = box3(e[j], W, H);
    std::fprintf(stderr, "%s: %d renders at %d spp\n", name.c_str(), renders, counts[j]);
  }
  std::vector<double> c(N), a(N), w(N);
  double lx[3], mx = 0, sxx = 0;
  for (int j = 0; j < 3; ++j) mx += (lx[j] = std::log(double(counts[j]))) / 3;
  for (int j = 0; j < 3; ++j) sxx += (lx[j] - mx) * (lx[j] - mx);
  double weighted = 0, weighted_a = 0;
  for (size_t i = 0; i < N; ++i) {
    double ly[3], my = 0, sxy = 0;
    for (int j = 0; j < 3; ++j) my += (ly[j] = std::log(std::max(e[j][i], 1e-12))) / 3;
    for (int j = 0; j < 3; ++j) sxy += (lx[j] - mx) * (ly[j] - my);
    a[i] = std::clamp(-sxy / sxx, 0.02, 1.5);
    c[i] = std::exp(my + a[i] * mx);
    w[i] = judge.pixels[i];
    const double at4 = w[i] * c[i] * std::pow(4.0, -a[i]);
    weighted += at4;
    weighted_a += at4 * a[i];
  }
  std::printf("%s: pixels' MSE ~ n^-a, error-weighted mean a = %.3f\n", name.c_str(),
              weighted_a / weighted);
  for (const double m : {4.0, 8.0}) {
    const ImageRGB uniform = tracer.render_uniform(W, H, int(m), options);
    const double uniform_error = weighted_rmse(uniform, reference, judge);
    for (const bool power_law : {true, false}) {
      const auto ci = [&](size_t i) { return power_law ? c[i] : e[1][i] * 8.0; };
      const auto ai = [&](size_t i) { return power_law ? a[i] : 1.0; };
      const auto n_at = [&](size_t i, double lambda) {
        const double g = w[i] * ci(i) * ai(i);
        if (!(g > 0)) return 1.0;
        return std::clamp(std::pow(g / lambda, 1.0 / (1.0 + ai(i))), 1.0, double(max_spp));
      };
      double lo = 1e-30, hi = 1e10;
      for (int it = 0; it < 200; ++it) {
        const double mid = std::sqrt(lo * hi);
        double total = 0;
        for (size_t i = 0; i < N; ++i) total += n_at(i, mid);
        (total > m * double(N) ? lo : hi) = mid;
      }
      std::vector<double> n(N);
      double predicted = 0, predicted_uniform = 0;
      for (size_t i = 0; i < N; ++i) {
        n[i] = n_at(i, std::sqrt(lo * hi));
        // Both judged by the power law, the better model of the two.
        predicted += w[i] * c[i] * std::pow(n[i], -a[i]);
        predicted_uniform += w[i] * c[i] * std::pow(m, -a[i]);
      }
      // Integer counts: floors, then the largest remainders up to the budget.
      ImageU8 spp(W, H);
      std::vector<std::pair<double, size_t>> remainder(N);
      uint64_t total = 0;
      for (size_t i = 0; i < N; ++i) {
        const int f = int(std::floor(n[i]));
        spp.pixels[i] = uint8_t(f);
        total += uint64_t(f);
        remainder[i] = {n[i] - f, i};
      }
      std::sort(remainder.begin(), remainder.end(), std::greater<>());
      for (size_t k = 0; total < uint64_t(m * double(N)) && k < N; ++k, ++total)
        spp.pixels[remainder[k].second]++;
      TraceOptions o = options;
      o.seed = 300;
      const ImageRGB image = tracer.render(spp, o);
      std::printf("%s @%g, %s: predicted %.4f, rendered %.4f of uniform's weighted RMSE\n",
                  name.c_str(), m, power_law ? "power-law oracle" : "1/n oracle      ",
                  std::sqrt(predicted / predicted_uniform),
                  weighted_rmse(image, reference, judge) / uniform_error);
      std::fflush(stdout);
    }
  }
  return 0;
}
