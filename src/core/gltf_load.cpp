// glTF 2.0 -> Scene. tinygltf parses the JSON/GLB container and resolves buffers; everything it
// hands over is range-checked here before use (indices, counts, offsets, strides, node links,
// animation samplers), because tinygltf checks syntax, not consistency. The mapping is documented
// in docs/scene-format.md ("glTF 2.0"); the decisions are:
// - every node that instances a mesh becomes one Object; a static node's world matrix is baked
//   into its vertices (so shear and mirroring survive), an animated node keeps its mesh in node
//   space and gets one TransformTrack key per frame (the world matrix decomposed);
// - animation is sampled at every frame, so STEP and CUBICSPLINE survive the tracks' linear
//   interpolation between keys;
// - non-finite numbers anywhere in geometry, transforms or animation are errors, not warnings:
//   a file holding them is broken, and guessing would hide it.
#include "core/gltf_load.h"

#include <tiny_gltf.h>

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/json.h"
#include "core/scene_load.h"
#include "core/shapes.h"

namespace sel {

namespace {

namespace fs = std::filesystem;

constexpr int64_t kMaxFrames = 1000000;
constexpr size_t kMaxElements = size_t(1) << 32;  // every index must fit in 32 bits
constexpr uint32_t kNoMaterial = UINT32_MAX;
// Frames x animated nodes: each sample is a key of 40 bytes kept for the whole render, so this
// bounds the tracks at about 320 MB (a minute at 24 fps for 5,000 animated nodes).
constexpr size_t kMaxAnimationSamples = size_t(1) << 23;
constexpr float kMinAnimatedScale = 1e-6f;

// Images are kept as the file's bytes while parsing and decoded afterwards, only those that a
// base-colour or emissive texture uses (a broken normal map costs nothing), through the decoder
// the caller gives (OpenImageIO's, which core does not link). width -1 marks the bytes undecoded.
bool keep_image_bytes(tinygltf::Image* image, const int, std::string*, std::string*, int, int,
                      const unsigned char* bytes, int size, void*) {
  image->image.assign(bytes, bytes + std::max(size, 0));
  image->width = image->height = -1;
  image->component = 0;
  return true;
}

// Files a glTF refers to (buffers, images) are read through these rather than tinygltf's own,
// so that a uri naming /dev/zero, a FIFO or a folder cannot hang the loader or fill memory:
// only regular files, at most kMaxExternalBytes.
constexpr uintmax_t kMaxExternalBytes = uintmax_t(1) << 32;

bool regular_file_exists(const std::string& path, void*) {
  std::error_code ec;
  return std::filesystem::is_regular_file(path, ec);
}

std::string same_path(const std::string& path, void*) { return path; }

bool read_regular_file(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                       void*) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    if (err) *err += "not a regular file: " + path + "\n";
    return false;
  }
  const uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxExternalBytes) {
    if (err) *err += "file too large (over 4 GiB) or unreadable: " + path + "\n";
    return false;
  }
  std::ifstream in(path, std::ios::binary);
  out->resize(size_t(size));
  if (size && !in.read(reinterpret_cast<char*>(out->data()), std::streamsize(size))) {
    if (err) *err += "cannot read " + path + "\n";
    return false;
  }
  return true;
}

bool refuse_write(std::string* err, const std::string&, const std::vector<unsigned char>&, void*) {
  if (err) *err += "writing is not supported\n";
  return false;
}

std::string one_line(std::string s) {
  while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}


const char* mode_name(int mode) {
  switch (mode) {
    case TINYGLTF_MODE_POINTS:
      return "POINTS";
    case TINYGLTF_MODE_LINE:
      return "LINES";
    case TINYGLTF_MODE_LINE_LOOP:
      return "LINE_LOOP";
    case TINYGLTF_MODE_LINE_STRIP:
      return "LINE_STRIP";
    default:
      return "unknown";
  }
}

// Extensions whose meaning is either mapped or safe to leave out with a warning.
const std::set<std::string> kKnownExtensions = {
    "KHR_materials_emissive_strength", "KHR_materials_transmission", "KHR_materials_ior",
    "KHR_texture_transform",           "KHR_lights_punctual",        "KHR_materials_specular",
    "KHR_materials_clearcoat",         "KHR_materials_sheen",        "KHR_materials_volume",
};

// ---- schema ----------------------------------------------------------------------------------
// tinygltf skips properties of the wrong type instead of refusing them (a name that is a
// number, a material's pbrMetallicRoughness that is an array, a texture index of -1), and the
// file then loads as something its author did not write. The glTF 2.0 JSON schema's types, by
// property name, are checked here first, with the line and column of the offending value.

enum class Kind { String, Index, Number, NumberOrArray, IndexOrObject, Object, Array, Bool };

const std::map<std::string_view, Kind>& schema_kinds() {
  static const std::map<std::string_view, Kind> kinds = [] {
    std::map<std::string_view, Kind> k;
    for (auto n : {"name", "uri", "mimeType", "type", "interpolation", "path", "alphaMode",
                   "generator", "version", "minVersion", "copyright"})
      k[n] = Kind::String;
    for (auto n : {"index",      "bufferView",    "buffer",
                   "byteOffset", "byteLength",    "byteStride",
                   "count",      "componentType", "mesh",
                   "camera",     "skin",          "material",
                   "mode",       "sampler",       "node",
                   "input",      "output",        "texCoord",
                   "scene",      "source",        "inverseBindMatrices",
                   "skeleton",   "magFilter",     "minFilter",
                   "wrapS",      "wrapT"})
      k[n] = Kind::Index;
    for (auto n : {"strength", "metallicFactor", "roughnessFactor", "alphaCutoff", "yfov", "znear",
                   "zfar", "aspectRatio", "xmag", "ymag", "transmissionFactor", "ior",
                   "emissiveStrength", "specularFactor"})
      k[n] = Kind::Number;
    k["scale"] = Kind::NumberOrArray;  // a texture's scale, or a node's
    // A primitive's indices or a sparse accessor's; a buffer view's target or a channel's.
    k["indices"] = k["target"] = Kind::IndexOrObject;
    for (auto n : {"extensions", "pbrMetallicRoughness", "normalTexture", "occlusionTexture",
                   "emissiveTexture", "baseColorTexture", "metallicRoughnessTexture",
                   "transmissionTexture", "asset",
                   "perspective", "orthographic", "attributes", "sparse", "values"})
      k[n] = Kind::Object;
    // clang-format off
    for (auto n : {"children", "nodes", "scenes", "meshes", "primitives", "accessors",
                   "bufferViews", "buffers", "materials", "textures", "images", "samplers",
                   "animations", "channels", "cameras", "skins", "joints", "extensionsUsed",
                   "extensionsRequired", "matrix", "rotation", "translation", "weights", "min",
                   "max", "targets", "baseColorFactor", "emissiveFactor"})
      k[n] = Kind::Array;
    // clang-format on
    for (auto n : {"doubleSided", "normalized"}) k[n] = Kind::Bool;
    return k;
  }();
  return kinds;
}

void check_schema(const json::Value& v, std::string_view key) {
  using json::Type;
  if (key == "extras") return;  // application data, anything goes
  if (!key.empty()) {
    const auto& kinds = schema_kinds();
    const auto it = kinds.find(key);
    if (it != kinds.end()) {
      const std::string k(key);
      switch (it->second) {
        case Kind::String:
          v.as_string();
          break;
        case Kind::Index:
          if (v.as_integer() < 0) v.fail(in_quotes(k) + " must not be negative");
          break;
        case Kind::Number:
          v.as_number();
          break;
        case Kind::NumberOrArray:
          if (!v.is(Type::Array)) v.as_number();
          break;
        case Kind::IndexOrObject:
          if (!v.is(Type::Object) && v.as_integer() < 0)
            v.fail(in_quotes(k) + " must not be negative");
          break;
        case Kind::Object:
          v.as_object();
          break;
        case Kind::Array:
          v.as_array();
          break;
        case Kind::Bool:
          v.as_bool();
          break;
      }
    }
    if (key == "extensions") {
      // Each extension's own properties follow its own schema: only its shape is checked.
      for (const json::Member& m : v.members) m.value.as_object();
      return;
    }
    if (key == "attributes") return;  // accessor indices under application-defined names
  }
  if (v.is(Type::Object))
    for (const json::Member& m : v.members) check_schema(m.value, m.key);
  else if (v.is(Type::Array))
    for (const json::Value& e : v.array)
      if (e.is(Type::Object) || e.is(Type::Array)) check_schema(e, {});
}

// The JSON text of a .gltf file, or the JSON chunk of a .glb (whose layout is checked here).
std::string json_text(const std::string& path, bool binary) {
  std::string data = read_scene_file(path);
  if (!binary) return data;
  const auto u32 = [&](size_t at) {
    uint32_t x;
    std::memcpy(&x, data.data() + at, 4);
    return x;
  };
  if (data.size() < 20 || data.compare(0, 4, "glTF") != 0)
    throw SceneError(path + ": not a GLB file (no \"glTF\" header)");
  if (u32(4) != 2)
    throw SceneError(path + ": GLB version " + std::to_string(u32(4)) + ", expected 2");
  // Header: magic, version, length; then the first chunk's length, type ("JSON") and data.
  const uint32_t length = u32(12);
  if (u32(16) != 0x4E4F534A) throw SceneError(path + ": the GLB file's first chunk is not JSON");
  if (length > data.size() - 20)
    throw SceneError(path + ": the GLB JSON chunk of " + std::to_string(length) +
                     " bytes reaches past the end of the file");
  return data.substr(20, length);
}

