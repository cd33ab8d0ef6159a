#include "eval/fixations.h"

#include <algorithm>
#include <cfloat>
#include <charconv>
#include <fstream>
#include <numeric>
#include <optional>
#include <span>
#include <system_error>

#include "core/budget.h"

namespace sel {

namespace {

constexpr size_t kMaxLineBytes = 4096;
constexpr size_t kMaxStemBytes = 255;
constexpr int kMaxSubjectOrIndex = 1'000'000;
constexpr double kMaxCoordinatePx = 1e6;
constexpr double kMaxDurationMs = 1e9;
constexpr std::string_view kHeader = "image,subject,index,x,y,duration_ms";
// The columns the header must name, in kHeader's order.
constexpr std::string_view kColumnNames[] = {"image", "subject", "index", "x", "y", "duration_ms"};
constexpr size_t kColumns = std::size(kColumnNames);

// splitmix64: a small, fast, well-mixed generator; the metrics need reproducible draws, not a
// particular stream.
struct Rng {
  uint64_t state;
  explicit Rng(uint64_t seed) : state(seed) {}
  uint64_t next() {
    uint64_t z = (state += 0x9E3779B97F4A7C15ull);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
  }
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  size_t below(size_t n) { return size_t(uniform() * double(n)); }
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// Printable excerpt of a field for a message: control bytes as '?', at most 40 bytes.
std::string shown(std::string_view s) {
  std::string out = "\"";
  for (size_t i = 0; i < s.size() && i < 40; ++i)
    out += (static_cast<unsigned char>(s[i]) < 0x20 || s[i] == 0x7f) ? '?' : s[i];
  if (s.size() > 40) out += "...";
  return out + "\"";
}

class Reader {
 public:
  Reader(const std::string& name, size_t line) : name_(name), line_(line) {}
  [[noreturn]] void fail(const std::string& what) const {
    throw FixationError(name_ + ":" + std::to_string(line_) + ": " + what);
  }
  int integer(std::string_view column, std::string_view text) const {
    int v = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, v);
    if (text.empty() || ec != std::errc() || ptr != end)
      fail(std::string(column) + ": expected a whole number, got " + shown(text));
    if (v < 0) fail(std::string(column) + " is negative (" + std::string(text) + ")");
    if (v > kMaxSubjectOrIndex)
      fail(std::string(column) + " is over " + std::to_string(kMaxSubjectOrIndex) + " (" +
           std::string(text) + ")");
    return v;
  }
  double number(std::string_view column, std::string_view text, double max) const {
    double v = 0;
    const char* end = text.data() + text.size();
    auto [ptr, ec] = std::from_chars(text.data(), end, v);
    if (text.empty() || ec == std::errc::invalid_argument || ptr != end)
      fail(std::string(column) + ": expected a number, got " + shown(text));
    if (ec != std::errc() || !std::isfinite(v))
      fail(std::string(column) + ": expected a finite number, got " + shown(text));
    if (v < 0) fail(std::string(column) + " is negative (" + std::string(text) + ")");
    if (v > max) fail(std::string(column) + " is too large (" + std::string(text) + ")");
    return v;
  }

