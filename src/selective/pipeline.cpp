#include "selective/pipeline.h"

#include <algorithm>
#include <chrono>
#include <stdexcept>

#include "core/timing.h"
#include "selective/frame_saliency.h"

namespace sel::selective {

SelectivePipeline::SelectivePipeline(const Scene& scene, int width, int height,
                                     const saliency::Options& model,
                                     const selective::AllocationOptions& allocation)
    : scene_(scene),
      width_(width),
      height_(height),
      model_(model),
      allocation_(allocation),
      still_(is_still(scene)),
      habituation_(!still_ && model.weights[size_t(saliency::Channel::kHabituation)] > 0.f),
      snapshot_(scene),
      screen_(scene.objects.size()),
      emitter_(scene.objects.size(), false),
      fixed_(size_t(width) * size_t(height), 0) {
  if (model_.fps <= 0.f) model_.fps = scene.fps;
  // Objects whose every triangle only emits: a pixel inside one (and its neighbours) is the
  // emitter's radiance whatever the samples.
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    bool all = !scene.objects[i].mesh.material.empty();
    for (uint32_t m : scene.objects[i].mesh.material)
      all = all && scene.materials[m].type == MaterialType::Light;
    emitter_[i] = all;
  }
}

SelectivePipeline::~SelectivePipeline() = default;

void SelectivePipeline::start(int first, const std::function<void(int)>& on_frame) {
  if (habituation_ && first > 0)
    screen_ = screen_time_before(scene_, first, width_, height_, on_frame);
}

void SelectivePipeline::skip(int f) {
  if (!habituation_) return;
  if (!visibility_) {
    SnapshotOptions buffers_only;
    buffers_only.shade = false;
    visibility_ = std::make_unique<Snapshot>(scene_, buffers_only);
  }
  std::vector<uint64_t> counts;
  visibility_->count_visible(scene_.frame_view(f), width_, height_, &counts);
  screen_.add_frame(counts);
}

void SelectivePipeline::map(int f, SelectiveFrame* out) { snapshot_and_map(f, out, true); }

void SelectivePipeline::snapshot_and_map(int f, SelectiveFrame* out, bool compute_map) {
  auto t0 = std::chrono::steady_clock::now();
  snapshot_.render(scene_.frame_view(f), width_, height_, &buffers_, VisibilityMethod::kHistogram,
                   &out->snapshot);
  out->snapshot_s = seconds_since(t0);

  t0 = std::chrono::steady_clock::now();
  out->channels.clear();
  out->saliency = {};
  if (compute_map) {
    seconds_ = screen_.seconds(model_.fps);
    engine_.compute(saliency_input(buffers_, seconds_, still_), model_, &maps_, &out->saliency);
    out->channels = channel_summary(out->saliency);
  }
  screen_.add_frame(buffers_.visible_pixels);
  out->saliency_s = seconds_since(t0);
}

void SelectivePipeline::frame(int f, SelectiveFrame* out, const ImageF* map, bool allocate) {
  snapshot_and_map(f, out, map == nullptr);
  if (!map) map = &maps_.composite;

  // Pixels where more samples cannot change the result: background or an emitter seen
  // directly, with all eight neighbours alike (edges keep their samples for anti-aliasing).
  const auto t0 = std::chrono::steady_clock::now();
  const int w = width_, h = height_;
  const std::vector<uint32_t>& ids = buffers_.object_id;
  auto plain = [&](uint32_t id) { return id == 0 || emitter_[id - 1]; };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const uint32_t id = ids[size_t(y) * size_t(w) + size_t(x)];
      bool same = plain(id);
      for (int dy = -1; dy <= 1 && same; ++dy)
        for (int dx = -1; dx <= 1 && same; ++dx) {
          const int u = std::clamp(x + dx, 0, w - 1), v = std::clamp(y + dy, 0, h - 1);
          same = ids[size_t(v) * size_t(w) + size_t(u)] == id;
        }
      fixed_[size_t(y) * size_t(w) + size_t(x)] = same ? 1 : 0;
    }
  if (allocate) out->counts = selective::allocate(*map, allocation_, fixed_, &out->allocation);
  out->allocation_s = seconds_since(t0);
}

ImageU8 SelectivePipeline::reallocate(const ImageF& map, const selective::AllocationOptions& o,
                                      selective::AllocationStats* stats) const {
  return selective::allocate(map, o, fixed_, stats);
}

ImageF SelectivePipeline::composite_of(std::span<const vec3> colour, std::span<const float> seconds,
                                       saliency::Engine& engine) const {
  saliency::Maps maps;
  saliency::Options model = model_;
  model.channel_maps = false;  // only the composite is wanted
  engine.compute(saliency_input(buffers_, seconds, still_, colour), model, &maps);
  return std::move(maps.composite);
}

ImageF SelectivePipeline::judging_map(std::span<const vec3> colour) const {
  saliency::Engine engine;
  return composite_of(colour, std::vector<float>(scene_.objects.size(), 0.f), engine);
}

ImageF SelectivePipeline::rendered_map(std::span<const vec3> colour) {
  if (seconds_.size() != scene_.objects.size() || colour.size() != buffers_.colour.size())
    throw std::logic_error("rendered_map: no map of this size was computed for the frame");
  return composite_of(colour, seconds_, engine_);
}

}  // namespace sel::selective
