#include "core/scene_hash.h"

#include <cstdio>

namespace sel {

namespace {

void hash_transform(const Transform& t, ContentHash* h) {
  h->value(t.translate);
  h->value(t.rotate);
  h->value(t.scale);
}

void hash_track(const TransformTrack& track, ContentHash* h) {
  h->value(track.keys.size());
  for (const TransformKey& k : track.keys) {
    h->value(k.frame);
    hash_transform(k.transform, h);
  }
}

void hash_camera(const Camera& c, ContentHash* h) {
  h->value(c.eye);
  h->value(c.look_at);
  h->value(c.up);
  h->value(c.fov_deg);
  h->value(c.znear);
}

void hash_material(const Material& m, ContentHash* h) {
  h->value(int(m.type));
  h->value(m.colour);
  h->value(m.specularity);
  h->value(m.roughness);
  h->value(m.ior);
  h->value(m.emission);
  h->value(m.two_sided);
  for (int32_t t : {m.colour_texture, m.emission_texture, m.metal_rough_texture,
                    m.transmission_texture, m.normal_texture})
    h->value(t);
  h->value(m.alpha_cutoff);
  h->value(m.alpha);
  h->value(m.alpha_blend);
  h->value(m.metallic);
  h->value(m.transmission);
  h->value(m.normal_scale);
}

}  // namespace

uint64_t scene_content_hash(const Scene& scene) {
  ContentHash h;
  h.value(scene.objects.size());
  for (const Object& obj : scene.objects) {
    h.array(obj.mesh.positions);
    h.array(obj.mesh.normals);
    h.array(obj.mesh.uvs);
    h.array(obj.mesh.tangents);
    h.array(obj.mesh.triangles);
    h.array(obj.mesh.material);
    hash_track(obj.track, &h);
    h.value(obj.studio);
  }
  h.value(scene.materials.size());
  for (const Material& m : scene.materials) hash_material(m, &h);
  h.value(scene.textures.size());
  for (const Texture& t : scene.textures) {
    h.value(t.width);
    h.value(t.height);
    h.array(t.rgba);
    for (int v : {int(t.linear), int(t.wrap_u), int(t.wrap_v), int(t.nearest)}) h.value(v);
  }
  h.value(scene.lights.size());
  for (const PunctualLight& l : scene.lights) {
    h.value(int(l.type));
    h.value(l.intensity);
    h.value(l.inner_cone);
    h.value(l.outer_cone);
    hash_track(l.track, &h);
  }
  h.value(scene.camera.keys.size());
  for (const CameraKey& k : scene.camera.keys) {
    h.value(k.frame);
    hash_camera(k.camera, &h);
  }
  h.value(scene.frame_count);
  h.value(scene.fps);
  h.value(scene.background);
  return h.digest();
}

void hash_frame_view(const FrameView& view, ContentHash* h) {
  h->value(view.frame);
  h->value(view.time_s);
  hash_camera(view.camera, h);
  hash_camera(view.prev_camera, h);
  h->array(view.object_to_world);
  h->array(view.prev_object_to_world);
  h->value(view.lights.size());
  for (const PunctualLightView& l : view.lights) {
    h->value(int(l.type));
    h->value(l.position);
    h->value(l.direction);
    h->value(l.intensity);
    h->value(l.cos_inner);
    h->value(l.cos_outer);
  }
}

std::string hex64(uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

}  // namespace sel