 private:
  const std::string& name_;
  size_t line_;
};

void check_sizes(const ImageD& a, const ImageD& b, const char* what) {
  if (a.width != b.width || a.height != b.height)
    throw std::invalid_argument(std::string(what) + ": the map is " + std::to_string(a.width) +
                                "x" + std::to_string(a.height) + ", the density " +
                                std::to_string(b.width) + "x" + std::to_string(b.height));
}

void check_pixels(const ImageD& map, const std::vector<uint32_t>& pixels, const char* what) {
  for (uint32_t p : pixels)
    if (p >= map.size())
      throw std::invalid_argument(std::string(what) + ": pixel index " + std::to_string(p) +
                                  " outside the " + std::to_string(map.width) + "x" +
                                  std::to_string(map.height) + " map");
}

// np.trapz(y, x) over (0,0), the points in order, (1,1).
double trapezoids(std::span<const double> tp, std::span<const double> fp) {
  double area = 0, x0 = 0, y0 = 0;
  for (size_t i = 0; i <= tp.size(); ++i) {
    const double x1 = i < tp.size() ? fp[i] : 1.0, y1 = i < tp.size() ? tp[i] : 1.0;
    area += (x1 - x0) * (y1 + y0) / 2;
    x0 = x1;
    y0 = y1;
  }
  return area;
}

// AUC-Judd of map + jitter (jitter may be empty: none).
double auc_judd_with(const ImageD& map, const std::vector<uint32_t>& fixated,
                     std::span<const double> jitter) {
  const size_t total = map.size(), n = fixated.size();
  if (n == 0 || n >= total) return NAN;
  auto value = [&](size_t i) { return map.pixels[i] + (jitter.empty() ? 0.0 : jitter[i]); };
  double lo = INFINITY, hi = -INFINITY;
  for (size_t i = 0; i < total; ++i) {
    const double v = value(i);
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi > lo)) return NAN;
  const double range = hi - lo;
  auto scaled = [&](size_t i) { return (value(i) - lo) / range; };
  std::vector<double> thresholds(n);  // ascending
  for (size_t j = 0; j < n; ++j) thresholds[j] = scaled(fixated[j]);
  std::sort(thresholds.begin(), thresholds.end());
  // at_or_above[c]: pixels at or above exactly the c lowest thresholds; one pass with a binary
  // search instead of sorting all the pixels.
  // A table over [0, 1] gives where the search starts: a few steps instead of a binary search.
  constexpr int kCells = 4096;
  std::vector<uint32_t> first_above(kCells + 1);
  for (int c = 0; c <= kCells; ++c)
    first_above[size_t(c)] =
        uint32_t(std::upper_bound(thresholds.begin(), thresholds.end(), double(c) / kCells) -
                 thresholds.begin());
  std::vector<uint64_t> at_or_above(n + 1, 0);
  for (size_t i = 0; i < total; ++i) {
    const double v = scaled(i);
    const int cell = std::clamp(int(v * kCells) - 1, 0, kCells);
    size_t c = first_above[size_t(cell)];  // thresholds <= cell / kCells <= v are counted
    while (c > 0 && thresholds[c - 1] > v) --c;
    while (c < n && thresholds[c] <= v) ++c;
    at_or_above[c]++;
  }
  // Pixels at or above threshold j (ascending) = sum of at_or_above[c] for c > j.
  std::vector<double> tp(n), fp(n);
  uint64_t above = 0;
  for (size_t j = n; j-- > 0;) {
    above += at_or_above[j + 1];
    const size_t rank = n - j;  // 1 for the highest threshold
    tp[rank - 1] = double(rank) / double(n);
    fp[rank - 1] = (double(above) - double(rank)) / double(total - n);
  }
  return trapezoids(tp, fp);
}

std::vector<double> jitter_for(size_t n, uint64_t seed) {
  Rng rng(seed);
  std::vector<double> j(n);
  for (double& v : j) v = rng.uniform() / 1e7;
  return j;
}

struct MeanStd {
  double mean = 0, std = 0;  // std with ddof = 1
};
MeanStd mean_std(const std::vector<double>& v) {
  MeanStd r;
  if (v.size() < 2) return {v.empty() ? NAN : v[0], NAN};
  double s = 0;
  for (double x : v) s += x;
  r.mean = s / double(v.size());
  double ss = 0;
  for (double x : v) ss += (x - r.mean) * (x - r.mean);
  r.std = std::sqrt(ss / double(v.size() - 1));
  return r;
}

double nss_with(const ImageD& map, const std::vector<uint32_t>& fixated, MeanStd ms) {
  if (fixated.empty()) return NAN;
  double s = 0;
  for (uint32_t p : fixated) s += (map.pixels[p] - ms.mean) / (ms.std + 1e-12);
  return s / double(fixated.size());
}

// 1-D Gaussian of scipy's _gaussian_kernel1d: exp(-x^2 / (2 sigma^2)) over [-r, r], sum 1.
std::vector<double> gaussian_kernel(double sigma, int radius) {
  std::vector<double> k(size_t(2 * radius + 1));
  double sum = 0;
  for (int i = -radius; i <= radius; ++i) {
    k[size_t(i + radius)] = std::exp(-0.5 / (sigma * sigma) * double(i) * double(i));
    sum += k[size_t(i + radius)];
  }
  for (double& v : k) v /= sum;
  return k;
}

// Adds weight * kernel(x - px) kernel(y - py) around pixel p, clipped to the image: the blur of
// an impulse, which is the separable filter's result exactly (zero outside the image).
void splat(ImageD& out, uint32_t p, double weight, const std::vector<double>& k, int radius) {
  const int px = int(p % uint32_t(out.width)), py = int(p / uint32_t(out.width));
  const int x0 = std::max(0, px - radius), x1 = std::min(out.width - 1, px + radius);
  const int y0 = std::max(0, py - radius), y1 = std::min(out.height - 1, py + radius);
  for (int y = y0; y <= y1; ++y) {
    const double wy = weight * k[size_t(y - py + radius)];
    double* row = &out.pixels[size_t(y) * size_t(out.width)];
    const double* kx = &k[size_t(x0 - px + radius)];
    for (int x = x0; x <= x1; ++x) row[x] += wy * kx[x - x0];
  }
}

int kernel_radius(double sigma) { return int(3.5 * sigma + 0.5); }

}  // namespace

