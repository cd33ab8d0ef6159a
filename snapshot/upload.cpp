// The scene as GL holds it: materials and their textures, and the objects' meshes, their
// levels of detail and faces.

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <chrono>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>
#include <glm/gtc/type_ptr.hpp>
#include <string>

#include "core/timing.h"
#include "snapshot/lod.h"
#include "snapshot/shaders.h"
#include "snapshot/snapshot_impl.h"

namespace sel {

using namespace snapshot_detail;

std::vector<MaterialGpu> Snapshot::Impl::upload_materials(const Scene& scene,
                                                       std::vector<Material>* single_out) {
  Impl& im = *this;
  const auto texture_of = [&](int32_t index) { return material_texture(scene.textures, index); };
  // Textures, and per material its maps and the entry the passes without uvs use.
  // Only the maps the preview draws with: colour, emission, normal and metallic-roughness (the
  // transmission map enters by its mean, single_material).
  {
    std::vector<bool> drawn(scene.textures.size(), false);
    for (const Material& m : scene.materials)
      for (int32_t t : {m.colour_texture, m.emission_texture, m.normal_texture,
                        m.metal_rough_texture})
        if (t >= 0 && size_t(t) < drawn.size()) drawn[size_t(t)] = true;
    for (size_t t = 0; t < scene.textures.size(); ++t)
      im.textures.push_back(drawn[t] ? upload_texture(scene.textures[t]) : 0u);
  }
  {
    static const uint8_t kWhite[4] = {255, 255, 255, 255};
    glGenTextures(1, &im.white_texture);
    glBindTexture(GL_TEXTURE_2D, im.white_texture);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_SRGB8_ALPHA8, 1, 1);
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, kWhite);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
  }
  std::vector<MaterialGpu> mats;
  // Each material as one of Radiance's (the glTF blend by its maps' means), once per scene.
  std::vector<Material>& single = *single_out;
  single.clear();
  single.reserve(scene.materials.size());
  for (const Material& m : scene.materials) single.push_back(single_material(scene.textures, m));
  for (size_t k = 0; k < single.size(); ++k) {
    const Material& m = scene.materials[k];
    const bool per_pixel = material_texture(scene.textures, m.metal_rough_texture) &&
                           (single[k].type == MaterialType::Plastic ||
                            single[k].type == MaterialType::Metal);
    mats.push_back(per_pixel ? gpu_blend_material(m) : gpu_material(single[k]));
  }
  for (uint32_t k = 0; k < scene.materials.size(); ++k) {
    const Material& m = scene.materials[k];
    const Texture* colour = texture_of(m.colour_texture);
    const Texture* emission = texture_of(m.emission_texture);
    const Texture* normal = texture_of(m.normal_texture);
    const Texture* metal_rough = texture_of(m.metal_rough_texture);
    im.material_maps.push_back(
        {colour ? im.textures[size_t(m.colour_texture)] : im.white_texture,
         emission ? im.textures[size_t(m.emission_texture)] : im.white_texture,
         normal ? im.textures[size_t(m.normal_texture)] : im.white_texture,
         metal_rough ? im.textures[size_t(m.metal_rough_texture)] : im.white_texture});
    im.material_normal_scale.push_back(normal && m.normal_scale != 0.f ? m.normal_scale : 0.f);
    im.material_textured.push_back(colour || emission || normal || metal_rough);
    im.forward_material.push_back(k);
    if (!colour && !emission && !normal && !metal_rough) continue;
    // The tracer's stand-in where there is no uv, Texture::mean.
    im.forward_material.back() = uint32_t(mats.size());
    // mean_material, without scanning the data maps again.
    mats.push_back(gpu_material(with_texture_means(scene.textures, single[k])));
  }
  if (mats.empty()) mats.push_back({});
  return mats;
}

void Snapshot::Impl::upload_objects(const Scene& scene, const std::vector<Material>& single) {
  Impl& im = *this;
  const auto texture_of = [&](int32_t index) { return material_texture(scene.textures, index); };
  std::vector<glm::vec4>& faces = im.object_faces;
  faces.reserve(scene.triangle_count());
  im.meshes.resize(scene.objects.size());
  im.lods.resize(scene.objects.size());
  im.object_boxes.resize(scene.objects.size());
  im.reflective.resize(scene.objects.size());
  im.is_planar_mirror.resize(scene.objects.size());
  for (size_t i = 0; i < scene.objects.size(); ++i) {
    const Mesh& m = scene.objects[i].mesh;
    for (const vec3& p : m.positions) im.object_boxes[i].extend(p);
    for (uint32_t mat : m.material) {
      const MaterialType t = single[mat].type;
      if (t == MaterialType::Glass || t == MaterialType::Mirror) im.reflective[i] = true;
    }
    im.is_planar_mirror[i] = planar_mirror(m, scene.materials);

    im.first_face.push_back(uint32_t(faces.size()));
    im.origin.push_back(im.object_boxes[i].empty() ? vec3(0.f) : im.object_boxes[i].centre());
    bool textured = false;
    for (uint32_t mat : m.material) textured = textured || im.material_textured[mat];
    im.meshes[i] = upload_mesh(m, im.origin[i], &faces, textured && m.has_uvs());
    im.meshes[i].closed = m.triangles.size() >= kCullFrom && closed_outward(m);
    for (DrawRange& r : im.meshes[i].ranges) {
      const Material& mat = scene.materials[r.material];
      if (!mat.masked()) continue;
      const Texture* colour = texture_of(mat.colour_texture);
      const bool per_fragment = colour && im.meshes[i].textured;
      if (mat.alpha_blend) {
        const float mean = colour ? colour->mean_alpha() : 1.f;
        r.dither = true;
        r.sample_map = per_fragment;
        r.cover = mat.alpha * (per_fragment ? 1.f : mean);
        if (mat.alpha * mean < 1.f) r.alpha = RangeAlpha::kMasked;
      } else if (per_fragment) {
        r.alpha = RangeAlpha::kMasked;
        r.sample_map = true;
        r.cover = mat.alpha;
      } else if (mat.alpha * (colour ? colour->mean_alpha() : 1.f) < mat.alpha_cutoff) {
        r.alpha = RangeAlpha::kHidden;
      }
      im.meshes[i].masked = im.meshes[i].masked || r.alpha != RangeAlpha::kOpaque;
    }
    im.any_masked = im.any_masked || im.meshes[i].masked;
    // The face's code: its material (the textures' mean copy without uvs) * 4, + 2 when the
    // G-buffer holds its textures' colours, + 1 when its mesh has normals.
    for (size_t f = im.first_face[i]; f < faces.size(); ++f) {
      const uint32_t mat = uint32_t(faces[f].w);
      const bool sampled = im.meshes[i].textured && im.material_textured[mat];
      const uint32_t entry = sampled ? mat : im.forward_material[mat];
      faces[f].w = float(entry * 4u + (sampled ? 2u : 0u) + (m.has_normals() ? 1u : 0u));
    }
    size_t triangles = m.triangles.size();
    const vec3 e = im.object_boxes[i].extent();
    const float longest = std::max({e.x, e.y, e.z});
    for (int cells : kLodCells) {
      Mesh coarse = cluster_vertices(m, cells);
      if (4 * coarse.triangles.size() > 3 * triangles) continue;
      triangles = coarse.triangles.size();
      im.lods[i].push_back({upload_mesh(coarse, im.origin[i]), longest / float(cells)});
    }
  }
  glBindVertexArray(0);
}

}  // namespace sel