void check_schema_of_file(const std::string& path, bool binary) {
  const std::string text = json_text(path, binary);
  try {
    const json::Value root = json::parse(text);
    root.as_object();
    // Only the specification's own top-level properties: old exporters add others (techniques,
    // programs) that belong to extensions the file then requires, refused by name later.
    // clang-format off
    static const std::set<std::string, std::less<>> kTopLevel = {
        "asset", "scene", "scenes", "nodes", "meshes", "accessors", "bufferViews", "buffers",
        "materials", "textures", "images", "samplers", "animations", "cameras", "skins",
        "extensionsUsed", "extensionsRequired", "extensions"};
    // clang-format on
    for (const json::Member& m : root.members)
      if (kTopLevel.count(m.key)) check_schema(m.value, m.key);
    // Required extensions before tinygltf reads the file: it parses a Draco-compressed mesh as
    // plain accessors and fails on those ("accessor[0] invalid bufferView"), which names
    // neither the cause nor the cure.
    for (const json::Member& m : root.members) {
      if (m.key != "extensionsRequired" || !m.value.is(json::Type::Array)) continue;
      for (const json::Value& e : m.value.array) {
        if (!e.is(json::Type::String) || kKnownExtensions.count(e.string)) continue;
        const bool compression = e.string == "KHR_draco_mesh_compression" ||
                                 e.string == "EXT_meshopt_compression" ||
                                 e.string == "KHR_mesh_quantization";
        throw SceneError(path + ": the file requires the extension " + e.string +
                         ", which is not supported" +
                         (compression ? " (export without mesh compression: the Compression "
                                        "option of Blender's glTF exporter)"
                                      : ""));
      }
    }
  } catch (const json::Error& e) {
    throw SceneError(path + ":" + (binary ? "JSON chunk:" : "") + std::to_string(e.pos.line) + ":" +
                     std::to_string(e.pos.col) + ": " + e.message);
  }
}

// Extensions whose properties the mapping reads; the others in kKnownExtensions only cost
// fidelity and are named in a warning.
const std::set<std::string> kMappedExtensions = {
    "KHR_lights_punctual",        "KHR_texture_transform", "KHR_materials_emissive_strength",
    "KHR_materials_transmission", "KHR_materials_ior",     "KHR_materials_specular"};
// Known extensions that are dropped, and what the render loses (docs/scenes.md, "glTF").
const std::map<std::string, std::string> kDroppedExtensions = {
    {"KHR_materials_volume",
     "its absorption (attenuationColor, attenuationDistance) and thickness are not rendered: "
     "glass is clear inside, tinted at its surface only"},
    {"KHR_materials_clearcoat", "the clear coat layer is not rendered"},
    {"KHR_materials_sheen", "the sheen layer is not rendered"}};

struct Sampler {
  enum class Interp { Step, Linear, Cubic } interp = Interp::Linear;
  std::vector<float> times;
  std::vector<float> values;  // cubic: (in-tangent, value, out-tangent) per key
  int components = 3;

  // Value at time t (glTF clamps outside the keyed range).
  void sample(float t, float* out) const {
    const size_t n = times.size();
    const int c = components;
    const size_t stride = interp == Interp::Cubic ? 3 : 1;
    const size_t value_at = interp == Interp::Cubic ? 1 : 0;
    const auto v = [&](size_t k, size_t part) { return &values[(k * stride + part) * c]; };
    if (t <= times.front() || n == 1) {
      std::memcpy(out, v(0, value_at), sizeof(float) * c);
      return;
    }
    if (t >= times.back()) {
      std::memcpy(out, v(n - 1, value_at), sizeof(float) * c);
      return;
    }
    const size_t k = size_t(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
    const float td = times[k + 1] - times[k];
    const float s = (t - times[k]) / td;
    if (interp == Interp::Step) {
      std::memcpy(out, v(k, 0), sizeof(float) * c);
    } else if (interp == Interp::Linear) {
      if (c == 4) {
        const float* a = v(k, 0);
        const float* b = v(k + 1, 0);
        // glTF stores (x, y, z, w); glm's constructor takes (w, x, y, z).
        const quat q = glm::slerp(glm::normalize(quat(a[3], a[0], a[1], a[2])),
                                  glm::normalize(quat(b[3], b[0], b[1], b[2])), s);
        out[0] = q.x, out[1] = q.y, out[2] = q.z, out[3] = q.w;
      } else {
        for (int i = 0; i < c; ++i) out[i] = v(k, 0)[i] + s * (v(k + 1, 0)[i] - v(k, 0)[i]);
      }
    } else {
      // Hermite spline, glTF 2.0 specification appendix C.
      const float s2 = s * s, s3 = s2 * s;
      const float h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2,
                  h11 = s3 - s2;
      for (int i = 0; i < c; ++i)
        out[i] = h00 * v(k, 1)[i] + h10 * td * v(k, 2)[i] + h01 * v(k + 1, 1)[i] +
                 h11 * td * v(k + 1, 0)[i];
      if (c == 4) {
        const float len =
            std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] + out[3] * out[3]);
        if (len > 0.f)
          for (int i = 0; i < 4; ++i) out[i] /= len;
      }
    }
  }
};

struct NodeAnimation {
  const Sampler* translation = nullptr;
  const Sampler* rotation = nullptr;
  const Sampler* scale = nullptr;
};

class Reader {
 public:
  Reader(const std::string& path, const GltfReadOptions& options,
         std::vector<std::string>* warnings)
      : path_(path), options_(options), warnings_(warnings) {}

  GltfModel read() {
    parse();
    check_extensions();
    read_materials();
    collect_nodes();
    read_animation();
    update_world(0.f, false);
    for (int n : order_) visit_node(n);
    // One warning per mesh, however many nodes instance it.
    for (const auto& [mesh, d] : dropped_by_mesh_)
      if (warnings_)
        warnings_->push_back(
            path_ + ": mesh " + std::to_string(mesh) + " " +
            in_quotes(m_.meshes[size_t(mesh)].name) + ": dropped " + std::to_string(d.triangles) +
            " degenerate triangle" + (d.triangles == 1 ? "" : "s") +
            (d.instances > 1 ? " in " + std::to_string(d.instances) + " of its instances" : ""));
    sample_animation();
    if (model_out_.objects.empty())
      fail(dropped_ ? "no triangles left (all " + std::to_string(dropped_) + " were degenerate)"
                    : "no triangles to render (no node of the scene instances a triangle mesh)");
    return std::move(model_out_);
  }

 private:
  const std::string& path_;
  const GltfReadOptions& options_;
  std::vector<std::string>* warnings_;
  tinygltf::Model m_;
  GltfModel model_out_;
  struct DroppedTriangles {
    size_t triangles = 0;
    int instances = 0;
  };
  std::map<int, DroppedTriangles> dropped_by_mesh_;
  std::vector<int> parent_;  // -1 for roots; only nodes of the scene
  std::vector<int> order_;   // scene nodes, parents before children
  std::vector<NodeAnimation> anim_;
  std::vector<bool> animated_;  // the node or an ancestor is animated
  std::vector<Sampler> samplers_;
  std::map<int, Mesh> mesh_cache_;
  // glTF texture (-2 - index for its linear decoding) -> index in model_out_.textures
  std::map<int, int32_t> texture_cache_;
  // Which TEXCOORD_n a textured material reads (-1: untextured), and the KHR_texture_transform
  // that maps it (uv' = offset + rotation (scale uv)), applied to the mesh's uvs at load.
  struct UvMapping {
    int set = -1;
    glm::mat3 transform{1.f};
  };
  std::vector<UvMapping> material_uv_;
  std::vector<std::pair<size_t, int>> animated_lights_;  // (index in lights, node)
  std::vector<mat4> world_;  // per node, at the frame update_world() last computed
  std::vector<std::pair<size_t, int>> animated_objects_;  // (index in objects, node)
  std::vector<std::pair<size_t, int>> animated_cameras_;  // (index in cameras, node)
  size_t triangles_ = 0;
  size_t dropped_ = 0;
  std::set<std::string> warned_;

  [[noreturn]] void fail(const std::string& message) const {
    throw SceneError(path_ + ": " + message);
  }

  void warn_once(const std::string& key, const std::string& message) {
    if (!warned_.insert(key).second) return;
    if (warnings_) warnings_->push_back(path_ + ": " + message);
  }

  void parse() {
    tinygltf::TinyGLTF loader;
    loader.SetImageLoader(keep_image_bytes, nullptr);
    loader.SetFsCallbacks(
        {regular_file_exists, same_path, read_regular_file, refuse_write, nullptr});
    std::string err, warn;
    std::string ext = fs::path(path_).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    std::error_code ec;
    if (!fs::is_regular_file(path_, ec)) fail("file not found or not a regular file");
    check_schema_of_file(path_, ext == ".glb");
    // tinygltf catches the JSON library's exceptions itself, but not std::bad_alloc or what its
    // containers throw on absurd sizes: keep those from leaving as anything but a SceneError.
    bool ok = false;
    try {
      ok = ext == ".glb" ? loader.LoadBinaryFromFile(&m_, &err, &warn, path_)
                         : loader.LoadASCIIFromFile(&m_, &err, &warn, path_);
    } catch (const std::bad_alloc&) {
      fail("out of memory while parsing (the file asks for too much)");
    } catch (const std::exception& e) {
      fail(std::string("cannot parse: ") + e.what());
    }
    if (!ok) fail(err.empty() ? "cannot parse the file" : one_line(err));
    if (!warn.empty()) {
      // A missing image the materials use is an error of its own (texture()); others only lose
      // what is not rendered anyway.
      if (warnings_)
        warnings_->push_back(path_ + ": warning from the glTF parser: " + one_line(warn));
    }
  }