namespace {

// The header's columns: where each of kColumnNames is (the file may order them as it likes and
// add others, which are ignored), and how many fields every row has.
struct Header {
  size_t at[kColumns] = {};
  size_t fields = 0;
};

Header parse_header(const std::vector<std::string_view>& fields, std::string_view line,
                    const Reader& r) {
  Header h;
  h.fields = fields.size();
  bool found[kColumns] = {};
  for (size_t i = 0; i < fields.size(); ++i)
    for (size_t c = 0; c < kColumns; ++c)
      if (fields[i] == kColumnNames[c]) {
        if (found[c]) r.fail("the header names column " + std::string(kColumnNames[c]) + " twice");
        found[c] = true;
        h.at[c] = i;
      }
  std::string missing;
  for (size_t c = 0; c < kColumns; ++c)
    if (!found[c]) missing += (missing.empty() ? "" : ", ") + std::string(kColumnNames[c]);
  if (!missing.empty())
    r.fail("expected the header \"" + std::string(kHeader) + "\" (columns in any order), got " +
           shown(line) + " (no " + missing + ")");
  return h;
}

void split_fields(std::string_view line, std::vector<std::string_view>* fields) {
  fields->clear();
  for (size_t start = 0;;) {
    const size_t comma = line.find(',', start);
    fields->push_back(
        trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
}

}  // namespace

FixationSet parse_fixations(std::string_view text, const std::string& name,
                            const FixationReadOptions& options) {
  FixationSet set;
  size_t line_no = 0, rows = 0;
  std::optional<Header> header;
  std::vector<std::string_view> fields;
  size_t pos = 0;
  while (pos < text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    std::string_view line = text.substr(pos, end - pos);
    pos = end + 1;
    ++line_no;
    const Reader r(name, line_no);
    if (line.size() > kMaxLineBytes)
      r.fail("line longer than " + std::to_string(kMaxLineBytes) + " bytes");
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (!header && line.substr(0, 3) == "\xEF\xBB\xBF") line.remove_prefix(3);
    if (trim(line).empty()) continue;
    split_fields(line, &fields);
    if (!header) {
      header = parse_header(fields, line, r);
      continue;
    }
    if (fields.size() != header->fields)
      r.fail("expected " + std::to_string(header->fields) + " columns (as the header), got " +
             std::to_string(fields.size()));
    if (++rows > kMaxFixationRows)
      r.fail("more than " + std::to_string(kMaxFixationRows) + " fixations");
    const auto field = [&](size_t column) { return fields[header->at[column]]; };
    const std::string_view stem = field(0);
    if (stem.empty()) r.fail("image: empty name");
    if (stem.size() > kMaxStemBytes)
      r.fail("image: name longer than " + std::to_string(kMaxStemBytes) + " bytes");
    for (char c : stem)
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f || c == '/' || c == '"')
        r.fail("image: " + shown(stem) + " is not a file stem (control character, '/' or '\"')");
    Fixation f;
    f.subject = r.integer("subject", field(1));
    f.index = r.integer("index", field(2));
    f.x = r.number("x", field(3), kMaxCoordinatePx);
    f.y = r.number("y", field(4), kMaxCoordinatePx);
    f.duration_ms = r.number("duration_ms", field(5), kMaxDurationMs);
    if (options.skip_first && f.index == 0) continue;
    auto it = set.find(stem);
    if (it == set.end()) it = set.emplace(std::string(stem), std::vector<Fixation>{}).first;
    it->second.push_back(f);
  }
  if (!header)
    throw FixationError(name + ":1: empty file (expected the header \"" + std::string(kHeader) +
                        "\")");
  return set;
}

FixationSet read_fixations(const std::string& path, const FixationReadOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FixationError(path + ":1: cannot be read");
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw FixationError(path + ":1: cannot be read");
  if (uint64_t(size) > kMaxFixationFileBytes) throw FixationError(path + ":1: larger than 1 GiB");
  in.seekg(0);
  std::string text(size_t(size), '\0');
  in.read(text.data(), size);
  if (!in) throw FixationError(path + ":1: cannot be read");
  return parse_fixations(text, path, options);
}

FixationPixels fixation_pixels(const std::vector<Fixation>& fixations, int width, int height,
                               double scale_x, double scale_y) {
  FixationPixels p;
  p.width = width;
  p.height = height;
  if (width <= 0 || height <= 0) return p;
  std::vector<uint32_t> all;
  all.reserve(fixations.size());
  for (const Fixation& f : fixations) {
    // nearbyint rounds half to even under the default rounding mode, as Python's round().
    const double x = std::clamp(std::nearbyint(f.x * scale_x), 0.0, double(width - 1));
    const double y = std::clamp(std::nearbyint(f.y * scale_y), 0.0, double(height - 1));
    all.push_back(uint32_t(y) * uint32_t(width) + uint32_t(x));
  }
  std::sort(all.begin(), all.end());
  for (size_t i = 0; i < all.size();) {
    size_t j = i;
    while (j < all.size() && all[j] == all[i]) ++j;
    p.pixels.push_back(all[i]);
    p.counts.push_back(uint32_t(j - i));
    i = j;
  }
  p.fixations = all.size();
  return p;
}

OutsideFixations fixations_outside(const std::vector<Fixation>& fixations, int width,
                                   int height) {
  OutsideFixations out;
  for (const Fixation& f : fixations)
    if (f.x >= width || f.y >= height)
      if (out.count++ == 0) out.first = f;
  return out;
}

ImageD fixation_density(const FixationPixels& p, double sigma_px, bool counts) {
  if (!(sigma_px > 0) || !std::isfinite(sigma_px))
    throw std::invalid_argument("fixation_density: sigma must be positive");
  ImageD d(p.width, p.height, 0.0);
  const int radius = kernel_radius(sigma_px);
  const std::vector<double> k = gaussian_kernel(sigma_px, radius);
  for (size_t i = 0; i < p.pixels.size(); ++i)
    splat(d, p.pixels[i], counts ? double(p.counts[i]) : 1.0, k, radius);
  return d;
}

double default_density_sigma_px(int width, int height) {
  return 24.0 * double(std::max(width, height)) / 800.0;
}

ImageD centre_prior(int width, int height) {
  ImageD m(width, height);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const double dx = (x - width / 2.0) / (0.25 * width);
      const double dy = (y - height / 2.0) / (0.25 * height);
      m.at(x, y) = std::exp(-(dx * dx + dy * dy) / 2);
    }
  return m;
}

