// Scene loading: see docs/scene-format.md for the format, its defaults and its limits. Everything
// is validated here so that the renderer can trust a Scene: finite numbers, valid indices,
// no degenerate triangles, a well-posed camera.
#include "core/scene_load.h"

#include <algorithm>
#include <cctype>
#include <cfloat>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "core/gltf_load.h"
#include "core/json.h"
#include "core/obj_reader.h"
#include "core/shapes.h"

namespace sel {

namespace {

namespace fs = std::filesystem;
using json::Value;

constexpr int kMaxImageSide = 16384;
constexpr int64_t kMaxImagePixels = int64_t(1) << 26;
// render.spp is the default of uniform renders, which take up to 65536 (traced in passes of at
// most 255: the tracer's per-pixel counts are 8-bit).
constexpr int kMaxSpp = 65536;
constexpr int kMaxDepth = 1024;
constexpr int64_t kMaxFrames = 1000000;
constexpr int kMaxSegments = 1 << 16;
constexpr uint32_t kNoMaterial = UINT32_MAX;
constexpr uint32_t kNoIndex = UINT32_MAX;
constexpr float kBareObjFovDeg = 40.f;


std::string num(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

std::string vec_str(const vec3& v) {
  return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]";
}

// ---- typed JSON values -------------------------------------------------------------------------

float read_float(const Value& v) {
  const double x = v.as_number();
  if (std::abs(x) > double(FLT_MAX))
    v.fail("number " + num(x) + " is too large (not a finite float)");
  return float(x);
}

vec3 read_vec3(const Value& v) {
  const auto& a = v.as_array(3);
  return {read_float(a[0]), read_float(a[1]), read_float(a[2])};
}

// Bounds are inclusive unless `open` says otherwise, e.g. fov in (0, 180).
float read_range(const Value& v, const char* what, double lo, double hi, bool lo_open = false,
                 bool hi_open = false) {
  const float x = read_float(v);
  const bool ok = (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi);
  if (!ok) {
    const std::string range = hi == DBL_MAX ? std::string(lo_open ? "> " : ">= ") + num(lo)
                                            : std::string("in ") + (lo_open ? "(" : "[") + num(lo) +
                                                  ", " + num(hi) + (hi_open ? ")" : "]");
    v.fail(std::string(what) + " must be " + range + ", got " + num(x));
  }
  return x;
}

int64_t read_int(const Value& v, const char* what, int64_t lo, int64_t hi) {
  const int64_t x = v.as_integer();
  if (x < lo || x > hi)
    v.fail(std::string(what) + " must be in " + std::to_string(lo) + ".." + std::to_string(hi) +
           ", got " + std::to_string(x));
  return x;
}

vec3 read_components(const Value& v, const char* what, double lo, double hi) {
  const auto& a = v.as_array(3);
  return {read_range(a[0], what, lo, hi), read_range(a[1], what, lo, hi),
          read_range(a[2], what, lo, hi)};
}

vec3 read_colour(const Value& v) { return read_components(v, "colour components", 0.0, 1.0); }

// Radiance: any finite non-negative value.
vec3 read_radiance(const Value& v, const char* what) {
  return read_components(v, what, 0.0, DBL_MAX);
}

const Value& require(const Value& obj, std::string_view key, std::string_view what) {
  const Value* v = obj.find(key);
  if (!v) obj.fail(std::string(what) + " is missing required key " + in_quotes(key));
  return *v;
}

// ---- OBJ ---------------------------------------------------------------------------------------

struct ObjModel {
  Mesh mesh;  // material indices into `materials`, kNoMaterial where a face has none
  std::vector<Material> materials;
};

Material material_from_mtl(const MtlMaterial& m) {
  const auto v3 = [](const vec3& c) { return glm::clamp(c, vec3(0.f), vec3(FLT_MAX)); };
  const vec3 kd = glm::min(v3(m.kd), vec3(1.f));
  const vec3 ks = glm::min(v3(m.ks), vec3(1.f));
  const vec3 ke = v3(m.ke);
  const vec3 tf = glm::min(v3(m.tf), vec3(1.f));
  const bool kd_zero = kd == vec3(0.f);
  Material out;
  out.name = m.name;
  if (ke.r > 0.f || ke.g > 0.f || ke.b > 0.f) {
    out.type = MaterialType::Light;
    out.colour = vec3(0.f);
    out.emission = ke;
  } else if (m.illum == 4 || m.illum == 6 || m.illum == 7 || m.d < 1.f) {
    out.type = MaterialType::Glass;
    // Ni 1 and Tf 0 are the values of absent statements, so they stand for "not given".
    out.ior = m.ni > 1.f ? m.ni : 1.5f;
    out.colour = tf == vec3(0.f) ? vec3(1.f) : tf;
  } else if ((m.illum == 3 || m.illum == 5) && kd_zero) {
    out.type = MaterialType::Mirror;
    out.colour = ks;
  } else {
    // Phong exponent to microfacet alpha (Walter et al. 2007): alpha = sqrt(2 / (Ns + 2)).
    const float ns = std::max(m.ns, 0.f);
    out.roughness = std::sqrt(2.f / (ns + 2.f));
    if (kd_zero && std::max({ks.r, ks.g, ks.b}) > 0.f) {
      out.type = MaterialType::Metal;
      out.colour = ks;
      out.specularity = 1.f;
    } else {
      out.type = MaterialType::Plastic;
      const float s = std::clamp(std::max({ks.r, ks.g, ks.b}), 0.f, 1.f);
      out.specularity = s;
      // Undo the (1 - s) the plastic model applies, so that the diffuse part equals Kd.
      out.colour = s < 1.f ? glm::min(kd / (1.f - s), vec3(1.f)) : vec3(0.f);
    }
  }
  return out;
}

ObjModel read_obj(const fs::path& file, size_t max_triangles, std::vector<std::string>* warnings) {
  const ObjData obj = read_obj_file(file, max_triangles, warnings);
  const size_t nv = obj.positions.size();
  ObjModel model;
  for (const MtlMaterial& m : obj.materials) model.materials.push_back(material_from_mtl(m));

  // Output vertices are (position, normal) pairs; a chain per position finds the existing pair
  // without hashing, and usually has length 1.
  std::vector<uint32_t> head(nv, kNoIndex), next, out_normal;
  Mesh& mesh = model.mesh;
  mesh.triangles.reserve(obj.triangles.size());
  mesh.material.reserve(obj.triangles.size());
  mesh.positions.reserve(nv);
  std::vector<vec3> normals;
  normals.reserve(obj.normals.empty() ? 0 : nv);
  bool any_normals = false;

  const auto vertex = [&](uint32_t v, uint32_t n, const vec3& normal) {
    for (uint32_t o = head[v]; o != kNoIndex; o = next[o])
      if (out_normal[o] == n) return o;
    const uint32_t o = uint32_t(mesh.positions.size());
    mesh.positions.push_back(obj.positions[v]);
    normals.push_back(normal);
    out_normal.push_back(n);
    next.push_back(head[v]);
    head[v] = o;
    return o;
  };

  for (const ObjTriangle& tri : obj.triangles) {
    bool has_normals = true;
    vec3 n[3];
    for (int k = 0; k < 3; ++k) {
      if (tri.c[k].n == ObjData::kNone) {
        has_normals = false;
        continue;
      }
      n[k] = obj.normals[tri.c[k].n];
      const float len = glm::length(n[k]);
      if (!(len > 0.f) || !std::isfinite(len))
        has_normals = false;
      else
        n[k] /= len;
    }
    glm::uvec3 t;
    if (has_normals) {
      any_normals = true;
      for (int k = 0; k < 3; ++k) t[k] = vertex(tri.c[k].v, tri.c[k].n, n[k]);
    } else {
      // Without normals at every corner the face shades flat: its corners share the key
      // "no normal" and get the face's normal filled in below if the mesh has normals at all.
      for (int k = 0; k < 3; ++k) t[k] = vertex(tri.c[k].v, kNoIndex, vec3(0.f));
    }
    mesh.triangles.push_back(t);
    mesh.material.push_back(tri.material < 0 ? kNoMaterial : uint32_t(tri.material));
  }

  if (any_normals) {
    // Flat faces in a mesh that has normals elsewhere: give each its own corners carrying the
    // geometric normal, since Mesh normals are all or nothing.
    for (glm::uvec3& t : mesh.triangles) {
      if (out_normal[t.x] != kNoIndex) continue;
      const vec3 a = mesh.positions[t.x], b = mesh.positions[t.y], c = mesh.positions[t.z];
      const vec3 g = glm::cross(b - a, c - a);
      const float len = glm::length(g);
      const vec3 n = len > 0.f && std::isfinite(len) ? g / len : vec3(0.f, 1.f, 0.f);
      for (int k = 0; k < 3; ++k) {
        mesh.positions.push_back(mesh.positions[t[k]]);
        normals.push_back(n);
        t[k] = uint32_t(mesh.positions.size() - 1);
      }
    }
    mesh.normals = std::move(normals);
  }
  return model;
}

// ---- camera ------------------------------------------------------------------------------------

// Empty when the camera is well posed, else what is wrong with it.
std::string camera_problem(const Camera& c) {
  if (c.eye == c.look_at) return "camera eye equals look_at " + vec_str(c.look_at);
  const vec3 f = glm::normalize(c.look_at - c.eye);
  if (!is_finite(f)) return "camera eye and look_at are too close or too far apart";
  const float len = glm::length(c.up);
  if (!(len > 0.f) || !std::isfinite(len))
    return "camera up " + vec_str(c.up) + " is not a direction";
  if (glm::length(glm::cross(f, c.up / len)) < 1e-6f)
    return "camera up " + vec_str(c.up) + " is parallel to the view direction";
  return {};
}

void apply_overrides(Camera& c, const CameraOverrides& o) {
  if (o.eye) c.eye = *o.eye;
  if (o.look_at) c.look_at = *o.look_at;
  if (o.up) c.up = *o.up;
  if (o.fov_deg) c.fov_deg = *o.fov_deg;
}

void check_overrides(const std::string& path, const CameraOverrides& o) {
  if (o.fov_deg && !(*o.fov_deg > 0.f && *o.fov_deg < 180.f))
    throw SceneError(path + ": camera override: fov must be in (0, 180), got " + num(*o.fov_deg));
  for (const auto* v : {&o.eye, &o.look_at, &o.up})
    if (*v && !is_finite(**v)) throw SceneError(path + ": camera override: non-finite vector");
}

// Looks at the bounds' centre from +z, slightly above, so that the bounding sphere fits both
// the vertical and the horizontal field of view.
Camera frame_bounds(const Bounds& b, float aspect, const CameraOverrides& o) {
  Camera c;
  c.fov_deg = o.fov_deg.value_or(kBareObjFovDeg);
  c.look_at = o.look_at.value_or(b.centre());
  c.up = o.up.value_or(vec3(0.f, 1.f, 0.f));
  const float radius = std::max(0.5f * glm::length(b.extent()), 1e-6f);
  const float half_v = glm::radians(c.fov_deg) * 0.5f;
  const float half_h = std::atan(std::tan(half_v) * aspect);
  const float half = std::min(half_v, half_h);
  // A look-at away from the centre must still see the whole sphere around the centre.
  const float distance = (radius + glm::length(c.look_at - b.centre())) / std::sin(half);
  c.eye = o.eye.value_or(c.look_at + distance * glm::normalize(vec3(0.f, 0.25f, 1.f)));
  return c;
}

// The track of `inner` (object -> parent) placed by `outer` (parent -> world), sampled at the
// keys of either. Both tracks come from a JSON include and a glTF file; shear from composing
// non-uniform scales under rotations is dropped, as for glTF's own animated nodes.
TransformTrack compose_tracks(const TransformTrack& outer, const TransformTrack& inner) {
  if (!inner.animated() && inner.keys.front().transform.matrix() == mat4(1.f)) return outer;
  std::vector<float> frames;
  for (const auto* t : {&outer, &inner})
    for (const TransformKey& k : t->keys) frames.push_back(k.frame);
  std::sort(frames.begin(), frames.end());
  frames.erase(std::unique(frames.begin(), frames.end()), frames.end());
  TransformTrack out;
  for (float f : frames) {
    const mat4 w = outer.at(f).matrix() * inner.at(f).matrix();
    out.keys.push_back({f, Transform::from_matrix(w)});
  }
  return out;
}

// ---- JSON scenes -------------------------------------------------------------------------------

class JsonLoader {
 public:
  JsonLoader(const std::string& path, const SceneLoadOptions& options,
             std::vector<std::string>* warnings)
      : path_(path), dir_(fs::path(path).parent_path()), options_(options), warnings_(warnings) {}

