#include "saliency/kernels.h"

namespace sel::saliency::detail {

// Level L -> L + 1: rows filtered in x into `tmp` (w/2 x h), then columns in y.
void downsample(const Planes& src, Planes* dst, Planes* tmp, int planes) {
  const int w2 = src.w / 2, h2 = src.h / 2;
  tmp->resize(w2, src.h, planes);
  dst->resize(w2, h2, planes);
  const bool big = size_t(src.w) * size_t(src.h) > 16384;
  auto rows_x = [&](int y0, int y1) {
    for (int p = 0; p < planes; ++p)
      for (int y = y0; y < y1; ++y) filter_row(src.row(p, y), src.w, tmp->row(p, y), w2);
  };
  auto rows_y = [&](int y0, int y1) {
    for (int p = 0; p < planes; ++p)
      for (int y = y0; y < y1; ++y) {
        const float* a = tmp->row(p, std::max(2 * y - 1, 0));
        const float* b = tmp->row(p, 2 * y);
        const float* c = tmp->row(p, std::min(2 * y + 1, src.h - 1));
        const float* d = tmp->row(p, std::min(2 * y + 2, src.h - 1));
        float* o = dst->row(p, y);
        for (int x = 0; x < w2; ++x) o[x] = 0.125f * (a[x] + d[x]) + 0.375f * (b[x] + c[x]);
      }
  };
  if (big) {
    tbb::parallel_for(tbb::blocked_range<int>(0, src.h, 32),
                      [&](const tbb::blocked_range<int>& r) { rows_x(r.begin(), r.end()); });
    tbb::parallel_for(tbb::blocked_range<int>(0, h2, 16),
                      [&](const tbb::blocked_range<int>& r) { rows_y(r.begin(), r.end()); });
  } else {
    rows_x(0, src.h);
    rows_y(0, h2);
  }
}

// Itti's N(.) factor of a channel map (any positive scale): (1 - m)^2, m the mean of the local
// maxima of its cell maxima other than the global maximum, relative to it. Cells are square,
// max(1, width / 48) pixels, and a local maximum is a cell at least as large as its 8
// neighbours and at least a tenth of the maximum (smaller ones are texture, not peaks).
float itti_factor(const float* map, int width, int height, std::vector<float>* cells_buf) {
  const int b = std::max(1, width / 48);
  const int cw = (width + b - 1) / b, ch = (height + b - 1) / b;
  std::vector<float>& cells = *cells_buf;
  cells.assign(size_t(cw) * size_t(ch), 0.f);
  tbb::parallel_for(tbb::blocked_range<int>(0, ch), [&](const tbb::blocked_range<int>& r) {
    for (int cy = r.begin(); cy < r.end(); ++cy)
      for (int y = cy * b; y < std::min(height, (cy + 1) * b); ++y) {
        const float* row = map + size_t(y) * size_t(width);
        float* c = cells.data() + size_t(cy) * size_t(cw);
        for (int cx = 0; cx < cw; ++cx) {
          float m = c[cx];
          for (int x = cx * b; x < std::min(width, (cx + 1) * b); ++x) m = std::max(m, row[x]);
          c[cx] = m;
        }
      }
  });
  float top = 0.f;
  for (float v : cells) top = std::max(top, v);
  if (!(top > 0.f)) return 1.f;
  double sum = 0;
  size_t count = 0;
  bool skipped_top = false;
  for (int cy = 0; cy < ch; ++cy)
    for (int cx = 0; cx < cw; ++cx) {
      const float v = cells[size_t(cy) * size_t(cw) + size_t(cx)];
      if (v < 0.1f * top) continue;
      bool peak = true;
      for (int dy = -1; dy <= 1 && peak; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int x = cx + dx, y = cy + dy;
          if ((dx || dy) && x >= 0 && y >= 0 && x < cw && y < ch &&
              cells[size_t(y) * size_t(cw) + size_t(x)] > v) {
            peak = false;
            break;
          }
        }
      if (!peak) continue;
      if (v == top && !skipped_top) {
        skipped_top = true;  // the global maximum itself
        continue;
      }
      sum += v;
      ++count;
    }
  const double m = count ? sum / double(count) / double(top) : 0.0;
  return float((1.0 - m) * (1.0 - m));
}

}  // namespace sel::saliency::detail