ImageD to_double(const ImageF& map) {
  ImageD d(map.width, map.height);
  std::copy(map.pixels.begin(), map.pixels.end(), d.pixels.begin());
  return d;
}

double auc_judd(const ImageD& map, const std::vector<uint32_t>& fixated, uint64_t seed) {
  check_pixels(map, fixated, "auc_judd");
  const std::vector<double> jitter = jitter_for(map.size(), seed);
  return auc_judd_with(map, fixated, jitter);
}

double shuffled_auc(const ImageD& map, const std::vector<uint32_t>& fixated,
                    const std::vector<uint32_t>& negatives, int splits, uint64_t seed) {
  check_pixels(map, fixated, "shuffled_auc");
  check_pixels(map, negatives, "shuffled_auc");
  const size_t k = std::min(fixated.size(), negatives.size());
  if (k == 0 || splits < 1 || map.empty()) return NAN;
  const auto [lo_it, hi_it] = std::minmax_element(map.pixels.begin(), map.pixels.end());
  const double lo = *lo_it, range = *hi_it - lo + 1e-12;
  std::vector<double> pos(fixated.size());
  for (size_t i = 0; i < fixated.size(); ++i) pos[i] = (map.pixels[fixated[i]] - lo) / range;
  const double pos_max = *std::max_element(pos.begin(), pos.end());
  Rng rng(seed);
  std::vector<uint32_t> pool = negatives;
  std::vector<double> neg(k), tp, fp;
  double sum = 0;
  for (int s = 0; s < splits; ++s) {
    // k of the pool without replacement: the first k steps of a Fisher-Yates shuffle.
    for (size_t i = 0; i < k; ++i) {
      std::swap(pool[i], pool[i + rng.below(pool.size() - i)]);
      neg[i] = (map.pixels[pool[i]] - lo) / range;
    }
    const double stop = std::max(pos_max, *std::max_element(neg.begin(), neg.end())) + 1e-12;
    // np.arange(0, stop, 0.1), highest first: ceil(stop / 0.1) thresholds i * 0.1.
    const int count = int(std::ceil(stop / 0.1));
    tp.assign(size_t(count), 0.0);
    fp.assign(size_t(count), 0.0);
    for (int t = 0; t < count; ++t) {
      const double th = double(count - 1 - t) * 0.1;
      size_t a = 0, b = 0;
      for (double v : pos) a += v >= th;
      for (double v : neg) b += v >= th;
      tp[size_t(t)] = double(a) / double(pos.size());
      fp[size_t(t)] = double(b) / double(k);
    }
    sum += trapezoids(tp, fp);
  }
  return sum / splits;
}