  Scene load(std::string_view text) {
    try {
      const Value root = json::parse(text);
      root.check_keys({"render", "animation", "background", "camera", "materials", "objects"},
                      "scene");
      scene_.name = fs::path(path_).stem().string();
      scene_.source_path = path_;
      if (const Value* v = root.find("render")) read_render(*v);
      if (const Value* v = root.find("animation")) read_animation(*v);
      if (const Value* v = root.find("background"))
        scene_.background = read_radiance(*v, "background components");
      read_camera(require(root, "camera", "scene"));
      read_materials(require(root, "materials", "scene"));
      read_objects(require(root, "objects", "scene"));
    } catch (const json::Error& e) {
      throw SceneError(path_ + ":" + std::to_string(e.pos.line) + ":" + std::to_string(e.pos.col) +
                       ": " + e.message);
    }
    if (!scene_.has_lights() && scene_.background == vec3(0.f))
      warn(path_ + ": no emitters and a black background: the image will be black");
    return std::move(scene_);
  }

 private:
  std::string path_;
  fs::path dir_;
  const SceneLoadOptions& options_;
  size_t scene_triangles_ = 0;  // of the objects read so far, after repeat
  std::vector<std::string>* warnings_;
  Scene scene_;
  std::map<std::string, uint32_t, std::less<>> material_index_;
  struct CachedObj {
    ObjModel model;
    uint32_t first_material = kNoMaterial;  // where its materials went in the scene, once added
  };
  std::map<std::string, CachedObj> obj_cache_;
  uint32_t grey_ = kNoMaterial;