  void check_extensions() {
    for (const std::string& e : m_.extensionsRequired)
      if (!kKnownExtensions.count(e))
        fail("the file requires the extension " + e + ", which is not supported");
    std::string ignored;
    for (const std::string& e : m_.extensionsUsed) {
      if (kMappedExtensions.count(e)) continue;
      if (const auto it = kDroppedExtensions.find(e); it != kDroppedExtensions.end()) {
        warn_once(e, e + ": " + it->second);
        continue;
      }
      ignored += (ignored.empty() ? "" : ", ") + e;
    }
    // Said once, so that a material that looks wrong can be traced to what was left out.
    if (!ignored.empty())
      warn_once("extensions", "extensions not supported and ignored: " + ignored);
    if (m_.animations.size() > 1)
      warn_once("animations", std::to_string(m_.animations.size()) +
                                  " animations: playing the first one (" +
                                  in_quotes(m_.animations[0].name) + ") only");
  }

  // ---- accessors ------------------------------------------------------------------------------

  struct View {
    const unsigned char* data = nullptr;
    size_t stride = 0;
    size_t count = 0;
    int component_type = 0;
    int components = 0;
    bool normalized = false;
  };

  View view(int index, const std::string& what, size_t max_count) const {
    if (index < 0 || size_t(index) >= m_.accessors.size())
      fail(what + ": accessor " + std::to_string(index) + " does not exist (the file has " +
           std::to_string(m_.accessors.size()) + ")");
    const tinygltf::Accessor& a = m_.accessors[size_t(index)];
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (a.sparse.isSparse) fail(where + ": sparse accessors are not supported");
    if (a.bufferView < 0 || size_t(a.bufferView) >= m_.bufferViews.size())
      fail(where + ": buffer view " + std::to_string(a.bufferView) + " does not exist");
    const tinygltf::BufferView& bv = m_.bufferViews[size_t(a.bufferView)];
    if (bv.buffer < 0 || size_t(bv.buffer) >= m_.buffers.size())
      fail(where + ": buffer " + std::to_string(bv.buffer) + " does not exist");
    const tinygltf::Buffer& buf = m_.buffers[size_t(bv.buffer)];
    const int32_t comp = tinygltf::GetComponentSizeInBytes(uint32_t(a.componentType));
    const int32_t n = tinygltf::GetNumComponentsInType(uint32_t(a.type));
    if (comp <= 0 || n <= 0) fail(where + ": unknown component type or element type");
    if (a.count > max_count || a.count > kMaxElements)
      fail(where + ": count " + std::to_string(a.count) + " is more than the limit of " +
           std::to_string(std::min(max_count, kMaxElements)));
    const size_t elem = size_t(comp) * size_t(n);
    const size_t stride = bv.byteStride ? bv.byteStride : elem;
    if (stride < elem)
      fail(where + ": byte stride " + std::to_string(stride) + " is less than the element size");
    if (bv.byteOffset > buf.data.size() || bv.byteLength > buf.data.size() - bv.byteOffset)
      fail(where + ": buffer view " + std::to_string(a.bufferView) + " (bytes " +
           std::to_string(bv.byteOffset) + " + " + std::to_string(bv.byteLength) +
           ") reaches past the end of its buffer (" + std::to_string(buf.data.size()) + " bytes)");
    if (a.count > 0) {
      const size_t length = bv.byteLength;
      // offset + stride * (count - 1) + elem <= length, without overflow.
      if (a.byteOffset > length || elem > length - a.byteOffset ||
          (a.count - 1) > (length - a.byteOffset - elem) / stride)
        fail(where + ": " + std::to_string(a.count) + " elements from byte " +
             std::to_string(a.byteOffset) + " reach past the end of buffer view " +
             std::to_string(a.bufferView) + " (" + std::to_string(length) + " bytes)");
    }
    View v;
    v.data = buf.data.data() + bv.byteOffset + a.byteOffset;
    v.stride = stride;
    v.count = a.count;
    v.component_type = a.componentType;
    v.components = n;
    v.normalized = a.normalized;
    return v;
  }

  static const char* type_name(int components) {
    switch (components) {
      case 1:
        return "SCALAR";
      case 2:
        return "VEC2";
      case 3:
        return "VEC3";
      case 4:
        return "VEC4";
      case 16:
        return "MAT4";
      default:
        return "a matrix";
    }
  }