double nss(const ImageD& map, const std::vector<uint32_t>& fixated) {
  check_pixels(map, fixated, "nss");
  return nss_with(map, fixated, mean_std(map.pixels));
}

double cc(const ImageD& map, const ImageD& density) {
  check_sizes(map, density, "cc");
  const size_t n = map.size();
  if (n < 2) return NAN;
  double ma = 0, mb = 0;
  for (size_t i = 0; i < n; ++i) {
    ma += map.pixels[i];
    mb += density.pixels[i];
  }
  ma /= double(n);
  mb /= double(n);
  double sab = 0, saa = 0, sbb = 0;
  for (size_t i = 0; i < n; ++i) {
    const double a = map.pixels[i] - ma, b = density.pixels[i] - mb;
    sab += a * b;
    saa += a * a;
    sbb += b * b;
  }
  return sab / std::sqrt(saa * sbb);
}

double kl_divergence(const ImageD& map, const ImageD& density) {
  check_sizes(map, density, "kl_divergence");
  double sm = 0, sd = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    sm += map.pixels[i];
    sd += density.pixels[i];
  }
  if (!(sm > 0) || !(sd > 0)) return NAN;
  const double eps = DBL_EPSILON;
  double kl = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    const double g = density.pixels[i] / sd;
    if (g == 0) continue;  // 0 log(eps) = 0
    kl += g * std::log(eps + g / (map.pixels[i] / sm + eps));
  }
  return kl;
}