  void warn(std::string w) {
    if (warnings_) warnings_->push_back(std::move(w));
  }

  void read_render(const Value& v) {
    v.check_keys({"width", "height", "spp", "max_depth"}, "render");
    RenderSettings& s = scene_.settings;
    if (const Value* x = v.find("width"))
      s.width = int(read_int(*x, "render.width", 1, kMaxImageSide));
    if (const Value* x = v.find("height"))
      s.height = int(read_int(*x, "render.height", 1, kMaxImageSide));
    if (const Value* x = v.find("spp")) s.spp = int(read_int(*x, "render.spp", 1, kMaxSpp));
    if (const Value* x = v.find("max_depth"))
      s.max_depth = int(read_int(*x, "render.max_depth", 0, kMaxDepth));
    if (int64_t(s.width) * s.height > kMaxImagePixels)
      v.fail("image of " + std::to_string(s.width) + " x " + std::to_string(s.height) +
             " pixels exceeds the limit of 2^26 pixels");
  }

  void read_animation(const Value& v) {
    v.check_keys({"frames", "fps"}, "animation");
    if (const Value* x = v.find("frames"))
      scene_.frame_count = int(read_int(*x, "animation.frames", 1, kMaxFrames));
    if (const Value* x = v.find("fps"))
      scene_.fps = read_range(*x, "animation.fps", 0.0, DBL_MAX, true);
  }

  Camera read_camera_fields(const Value& v, const Camera& defaults, bool require_points) {
    Camera c = defaults;
    const Value* eye = v.find("eye");
    const Value* look_at = v.find("look_at");
    if (require_points) {
      require(v, "eye", "camera");
      require(v, "look_at", "camera");
    }
    if (eye) c.eye = read_vec3(*eye);
    if (look_at) c.look_at = read_vec3(*look_at);
    if (const Value* x = v.find("up")) c.up = read_vec3(*x);
    if (const Value* x = v.find("fov"))
      c.fov_deg = read_range(*x, "camera fov", 0.0, 180.0, true, true);
    if (!options_.camera.any()) {
      // Point at the value most likely to be wrong.
      const std::string problem = camera_problem(c);
      if (!problem.empty()) {
        const Value* at = problem.find(" up ") != std::string::npos ? v.find("up") : look_at;
        (at ? *at : v).fail(problem);
      }
    }
    return c;
  }

  void read_camera(const Value& v) {
    v.as_object();
    CameraTrack& track = scene_.camera;
    if (const Value* keys = v.find("keys")) {
      v.check_keys({"keys"}, "animated camera");
      const auto& arr = keys->as_array();
      if (arr.empty()) keys->fail("camera keys must not be empty");
      for (size_t i = 0; i < arr.size(); ++i) {
        arr[i].check_keys({"frame", "eye", "look_at", "up", "fov"}, "camera key");
        const Value& f = require(arr[i], "frame", "camera key");
        CameraKey k;
        k.frame = read_float(f);
        // Fields a key leaves out carry over from the previous key.
        k.camera = read_camera_fields(arr[i], i ? track.keys.back().camera : Camera{}, i == 0);
        if (i && !(k.frame > track.keys.back().frame))
          f.fail("camera key frame " + num(k.frame) + " must be greater than the previous key's " +
                 num(track.keys.back().frame));
        track.keys.push_back(k);
      }
    } else {
      v.check_keys({"eye", "look_at", "up", "fov"}, "camera");
      track.keys.push_back({0.f, read_camera_fields(v, Camera{}, true)});
    }
    if (options_.camera.any()) {
      check_overrides(path_, options_.camera);
      for (CameraKey& k : track.keys) {
        apply_overrides(k.camera, options_.camera);
        const std::string problem = camera_problem(k.camera);
        if (!problem.empty()) throw SceneError(path_ + ": with the camera overrides, " + problem);
      }
    }
  }