  // Float elements of `components` each; normalized integers are accepted where the
  // specification allows them (rotations), converted as it says.
  std::vector<float> floats(int index, int components, const std::string& what, size_t max_count,
                            bool allow_normalized = false) const {
    const View v = view(index, what, max_count);
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (v.components != components)
      fail(where + ": expected " + type_name(components) + ", got " + type_name(v.components));
    const bool is_float = v.component_type == TINYGLTF_COMPONENT_TYPE_FLOAT;
    if (!is_float && !(allow_normalized && v.normalized &&
                       v.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT))
      fail(where + ": expected FLOAT components" +
           std::string(allow_normalized ? " (or normalized integers)" : ""));
    std::vector<float> out(v.count * size_t(components));
    for (size_t i = 0; i < v.count; ++i) {
      const unsigned char* e = v.data + i * v.stride;
      for (int c = 0; c < components; ++c) {
        float x = 0.f;
        switch (v.component_type) {
          case TINYGLTF_COMPONENT_TYPE_FLOAT:
            std::memcpy(&x, e + 4 * c, 4);
            break;
          case TINYGLTF_COMPONENT_TYPE_BYTE:
            x = std::max(float(int8_t(e[c])) / 127.f, -1.f);
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            x = float(e[c]) / 255.f;
            break;
          case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t s;
            std::memcpy(&s, e + 2 * c, 2);
            x = std::max(float(s) / 32767.f, -1.f);
            break;
          }
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t s;
            std::memcpy(&s, e + 2 * c, 2);
            x = float(s) / 65535.f;
            break;
          }
          default:
            fail(where + ": unsupported component type");
        }
        if (!std::isfinite(x))
          fail(where + ": element " + std::to_string(i) + " is not a finite number");
        out[i * size_t(components) + size_t(c)] = x;
      }
    }
    return out;
  }

  std::vector<uint32_t> indices(int index, const std::string& what, size_t max_count,
                                size_t vertex_count) const {
    const View v = view(index, what, max_count);
    const std::string where = what + " (accessor " + std::to_string(index) + ")";
    if (v.components != 1) fail(where + ": expected SCALAR, got " + type_name(v.components));
    std::vector<uint32_t> out(v.count);
    for (size_t i = 0; i < v.count; ++i) {
      const unsigned char* e = v.data + i * v.stride;
      uint32_t x;
      switch (v.component_type) {
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
          x = e[0];
          break;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
          uint16_t s;
          std::memcpy(&s, e, 2);
          x = s;
          break;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
          std::memcpy(&x, e, 4);
          break;
        default:
          fail(where + ": indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT");
      }
      if (x >= vertex_count)
        fail(where + ": index " + std::to_string(x) + " at position " + std::to_string(i) +
             " is out of range (" + std::to_string(vertex_count) + " vertices)");
      out[i] = x;
    }
    return out;
  }

  // ---- materials ------------------------------------------------------------------------------

  static double ext_number(const tinygltf::ExtensionMap& ext, const char* name, const char* key,
                           double fallback, bool* present = nullptr) {
    const auto it = ext.find(name);
    if (present) *present = it != ext.end();
    if (it == ext.end() || !it->second.IsObject() || !it->second.Has(key)) return fallback;
    const tinygltf::Value& v = it->second.Get(key);
    return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
  }

  vec3 factor3(const std::vector<double>& f, size_t size, const std::string& what) const {
    if (f.size() != size)
      fail(what + " must have " + std::to_string(size) + " numbers, got " +
           std::to_string(f.size()));
    for (double x : f)
      if (!std::isfinite(x)) fail(what + " must be finite");
    return vec3(float(f[0]), float(f[1]), float(f[2]));
  }

  // ---- textures -------------------------------------------------------------------------------

  // The scene texture of glTF texture `index` (decoded once however many materials use it), or
  // -1 when there is no decoder.
  // `linear`: the map holds data (metallic-roughness, normal, transmission), not sRGB colour; a
  // texture used both ways is decoded once for each.
  int32_t texture(int index, const std::string& what, bool linear = false) {
    if (index < 0 || size_t(index) >= m_.textures.size())
      fail(what + ": texture " + std::to_string(index) + " does not exist");
    const int key = linear ? -2 - index : index;
    if (const auto it = texture_cache_.find(key); it != texture_cache_.end()) return it->second;
    const tinygltf::Texture& t = m_.textures[size_t(index)];
    const std::string tw = "texture " + std::to_string(index) + " " + in_quotes(t.name);
    if (t.source < 0 || size_t(t.source) >= m_.images.size())
      fail(tw + ": image " + std::to_string(t.source) +
           (t.source < 0 ? " is not given (or only through an extension that is not supported)"
                         : " does not exist"));
    const tinygltf::Image& im = m_.images[size_t(t.source)];
    const std::string iw =
        "image " + std::to_string(t.source) + " " +
        in_quotes(!im.uri.empty() && im.uri.rfind("data:", 0) != 0 ? im.uri : im.name);
    if (!options_.decode_image) {
      warn_once("decoder",
                "textures are left out: this program was built without an image "
                "decoder (materials keep their factors)");
      texture_cache_[key] = -1;
      return -1;
    }
    if (im.image.empty())
      fail(iw + ": no image data" +
           (im.uri.empty() || im.uri.rfind("data:", 0) == 0
                ? std::string(" (an empty or broken data URI or buffer view)")
                : " (file " + in_quotes(im.uri) + " missing or unreadable)"));
    DecodedImage d;
    std::string err;
    if (!options_.decode_image(im.image.data(), im.image.size(), &d, &err)) fail(iw + ": " + err);
    Texture tex;
    tex.name = iw;
    tex.width = d.width;
    tex.height = d.height;
    tex.rgba = std::move(d.rgba);
    tex.linear = linear;
    if (t.sampler >= 0) {
      if (size_t(t.sampler) >= m_.samplers.size())
        fail(tw + ": sampler " + std::to_string(t.sampler) + " does not exist");
      const tinygltf::Sampler& s = m_.samplers[size_t(t.sampler)];
      const auto wrap = [&](int mode, const char* axis) {
        switch (mode) {
          case TINYGLTF_TEXTURE_WRAP_REPEAT:
            return TextureWrap::kRepeat;
          case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE:
            return TextureWrap::kClamp;
          case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT:
            return TextureWrap::kMirror;
          default:
            fail(tw + ": sampler " + std::to_string(t.sampler) + ": unknown " + axis + " " +
                 std::to_string(mode));
        }
      };
      tex.wrap_u = wrap(s.wrapS, "wrapS");
      tex.wrap_v = wrap(s.wrapT, "wrapT");
      tex.nearest = s.magFilter == TINYGLTF_TEXTURE_FILTER_NEAREST;
    }
    const int32_t out = int32_t(model_out_.textures.size());
    model_out_.textures.push_back(std::move(tex));
    texture_cache_[key] = out;
    return out;
  }

  UvMapping uv_mapping(const tinygltf::TextureInfo& info, const std::string& what) const {
    UvMapping m;
    m.set = std::clamp(info.texCoord, 0, 64);
    const auto it = info.extensions.find("KHR_texture_transform");
    if (it == info.extensions.end() || !it->second.IsObject()) return m;
    const tinygltf::Value& t = it->second;
    const std::string tw = what + ": KHR_texture_transform";
    const auto number = [&](const tinygltf::Value& v, const char* name) {
      if (!v.IsNumber() || !std::isfinite(v.GetNumberAsDouble()) ||
          std::abs(v.GetNumberAsDouble()) > 1e30)
        fail(tw + ": " + name + " must be a finite number");
      return float(v.GetNumberAsDouble());
    };
    const auto pair = [&](const char* name, float fallback) {
      if (!t.Has(name)) return vec2(fallback);
      const tinygltf::Value& v = t.Get(name);
      if (!v.IsArray() || v.ArrayLen() != 2) fail(tw + ": " + name + " must have 2 numbers");
      return vec2(number(v.Get(0), name), number(v.Get(1), name));
    };
    const vec2 offset = pair("offset", 0.f), scale = pair("scale", 1.f);
    const float rotation = t.Has("rotation") ? number(t.Get("rotation"), "rotation") : 0.f;
    if (t.Has("texCoord")) {
      const tinygltf::Value& c = t.Get("texCoord");
      if (!c.IsInt() || c.GetNumberAsInt() < 0) fail(tw + ": texCoord must be an index");
      m.set = std::min(c.GetNumberAsInt(), 64);
    }
    // The extension's matrix T R S. R turns counter-clockwise in glTF's uv space, whose v axis
    // points down: u' = cos u + sin v, v' = -sin u + cos v. (The specification's GLSL listing
    // has the transpose, counter-clockwise in a y-up space: KhronosGroup/glTF issue 1563. The
    // Khronos TextureTransformTest sample, and the viewers, agree with this one: with the
    // listing's matrix its rotation quad points at the "rotated the wrong way" marker.)
    const float c = std::cos(rotation), s = std::sin(rotation);
    m.transform = glm::mat3(c * scale.x, -s * scale.x, 0.f, s * scale.y, c * scale.y, 0.f, offset.x,
                            offset.y, 1.f);
    return m;
  }

  // A texture reference inside an extension ({"index": n, "texCoord": m, "extensions": ...}),
  // as tinygltf's TextureInfo; index -1 when the extension has none.
  tinygltf::TextureInfo ext_texture(const tinygltf::ExtensionMap& ext, const char* name,
                                    const char* key, const std::string& what) const {
    tinygltf::TextureInfo info;
    const auto it = ext.find(name);
    if (it == ext.end() || !it->second.IsObject() || !it->second.Has(key)) return info;
    const tinygltf::Value& v = it->second.Get(key);
    const std::string where = what + ": " + name + " " + key;
    if (!v.IsObject() || !v.Has("index") || !v.Get("index").IsInt())
      fail(where + " must be an object with a texture index");
    info.index = v.Get("index").GetNumberAsInt();
    if (info.index < 0) fail(where + ": index must not be negative");
    if (v.Has("texCoord")) {
      if (!v.Get("texCoord").IsInt() || v.Get("texCoord").GetNumberAsInt() < 0)
        fail(where + ": texCoord must be an index");
      info.texCoord = v.Get("texCoord").GetNumberAsInt();
    }
    if (v.Has("extensions") && v.Get("extensions").IsObject()) {
      const tinygltf::Value& e = v.Get("extensions");
      for (const std::string& k : e.Keys()) info.extensions[k] = e.Get(k);
    }
    return info;
  }

  // KHR_materials_specular: it scales the dielectric's reflectance at normal incidence by its
  // factor, and by its colour's luminance (Selective's dielectric specular is white).
  struct SpecularExt {
    float factor = 1.f;
    vec3 colour{1.f};
  };
  SpecularExt specular_extension(const tinygltf::Material& g, const std::string& what) {
    SpecularExt out;
    bool has_specular = false;
    const double specular_factor = ext_number(g.extensions, "KHR_materials_specular",
                                              "specularFactor", 1.0, &has_specular);
    if (has_specular) {
      const auto& e = g.extensions.at("KHR_materials_specular");
      if (e.IsObject() && e.Has("specularColorFactor")) {
        const tinygltf::Value& c = e.Get("specularColorFactor");
        if (!c.IsArray() || c.ArrayLen() != 3)
          fail(what + ": KHR_materials_specular specularColorFactor must have 3 numbers");
        for (int k = 0; k < 3; ++k) {
          const double x = c.Get(k).IsNumber() ? c.Get(k).GetNumberAsDouble() : NAN;
          if (!std::isfinite(x) || x < 0.0)
            fail(what + ": KHR_materials_specular specularColorFactor must be finite and >= 0");
          out.colour[k] = float(x);
        }
      }
      if (e.IsObject() && (e.Has("specularTexture") || e.Has("specularColorTexture")))
        warn_once("specular texture", "KHR_materials_specular: its textures are not used (its "
                                      "factors are)");
    }
    if (!std::isfinite(specular_factor) || specular_factor < 0.0)
      fail(what + ": KHR_materials_specular specularFactor must be finite and >= 0");
    out.factor = float(specular_factor);
    return out;
  }

  void read_materials() {
    material_uv_.assign(m_.materials.size(), UvMapping{});
    for (size_t i = 0; i < m_.materials.size(); ++i) {
      const tinygltf::Material& g = m_.materials[i];
      const std::string what = "material " + std::to_string(i) + " " + in_quotes(g.name);
      const auto& pbr = g.pbrMetallicRoughness;
      const vec3 base =
          glm::clamp(factor3(pbr.baseColorFactor, 4, what + ": baseColorFactor"), 0.f, 1.f);
      const float alpha = std::clamp(float(pbr.baseColorFactor[3]), 0.f, 1.f);
      // Alpha modes. BLEND is coverage: the tracer lets a ray through with probability
      // 1 - alpha (stochastic transparency, unbiased), the preview dithers it.
      float cutoff = -1.f;
      bool blend = false;
      if (g.alphaMode == "MASK") {
        if (!std::isfinite(g.alphaCutoff) || g.alphaCutoff < 0.0 || g.alphaCutoff > 1.0)
          fail(what + ": alphaCutoff must be a number from 0 to 1, got " +
               std::to_string(g.alphaCutoff));
        cutoff = float(g.alphaCutoff);
      } else if (g.alphaMode == "BLEND") {
        cutoff = 0.5f;
        blend = true;
      } else if (g.alphaMode != "OPAQUE") {
        fail(what + ": alphaMode must be OPAQUE, MASK or BLEND, got " + in_quotes(g.alphaMode));
      }
      const auto unit = [&](double x, const char* name) {
        if (!std::isfinite(x)) fail(what + ": " + name + " must be finite");
        return std::clamp(float(x), 0.f, 1.f);
      };
      const float metallic = unit(pbr.metallicFactor, "metallicFactor");
      const float rough = unit(pbr.roughnessFactor, "roughnessFactor");
      const float transmission = unit(
          ext_number(g.extensions, "KHR_materials_transmission", "transmissionFactor", 0.0),
          "transmissionFactor");
      const double ior = ext_number(g.extensions, "KHR_materials_ior", "ior", 1.5);
      const double strength =
          ext_number(g.extensions, "KHR_materials_emissive_strength", "emissiveStrength", 1.0);
      if (!std::isfinite(ior) || !std::isfinite(strength) || strength < 0.0)
        fail(what + ": ior and emissiveStrength must be finite (and the strength >= 0)");
      const SpecularExt specular_ext = specular_extension(g, what);
      if (g.occlusionTexture.index >= 0)
        warn_once("occlusion", "occlusion textures are not used: the path tracer finds its own "
                               "occlusion (as Cycles does)");

      Material out;
      out.name = g.name.empty() ? "material" + std::to_string(i) : g.name;
      // glTF's metallic-roughness blend as the specification defines it (docs/scenes.md,
      // "Your own scenes"): metal is `metallic`, transmission is its share of the dielectric
      // rest, the dielectric reflects F0 = ((ior - 1) / (ior + 1))^2 at normal incidence.
      // Perceptual roughness squared is the GGX alpha. The tracer works the blend out per hit;
      // transmission 1 without metal or maps is glass outright.
      const float ior_f = std::clamp(float(ior), 1.0001f, 100.f);
      const float f0 = ((ior_f - 1.f) / (ior_f + 1.f)) * ((ior_f - 1.f) / (ior_f + 1.f));
      out.type = MaterialType::Plastic;
      out.colour = base;
      out.specularity = std::clamp(
          f0 * specular_ext.factor * luminance(glm::min(specular_ext.colour, 1.f / f0)), 0.f, 1.f);
      out.roughness = rough * rough;
      out.ior = ior_f;
      out.metallic = metallic;
      out.transmission = transmission;
      const vec3 emissive = glm::max(factor3(g.emissiveFactor, 3, what + ": emissiveFactor"), 0.f);
      out.emission = emissive * float(strength);
      if (!is_finite(out.emission)) fail(what + ": emission is too large");
      out.two_sided = g.doubleSided;
      out.alpha_cutoff = cutoff;
      out.alpha = cutoff >= 0.f ? alpha : 1.f;  // OPAQUE: the alpha means nothing
      out.alpha_blend = blend;
      // The maps, and one uv mapping for all of them (a mesh has one set of uvs in Selective):
      // the first map's, in the order below, with its KHR_texture_transform.
      UvMapping uv;
      std::string uv_owner;
      const auto map = [&](const tinygltf::TextureInfo& info, const char* name, bool linear,
                           int32_t* slot) {
        if (info.index < 0) return;
        const std::string where = what + ": " + name;
        *slot = texture(info.index, where, linear);
        const UvMapping m = uv_mapping(info, where);
        if (uv.set < 0) {
          uv = m;
          uv_owner = name;
        } else if (m.set != uv.set || m.transform != uv.transform) {
          warn_once("uv sets" + what, what + ": its " + name + "'s TEXCOORD_" +
                                          std::to_string(m.set) +
                                          " or texture transform differs from the " + uv_owner +
                                          "'s; using the " + uv_owner + "'s for all its maps");
        }
      };
      map(pbr.baseColorTexture, "baseColorTexture", false, &out.colour_texture);
      map(pbr.metallicRoughnessTexture, "metallicRoughnessTexture", true,
          &out.metal_rough_texture);
      if (g.normalTexture.index >= 0) {
        tinygltf::TextureInfo info;
        info.index = g.normalTexture.index;
        info.texCoord = g.normalTexture.texCoord;
        info.extensions = g.normalTexture.extensions;
        map(info, "normalTexture", true, &out.normal_texture);
        if (!std::isfinite(g.normalTexture.scale))
          fail(what + ": normalTexture scale must be finite");
        out.normal_scale = float(g.normalTexture.scale);
      }
      if (out.transmission > 0.f)
        map(ext_texture(g.extensions, "KHR_materials_transmission", "transmissionTexture", what),
            "transmissionTexture", true, &out.transmission_texture);
      if (out.emissive()) map(g.emissiveTexture, "emissiveTexture", false, &out.emission_texture);
      bool any_map = false;
      for (int32_t t : {out.colour_texture, out.metal_rough_texture, out.normal_texture,
                        out.transmission_texture, out.emission_texture})
        any_map = any_map || t >= 0;
      if (!any_map) uv = UvMapping{};
      // Where the blend is one of Radiance's materials everywhere, say so in its type: glass
      // (transmission 1 without metal), metal (metallic 1); the tracer renders these the same
      // either way, and `info` and the preview read them plainly.
      const bool varies = out.metal_rough_texture >= 0 || out.transmission_texture >= 0 ||
                          out.normal_texture >= 0;
      if (!varies && out.metallic <= 0.f && out.transmission >= 1.f) {
        out.type = MaterialType::Glass;
        out.metallic = out.transmission = 0.f;
      } else if (!varies && out.metallic >= 1.f) {
        out.type = MaterialType::Metal;
        out.specularity = 1.f;
        out.metallic = out.transmission = 0.f;
      }
      material_uv_[i] = uv;
      model_out_.materials.push_back(out);
    }
  }

  uint32_t grey() {
    for (size_t i = m_.materials.size(); i < model_out_.materials.size(); ++i)
      if (model_out_.materials[i].name == "default grey") return uint32_t(i);
    Material g;
    g.name = "default grey";
    model_out_.materials.push_back(g);
    return uint32_t(model_out_.materials.size() - 1);
  }

  // ---- nodes ----------------------------------------------------------------------------------

  void collect_nodes() {
    const size_t n = m_.nodes.size();
    std::vector<int> roots;
    if (!m_.scenes.empty()) {
      int s = m_.defaultScene < 0 ? 0 : m_.defaultScene;
      if (size_t(s) >= m_.scenes.size()) fail("scene " + std::to_string(s) + " does not exist");
      roots = m_.scenes[size_t(s)].nodes;
    } else {
      // No scene: every node that is nobody's child.
      std::vector<bool> child(n, false);
      for (const auto& node : m_.nodes)
        for (int c : node.children)
          if (c >= 0 && size_t(c) < n) child[size_t(c)] = true;
      for (size_t i = 0; i < n; ++i)
        if (!child[i]) roots.push_back(int(i));
    }
    parent_.assign(n, -1);
    std::vector<bool> seen(n, false);
    // Depth first without recursion: a chain of a million nodes must not overflow the stack.
    std::vector<std::pair<int, int>> stack;  // (node, parent)
    for (auto it = roots.rbegin(); it != roots.rend(); ++it) stack.push_back({*it, -1});
    while (!stack.empty()) {
      const auto [node, parent] = stack.back();
      stack.pop_back();
      if (node < 0 || size_t(node) >= n)
        fail((parent < 0 ? std::string("the scene") : "node " + std::to_string(parent)) +
             " refers to node " + std::to_string(node) + ", which does not exist");
      if (seen[size_t(node)])
        fail("node " + std::to_string(node) + " " + in_quotes(m_.nodes[size_t(node)].name) +
             " is reached twice from the scene (a cycle in the node hierarchy, or a node with "
             "two parents)");
      seen[size_t(node)] = true;
      parent_[size_t(node)] = parent;
      order_.push_back(node);
      const auto& children = m_.nodes[size_t(node)].children;
      for (auto it = children.rbegin(); it != children.rend(); ++it) stack.push_back({*it, node});
    }
  }

  Transform node_trs(const tinygltf::Node& node, const std::string& what) const {
    Transform t;
    const auto finite = [&](const std::vector<double>& v, size_t size, const char* name) {
      if (v.empty()) return false;
      if (v.size() != size)
        fail(what + ": " + name + " must have " + std::to_string(size) + " numbers");
      for (double x : v)
        if (!std::isfinite(x) || std::abs(x) > FLT_MAX)
          fail(what + ": " + name + " must be finite");
      return true;
    };
    if (finite(node.translation, 3, "translation"))
      t.translate =
          vec3(float(node.translation[0]), float(node.translation[1]), float(node.translation[2]));
    if (finite(node.rotation, 4, "rotation")) {
      const quat q(float(node.rotation[3]), float(node.rotation[0]), float(node.rotation[1]),
                   float(node.rotation[2]));
      if (!(glm::length(q) > 0.f)) fail(what + ": rotation is not a unit quaternion");
      t.rotate = glm::normalize(q);
    }
    if (finite(node.scale, 3, "scale"))
      t.scale = vec3(float(node.scale[0]), float(node.scale[1]), float(node.scale[2]));
    return t;
  }

  mat4 local_matrix(int index, float frame) const {
    const tinygltf::Node& node = m_.nodes[size_t(index)];
    const std::string what = "node " + std::to_string(index) + " " + in_quotes(node.name);
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) fail(what + ": matrix must have 16 numbers");
      mat4 mm;
      for (int i = 0; i < 16; ++i) {
        const double x = node.matrix[size_t(i)];
        if (!std::isfinite(x) || std::abs(x) > FLT_MAX) fail(what + ": matrix must be finite");
        mm[i / 4][i % 4] = float(x);  // column-major, as glm
      }
      return mm;
    }
    Transform t = node_trs(node, what);
    const NodeAnimation& a = anim_[size_t(index)];
    const float time_s = frame / options_.fps;
    float v[4];
    if (a.translation) a.translation->sample(time_s, v), t.translate = vec3(v[0], v[1], v[2]);
    if (a.rotation) {
      a.rotation->sample(time_s, v);
      const quat q(v[3], v[0], v[1], v[2]);
      t.rotate = glm::length(q) > 0.f ? glm::normalize(q) : quat(1.f, 0.f, 0.f, 0.f);
    }
    if (a.scale) a.scale->sample(time_s, v), t.scale = vec3(v[0], v[1], v[2]);
    return t.matrix();
  }

  // World matrices at a frame, parents before children: each node costs one product, however
  // deep the hierarchy. With animated_only, static nodes keep what frame 0 gave them.
  void update_world(float frame, bool animated_only) {
    world_.resize(m_.nodes.size(), mat4(1.f));
    for (int n : order_) {
      if (animated_only && !animated_[size_t(n)]) continue;
      const int p = parent_[size_t(n)];
      world_[size_t(n)] = (p < 0 ? mat4(1.f) : world_[size_t(p)]) * local_matrix(n, frame);
    }
  }

  // One key per frame for every animated object and camera, after the frame-0 pass made them.
  void sample_animation() {
    if (animated_objects_.empty() && animated_cameras_.empty() && animated_lights_.empty()) return;
    size_t nodes = 0;
    for (int n : order_) nodes += animated_[size_t(n)];
    const size_t frames = size_t(model_out_.frame_count);
    if (nodes > kMaxAnimationSamples / frames)
      fail("animation of " + std::to_string(frames) + " frames x " + std::to_string(nodes) +
           " animated nodes is more than " + std::to_string(kMaxAnimationSamples) +
           " samples (shorten it or lower the frame rate)");
    for (size_t f = 0; f < frames; ++f) {
      if (f) update_world(float(f), true);
      for (const auto& [object, node] : animated_objects_)
        model_out_.objects[object].track.keys.push_back(
            {float(f), decompose(world_[size_t(node)], "node " + std::to_string(node))});
      for (const auto& [light, node] : animated_lights_)
        model_out_.lights[light].track.keys.push_back({float(f), light_at(world_[size_t(node)])});
      for (const auto& [camera, node] : animated_cameras_) {
        GltfCamera& c = model_out_.cameras[camera];
        c.track.keys.push_back({float(f), camera_at(world_[size_t(node)], c)});
      }
    }
  }

  // ---- animation ------------------------------------------------------------------------------

  void read_animation() {
    anim_.assign(m_.nodes.size(), {});
    animated_.assign(m_.nodes.size(), false);
    if (m_.animations.empty()) return;
    const tinygltf::Animation& an = m_.animations[0];
    const std::string what = "animation 0 " + in_quotes(an.name);
    samplers_.resize(an.samplers.size());
    std::vector<bool> used(an.samplers.size(), false);
    float duration = 0.f;
    for (size_t ci = 0; ci < an.channels.size(); ++ci) {
      const tinygltf::AnimationChannel& ch = an.channels[ci];
      const std::string cw = what + " channel " + std::to_string(ci);
      if (ch.sampler < 0 || size_t(ch.sampler) >= an.samplers.size())
        fail(cw + ": sampler " + std::to_string(ch.sampler) + " does not exist");
      if (ch.target_node < 0 || size_t(ch.target_node) >= m_.nodes.size())
        fail(cw + ": target node " + std::to_string(ch.target_node) + " does not exist");
      const int comps = ch.target_path == "rotation" ? 4 : 3;
      if (ch.target_path == "weights") {
        warn_once("morph",
                  "morph targets are not supported: rendered without them (weights "
                  "animation ignored)");
        continue;
      }
      if (ch.target_path != "translation" && ch.target_path != "rotation" &&
          ch.target_path != "scale")
        fail(cw + ": unknown target path " + in_quotes(ch.target_path));
      if (!m_.nodes[size_t(ch.target_node)].matrix.empty())
        fail(cw + ": animates node " + std::to_string(ch.target_node) +
             ", which has a matrix (the specification allows only TRS on animated nodes)");
      Sampler& s = samplers_[size_t(ch.sampler)];
      if (!used[size_t(ch.sampler)]) {
        used[size_t(ch.sampler)] = true;
        read_sampler(an.samplers[size_t(ch.sampler)], comps,
                     what + " sampler " + std::to_string(ch.sampler), s);
      } else if (s.components != comps) {
        fail(cw + ": sampler " + std::to_string(ch.sampler) +
             " is shared by channels of different types");
      }
      duration = std::max(duration, s.times.back());
      NodeAnimation& na = anim_[size_t(ch.target_node)];
      (ch.target_path == "translation" ? na.translation
       : ch.target_path == "rotation"  ? na.rotation
                                       : na.scale) = &s;
    }
    const double frames = std::round(double(duration) * options_.fps) + 1.0;
    if (!(frames <= double(kMaxFrames)))
      fail(what + ": " + std::to_string(duration) + " s at " + std::to_string(options_.fps) +
           " fps is more than " + std::to_string(kMaxFrames) + " frames");
    model_out_.frame_count = int(frames);
    for (int n : order_) {
      const NodeAnimation& a = anim_[size_t(n)];
      const bool self = a.translation || a.rotation || a.scale;
      const int p = parent_[size_t(n)];
      animated_[size_t(n)] =
          model_out_.frame_count > 1 && (self || (p >= 0 && animated_[size_t(p)]));
    }
  }

  void read_sampler(const tinygltf::AnimationSampler& as, int comps, const std::string& what,
                    Sampler& s) {
    if (as.interpolation == "STEP")
      s.interp = Sampler::Interp::Step;
    else if (as.interpolation == "CUBICSPLINE")
      s.interp = Sampler::Interp::Cubic;
    else if (as.interpolation == "LINEAR" || as.interpolation.empty())
      s.interp = Sampler::Interp::Linear;
    else
      fail(what + ": unknown interpolation " + in_quotes(as.interpolation));
    s.components = comps;
    // A key per frame at most is useful, but files do carry dense keys: bound them like frames.
    s.times = floats(as.input, 1, what + " input", size_t(kMaxFrames) * 16);
    if (s.times.empty()) fail(what + ": no keys");
    for (size_t i = 0; i < s.times.size(); ++i) {
      if (s.times[i] < 0.f)
        fail(what + ": key time " + std::to_string(s.times[i]) + " is negative");
      if (i && !(s.times[i] > s.times[i - 1]))
        fail(what + ": key times must increase strictly (key " + std::to_string(i) + ")");
    }
    const size_t per_key = s.interp == Sampler::Interp::Cubic ? 3 : 1;
    s.values = floats(as.output, comps, what + " output", s.times.size() * per_key, comps == 4);
    if (s.values.size() != s.times.size() * per_key * size_t(comps))
      fail(what + ": " + std::to_string(s.values.size() / size_t(comps)) + " output values for " +
           std::to_string(s.times.size()) + " keys (" +
           (per_key == 3 ? "CUBICSPLINE needs 3 per key)" : "needs 1 per key)"));
  }

  // ---- meshes ---------------------------------------------------------------------------------

  size_t triangles_left() const {
    return options_.max_triangles > triangles_ ? options_.max_triangles - triangles_ : 0;
  }

  // The mesh in node space: primitives merged, one material per triangle.
  // One primitive's data, before the primitives of a mesh are merged into one Mesh.
  struct Part {
    std::vector<vec3> positions, normals;
    std::vector<vec2> uvs;
    std::vector<glm::vec4> tangents;  // the file's TANGENT, when the material is normal-mapped
    std::vector<glm::uvec3> triangles;
    uint32_t material;
  };

  // The primitives as one mesh with a material per triangle. Normals and uvs are all or nothing
  // in a Mesh: parts without them get face normals (their own corners) and zero uvs. Normal maps
  // read the file's tangents when every part brings them, else ones built from the uvs.
  Mesh merge_parts(std::vector<Part>& parts, bool normal_mapped, int index) {
    bool any_normals = false, any_uvs = false, all_tangents = true;
    for (const Part& part : parts) {
      any_normals |= !part.normals.empty(), any_uvs |= !part.uvs.empty();
      all_tangents &= !part.tangents.empty();
    }
    Mesh mesh;
    size_t triangles = 0;
    for (const Part& part : parts) triangles += part.triangles.size();
    mesh.triangles.reserve(triangles);
    for (Part& part : parts) {
      const uint32_t mat = part.material == kNoMaterial ? grey() : part.material;
      // uvs too are all or nothing; a part without them is untextured (or uses the mean).
      if (any_uvs && part.uvs.empty()) part.uvs.assign(part.positions.size(), vec2(0.f));
      if (any_normals && part.normals.empty()) {
        // Mesh normals are all or nothing: a flat part gets its own corners with face normals.
        for (const glm::uvec3& t : part.triangles) {
          const vec3 a = part.positions[t.x], b = part.positions[t.y], c = part.positions[t.z];
          const vec3 g = glm::cross(b - a, c - a);
          const float len = glm::length(g);
          const vec3 n = len > 0.f && std::isfinite(len) ? g / len : vec3(0.f, 1.f, 0.f);
          const uint32_t base = uint32_t(mesh.positions.size());
          for (const vec3& q : {a, b, c}) mesh.positions.push_back(q), mesh.normals.push_back(n);
          if (any_uvs)
            for (uint32_t v : {t.x, t.y, t.z}) mesh.uvs.push_back(part.uvs[v]);
          mesh.triangles.push_back({base, base + 1, base + 2});
          mesh.material.push_back(mat);
        }
        continue;
      }
      const uint32_t base = uint32_t(mesh.positions.size());
      mesh.positions.insert(mesh.positions.end(), part.positions.begin(), part.positions.end());
      mesh.normals.insert(mesh.normals.end(), part.normals.begin(), part.normals.end());
      mesh.uvs.insert(mesh.uvs.end(), part.uvs.begin(), part.uvs.end());
      mesh.tangents.insert(mesh.tangents.end(), part.tangents.begin(), part.tangents.end());
      for (const glm::uvec3& t : part.triangles)
        mesh.triangles.push_back(t + base), mesh.material.push_back(mat);
    }
    // Normal maps read in the file's tangent frames when every part brings them, else in ones
    // built as MikkTSpace builds them (compute_tangents); none without normals and uvs.
    if (!normal_mapped || !all_tangents || mesh.tangents.size() != mesh.positions.size())
      mesh.tangents.clear();
    if (normal_mapped && mesh.tangents.empty()) compute_tangents(&mesh);
    if (mesh.positions.size() >= kMaxElements)
      fail("mesh " + std::to_string(index) + " has too many vertices");
    return mesh;
  }

  Mesh build_mesh(int index) {
    if (index < 0 || size_t(index) >= m_.meshes.size())
      fail("mesh " + std::to_string(index) + " does not exist");
    const tinygltf::Mesh& gm = m_.meshes[size_t(index)];
    bool normal_mapped = false;
    std::vector<Part> parts;
    size_t triangles = 0;
    const size_t left = triangles_left();
    for (size_t pi = 0; pi < gm.primitives.size(); ++pi) {
      const tinygltf::Primitive& p = gm.primitives[pi];
      const std::string what = "mesh " + std::to_string(index) + " " + in_quotes(gm.name) +
                               " primitive " + std::to_string(pi);
      if (p.mode < 0 || p.mode > 6)
        fail(what + ": unknown primitive mode " + std::to_string(p.mode));
      if (p.mode <= 3) {
        warn_once("mode" + std::to_string(p.mode),
                  what + ": primitive mode " + mode_name(p.mode) +
                      " has no surface to render and is skipped (and others like it)");
        continue;
      }
      if (!p.targets.empty())
        warn_once("morph", "morph targets are not supported: meshes are rendered without them");
      const auto pos_it = p.attributes.find("POSITION");
      if (pos_it == p.attributes.end()) fail(what + ": no POSITION attribute");
      // Every vertex can make at most one triangle (strips and fans), three per triangle in lists.
      const size_t max_vertices = left > (SIZE_MAX - 2) / 3 ? SIZE_MAX : 3 * left + 2;
      Part part;
      const std::vector<float> pos = floats(pos_it->second, 3, what + " POSITION", max_vertices);
      part.positions.resize(pos.size() / 3);
      // memcpy with no elements is still undefined for null pointers (an empty accessor).
      if (!pos.empty()) std::memcpy(part.positions.data(), pos.data(), pos.size() * sizeof(float));
      const size_t nv = part.positions.size();
      if (const auto it = p.attributes.find("NORMAL"); it != p.attributes.end()) {
        const std::vector<float> nrm = floats(it->second, 3, what + " NORMAL", max_vertices);
        if (nrm.size() != pos.size())
          fail(what + ": " + std::to_string(nrm.size() / 3) + " normals for " + std::to_string(nv) +
               " positions");
        part.normals.resize(nv);
        bool usable = true;
        for (size_t i = 0; i < nv; ++i) {
          const vec3 n(nrm[3 * i], nrm[3 * i + 1], nrm[3 * i + 2]);
          const float len = glm::length(n);
          usable &= len > 0.f && std::isfinite(len);
          part.normals[i] = usable ? n / len : vec3(0.f);
        }
        if (!usable) {
          warn_once("normals" + what, what + ": zero-length normals; shading it flat");
          part.normals.clear();
        }
      }
      const bool mapped = p.material >= 0 && size_t(p.material) < model_out_.materials.size() &&
                          model_out_.materials[size_t(p.material)].normal_texture >= 0;
      normal_mapped = normal_mapped || mapped;
      if (const auto it = p.attributes.find("TANGENT");
          mapped && !part.normals.empty() && it != p.attributes.end()) {
        const std::vector<float> tan = floats(it->second, 4, what + " TANGENT", max_vertices);
        if (tan.size() != 4 * nv)
          fail(what + ": " + std::to_string(tan.size() / 4) + " tangents for " +
               std::to_string(nv) + " positions");
        part.tangents.resize(nv);
        for (size_t i = 0; i < nv; ++i)
          part.tangents[i] = glm::vec4(tan[4 * i], tan[4 * i + 1], tan[4 * i + 2],
                                       tan[4 * i + 3] < 0.f ? -1.f : 1.f);
      }
      if (p.material >= 0 && size_t(p.material) < material_uv_.size() &&
          material_uv_[size_t(p.material)].set >= 0) {
        const UvMapping& mapping = material_uv_[size_t(p.material)];
        const std::string set = "TEXCOORD_" + std::to_string(mapping.set);
        if (const auto it = p.attributes.find(set); it != p.attributes.end()) {
          const std::vector<float> uv = floats(it->second, 2, what + " " + set, max_vertices, true);
          if (uv.size() != 2 * nv)
            fail(what + ": " + std::to_string(uv.size() / 2) + " texture coordinates for " +
                 std::to_string(nv) + " positions");
          part.uvs.resize(nv);
          if (!uv.empty()) std::memcpy(part.uvs.data(), uv.data(), uv.size() * sizeof(float));
          for (vec2& t : part.uvs) {
            if (mapping.transform != glm::mat3(1.f)) t = vec2(mapping.transform * vec3(t, 1.f));
            if (!std::isfinite(t.x) || !std::isfinite(t.y))
              fail(what + " " + set + ": texture coordinates must be finite (after the "
                                      "material's texture transform, if any)");
          }
        } else {
          warn_once("no uvs" + what, what + ": its material is textured but it has no " + set +
                                         ": the texture's mean colour is used");
        }
      }
      std::vector<uint32_t> idx;
      if (p.indices >= 0) {
        idx = indices(p.indices, what + " indices", max_vertices, nv);
      } else {
        idx.resize(nv);
        for (size_t i = 0; i < nv; ++i) idx[i] = uint32_t(i);
      }
      const size_t ni = idx.size();
      if (p.mode == TINYGLTF_MODE_TRIANGLES) {
        if (ni % 3)
          fail(what + ": " + std::to_string(ni) + " vertices is not a whole number of triangles");
        for (size_t i = 0; i + 2 < ni; i += 3)
          part.triangles.push_back({idx[i], idx[i + 1], idx[i + 2]});
      } else if (p.mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        // Every other triangle swaps its first two corners to keep the winding.
        for (size_t i = 0; i + 2 < ni; ++i)
          part.triangles.push_back(i % 2 ? glm::uvec3(idx[i + 1], idx[i], idx[i + 2])
                                         : glm::uvec3(idx[i], idx[i + 1], idx[i + 2]));
      } else {
        for (size_t i = 1; i + 1 < ni; ++i) part.triangles.push_back({idx[0], idx[i], idx[i + 1]});
      }
      triangles += part.triangles.size();
      if (triangles > left)
        fail("more than the limit of " + std::to_string(options_.max_triangles) +
             " triangles (at " + what + ")");
      if (p.material >= 0 && size_t(p.material) >= m_.materials.size())
        fail(what + ": material " + std::to_string(p.material) + " does not exist");
      part.material = p.material >= 0 ? uint32_t(p.material) : kNoMaterial;
      parts.push_back(std::move(part));
    }
    return merge_parts(parts, normal_mapped, index);
  }

  // Shear (from non-uniform scale under a rotated parent) has no place in a Transform and is
  // dropped with a warning.
  Transform decompose(const mat4& w, const std::string& what) {
    float shear = 0.f;
    Transform t = Transform::from_matrix(w, &shear);
    if (shear > 1e-3f)
      warn_once("shear" + what, what + ": its animated transform has shear, which is dropped");
    if (!is_finite(t.translate) || !is_finite(t.scale))
      fail(what + ": its animated transform is not finite");
    // Animations hide objects by scaling them to 0. 1e-6 is as good as hidden and keeps each
    // key's matrix invertible for whoever inverts it (normal matrices, the tracer's instances;
    // the tracer also leaves out a frame whose matrix has no inverse, as a JSON flip can make).
    for (int i = 0; i < 3; ++i)
      if (std::abs(t.scale[i]) < kMinAnimatedScale)
        t.scale[i] = std::copysign(kMinAnimatedScale, t.scale[i]);
    return t;
  }

  void visit_node(int index) {
    const tinygltf::Node& node = m_.nodes[size_t(index)];
    const std::string what = "node " + std::to_string(index) + " " + in_quotes(node.name);
    if (node.skin >= 0)
      warn_once("skin", "skins are not supported: skinned meshes are rendered in their rest pose");
    if (node.camera >= 0) add_camera(index);
    add_light(index);
    if (node.mesh < 0) return;
    auto it = mesh_cache_.find(node.mesh);
    if (it == mesh_cache_.end()) it = mesh_cache_.emplace(node.mesh, build_mesh(node.mesh)).first;
    if (it->second.triangles.size() > triangles_left())
      fail("more than the limit of " + std::to_string(options_.max_triangles) + " triangles (at " +
           what + ")");
    Object obj;
    obj.name = !node.name.empty()                           ? node.name
               : !m_.meshes[size_t(node.mesh)].name.empty() ? m_.meshes[size_t(node.mesh)].name
                                                            : "node" + std::to_string(index);
    obj.mesh = it->second;
    const bool animated = animated_[size_t(index)];
    if (!animated) {
      // Baked: vertices to world space, normals by the inverse transpose. A mirroring matrix
      // needs no change of winding: glTF's front face is counter-clockwise in world space.
      const mat4& w = world_[size_t(index)];
      const mat3 nm = glm::transpose(glm::inverse(mat3(w)));
      for (vec3& p : obj.mesh.positions) p = vec3(w * vec4(p, 1.f));
      bool normals_ok = true;
      for (vec3& n : obj.mesh.normals) {
        n = glm::normalize(nm * n);
        normals_ok &= is_finite(n);
      }
      if (!normals_ok) obj.mesh.normals.clear();
      for (const vec3& p : obj.mesh.positions)
        if (!is_finite(p)) fail(what + ": its world transform takes vertices out of float range");
      obj.track.keys.push_back({0.f, Transform{}});
    }
    // Degenerate in world space (a scale may flatten an instance), so counted per instance and
    // reported per mesh after the traversal.
    const size_t dropped = drop_degenerate_triangles(obj.mesh);
    dropped_ += dropped;
    if (dropped) {
      DroppedTriangles& d = dropped_by_mesh_[node.mesh];
      d.triangles += dropped;
      ++d.instances;
    }
    if (obj.mesh.triangles.empty()) return;
    triangles_ += obj.mesh.triangles.size();
    if (animated) animated_objects_.push_back({model_out_.objects.size(), index});
    model_out_.objects.push_back(std::move(obj));
  }

  // KHR_lights_punctual: the light's colour times its intensity, converted to W/sr or W/m^2 by
  // gltf_light_scale (gltf_load.h, docs/scenes.md "Your own scenes"), placed at its node's origin
  // and shining along the node's -z axis.
  void add_light(int index) {
    const tinygltf::Node& node = m_.nodes[size_t(index)];
    const auto ext = node.extensions.find("KHR_lights_punctual");
    if (ext == node.extensions.end()) return;
    const std::string what = "node " + std::to_string(index) + " " + in_quotes(node.name);
    if (!ext->second.IsObject() || !ext->second.Has("light") || !ext->second.Get("light").IsInt())
      fail(what + ": KHR_lights_punctual must name a light by its index");
    const int li = ext->second.Get("light").GetNumberAsInt();
    if (li < 0 || size_t(li) >= m_.lights.size())
      fail(what + ": light " + std::to_string(li) + " does not exist (the file has " +
           std::to_string(m_.lights.size()) + ")");
    const tinygltf::Light& gl = m_.lights[size_t(li)];
    const std::string lw = "light " + std::to_string(li) + " " + in_quotes(gl.name);
    PunctualLight l;
    l.name = !gl.name.empty()     ? gl.name
             : !node.name.empty() ? node.name
                                  : "light" + std::to_string(li);
    if (gl.type == "point")
      l.type = PunctualType::kPoint;
    else if (gl.type == "spot")
      l.type = PunctualType::kSpot;
    else if (gl.type == "directional")
      l.type = PunctualType::kDirectional;
    else
      fail(lw + ": unknown light type " + in_quotes(gl.type) +
           " (point, spot and directional are defined)");
    const vec3 colour = gl.color.empty() ? vec3(1.f) : factor3(gl.color, 3, lw + ": color");
    if (!(gl.intensity >= 0.0) || !std::isfinite(gl.intensity) || gl.intensity > 1e30)
      fail(lw + ": intensity must be finite and >= 0, got " + std::to_string(gl.intensity));
    if (colour.r < 0.f || colour.g < 0.f || colour.b < 0.f)
      fail(lw + ": color must not be negative");
    l.intensity = colour * float(gl.intensity) * gltf_light_scale(options_.light_units);
    if (!is_finite(l.intensity)) fail(lw + ": intensity is too large");
    if (l.type == PunctualType::kSpot) {
      const double inner = gl.spot.innerConeAngle, outer = gl.spot.outerConeAngle;
      if (!(inner >= 0.0 && inner < outer && outer <= double(kPi) / 2 + 1e-6))
        fail(lw +
             ": spot cone angles must satisfy 0 <= innerConeAngle < outerConeAngle <= pi/2, "
             "got " +
             std::to_string(inner) + " and " + std::to_string(outer));
      l.inner_cone = float(inner);
      l.outer_cone = float(std::min(outer, double(kPi) / 2));
    }
    if (gl.range > 0.0 && l.type != PunctualType::kDirectional)
      warn_once("range", lw + ": range is ignored: lights fall off with the inverse square of "
                              "distance, as the specification recommends for physically based "
                              "renderers (and others like it)");
    if (animated_[size_t(index)])
      animated_lights_.push_back({model_out_.lights.size(), index});
    else
      l.track.keys.push_back({0.f, light_at(world_[size_t(index)])});
    model_out_.lights.push_back(std::move(l));
  }

  // The node's origin and rotation; a light has no size, so scale means nothing to it.
  Transform light_at(const mat4& w) const {
    Transform t;
    t.translate = vec3(w[3]);
    const vec3 z = glm::normalize(vec3(w[2])), y = glm::normalize(vec3(w[1]));
    const vec3 x = glm::cross(y, z);
    if (!is_finite(t.translate) || !is_finite(x) || !(glm::length(x) > 0.5f))
      fail("a light's node transform does not give it a position and direction");
    // Rebuilt orthonormal, so that shear or mirroring cannot tilt the axis the light follows.
    const vec3 yy = glm::cross(z, glm::normalize(x));
    t.rotate = glm::quat_cast(mat3(glm::normalize(x), yy, z));
    return t;
  }

  void add_camera(int index) {
    const tinygltf::Node& node = m_.nodes[size_t(index)];
    if (size_t(node.camera) >= m_.cameras.size())
      fail("node " + std::to_string(index) + ": camera " + std::to_string(node.camera) +
           " does not exist");
    const tinygltf::Camera& gc = m_.cameras[size_t(node.camera)];
    GltfCamera c;
    c.name = !gc.name.empty()     ? gc.name
             : !node.name.empty() ? node.name
                                  : "camera" + std::to_string(node.camera);
    c.node_name = node.name;
    const std::string what = "camera " + in_quotes(c.name);
    if (gc.type == "orthographic") {
      c.orthographic = true;
      model_out_.cameras.push_back(std::move(c));
      return;
    }
    if (gc.type != "perspective") fail(what + ": unknown camera type " + in_quotes(gc.type));
    const double yfov_deg = gc.perspective.yfov * 180.0 / double(kPi);
    if (!(yfov_deg > 0.0 && yfov_deg < 180.0))
      fail(what + ": yfov must be in (0, pi), got " + std::to_string(gc.perspective.yfov));
    const double aspect = gc.perspective.aspectRatio;
    if (!(aspect >= 0.0 && aspect < 1e4)) fail(what + ": aspectRatio must be positive");
    c.aspect = float(aspect);
    c.fov_deg = float(yfov_deg);
    const double znear = gc.perspective.znear;
    if (!(znear >= 0.0 && znear < 1e30)) fail(what + ": znear must be positive");
    c.znear = float(znear);
    if (animated_[size_t(index)])
      animated_cameras_.push_back({model_out_.cameras.size(), index});
    else
      c.track.keys.push_back({0.f, camera_at(world_[size_t(index)], c)});
    model_out_.cameras.push_back(std::move(c));
  }

  // The node's origin is the eye, its -z axis the view direction and +y the up direction.
  Camera camera_at(const mat4& w, const GltfCamera& c) const {
    Camera cam;
    cam.fov_deg = c.fov_deg;
    cam.znear = c.znear;
    cam.eye = vec3(w[3]);
    const vec3 forward = -glm::normalize(vec3(w[2]));
    cam.up = glm::normalize(vec3(w[1]));
    cam.look_at = cam.eye + forward;
    if (!is_finite(cam.eye) || !is_finite(forward) || !is_finite(cam.up) || cam.look_at == cam.eye)
      fail("camera " + in_quotes(c.name) +
           ": its node's transform does not give a camera position and direction");
    return cam;
  }
};

}  // namespace

bool has_gltf_extension(const std::string& path) {
  std::string ext = fs::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
  return ext == ".gltf" || ext == ".glb";
}

GltfModel read_gltf(const std::string& path, const GltfReadOptions& options,
                    std::vector<std::string>* warnings) {
  return Reader(path, options, warnings).read();
}

}  // namespace sel