double similarity(const ImageD& map, const ImageD& density) {
  check_sizes(map, density, "similarity");
  if (map.empty()) return NAN;
  const auto [lo_it, hi_it] = std::minmax_element(map.pixels.begin(), map.pixels.end());
  const double lo = *lo_it, range = *hi_it - lo + 1e-12;
  double sx = 0, sd = 0;
  for (size_t i = 0; i < map.size(); ++i) {
    sx += (map.pixels[i] - lo) / range;
    sd += density.pixels[i];
  }
  if (!(sx > 0) || !(sd > 0)) return NAN;
  double s = 0;
  for (size_t i = 0; i < map.size(); ++i)
    s += std::min((map.pixels[i] - lo) / range / sx, density.pixels[i] / sd);
  return s;
}

double concentration(const ImageD& w) {
  double s = 0, r = 0;
  for (double v : w.pixels) {
    v = std::max(v, 0.0);
    s += v;
    r += std::sqrt(v);
  }
  if (!(s > 0)) return NAN;
  return r * r / (double(w.size()) * s);
}

double allocation_scale(const std::vector<double>& x, double mean_spp, double lo, double hi) {
  // The renderer's budget solver, to the last bit rather than the renderer's thousandth of a
  // sample: human_gain.py bisects [0, 1e6] 100 times, which pins the same k.
  const size_t n = x.size();
  if (n == 0) return NAN;
  auto total = [&](double k) {
    double s = 0;
    for (double v : x) s += std::min(lo + k * v, hi);
    return s;
  };
  return budget_scale(total, mean_spp * double(n), 0.0, 1e6);
}

double allocation_gain(const ImageD& map, const ImageD& count_density, GainMapping mapping,
                       double mean_spp, double lo, double hi) {
  check_sizes(map, count_density, "allocation_gain");
  if (map.empty()) return NAN;
  std::vector<double> x(map.size());
  double top = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double m = std::max(map.pixels[i], 0.0);
    x[i] = mapping == GainMapping::kSqrt ? std::sqrt(m) : m;
    top = std::max(top, x[i]);
  }
  for (double& v : x) v /= top + 1e-12;
  const double k = allocation_scale(x, mean_spp, lo, hi);
  double sw = 0, swn = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double w = count_density.pixels[i];
    if (w == 0) continue;
    sw += w;
    swn += w / std::clamp(lo + k * x[i], lo, hi);
  }
  if (!(sw > 0)) return NAN;
  return (1.0 / mean_spp) / (swn / sw);
}

std::vector<size_t> pick_others(size_t pool, size_t self, size_t count, uint64_t seed) {
  std::vector<size_t> all;
  for (size_t i = 0; i < pool; ++i)
    if (i != self) all.push_back(i);
  Rng rng(seed ^ 0x5A17E5A17E5ull);
  const size_t k = std::min(count, all.size());
  for (size_t i = 0; i < k; ++i) std::swap(all[i], all[i + rng.below(all.size() - i)]);
  all.resize(k);
  return all;
}

std::vector<uint32_t> negative_pixels(const std::vector<SizedFixations>& others, int width,
                                      int height) {
  std::vector<uint32_t> all;
  for (const SizedFixations& o : others) {
    if (!o.fixations || o.width <= 0 || o.height <= 0) continue;
    const FixationPixels p = fixation_pixels(*o.fixations, width, height, double(width) / o.width,
                                             double(height) / o.height);
    all.insert(all.end(), p.pixels.begin(), p.pixels.end());
  }
  std::sort(all.begin(), all.end());
  all.erase(std::unique(all.begin(), all.end()), all.end());
  return all;
}