  void read_materials(const Value& v) {
    v.as_object();
    for (const json::Member& m : v.members) {
      const Value& mv = m.value;
      mv.as_object();
      const Value& type_v = require(mv, "type", "material " + in_quotes(m.key));
      const std::string& type = type_v.as_string();
      Material mat;
      mat.name = m.key;
      const std::string what = "material " + in_quotes(m.key);
      if (type == "plastic" || type == "metal") {
        mv.check_keys(
            {"type", "colour", "color", "specularity", "roughness", "emission", "two_sided"}, what);
        mat.type = type == "plastic" ? MaterialType::Plastic : MaterialType::Metal;
        if (const Value* x = mv.find("specularity"))
          mat.specularity = read_range(*x, "specularity", 0, 1);
        if (const Value* x = mv.find("roughness"))
          mat.roughness = read_range(*x, "roughness", 0, 1);
      } else if (type == "glass") {
        mv.check_keys({"type", "colour", "color", "ior", "roughness", "emission", "two_sided"},
                      what);
        mat.type = MaterialType::Glass;
        mat.colour = vec3(1.f);
        if (const Value* x = mv.find("ior")) mat.ior = read_range(*x, "ior", 1.0, 100.0, true);
        if (const Value* x = mv.find("roughness"))
          mat.roughness = read_range(*x, "roughness", 0, 1);
      } else if (type == "mirror") {
        mv.check_keys({"type", "colour", "color", "emission", "two_sided"}, what);
        mat.type = MaterialType::Mirror;
        mat.colour = vec3(1.f);
      } else if (type == "light") {
        mv.check_keys({"type", "emission", "two_sided"}, what);
        mat.type = MaterialType::Light;
        mat.colour = vec3(0.f);
        require(mv, "emission", what);
      } else {
        type_v.fail("unknown material type " + in_quotes(type) +
                    "; allowed: plastic, metal, glass, mirror, light");
      }
      const Value* colour = mv.find("colour");
      if (const Value* color = mv.find("color")) {
        if (colour) color->fail("give either \"colour\" or \"color\", not both");
        colour = color;
      }
      if (colour) mat.colour = read_colour(*colour);
      if (const Value* x = mv.find("emission"))
        mat.emission = read_radiance(*x, "emission components");
      if (const Value* x = mv.find("two_sided")) mat.two_sided = x->as_bool();
      material_index_[m.key] = uint32_t(scene_.materials.size());
      scene_.materials.push_back(std::move(mat));
    }
  }

  Transform read_transform_fields(const Value& v, Transform t) {
    if (const Value* x = v.find("translate")) t.translate = read_vec3(*x);
    if (const Value* x = v.find("rotate")) {
      const auto& a = x->as_array(4);
      const vec3 axis(read_float(a[0]), read_float(a[1]), read_float(a[2]));
      if (axis == vec3(0.f)) x->fail("rotation axis is zero");
      t.rotate = glm::angleAxis(glm::radians(read_float(a[3])), glm::normalize(axis));
    }
    if (const Value* x = v.find("scale")) {
      t.scale = x->is(json::Type::Number) ? vec3(read_float(*x)) : read_vec3(*x);
      if (t.scale.x == 0.f || t.scale.y == 0.f || t.scale.z == 0.f)
        x->fail("scale must be non-zero");
    }
    return t;
  }

  TransformTrack read_track(const Value& obj) {
    Transform base;
    if (const Value* t = obj.find("transform")) {
      t->check_keys({"translate", "rotate", "scale"}, "transform");
      base = read_transform_fields(*t, base);
    }
    TransformTrack track;
    const Value* anim = obj.find("animation");
    if (!anim) {
      track.keys.push_back({0.f, base});
      return track;
    }
    const auto& keys = anim->as_array();
    if (keys.empty()) anim->fail("animation must have at least one key");
    for (const Value& k : keys) {
      k.check_keys({"frame", "translate", "rotate", "scale"}, "animation key");
      const Value& f = require(k, "frame", "animation key");
      TransformKey key{read_float(f), read_transform_fields(k, base)};
      if (!track.keys.empty() && !(key.frame > track.keys.back().frame))
        f.fail("animation key frame " + num(key.frame) +
               " must be greater than the previous key's " + num(track.keys.back().frame));
      track.keys.push_back(key);
    }
    return track;
  }

  uint32_t material(const Value& v) {
    const std::string& name = v.as_string();
    const auto it = material_index_.find(name);
    if (it == material_index_.end()) v.fail("material " + in_quotes(name) + " is not defined");
    return it->second;
  }

  uint32_t grey() {
    if (grey_ == kNoMaterial) {
      Material m;
      m.name = "default grey";
      grey_ = uint32_t(scene_.materials.size());
      scene_.materials.push_back(m);
    }
    return grey_;
  }

  int segments(const Value& obj, const char* key, int fallback, int lo) {
    const Value* x = obj.find(key);
    return x ? int(read_int(*x, key, lo, kMaxSegments)) : fallback;
  }

  vec3 optional_vec3(const Value& obj, const char* key) {
    const Value* x = obj.find(key);
    return x ? read_vec3(*x) : vec3(0.f);
  }