uint64_t seed_from_name(std::string_view name) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (char c : name) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

ImageFixations image_fixations(const std::vector<Fixation>& fixations, int width, int height,
                               double sigma_px, std::vector<uint32_t> negatives, uint64_t seed) {
  ImageFixations f;
  f.points = fixation_pixels(fixations, width, height);
  f.density = fixation_density(f.points, sigma_px, false);
  f.count_density = fixation_density(f.points, sigma_px, true);
  f.negatives = std::move(negatives);
  f.seed = seed;
  f.jitter = jitter_for(f.density.size(), seed);
  f.sigma_px = sigma_px;
  return f;
}

MapScores score_map(const ImageD& map, const ImageFixations& f, const ScoreOptions& o) {
  check_sizes(map, f.density, "score_map");
  MapScores s;
  const std::vector<uint32_t>& px = f.points.pixels;
  check_pixels(map, px, "score_map");
  s.auc_judd =
      f.jitter.size() == map.size() ? auc_judd_with(map, px, f.jitter) : auc_judd(map, px, f.seed);
  s.sauc = shuffled_auc(map, px, f.negatives, o.sauc_splits, f.seed + 1);
  s.nss = nss(map, px);
  s.cc = cc(map, f.density);
  s.kl = kl_divergence(map, f.density);
  s.sim = similarity(map, f.density);
  s.f_map = concentration(map);
  s.gain_linear =
      allocation_gain(map, f.count_density, GainMapping::kLinear, o.mean_spp, o.min_spp, o.max_spp);
  s.gain_sqrt =
      allocation_gain(map, f.count_density, GainMapping::kSqrt, o.mean_spp, o.min_spp, o.max_spp);
  return s;
}

MapScores score_humans(const std::vector<Fixation>& fixations, const ImageFixations& f,
                       const ScoreOptions& o) {
  MapScores s;
  const int w = f.points.width, h = f.points.height;
  const ImageD& d = f.density;
  const double n = double(d.size());
  if (d.size() < 2) return s;
  std::map<int, std::vector<Fixation>> by_subject;
  for (const Fixation& x : fixations) by_subject[x.subject].push_back(x);
  // A pixel leaves the others' 0/1 map only if no other observer fixated it, so an observer's
  // "rest" density is the full one minus K, the kernels of the pixels only they hit. Its mean and
  // spread follow from sums of D, D^2 and of D K, K^2 over K's few windows: no full map per
  // observer.
  auto index_of = [&](uint32_t p) {
    return size_t(std::lower_bound(f.points.pixels.begin(), f.points.pixels.end(), p) -
                  f.points.pixels.begin());
  };
  std::vector<uint32_t> observers_on(f.points.pixels.size(), 0);
  std::vector<FixationPixels> own;
  for (const auto& [subject, list] : by_subject) {
    own.push_back(fixation_pixels(list, w, h));
    for (uint32_t p : own.back().pixels) observers_on[index_of(p)]++;
  }
  double s1 = 0, s2 = 0;
  for (double v : d.pixels) s1 += v, s2 += v * v;
  const int r = kernel_radius(f.sigma_px);
  const std::vector<double> k = gaussian_kernel(f.sigma_px, r);
  // The kernel is separable, so sums over K and K^2 are products of 1-D sums over the clipped
  // windows; only sum D K needs the windows' pixels.
  auto tap = [&](int d) { return std::abs(d) <= r ? k[size_t(d + r)] : 0.0; };
  auto dot1 = [&](int c1, int c2, int len) {  // sum over x in the image of k(x - c1) k(x - c2)
    double t = 0;
    for (int x = std::max({0, c1 - r, c2 - r}); x <= std::min({len - 1, c1 + r, c2 + r}); ++x)
      t += k[size_t(x - c1 + r)] * k[size_t(x - c2 + r)];
    return t;
  };
  auto sum1 = [&](int c, int len) {
    double t = 0;
    for (int x = std::max(0, c - r); x <= std::min(len - 1, c + r); ++x) t += k[size_t(x - c + r)];
    return t;
  };
  double sum_nss = 0;
  int n_nss = 0;
  std::vector<uint32_t> alone;  // the observer's pixels nobody else fixated
  for (const FixationPixels& mine : own) {
    if (mine.pixels.empty()) continue;
    alone.clear();
    for (uint32_t p : mine.pixels)
      if (observers_on[index_of(p)] == 1) alone.push_back(p);
    double k1 = 0, dk = 0, k2 = 0;
    for (uint32_t p : alone) {
      const int px = int(p % uint32_t(w)), py = int(p / uint32_t(w));
      k1 += sum1(px, w) * sum1(py, h);
      for (uint32_t q : alone)
        k2 += dot1(px, int(q % uint32_t(w)), w) * dot1(py, int(q / uint32_t(w)), h);
      for (int y = std::max(0, py - r); y <= std::min(h - 1, py + r); ++y) {
        const double ky = k[size_t(y - py + r)];
        const double* row = &d.pixels[size_t(y) * size_t(w)];
        double t = 0;
        for (int x = std::max(0, px - r); x <= std::min(w - 1, px + r); ++x)
          t += row[x] * k[size_t(x - px + r)];
        dk += ky * t;
      }
    }
    const double mean = (s1 - k1) / n;
    const double var = std::max(0.0, ((s2 - 2 * dk + k2) - n * mean * mean) / (n - 1));
    const double sd = std::sqrt(var);
    double z = 0;
    for (uint32_t u : mine.pixels) {
      const int ux = int(u % uint32_t(w)), uy = int(u / uint32_t(w));
      double ku = 0;
      for (uint32_t p : alone)
        ku += tap(ux - int(p % uint32_t(w))) * tap(uy - int(p / uint32_t(w)));
      z += (d.pixels[u] - ku - mean) / (sd + 1e-12);
    }
    sum_nss += z / double(mine.pixels.size());
    ++n_nss;
  }
  if (n_nss) s.nss = sum_nss / n_nss;
  s.f_map = concentration(f.density);
  s.gain_linear = allocation_gain(f.count_density, f.count_density, GainMapping::kLinear,
                                  o.mean_spp, o.min_spp, o.max_spp);
  s.gain_sqrt = allocation_gain(f.count_density, f.count_density, GainMapping::kSqrt, o.mean_spp,
                                o.min_spp, o.max_spp);
  return s;
}

MeanScores mean_scores(const std::vector<MapScores>& per_image) {
  MeanScores m;
  auto arithmetic = [&](double MapScores::*field) {
    double s = 0;
    int n = 0;
    for (const MapScores& x : per_image)
      if (std::isfinite(x.*field)) s += x.*field, ++n;
    return n ? s / n : NAN;
  };
  auto geometric = [&](double MapScores::*field) {
    double s = 0;
    int n = 0;
    for (const MapScores& x : per_image)
      if (std::isfinite(x.*field) && x.*field > 0) s += std::log(x.*field), ++n;
    return n ? std::exp(s / n) : NAN;
  };
  m.mean.auc_judd = arithmetic(&MapScores::auc_judd);
  m.mean.sauc = arithmetic(&MapScores::sauc);
  m.mean.nss = arithmetic(&MapScores::nss);
  m.mean.cc = arithmetic(&MapScores::cc);
  m.mean.kl = arithmetic(&MapScores::kl);
  m.mean.sim = arithmetic(&MapScores::sim);
  m.mean.f_map = arithmetic(&MapScores::f_map);
  m.mean.gain_linear = geometric(&MapScores::gain_linear);
  m.mean.gain_sqrt = geometric(&MapScores::gain_sqrt);
  for (const MapScores& x : per_image) m.images += std::isfinite(x.nss);
  return m;
}

}  // namespace sel