  Mesh read_shape(const Value& obj, const std::string& shape, const std::string& name,
                  uint32_t mat) {
    const auto need_material = [&] {
      if (mat == kNoMaterial) obj.fail("object " + in_quotes(name) + " needs a \"material\"");
    };
    if (shape == "quad") {
      need_material();
      const auto& a = require(obj, "vertices", "quad").as_array(4);
      return make_quad({read_vec3(a[0]), read_vec3(a[1]), read_vec3(a[2]), read_vec3(a[3])}, mat);
    }
    if (shape == "mesh") {
      need_material();
      const Value& vs_v = require(obj, "vertices", "mesh");
      const auto& vs = vs_v.as_array();
      if (vs.empty()) vs_v.fail("mesh vertices must not be empty");
      const Value& faces_v = require(obj, "faces", "mesh");
      const auto& faces = faces_v.as_array();
      std::vector<vec3> positions;
      positions.reserve(vs.size());
      for (const Value& p : vs) positions.push_back(read_vec3(p));
      std::vector<uint32_t> indices, sizes;
      sizes.reserve(faces.size());
      for (const Value& f : faces) {
        const auto& fi = f.as_array();
        if (fi.size() < 3)
          f.fail("a face needs at least 3 vertex indices, got " + std::to_string(fi.size()));
        for (const Value& i : fi)
          indices.push_back(
              uint32_t(read_int(i, "vertex index", 0, int64_t(positions.size()) - 1)));
        sizes.push_back(uint32_t(fi.size()));
      }
      return make_polygon_mesh(positions, indices, sizes, mat);
    }
    if (shape == "box") {
      need_material();
      const vec3 size = read_components(require(obj, "size", "box"), "box size", 0.0, DBL_MAX);
      if (std::min({size.x, size.y, size.z}) <= 0.f)
        obj.find("size")->fail("box size components must be > 0");
      return make_box(size, optional_vec3(obj, "centre"), mat);
    }
    if (shape == "sphere") {
      need_material();
      const float r = read_range(require(obj, "radius", "sphere"), "radius", 0.0, DBL_MAX, true);
      return make_sphere(r, optional_vec3(obj, "centre"), segments(obj, "segments", 32, 3),
                         segments(obj, "rings", 16, 2), mat);
    }
    if (shape == "cylinder") {
      need_material();
      const float r = read_range(require(obj, "radius", "cylinder"), "radius", 0.0, DBL_MAX, true);
      const float h = read_range(require(obj, "height", "cylinder"), "height", 0.0, DBL_MAX, true);
      const Value* caps = obj.find("caps");
      return make_cylinder(r, h, optional_vec3(obj, "base"), segments(obj, "segments", 32, 3),
                           caps ? caps->as_bool() : true, mat);
    }
    // obj
    const Value& file_v = require(obj, "file", "obj object");
    const fs::path file = referenced_file(file_v, "mesh");
    auto [it, fresh] = obj_cache_.try_emplace(file.string());
    CachedObj& cached = it->second;
    if (fresh) {
      try {
        cached.model = read_obj(file, triangles_left(), warnings_);
      } catch (const SceneError& e) {
        obj_cache_.erase(it);
        file_v.fail(e.what());
      }
    }
    Mesh mesh = cached.model.mesh;
    if (mat != kNoMaterial) {
      std::fill(mesh.material.begin(), mesh.material.end(), mat);
      return mesh;
    }
    if (cached.first_material == kNoMaterial) {
      cached.first_material = uint32_t(scene_.materials.size());
      scene_.materials.insert(scene_.materials.end(), cached.model.materials.begin(),
                              cached.model.materials.end());
    }
    size_t unassigned = 0;
    for (uint32_t& m : mesh.material) {
      if (m == kNoMaterial) {
        m = grey();
        ++unassigned;
      } else {
        m += cached.first_material;
      }
    }
    if (unassigned)
      warn(file.string() + ": object " + in_quotes(name) + ": " + std::to_string(unassigned) +
           " triangles have no material; using grey plastic");
    return mesh;
  }

  void read_objects(const Value& v) {
    const auto& objects = v.as_array();
    if (objects.empty()) v.fail("scene has no objects");
    size_t dropped_total = 0;
    for (size_t i = 0; i < objects.size(); ++i) {
      const Value& o = objects[i];
      o.as_object();
      const Value& shape_v = require(o, "shape", "object");
      const std::string& shape = shape_v.as_string();
      static const std::map<std::string, std::vector<std::string_view>, std::less<>> kKeys = {
          {"quad", {"shape", "name", "material", "transform", "animation", "repeat", "vertices"}},
          {"mesh",
           {"shape", "name", "material", "transform", "animation", "repeat", "vertices", "faces"}},
          {"box",
           {"shape", "name", "material", "transform", "animation", "repeat", "size", "centre"}},
          {"sphere",
           {"shape", "name", "material", "transform", "animation", "repeat", "radius", "centre",
            "segments", "rings"}},
          {"cylinder",
           {"shape", "name", "material", "transform", "animation", "repeat", "radius", "height",
            "base", "segments", "caps"}},
          {"obj", {"shape", "name", "material", "transform", "animation", "repeat", "file"}},
          {"gltf", {"shape", "name", "material", "transform", "animation", "file"}},
      };
      const auto keys = kKeys.find(shape);
      if (keys == kKeys.end())
        shape_v.fail("unknown shape " + in_quotes(shape) +
                     "; allowed: quad, mesh, box, sphere, cylinder, obj, gltf");
      o.check_keys(keys->second, shape + " object");
      if (shape == "gltf") {
        read_gltf_include(o, i);
        continue;
      }

      Object obj;
      const Value* name_v = o.find("name");
      obj.name = name_v ? name_v->as_string() : "object" + std::to_string(i);
      const Value* material_v = o.find("material");
      const uint32_t mat = material_v ? material(*material_v) : kNoMaterial;
      obj.track = read_track(o);

      glm::uvec3 count(1);
      vec3 step(0.f);
      const Value* repeat_v = o.find("repeat");
      if (repeat_v) {
        repeat_v->check_keys({"count", "step"}, "repeat");
        const auto& c = require(*repeat_v, "count", "repeat").as_array(3);
        for (int k = 0; k < 3; ++k) count[k] = uint32_t(read_int(c[k], "repeat count", 1, 1000000));
        step = read_vec3(require(*repeat_v, "step", "repeat"));
      }
      const size_t copies = size_t(count.x) * count.y * count.z;
      check_size(o, shape, copies, repeat_v);

      obj.mesh = read_shape(o, shape, obj.name, mat);
      const size_t dropped = drop_degenerate_triangles(obj.mesh) * copies;
      // Divisions, since the products can overflow 64 bits for absurd counts.
      if (obj.mesh.triangles.size() > triangles_left() / copies ||
          obj.mesh.positions.size() > (size_t(kNoIndex) - 1) / copies)
        (repeat_v ? *repeat_v : o)
            .fail("object " + in_quotes(obj.name) + " has " +
                  std::to_string(obj.mesh.triangles.size()) + " x " + std::to_string(copies) +
                  " triangles, more than the scene's limit of " +
                  std::to_string(options_.max_triangles) + " (or 2^32 vertices)");
      scene_triangles_ += obj.mesh.triangles.size() * copies;
      if (copies > 1) obj.mesh = repeat(obj.mesh, count, step);
      dropped_total += dropped;
      if (dropped)
        warn(path_ + ": object " + in_quotes(obj.name) + ": dropped " + std::to_string(dropped) +
             " degenerate triangle" + (dropped == 1 ? "" : "s"));
      if (obj.mesh.triangles.empty()) {
        warn(path_ + ": object " + in_quotes(obj.name) + " has no triangles left and is skipped");
        continue;
      }
      scene_.objects.push_back(std::move(obj));
    }
    if (scene_.objects.empty())
      v.fail("scene has no triangles" +
             (dropped_total ? " (all " + std::to_string(dropped_total) + " were degenerate)"
                            : std::string()));
  }

  // A "file" value: relative to the scene file's folder, and a regular file.
  fs::path referenced_file(const Value& file_v, const char* what) const {
    fs::path file(file_v.as_string());
    if (file.is_relative()) file = dir_ / file;
    file = file.lexically_normal();
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
      file_v.fail(std::string(what) + " file not found: " + file.string());
    return file;
  }

  // {"shape": "gltf", "file": ...}: every mesh node of the file becomes an object named
  // "<name>/<node>", placed by the include's transform (and animation) on top of the file's
  // own node transforms. The file's cameras are not used: the scene has its own.
  void read_gltf_include(const Value& o, size_t i) {
    const Value* name_v = o.find("name");
    const std::string name = name_v ? name_v->as_string() : "object" + std::to_string(i);
    const Value* material_v = o.find("material");
    const uint32_t mat = material_v ? material(*material_v) : kNoMaterial;
    const TransformTrack track = read_track(o);
    const Value& file_v = require(o, "file", "gltf object");
    const fs::path file = referenced_file(file_v, "glTF");
    GltfModel model;
    try {
      model = read_gltf(
          file.string(),
          {triangles_left(), scene_.fps, options_.decode_image, options_.gltf_light_units},
          warnings_);
    } catch (const SceneError& e) {
      file_v.fail(e.what());
    }
    const uint32_t first_material = uint32_t(scene_.materials.size());
    const int32_t first_texture = int32_t(scene_.textures.size());
    if (mat == kNoMaterial) {
      for (Material& m : model.materials) {
        if (m.colour_texture >= 0) m.colour_texture += first_texture;
        if (m.emission_texture >= 0) m.emission_texture += first_texture;
        scene_.materials.push_back(std::move(m));
      }
      for (Texture& t : model.textures) scene_.textures.push_back(std::move(t));
    }
    for (PunctualLight& l : model.lights) {
      l.name = name + "/" + l.name;
      l.track = compose_tracks(track, l.track);
      scene_.lights.push_back(std::move(l));
    }
    for (Object& obj : model.objects) {
      obj.name = name + "/" + obj.name;
      for (uint32_t& m : obj.mesh.material) m = mat == kNoMaterial ? m + first_material : mat;
      obj.track = compose_tracks(track, obj.track);
      scene_triangles_ += obj.mesh.triangles.size();
      scene_.objects.push_back(std::move(obj));
    }
  }

  // Rejects absurd generated shapes before allocating them.
  void check_size(const Value& o, const std::string& shape, size_t copies, const Value* repeat_v) {
    size_t triangles = 0;
    if (shape == "sphere")
      triangles =
          2 * size_t(segments(o, "segments", 32, 3)) * size_t(segments(o, "rings", 16, 2) - 1);
    else if (shape == "cylinder")
      triangles = 4 * size_t(segments(o, "segments", 32, 3));
    else if (shape == "box")
      triangles = 12;
    else
      triangles = 2;  // quad; mesh and obj are checked again once loaded
    if (triangles > triangles_left() / copies)
      (repeat_v ? *repeat_v : o)
          .fail("object would have " + std::to_string(triangles) + " x " + std::to_string(copies) +
                " triangles, more than the scene's limit of " +
                std::to_string(options_.max_triangles));
  }

  size_t triangles_left() const {
    return options_.max_triangles > scene_triangles_ ? options_.max_triangles - scene_triangles_
                                                     : 0;
  }
};

// The studio look: how a model that brings no light of its own is lit (a bare OBJ, a glTF file
// in which nothing emits), as a DCC tool's viewport lights it. From the centre c of the model's
// bounds at frame 0 (radius R, half the diagonal) and the first frame's camera: a key panel 45
// degrees above and 45 to the left of the direction to the camera, a fill panel 15 above and 60
// to the right, each at distance D = max(3 R, the camera's distance), facing c, a square of
// side D / 2; and a soft sky. Irradiance at c, facing the panel: key 2.5, fill 0.8 (a third);
// sky radiance 0.2. (A square of half-side a at distance D on its axis gives E = 4 L s atan(s),
// s = a / sqrt(a^2 + D^2): 0.2308 L for a = D / 4.) A grey of albedo 0.5 then shows about 0.73
// where the key lights it, 0.52 under the fill alone and 0.35 in shadow (display values). 60
// degrees from the camera's axis, both stay out of view for fields of view up to about 80 degrees.
// The studio look's two panels: where they stand and how bright they are.
struct StudioPanel {
  const char* name;
  vec3 corners[4];
  float radiance;
};
std::vector<StudioPanel> studio_panels(const Scene& scene) {
  const Bounds b = scene.bounds(0);
  const vec3 c = b.centre();
  const float radius = std::max(0.5f * glm::length(b.hi - b.lo), 1e-6f);
  const Camera cam = scene.camera.at(0.f);
  const vec3 to_camera = cam.eye - c;
  const float camera_distance = glm::length(to_camera);
  const vec3 back = camera_distance > 0.f ? to_camera / camera_distance : vec3(0.f, 0.f, 1.f);
  vec3 right = glm::cross(-back, cam.up);  // image right = forward x up
  if (!(glm::length(right) > 1e-6f))
    right = glm::cross(-back, std::abs(back.y) < 0.9f ? vec3(0.f, 1.f, 0.f) : vec3(1.f, 0.f, 0.f));
  right = glm::normalize(right);
  const vec3 up = glm::cross(right, -back);
  const float D = std::max(3.f * radius, camera_distance);
  struct Panel {
    const char* name;
    float elevation_deg, azimuth_deg, irradiance;  // azimuth: positive to the image's right
  };
  std::vector<StudioPanel> panels;
  for (const Panel& p :
       {Panel{"studio key", 45.f, -45.f, 2.5f}, Panel{"studio fill", 15.f, 60.f, 0.8f}}) {
    const float el = glm::radians(p.elevation_deg), az = glm::radians(p.azimuth_deg);
    const vec3 dir = glm::normalize(std::cos(el) * (std::cos(az) * back + std::sin(az) * right) +
                                    std::sin(el) * up);
    const vec3 centre = c + D * dir;
    // The panel's own axes, perpendicular to dir; corners counter-clockwise seen from c.
    const vec3 u = glm::normalize(glm::cross(up, dir));
    const vec3 v = glm::cross(dir, u);
    const float a = 0.25f * D;
    const float s = 0.25f / std::sqrt(1.0625f);
    panels.push_back({p.name,
                      {centre - a * u - a * v, centre - a * u + a * v, centre + a * u + a * v,
                       centre + a * u - a * v},
                      p.irradiance / (4.f * s * std::atan(s))});
  }
  return panels;
}

void add_studio_look(Scene& scene) {
  for (const StudioPanel& p : studio_panels(scene)) {
    Material m;
    m.name = p.name;
    m.type = MaterialType::Light;
    m.emission = vec3(p.radiance);
    scene.materials.push_back(m);
    Object o;
    o.name = p.name;
    o.mesh = make_quad({p.corners[0], p.corners[1], p.corners[2], p.corners[3]},
                       uint32_t(scene.materials.size() - 1));
    o.track.keys.push_back({});
    o.studio = true;
    scene.objects.push_back(std::move(o));
  }
  scene.background = vec3(0.2f);
}

// Whether a bare model gets the studio look (SceneLoadOptions::studio). In auto, a model is lit
// by its own light when it has a punctual light, or when its emitters' power P, spread over a
// hemisphere of the model's radius R (E = P / (2 pi R^2)), gives at least a tenth of the studio
// look's irradiance at the model (2.5 + 0.8). P is the largest of five frames spread over the
// animation (an emitter may be hidden at frame 0). An emissive plane standing in for a lamp
// lights the model; a display's glow or an emissive factor of 1 over a mostly black map does
// not. *why says what decided.
bool wants_studio_look(const Scene& scene, SceneLoadOptions::Studio mode, std::string* why) {
  if (mode == SceneLoadOptions::Studio::kOn) {
    *why = "the studio look asked for (--studio on)";
    return true;
  }
  if (mode == SceneLoadOptions::Studio::kOff) return false;
  if (!scene.lights.empty()) return false;
  double emitted = 0;
  const int last = std::max(0, scene.frame_count - 1);
  for (int k = 0; k <= 4; ++k) emitted = std::max(emitted, scene.emitted_power(last * k / 4));
  if (emitted <= 0.0) {
    *why = "no lights and nothing emits";
    return true;
  }
  const Bounds b = scene.bounds(0);
  const double radius = std::max(0.5 * double(glm::length(b.hi - b.lo)), 1e-6);
  const double irradiance = emitted / (2.0 * double(kPi) * radius * radius);
  constexpr double kStudioIrradiance = 2.5 + 0.8;  // the key's and the fill's (add_studio_look)
  if (irradiance >= 0.1 * kStudioIrradiance) return false;
  *why = "its emitters send out " + num(emitted) + " W, about " + num(irradiance) +
         " W/m^2 over the model, under a tenth of the studio look's " + num(kStudioIrradiance) +
         ", so they do not light it";
  return true;
}

Scene load_bare_obj(const std::string& path, const SceneLoadOptions& options,
                    std::vector<std::string>* warnings) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw SceneError(path + ": file not found or not a regular file");
  check_overrides(path, options.camera);
  ObjModel model = read_obj(path, options.max_triangles, warnings);
  Scene scene;
  scene.name = fs::path(path).stem().string();
  scene.source_path = path;
  scene.materials = std::move(model.materials);
  Object obj;
  obj.name = scene.name;
  obj.mesh = std::move(model.mesh);
  obj.track.keys.push_back({});
  size_t unassigned = 0;
  for (uint32_t& m : obj.mesh.material) {
    if (m != kNoMaterial) continue;
    if (unassigned++ == 0) {
      Material grey;
      grey.name = "default grey";
      scene.materials.push_back(grey);
    }
    m = uint32_t(scene.materials.size() - 1);
  }
  if (unassigned)
    if (warnings)
      warnings->push_back(path + ": " + std::to_string(unassigned) +
                          " triangles have no material; using grey plastic");
  if (const size_t dropped = drop_degenerate_triangles(obj.mesh); dropped && warnings)
    warnings->push_back(path + ": object " + in_quotes(obj.name) + ": dropped " +
                        std::to_string(dropped) + " degenerate triangle" +
                        (dropped == 1 ? "" : "s"));
  if (obj.mesh.triangles.empty())
    throw SceneError(path + ": no triangles (after dropping degenerate ones)");
  scene.objects.push_back(std::move(obj));

  if (options.width > 0) scene.settings.width = options.width;
  if (options.height > 0) scene.settings.height = options.height;
  const Camera c = frame_bounds(
      scene.bounds(0), float(scene.settings.width) / float(scene.settings.height), options.camera);
  if (const std::string problem = camera_problem(c); !problem.empty())
    throw SceneError(path + ": with the camera overrides, " + problem);
  scene.camera.keys.push_back({0.f, c});
  // Without light of its own a bare model would render black: the studio look shows its shape.
  std::string why;
  if (wants_studio_look(scene, options.studio, &why)) add_studio_look(scene);
  return scene;
}

bool has_obj_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".obj";
}

// A .gltf or .glb file as a scene: its first camera (or --camera NAME), else framed as a bare
// OBJ is; its animation sampled at options.gltf_fps (24); the studio look when it has no light.
Scene load_bare_gltf(const std::string& path, const SceneLoadOptions& options,
                     std::vector<std::string>* warnings) {
  check_overrides(path, options.camera);
  if (!(options.gltf_fps >= 0.f && options.gltf_fps <= 1e6f))
    throw SceneError(path + ": frame rate " + num(options.gltf_fps) + " out of range");
  const float fps = options.gltf_fps > 0.f ? options.gltf_fps : 24.f;
  GltfModel model = read_gltf(
      path, {options.max_triangles, fps, options.decode_image, options.gltf_light_units}, warnings);
  Scene scene;
  scene.name = fs::path(path).stem().string();
  scene.source_path = path;
  scene.materials = std::move(model.materials);
  scene.objects = std::move(model.objects);
  scene.textures = std::move(model.textures);
  scene.lights = std::move(model.lights);
  scene.frame_count = model.frame_count;
  scene.fps = fps;

  const GltfCamera* chosen = nullptr;
  if (options.camera.name) {
    std::string names;
    for (const GltfCamera& c : model.cameras) {
      if (c.name == *options.camera.name || c.node_name == *options.camera.name) {
        chosen = &c;
        break;
      }
      names += (names.empty() ? "" : ", ") + in_quotes(c.name);
    }
    if (!chosen)
      throw SceneError(path + ": --camera: no camera named " + in_quotes(*options.camera.name) +
                       (names.empty() ? std::string(" (the file has no cameras)")
                                      : "; the file's cameras: " + names));
  } else if (!model.cameras.empty()) {
    chosen = &model.cameras.front();
  }
  for (const GltfCamera& c : model.cameras)
    scene.camera_choices.push_back(c.name + (c.orthographic ? " (orthographic)" : ""));
  if (chosen) scene.camera_name = chosen->name;
  if (chosen && chosen->orthographic)
    throw SceneError(path + ": camera " + in_quotes(chosen->name) +
                     " is orthographic, which is not supported (only perspective cameras; choose "
                     "another with --camera NAME)");

  int& w = scene.settings.width;
  int& h = scene.settings.height;
  if (options.width > 0) w = options.width;
  if (options.height > 0) h = options.height;
  if (chosen && chosen->aspect > 0.f && (options.width <= 0 || options.height <= 0)) {
    // The file's aspect ratio decides the side not given (default: 512 on the shorter side).
    const auto side = [](double x) {
      return int(std::clamp(std::lround(x), 1L, long(kMaxImageSide)));
    };
    if (options.width > 0)
      h = side(w / chosen->aspect);
    else if (options.height > 0)
      w = side(h * chosen->aspect);
    else if (chosen->aspect >= 1.f)
      w = side(h * chosen->aspect);
    else
      h = side(w / chosen->aspect);
  }
  if (chosen) {
    scene.camera = chosen->track;
    for (CameraKey& k : scene.camera.keys) {
      apply_overrides(k.camera, options.camera);
      if (const std::string problem = camera_problem(k.camera); !problem.empty())
        throw SceneError(path + ": camera " + in_quotes(chosen->name) +
                         (options.camera.any() ? " with the overrides: " : ": ") + problem);
    }
  } else {
    const Camera c = frame_bounds(scene.bounds(0), float(w) / float(h), options.camera);
    if (const std::string problem = camera_problem(c); !problem.empty())
      throw SceneError(path + ": with the camera overrides, " + problem);
    scene.camera.keys.push_back({0.f, c});
  }
  std::string why;
  if (wants_studio_look(scene, options.studio, &why)) {
    add_studio_look(scene);
    if (warnings)
      warnings->push_back(path + ": " + why +
                          ": lit by the studio look (a key and a fill panel, a soft sky; "
                          "--studio off leaves it out)");
  }
  return scene;
}

}  // namespace

std::string in_quotes(std::string_view s) { return "\"" + std::string(s) + "\""; }

std::string read_scene_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw SceneError(path + ": file not found or not a regular file");
  // A scene file is read whole, so a huge one would take that much memory before its first
  // error. 4 GiB is a .glb's own limit (its header's length is 32 bits), and the external
  // buffers' (gltf_load.cpp).
  constexpr uintmax_t kMaxSceneFileBytes = uintmax_t(4) << 30;
  const uintmax_t size = fs::file_size(path, ec);
  if (!ec && size > kMaxSceneFileBytes)
    throw SceneError(path + ": is " + std::to_string(size) +
                     " bytes, more than the 4 GiB a scene file may be");
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  if (!in) throw SceneError(path + ": cannot read file");
  return s.str();
}

Scene parse_scene_json(std::string_view text, const std::string& path,
                       const SceneLoadOptions& options, std::vector<std::string>* warnings) {
  return JsonLoader(path, options, warnings).load(text);
}

namespace {

// What a file that is not a scene is, from its first bytes ("" when nothing is recognised).
std::string known_file_kind(std::string_view head) {
  const auto starts = [&](std::string_view magic) { return head.substr(0, magic.size()) == magic; };
  if (starts("\x89PNG")) return "a PNG image";
  if (starts("\xff\xd8\xff")) return "a JPEG image";
  if (starts("\x76\x2f\x31\x01")) return "an OpenEXR image";
  if (starts("II*") || starts("MM\0*")) return "a TIFF image";
  if (starts("#?RADIANCE") || starts("#?RGBE")) return "a Radiance HDR image";
  if (starts("glTF")) return "a binary glTF file without the .glb extension";
  if (starts("%PDF")) return "a PDF document";
  if (starts("PK\x03\x04")) return "a ZIP archive";
  return {};
}

}  // namespace

Scene load_scene(const std::string& path, const SceneLoadOptions& options,
                 std::vector<std::string>* warnings) {
  if (has_gltf_extension(path)) return load_bare_gltf(path, options, warnings);
  if (options.camera.name)
    throw SceneError(path +
                     ": --camera NAME chooses among a glTF file's cameras; this scene has "
                     "one camera");
  if (has_obj_extension(path)) return load_bare_obj(path, options, warnings);
  const std::string text = read_scene_file(path);
  // A picture or another file given as SCENE gets what it is, not a JSON parser's complaint
  // about its first byte; a file with another extension is still read when it looks like JSON.
  const size_t first = text.find_first_not_of(" \t\r\n");
  const bool looks_json = first != std::string::npos &&
                          (text[first] == '{' || text.compare(first, 3, "\xef\xbb\xbf") == 0);
  std::string ext = fs::path(path).extension().string();
  for (char& c : ext) c = char(std::tolower(static_cast<unsigned char>(c)));
  const std::string kind = known_file_kind(text);
  if (!kind.empty() || (!looks_json && ext != ".json" && !text.empty()))
    throw SceneError(path + ": not a scene" + (kind.empty() ? "" : " (it is " + kind + ")") +
                     "; a scene is a .json scene, an .obj mesh, or a .gltf or .glb file");
  return parse_scene_json(text, path, options, warnings);
}

}  // namespace sel
