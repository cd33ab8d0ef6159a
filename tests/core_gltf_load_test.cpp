// glTF 2.0 import (src/core/gltf_load.cpp, through load_scene). Small glTF files are written by
// the tests themselves (JSON text plus a .bin built here), so every expected value is computed
// by hand from what the file says; the Khronos samples and malformed files of Debian's
// assimp-testmodels package are read in place when it is installed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <set>

#include "core/gltf_load.h"
#include "core/scene_load.h"
#include "gltf_samples.h"

namespace sel {
namespace {

// The file's own triangles and objects: the studio look adds its two panels after them when
// nothing in the file emits.
size_t file_triangles(const Scene& s) {
  size_t n = 0;
  for (const Object& o : s.objects) n += o.studio ? 0 : o.mesh.triangle_count();
  return n;
}
size_t file_objects(const Scene& s) {
  size_t n = 0;
  for (const Object& o : s.objects) n += o.studio ? 0 : 1;
  return n;
}

namespace fs = std::filesystem;

const fs::path& kSamples = test::kGltfSamples;
#define NEED_SAMPLES() SELECTIVE_NEED_GLTF_SAMPLES()

// A glTF document under construction: one triangle (accessors 0 and 1, mesh 0) to start with,
// more data appended by each test.
struct Doc {
  std::vector<unsigned char> bin;
  std::vector<std::string> views, accessors;
  std::string nodes = R"([{"mesh": 0}])";
  std::string roots = "[0]";  // the scene's nodes
  std::string meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}])";
  std::string rest;  // further top-level members, each starting with a comma

  Doc() {
    add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0}, "VEC3", 3);
    add_raw(std::vector<uint16_t>{0, 1, 2}, 5123, "SCALAR", 3);
  }

  template <class T>
  int add_raw(const std::vector<T>& v, int component_type, const char* type, size_t count,
              const std::string& accessor_extra = "") {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    const size_t bytes = v.size() * sizeof(T);
    bin.resize(offset + bytes);
    std::memcpy(bin.data() + offset, v.data(), bytes);
    views.push_back(R"({"buffer": 0, "byteOffset": )" + std::to_string(offset) +
                    R"(, "byteLength": )" + std::to_string(bytes) + "}");
    accessors.push_back(R"({"bufferView": )" + std::to_string(views.size() - 1) +
                        R"(, "componentType": )" + std::to_string(component_type) +
                        R"(, "count": )" + std::to_string(count) + R"(, "type": ")" + type + "\"" +
                        accessor_extra + "}");
    return int(accessors.size() - 1);
  }

  int add_floats(const std::vector<float>& v, const char* type, int components) {
    return add_raw(v, 5126, type, v.size() / size_t(components));
  }

  std::string json(const std::string& buffer_uri) const {
    const auto list = [](const std::vector<std::string>& items) {
      std::string s = "[";
      for (size_t i = 0; i < items.size(); ++i) s += (i ? ", " : "") + items[i];
      return s + "]";
    };
    std::string buffer = R"({"byteLength": )" + std::to_string(bin.size());
    if (!buffer_uri.empty()) buffer += R"(, "uri": ")" + buffer_uri + "\"";
    buffer += "}";
    return R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": )" + roots +
           R"(}], "nodes": )" + nodes + R"(, "meshes": )" + meshes + R"(, "buffers": [)" + buffer +
           R"(], "bufferViews": )" + list(views) + R"(, "accessors": )" + list(accessors) + rest +
           "}";
  }

  // name.gltf beside name.bin.
  fs::path write(const fs::path& dir, const std::string& name) const {
    std::ofstream(dir / (name + ".bin"), std::ios::binary)
        .write(reinterpret_cast<const char*>(bin.data()), std::streamsize(bin.size()));
    std::ofstream(dir / (name + ".gltf")) << json(name + ".bin");
    return dir / (name + ".gltf");
  }

  // The same document as one GLB file: header, JSON chunk, BIN chunk (both padded to 4).
  fs::path write_glb(const fs::path& dir, const std::string& name) const {
    std::string j = json("");
    while (j.size() % 4) j += ' ';
    std::vector<unsigned char> b = bin;
    while (b.size() % 4) b.push_back(0);
    const auto u32 = [](std::string& out, uint32_t x) {
      out.append(reinterpret_cast<char*>(&x), 4);
    };
    std::string out = "glTF";
    u32(out, 2);
    u32(out, uint32_t(12 + 8 + j.size() + 8 + b.size()));
    u32(out, uint32_t(j.size()));
    u32(out, 0x4E4F534A);
    out += j;
    u32(out, uint32_t(b.size()));
    u32(out, 0x004E4942);
    out.append(reinterpret_cast<const char*>(b.data()), b.size());
    std::ofstream(dir / (name + ".glb"), std::ios::binary) << out;
    return dir / (name + ".glb");
  }
};

class GltfTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("selective-gltf-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  Scene load(const Doc& d, const SceneLoadOptions& o = {}, std::vector<std::string>* w = nullptr) {
    return load_scene(d.write(dir_, "t").string(), o, w);
  }

  // The message of the SceneError loading `d` gives (and a failure if it loads).
  std::string refusal(const Doc& d, const SceneLoadOptions& o = {}) {
    const std::string path = d.write(dir_, "t").string();
    try {
      load_scene(path, o);
    } catch (const SceneError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(path, 0), 0u) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "loaded: " << d.json("t.bin");
    return {};
  }

  fs::path dir_;
};

void expect_near(const vec3& a, const vec3& b, float tol = 1e-5f) {
  EXPECT_LT(glm::length(a - b), tol) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x
                                     << ", " << b.y << ", " << b.z << ")";
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

// ---- geometry and hierarchy ---------------------------------------------------------------------

TEST_F(GltfTest, ChildOfAParentIsPlacedByBothTransforms) {
  Doc d;
  // Parent: scale 2, then translate (1, 0, 0). Child: rotate 90 degrees about z, then
  // translate (0, 1, 0). The triangle (0,0,0), (1,0,0), (0,1,0) goes by hand to
  // child: (0,1,0), (0,2,0), (-1,1,0); parent: (1,2,0), (1,4,0), (-1,2,0).
  d.nodes = R"([{"children": [1], "scale": [2, 2, 2], "translation": [1, 0, 0]},
                {"mesh": 0, "translation": [0, 1, 0], "rotation": [0, 0, 0.70710678, 0.70710678]}])";
  const Scene s = load(d);
  ASSERT_EQ(file_objects(s), 1u);
  const Mesh& m = s.objects[0].mesh;
  ASSERT_EQ(m.triangle_count(), 1u);
  EXPECT_FALSE(s.objects[0].animated());
  expect_near(m.positions[m.triangles[0].x], {1, 2, 0});
  expect_near(m.positions[m.triangles[0].y], {1, 4, 0});
  expect_near(m.positions[m.triangles[0].z], {-1, 2, 0});
}

TEST_F(GltfTest, MatrixNodesAreColumnMajor) {
  Doc d;
  // Column-major: the last four numbers are the translation (3, 4, 5); x scaled by 2.
  d.nodes = R"([{"mesh": 0, "matrix": [2,0,0,0, 0,1,0,0, 0,0,1,0, 3,4,5,1]}])";
  const Scene s = load(d);
  const Mesh& m = s.objects[0].mesh;
  expect_near(m.positions[m.triangles[0].y], {5, 4, 5});
  expect_near(m.positions[m.triangles[0].z], {3, 5, 5});
}

TEST_F(GltfTest, StripsAndFansBecomeTriangles) {
  Doc d;
  d.add_floats({0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0}, "VEC3", 3);  // accessor 2: 4 vertices
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 2}, "mode": 5},
                                 {"attributes": {"POSITION": 2}, "mode": 6},
                                 {"attributes": {"POSITION": 2}, "mode": 1}]}])";
  std::vector<std::string> warnings;
  const Scene s = load(d, {}, &warnings);
  const Mesh& m = s.objects[0].mesh;
  ASSERT_EQ(m.triangle_count(), 4u);  // 2 from the strip, 2 from the fan, none from the lines
  // The strip's second triangle (1, 2, 3) keeps the first's winding: (2, 1, 3).
  EXPECT_EQ(m.triangles[1], glm::uvec3(2, 1, 3));
  EXPECT_EQ(m.triangles[3], glm::uvec3(4 + 0, 4 + 2, 4 + 3));
  bool lines_warned = false;
  for (const auto& w : warnings) lines_warned |= contains(w, "LINES");
  EXPECT_TRUE(lines_warned);
}

TEST_F(GltfTest, GlbAndGltfGiveTheSameScene) {
  Doc d;
  d.nodes = R"([{"mesh": 0, "translation": [0, 0, -3]}])";
  const Scene a = load(d);
  const Scene b = load_scene(d.write_glb(dir_, "t").string());
  ASSERT_EQ(a.objects.size(), b.objects.size());
  EXPECT_EQ(a.objects[0].mesh.positions, b.objects[0].mesh.positions);
  EXPECT_EQ(a.objects[0].mesh.triangles, b.objects[0].mesh.triangles);
}

// ---- materials ----------------------------------------------------------------------------------

TEST_F(GltfTest, MaterialsMapOntoPlasticMetalGlassAndLights) {
  Doc d;
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "material": 0},
                                 {"attributes": {"POSITION": 0}, "material": 1},
                                 {"attributes": {"POSITION": 0}, "material": 2},
                                 {"attributes": {"POSITION": 0}, "material": 3},
                                 {"attributes": {"POSITION": 0}}]}])";
  d.rest = R"(, "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_ior",
                                   "KHR_materials_emissive_strength"],
    "materials": [
      {"name": "paint", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.2, 0.1, 1],
                                                 "metallicFactor": 0, "roughnessFactor": 0.5}},
      {"name": "gold", "pbrMetallicRoughness": {"baseColorFactor": [1, 0.8, 0.3, 1],
                                                "metallicFactor": 1, "roughnessFactor": 0.2}},
      {"name": "water", "extensions": {"KHR_materials_transmission": {"transmissionFactor": 1},
                                       "KHR_materials_ior": {"ior": 1.33}},
       "pbrMetallicRoughness": {"baseColorFactor": [0.9, 1, 1, 1], "metallicFactor": 0}},
      {"name": "lamp", "emissiveFactor": [1, 0.5, 0], "doubleSided": true,
       "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": 4}}}
    ])";
  const Scene s = load(d);
  ASSERT_EQ(s.materials.size(), 5u);
  const Material& paint = s.materials[0];
  EXPECT_EQ(paint.type, MaterialType::Plastic);
  expect_near(paint.colour, {0.8f, 0.2f, 0.1f});
  EXPECT_FLOAT_EQ(paint.roughness, 0.25f);  // perceptual 0.5 squared
  EXPECT_FLOAT_EQ(paint.specularity, 0.04f);
  const Material& gold = s.materials[1];
  EXPECT_EQ(gold.type, MaterialType::Metal);
  EXPECT_FLOAT_EQ(gold.roughness, 0.04f);
  EXPECT_FLOAT_EQ(gold.specularity, 1.f);
  const Material& water = s.materials[2];
  EXPECT_EQ(water.type, MaterialType::Glass);
  EXPECT_FLOAT_EQ(water.ior, 1.33f);
  const Material& lamp = s.materials[3];
  expect_near(lamp.emission, {4, 2, 0});
  EXPECT_TRUE(lamp.two_sided);
  EXPECT_EQ(s.materials[4].name, "default grey");
  EXPECT_EQ(s.background, vec3(0.f));  // something emits: no sky
  EXPECT_EQ(s.objects[0].mesh.material, (std::vector<uint32_t>{0, 1, 2, 3, 4}));
}

// The specification mixes transmission into the dielectric part only: metallic first, then
// transmission of what is left. So metallic 1 with transmission 1 is metal (TransmissionTest's
// metal row), transmission 1 alone is glass, and the rest keep the blend's weights for the
// tracer to mix per hit (tracer_blend_test.cpp renders them).
TEST_F(GltfTest, MetallicComesBeforeTransmission) {
  Doc d;
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "material": 0},
                                 {"attributes": {"POSITION": 0}, "material": 1},
                                 {"attributes": {"POSITION": 0}, "material": 2},
                                 {"attributes": {"POSITION": 0}, "material": 3}]}])";
  const auto mat = [](double m, double t) {
    return R"({"extensions": {"KHR_materials_transmission": {"transmissionFactor": )" +
           std::to_string(t) + R"(}}, "pbrMetallicRoughness": {"metallicFactor": )" +
           std::to_string(m) + "}}";
  };
  d.rest = R"(, "extensionsUsed": ["KHR_materials_transmission"], "materials": [)" + mat(1, 1) +
           "," + mat(0.3, 0.9) + "," + mat(0, 1) + "," + mat(0.2, 0.4) + "]";
  const Scene s = load(d);
  ASSERT_GE(s.materials.size(), 4u);
  EXPECT_EQ(s.materials[0].type, MaterialType::Metal);  // metallic 1: no glass left
  EXPECT_FLOAT_EQ(s.materials[0].specularity, 1.f);
  EXPECT_EQ(s.materials[2].type, MaterialType::Glass);  // transmission 1, no metal
  for (int k : {1, 3}) {
    const Material& m = s.materials[size_t(k)];
    EXPECT_EQ(m.type, MaterialType::Plastic) << k;
    EXPECT_TRUE(m.blended()) << k;
  }
  EXPECT_FLOAT_EQ(s.materials[1].metallic, 0.3f);
  EXPECT_FLOAT_EQ(s.materials[1].transmission, 0.9f);
  EXPECT_FLOAT_EQ(s.materials[3].metallic, 0.2f);
  EXPECT_FLOAT_EQ(s.materials[3].transmission, 0.4f);
  // The preview's one type: glass where its share (1 - m) t is at least a half.
  EXPECT_EQ(single_material({}, s.materials[1]).type, MaterialType::Glass);  // 0.63
  EXPECT_EQ(single_material({}, s.materials[3]).type, MaterialType::Plastic);  // 0.32
}

// A stand-in image decoder: every image is one texel of the file's first byte, grey.
SceneLoadOptions grey_decoder() {
  SceneLoadOptions o;
  o.decode_image = [](const unsigned char* data, size_t size, DecodedImage* out, std::string*) {
    out->width = out->height = 1;
    out->rgba = {size ? data[0] : uint8_t(0), size ? data[0] : uint8_t(0),
                 size ? data[0] : uint8_t(0), 255};
    return true;
  };
  return o;
}

// The triangle with normals, uvs and (when `tangents`) the file's TANGENT, one material.
Doc mapped_triangle(const std::string& material, bool tangents) {
  Doc d;
  const int n = d.add_floats({0, 0, 1, 0, 0, 1, 0, 0, 1}, "VEC3", 3);
  const int uv = d.add_floats({0, 1, 1, 1, 0, 0}, "VEC2", 2);
  std::string attributes = R"({"POSITION": 0, "NORMAL": )" + std::to_string(n) +
                           R"(, "TEXCOORD_0": )" + std::to_string(uv);
  if (tangents) {
    const int t = d.add_floats({0, 1, 0, -1, 0, 1, 0, -1, 0, 1, 0, -1}, "VEC4", 4);
    attributes += R"(, "TANGENT": )" + std::to_string(t);
  }
  d.meshes = R"([{"primitives": [{"attributes": )" + attributes + R"(}, "indices": 1,
                                  "material": 0}]}])";
  d.rest = R"(, "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_specular",
                                   "KHR_materials_ior"],
    "images": [{"uri": "data:image/png;base64,gA=="}],
    "textures": [{"source": 0}, {"source": 0}], "materials": [)" +
           material + "]";
  return d;
}

// The maps the tracer reads per hit: metallic-roughness, normal (with its scale and the
// file's tangents, or ones built from the uvs) and transmission, all as linear data; the base
// colour of the same image as sRGB colour, so the image is decoded once each way.
TEST_F(GltfTest, DataMapsAreLinearAndNormalMapsGetTangents) {
  const std::string material = R"({"pbrMetallicRoughness": {
      "baseColorTexture": {"index": 0}, "metallicRoughnessTexture": {"index": 1},
      "metallicFactor": 0.5, "roughnessFactor": 0.6},
    "normalTexture": {"index": 1, "scale": 0.8},
    "extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.3,
                                                  "transmissionTexture": {"index": 0}}}})";
  for (const bool tangents : {true, false}) {
    const Scene s = load(mapped_triangle(material, tangents), grey_decoder());
    const Material& m = s.materials[0];
    EXPECT_EQ(m.type, MaterialType::Plastic);
    EXPECT_TRUE(m.blended());
    EXPECT_FLOAT_EQ(m.metallic, 0.5f);
    EXPECT_FLOAT_EQ(m.roughness, 0.36f);
    EXPECT_FLOAT_EQ(m.transmission, 0.3f);
    EXPECT_FLOAT_EQ(m.normal_scale, 0.8f);
    ASSERT_GE(m.colour_texture, 0);
    ASSERT_GE(m.metal_rough_texture, 0);
    ASSERT_GE(m.normal_texture, 0);
    ASSERT_GE(m.transmission_texture, 0);
    // glTF texture 0 as colour (base) and as data (transmission), texture 1 as data: each
    // decoded once for each use.
    ASSERT_EQ(s.textures.size(), 3u);
    EXPECT_NE(m.transmission_texture, m.colour_texture);
    EXPECT_FALSE(s.textures[size_t(m.colour_texture)].linear);
    EXPECT_TRUE(s.textures[size_t(m.metal_rough_texture)].linear);
    EXPECT_EQ(m.normal_texture, m.metal_rough_texture);
    EXPECT_TRUE(s.textures[size_t(m.transmission_texture)].linear);
    // 128 as data is 128 / 255; as sRGB colour 0.216.
    EXPECT_NEAR(s.textures[size_t(m.metal_rough_texture)].texel(0, 0).x, 128.f / 255.f, 1e-6f);
    EXPECT_NEAR(s.textures[size_t(m.colour_texture)].texel(0, 0).x, 0.2158f, 1e-4f);
    const Mesh& mesh = s.objects[0].mesh;
    ASSERT_EQ(mesh.tangents.size(), 3u);
    if (tangents) {  // the file's: +y, left-handed
      EXPECT_EQ(mesh.tangents[0], glm::vec4(0, 1, 0, -1));
    } else {  // u grows along +x; v grows along -y, so the bitangent (decreasing v) is +y
      EXPECT_NEAR(mesh.tangents[0].x, 1.f, 1e-6f);
      EXPECT_EQ(mesh.tangents[0].w, 1.f);
    }
  }
}

// KHR_materials_ior and KHR_materials_specular set the dielectric's reflectance at normal
// incidence, ((ior - 1) / (ior + 1))^2 times the specular factor and its colour's luminance;
// the specular textures are named as unused.
TEST_F(GltfTest, IorAndSpecularSetTheDielectricsReflectance) {
  const std::string material = R"({"pbrMetallicRoughness": {"metallicFactor": 0},
    "extensions": {"KHR_materials_ior": {"ior": 2.0},
      "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1, 0.5, 0.5],
                                 "specularTexture": {"index": 0}}}})";
  std::vector<std::string> warnings;
  const Scene s = load(mapped_triangle(material, false), grey_decoder(), &warnings);
  const float f0 = (1.f / 3.f) * (1.f / 3.f);
  const float lum = luminance(vec3(1.f, 0.5f, 0.5f));
  EXPECT_NEAR(s.materials[0].specularity, f0 * 0.5f * lum, 1e-6f);
  EXPECT_FLOAT_EQ(s.materials[0].ior, 2.f);
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_TRUE(contains(all, "KHR_materials_specular: its textures are not used")) << all;
}

TEST_F(GltfTest, BadMapsAndSpecularAreRefused) {
  const auto bad = [&](const std::string& material) {
    return refusal(mapped_triangle(material, false), grey_decoder());
  };
  EXPECT_TRUE(contains(
      bad(R"({"extensions": {"KHR_materials_transmission": {"transmissionFactor": 1,
                                                            "transmissionTexture": 3}}})"),
      "transmissionTexture must be an object with a texture index"));
  EXPECT_TRUE(contains(
      bad(R"({"extensions": {"KHR_materials_transmission": {"transmissionFactor": 1,
                                                            "transmissionTexture": {"index": 9}}}})"),
      "texture 9 does not exist"));
  EXPECT_TRUE(contains(bad(R"({"extensions": {"KHR_materials_specular": {"specularFactor": -1}}})"),
                       "specularFactor must be finite and >= 0"));
  EXPECT_TRUE(contains(
      bad(R"({"extensions": {"KHR_materials_specular": {"specularColorFactor": [1, 2]}}})"),
      "specularColorFactor must have 3 numbers"));
  EXPECT_TRUE(contains(bad(R"({"normalTexture": {"index": 5}})"), "texture 5 does not exist"));
}

TEST_F(GltfTest, WithoutEmittersTheStudioLooksLightsTheModelAndSaysSo) {
  Doc d;
  std::vector<std::string> warnings;
  const Scene s = load(d, {}, &warnings);
  EXPECT_EQ(s.background, vec3(0.2f));
  EXPECT_EQ(s.objects.size(), file_objects(s) + 2);
  // The geometry's own bounds leave the panels out (`info` reports those).
  Bounds own;
  for (const Object& o : s.objects)
    if (!o.studio)
      for (const vec3& p : o.mesh.positions)
        own.extend(vec3(o.track.at(0.f).matrix() * vec4(p, 1.f)));
  const Bounds b = s.bounds(0, false);
  expect_near(b.lo, own.lo);
  expect_near(b.hi, own.hi);
  EXPECT_GT(glm::length(s.bounds(0).extent()), glm::length(b.extent()));
  ASSERT_FALSE(warnings.empty());
  EXPECT_TRUE(contains(warnings.back(), "no lights and nothing emits"));
}

// The studio look is for models that bring no light of their own: decided by the power their
// emitters send out against the look's (a tenth of it), and forced on or off by --studio.
TEST_F(GltfTest, WeakEmittersGetTheStudioLookALampDoesNotAndTheOptionForcesIt) {
  const auto glowing = [](const char* emission) {
    Doc d;
    d.meshes =
        R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}])";
    d.rest = std::string(R"(, "extensionsUsed": ["KHR_materials_emissive_strength"],
      "materials": [{"emissiveFactor": [1, 1, 1], "extensions":
        {"KHR_materials_emissive_strength": {"emissiveStrength": )") +
             emission + "}}}]";
    return d;
  };
  // A display's glow (emission 1e-3 over half a square metre): the studio look, and why.
  std::vector<std::string> warnings;
  const Scene weak = load(glowing("0.001"), {}, &warnings);
  EXPECT_EQ(weak.objects.size(), file_objects(weak) + 2);
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_TRUE(contains(all, "under a tenth of the studio look's 3.3, so they do not light it"))
      << all;
  // A lamp (emission 50): lit by itself.
  const Scene lamp = load(glowing("50"));
  EXPECT_EQ(lamp.objects.size(), file_objects(lamp));
  EXPECT_EQ(lamp.background, vec3(0.f));
  // Forced.
  SceneLoadOptions on, off;
  on.studio = SceneLoadOptions::Studio::kOn;
  off.studio = SceneLoadOptions::Studio::kOff;
  EXPECT_EQ(load(glowing("50"), on).objects.size(), file_objects(lamp) + 2);
  const Scene dark = load(Doc{}, off);
  EXPECT_EQ(dark.objects.size(), file_objects(dark));
  EXPECT_EQ(dark.background, vec3(0.f));
  // The power the rule weighs: pi x area x emission, per side.
  EXPECT_NEAR(lamp.emitted_power(0), kPi * 0.5 * 50.0, 1e-3);
}

TEST_F(GltfTest, WithoutAnImageDecoderTexturesAreLeftOutAndSaidSo) {
  Doc d;
  d.rest = R"(, "textures": [{"source": 0}], "images": [{"uri": "missing.png"}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])";
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}])";
  std::vector<std::string> warnings;
  const Scene s = load(d, {}, &warnings);
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_TRUE(contains(all, "without an image decoder")) << all;
  EXPECT_TRUE(s.textures.empty());
  EXPECT_EQ(s.materials[0].colour_texture, -1);
}

TEST_F(GltfTest, TextureIndicesOutOfRangeAreRefused) {
  Doc d;
  d.rest = R"(, "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 3}}}])";
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}])";
  SceneLoadOptions o;
  o.decode_image = [](const unsigned char*, size_t, DecodedImage*, std::string*) { return true; };
  const std::string e = refusal(d, o);
  EXPECT_TRUE(contains(e, "material 0 \"\": baseColorTexture: texture 3 does not exist")) << e;
}

// alphaMode: MASK keeps its cutoff (0.5 when absent) and the base colour factor's alpha;
// BLEND is coverage (alpha_blend, for the tracer) with a cutoff of 0.5 for the preview, and says
// so once, however many materials blend; OPAQUE ignores alpha (the factor's alpha is not kept,
// so nothing downstream can cut).
TEST_F(GltfTest, AlphaModesMapToACutoffOrCoverage) {
  Doc d;
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "material": 0},
                                 {"attributes": {"POSITION": 0}, "material": 1},
                                 {"attributes": {"POSITION": 0}, "material": 2},
                                 {"attributes": {"POSITION": 0}, "material": 3},
                                 {"attributes": {"POSITION": 0}, "material": 4}]}])";
  d.rest = R"(, "materials": [
      {"name": "leaf", "alphaMode": "MASK", "alphaCutoff": 0.3,
       "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.75]}},
      {"name": "fence", "alphaMode": "MASK"},
      {"name": "decal", "alphaMode": "BLEND",
       "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.25]}},
      {"name": "veil", "alphaMode": "BLEND"},
      {"name": "wall", "alphaMode": "OPAQUE", "alphaCutoff": 0.9,
       "pbrMetallicRoughness": {"baseColorFactor": [1, 1, 1, 0.1]}}
    ])";
  std::vector<std::string> warnings;
  const Scene s = load(d, {}, &warnings);
  ASSERT_GE(s.materials.size(), 5u);
  EXPECT_FLOAT_EQ(s.materials[0].alpha_cutoff, 0.3f);
  EXPECT_FLOAT_EQ(s.materials[0].alpha, 0.75f);
  EXPECT_FLOAT_EQ(s.materials[1].alpha_cutoff, 0.5f);  // the specification's default
  EXPECT_FLOAT_EQ(s.materials[1].alpha, 1.f);
  EXPECT_FLOAT_EQ(s.materials[2].alpha_cutoff, 0.5f);  // BLEND: the preview's MASK at 0.5
  EXPECT_FLOAT_EQ(s.materials[2].alpha, 0.25f);
  EXPECT_TRUE(s.materials[2].alpha_blend);  // and the tracer's coverage
  EXPECT_FLOAT_EQ(s.materials[3].alpha_cutoff, 0.5f);
  EXPECT_TRUE(s.materials[3].alpha_blend);
  EXPECT_FALSE(s.materials[0].alpha_blend);
  EXPECT_FALSE(s.materials[4].masked());
  EXPECT_FLOAT_EQ(s.materials[4].alpha, 1.f);
  // Both the tracer and the preview render BLEND as coverage now: nothing to warn about.
  for (const auto& w : warnings) EXPECT_FALSE(contains(w, "BLEND")) << w;
}

TEST_F(GltfTest, BadAlphaModesAndCutoffsAreRefused) {
  const auto with = [](const std::string& material) {
    Doc d;
    d.meshes =
        R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}])";
    d.rest = R"(, "materials": [)" + material + "]";
    return d;
  };
  std::string e = refusal(with(R"({"alphaMode": "MASK", "alphaCutoff": 1.5})"));
  EXPECT_TRUE(contains(e, "material 0 \"\": alphaCutoff must be a number from 0 to 1")) << e;
  e = refusal(with(R"({"alphaMode": "MASK", "alphaCutoff": -0.1})"));
  EXPECT_TRUE(contains(e, "alphaCutoff must be a number from 0 to 1")) << e;
  e = refusal(with(R"({"alphaMode": "CUTOUT"})"));
  EXPECT_TRUE(contains(e, "alphaMode must be OPAQUE, MASK or BLEND, got \"CUTOUT\"")) << e;
  e = refusal(with(R"({"alphaMode": "MASK", "alphaCutoff": "half"})"));
  EXPECT_TRUE(contains(e, "expected a number, got a string")) << e;  // the schema check
}

// ---- punctual lights ----------------------------------------------------------------------------

// Three lights, each on a node of its own beside the mesh node: a point light at (1, 2, 3), a
// spot at (0, -1, 0) turned 90 degrees about x (its -z axis becomes +y), and a directional light
// with the default orientation (shining along -z).
Doc lights_doc(const std::string& lights) {
  Doc d;
  d.nodes = R"([{"mesh": 0},
    {"translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    {"rotation": [0.70710678, 0, 0, 0.70710678], "translation": [0, -1, 0],
     "extensions": {"KHR_lights_punctual": {"light": 1}}},
    {"extensions": {"KHR_lights_punctual": {"light": 2}}}])";
  d.roots = "[0, 1, 2, 3]";
  d.rest = R"(, "extensionsUsed": ["KHR_lights_punctual"],
    "extensions": {"KHR_lights_punctual": {"lights": )" +
           lights + "}}";
  return d;
}

const char* kThreeLights = R"([{"type": "point", "name": "bulb", "color": [1, 0.5, 0.25],
   "intensity": 20},
  {"type": "spot", "intensity": 100, "spot": {"innerConeAngle": 0.2, "outerConeAngle": 0.5}},
  {"type": "directional", "intensity": 3, "range": 5}])";

TEST_F(GltfTest, PunctualLightsKeepTheirKindIntensityAndPlacement) {
  std::vector<std::string> warnings;
  const Scene s = load(lights_doc(kThreeLights), {}, &warnings);
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_EQ(s.lights[0].name, "bulb");
  EXPECT_EQ(s.lights[0].type, PunctualType::kPoint);
  // Colour times candela, over 683 lm/W (Blender's convention, the default): W/sr.
  expect_near(s.lights[0].intensity, vec3(20.f, 10.f, 5.f) / 683.f);
  expect_near(s.lights[2].intensity, vec3(3.f) / 683.f);  // lux over 683: W/m^2
  EXPECT_EQ(s.lights[1].type, PunctualType::kSpot);
  EXPECT_FLOAT_EQ(s.lights[1].inner_cone, 0.2f);
  EXPECT_FLOAT_EQ(s.lights[1].outer_cone, 0.5f);
  EXPECT_EQ(s.lights[2].type, PunctualType::kDirectional);
  const FrameView v = s.frame_view(0);
  expect_near(v.lights[0].position, vec3(1.f, 2.f, 3.f));
  expect_near(v.lights[1].position, vec3(0.f, -1.f, 0.f));
  expect_near(v.lights[1].direction, vec3(0.f, 1.f, 0.f));  // -z rotated 90 degrees about x
  // Blender's blend 1 - inner / outer = 0.6 of the way from cos_outer to 1 (spot_cos_full).
  EXPECT_NEAR(v.lights[1].cos_inner, std::cos(0.5f) + (1 - std::cos(0.5f)) * 0.6f, 1e-6f);
  EXPECT_NEAR(v.lights[1].cos_outer, std::cos(0.5f), 1e-6f);
  expect_near(v.lights[2].direction, vec3(0.f, 0.f, -1.f));
  // A scene with lights gets no studio look.
  EXPECT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.background, vec3(0.f));
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_FALSE(contains(all, "studio look")) << all;
  EXPECT_FALSE(contains(all, "range is ignored")) << all;  // directional lights have no range
}

// What Blender 3.4.1 writes in its default (Standard) lighting mode, and what Cycles renders of
// it (measured in Blender): a sun of E W/m^2 is 683 E lux, a P W point lamp 683 P / (4 pi) cd.
// A white diffuse plane facing a 3 W/m^2 sun reads 3 / pi = 0.955, and 2 m under a 300 W point
// lamp 300 / (4 pi) / 2^2 / pi = 1.90. The loaded lights give exactly those irradiances, E and
// I / d^2 (the tracer's own closed-form tests, tracer_punctual_test, take it from there).
TEST_F(GltfTest, LightUnitsFollowBlendersConventionAndUnitlessOnRequest) {
  const double kPi = 3.14159265358979;
  const std::string blender = R"([{"type": "directional", "intensity": )" +
                              std::to_string(683.0 * 3.0) + R"(},
      {"type": "point", "intensity": )" +
                              std::to_string(683.0 * 300.0 / (4 * kPi)) + R"(},
      {"type": "point", "intensity": 1}])";
  const Scene s = load(lights_doc(blender));
  ASSERT_EQ(s.lights.size(), 3u);
  const double sun_radiance = double(s.lights[0].intensity.g) / kPi;
  EXPECT_NEAR(sun_radiance, 3.0 / kPi, 1e-5);  // 0.955, Cycles' reading
  const double point_radiance = double(s.lights[1].intensity.g) / (2.0 * 2.0) / kPi;
  EXPECT_NEAR(point_radiance, 300.0 / (4 * kPi) / 4.0 / kPi, 1e-5);  // 1.90
  EXPECT_NEAR(point_radiance, 1.90, 0.005);
  // --gltf-lights unitless: the numbers as W/sr and W/m^2.
  SceneLoadOptions unitless;
  unitless.gltf_light_units = GltfLightUnits::kUnitless;
  const Scene u = load(lights_doc(blender), unitless);
  EXPECT_NEAR(u.lights[0].intensity.g, 683.f * 3.f, 1e-2f);
  EXPECT_FLOAT_EQ(u.lights[2].intensity.g, 1.f);
  // The one conversion factor.
  EXPECT_FLOAT_EQ(gltf_light_scale(GltfLightUnits::kPhotometric), 1.f / 683.f);
  EXPECT_FLOAT_EQ(gltf_light_scale(GltfLightUnits::kUnitless), 1.f);
}

TEST_F(GltfTest, BadPunctualLightsAreRefused) {
  EXPECT_TRUE(contains(refusal(lights_doc(R"([{"type": "area"}, {"type": "point"},
      {"type": "point"}])")),
                       "light 0 \"\": unknown light type \"area\""));
  EXPECT_TRUE(contains(refusal(lights_doc(R"([{"type": "point"}, {"type": "spot", "spot":
      {"innerConeAngle": 0.6, "outerConeAngle": 0.5}}, {"type": "point"}])")),
                       "light 1 \"\": spot cone angles must satisfy"));
  EXPECT_TRUE(contains(refusal(lights_doc(R"([{"type": "point", "intensity": -1}, {"type":
      "point"}, {"type": "point"}])")),
                       "intensity must be finite and >= 0"));
  EXPECT_TRUE(contains(refusal(lights_doc(R"([{"type": "point"}])")),
                       "node 2 \"\": light 1 does not exist (the file has 1)"));
}

// A top-level "animations" member: one channel on `node`'s `path`, from one sampler.
std::string animation(int node, const char* path, int in, int out,
                      const std::string& interpolation = "LINEAR") {
  return R"(, "animations": [{"channels": [{"sampler": 0, "target": {"node": )" +
         std::to_string(node) + R"(, "path": ")" + path + R"("}}], "samplers": [{"input": )" +
         std::to_string(in) + R"(, "output": )" + std::to_string(out) + R"(, "interpolation": ")" +
         interpolation + "\"}]}]";
}

TEST_F(GltfTest, AnimatedLightsGetAKeyPerFrame) {
  Doc d = lights_doc(R"([{"type": "point"}, {"type": "point"}, {"type": "point"}])");
  const int in = d.add_floats({0.f, 1.f}, "SCALAR", 1);
  const int out = d.add_floats({0, 0, 0, 0, 4, 0}, "VEC3", 3);
  d.rest += animation(1, "translation", in, out);
  const Scene s = load(d);
  ASSERT_EQ(s.lights.size(), 3u);
  EXPECT_TRUE(s.lights[0].animated());
  EXPECT_FALSE(s.lights[1].animated());
  EXPECT_TRUE(s.animated());
  expect_near(s.frame_view(0).lights[0].position, vec3(0.f));
  expect_near(s.frame_view(12).lights[0].position, vec3(0.f, 2.f, 0.f));  // half a second
  expect_near(s.frame_view(24).lights[0].position, vec3(0.f, 4.f, 0.f));
}

TEST_F(GltfTest, OtherExtensionsUsedAreNamedInOneWarning) {
  Doc d;
  d.rest = R"(, "extensionsUsed": ["KHR_materials_clearcoat", "KHR_materials_ior", "EXT_foo",
                                   "KHR_materials_volume", "KHR_materials_sheen", "EXT_bar",
                                   "KHR_materials_specular", "KHR_texture_transform"])";
  std::vector<std::string> warnings;
  load(d, {}, &warnings);
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  // The unknown ones in one line; Blender's that are dropped each say what is lost; the mapped
  // ones (ior, specular, texture transform) in none.
  EXPECT_TRUE(contains(all, "extensions not supported and ignored: EXT_foo, EXT_bar\n")) << all;
  EXPECT_TRUE(contains(all, "KHR_materials_clearcoat: the clear coat layer is not rendered"));
  EXPECT_TRUE(contains(all, "KHR_materials_sheen: the sheen layer is not rendered"));
  EXPECT_TRUE(contains(all, "KHR_materials_volume: its absorption"));
  EXPECT_FALSE(contains(all, "KHR_materials_ior")) << all;
  EXPECT_FALSE(contains(all, "KHR_materials_specular")) << all;
  EXPECT_FALSE(contains(all, "KHR_texture_transform")) << all;
  size_t about_extensions = 0;
  for (const auto& w : warnings) about_extensions += contains(w, "KHR_") || contains(w, "EXT_");
  EXPECT_EQ(about_extensions, 4u) << all;
}

// ---- animation ----------------------------------------------------------------------------------

// A node translated along x by a sampler with keys at 0 s and 1 s.
Doc translated(const std::string& interpolation, const std::vector<float>& values) {
  Doc d;
  const int in = d.add_floats({0, 1}, "SCALAR", 1);
  const int out = d.add_floats(values, "VEC3", 3);
  d.rest = animation(0, "translation", in, out, interpolation);
  return d;
}

TEST_F(GltfTest, LinearAnimationIsSampledAtEveryFrame) {
  const Scene s = load(translated("LINEAR", {0, 0, 0, 2, 0, 0}));
  EXPECT_EQ(s.frame_count, 25);  // 1 s at 24 fps, both ends
  ASSERT_TRUE(s.objects[0].animated());
  EXPECT_EQ(s.objects[0].track.keys.size(), 25u);
  EXPECT_NEAR(s.objects[0].track.at(12).translate.x, 1.f, 1e-6f);
  EXPECT_NEAR(s.objects[0].track.at(6).translate.x, 0.5f, 1e-6f);
  EXPECT_NEAR(s.objects[0].track.at(24).translate.x, 2.f, 1e-6f);
}

TEST_F(GltfTest, FrameRateOptionSetsTheSampling) {
  SceneLoadOptions o;
  o.gltf_fps = 10.f;
  const Scene s = load(translated("LINEAR", {0, 0, 0, 2, 0, 0}), o);
  EXPECT_EQ(s.frame_count, 11);
  EXPECT_EQ(s.fps, 10.f);
  EXPECT_NEAR(s.objects[0].track.at(5).translate.x, 1.f, 1e-6f);
}

TEST_F(GltfTest, StepAnimationHoldsUntilTheNextKey) {
  const Scene s = load(translated("STEP", {0, 0, 0, 2, 0, 0}));
  EXPECT_EQ(s.objects[0].track.at(12).translate.x, 0.f);
  EXPECT_EQ(s.objects[0].track.at(23).translate.x, 0.f);
  EXPECT_EQ(s.objects[0].track.at(24).translate.x, 2.f);
}

TEST_F(GltfTest, CubicSplineAnimationFollowsTheHermiteCurve) {
  // (in-tangent, value, out-tangent) per key: value 0 leaving with slope 3, value 2 arriving
  // with slope 0. At s = 0.5, td = 1: 0.5 * 0 + 0.125 * 3 + 0.5 * 2 - 0.125 * 0 = 1.375; at
  // s = 0.25: (1/64 - 2/16 + 1/4) * 3 + (-2/64 + 3/16) * 2 = 0.421875 + 0.3125 = 0.734375.
  const Scene s = load(translated("CUBICSPLINE", {0, 0, 0, 0, 0, 0, 3, 0, 0,  //
                                                  0, 0, 0, 2, 0, 0, 0, 0, 0}));
  EXPECT_NEAR(s.objects[0].track.at(12).translate.x, 1.375f, 1e-5f);
  EXPECT_NEAR(s.objects[0].track.at(6).translate.x, 0.734375f, 1e-5f);
  EXPECT_NEAR(s.objects[0].track.at(24).translate.x, 2.f, 1e-6f);
}

TEST_F(GltfTest, ZeroScaleInAnAnimationStaysInvertible) {
  Doc d;
  const int in = d.add_floats({0, 1}, "SCALAR", 1);
  const int out = d.add_floats({0, 0, 0, 1, 1, 1}, "VEC3", 3);
  d.rest = animation(0, "scale", in, out);
  const Scene s = load(d);
  const vec3 scale = s.objects[0].track.at(0).scale;
  EXPECT_EQ(scale, vec3(1e-6f));
  EXPECT_NE(glm::determinant(s.objects[0].track.at(0).matrix()), 0.f);
  expect_near(s.objects[0].track.at(24).scale, vec3(1.f));
}

TEST_F(GltfTest, RotationIsSlerpedAndChildrenFollowTheirAnimatedParent) {
  Doc d;
  const int in = d.add_floats({0, 1}, "SCALAR", 1);
  // Identity to 90 degrees about y, (x, y, z, w).
  const int out = d.add_floats({0, 0, 0, 1, 0, 0.70710678f, 0, 0.70710678f}, "VEC4", 4);
  d.nodes = R"([{"children": [1]}, {"mesh": 0, "translation": [1, 0, 0]}])";
  d.rest = animation(0, "rotation", in, out);
  const Scene s = load(d);
  ASSERT_TRUE(s.objects[0].animated());
  // At 0.5 s the parent has turned 45 degrees: the child's origin (1, 0, 0) is at
  // (cos 45, 0, -sin 45).
  const mat4 w = s.objects[0].track.at(12).matrix();
  expect_near(vec3(w * vec4(0, 0, 0, 1)), {0.70710678f, 0, -0.70710678f});
}

TEST_F(GltfTest, LongAnimationsOfManyNodesAreRefusedBeforeSampling) {
  // Keys at 0 and 40000 s: 960001 frames at 24 fps, for 10 animated nodes, is more than 2^23.
  Doc e;
  const int in = e.add_floats({0, 40000}, "SCALAR", 1);
  const int out = e.add_floats({0, 0, 0, 2, 0, 0}, "VEC3", 3);
  e.nodes = R"([{"children": [1, 2, 3, 4, 5, 6, 7, 8, 9]}, {"mesh": 0}, {"mesh": 0}, {"mesh": 0},
                {"mesh": 0}, {"mesh": 0}, {"mesh": 0}, {"mesh": 0}, {"mesh": 0}, {"mesh": 0}])";
  e.rest = animation(0, "translation", in, out);
  EXPECT_TRUE(contains(refusal(e), "960001 frames x 10 animated nodes is more than 8388608"));
}

// ---- cameras ------------------------------------------------------------------------------------

Doc with_cameras() {
  Doc d;
  d.nodes = R"([{"mesh": 0}, {"name": "wide node", "camera": 0, "translation": [0, 0, 5]},
                {"camera": 1, "translation": [0, 5, 0]},
                {"camera": 2, "translation": [5, 0, 0], "rotation": [0, 0.70710678, 0, 0.70710678]}])";
  d.roots = "[0, 1, 2, 3]";
  d.rest =
      R"(, "cameras": [{"name": "wide", "type": "perspective", "perspective": {"yfov": 1.0, "znear": 0.1, "aspectRatio": 2}},
                {"name": "top", "type": "orthographic", "orthographic": {"xmag": 1, "ymag": 1, "znear": 0.1, "zfar": 10}},
                {"name": "side", "type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}])";
  return d;
}

TEST_F(GltfTest, FirstCameraIsTheDefaultWithItsAspectRatio) {
  with_cameras().write(dir_, "t");
  const Scene s = load_scene((dir_ / "t.gltf").string());
  const Camera c = s.camera.at(0);
  expect_near(c.eye, {0, 0, 5});
  expect_near(glm::normalize(c.look_at - c.eye), {0, 0, -1});
  EXPECT_NEAR(c.fov_deg, 57.29578f, 1e-3f);
  EXPECT_FLOAT_EQ(c.znear, 0.1f);  // the near plane is kept (zfar is not used)
  EXPECT_EQ(s.settings.width, 1024);
  EXPECT_EQ(s.settings.height, 512);

  SceneLoadOptions o;
  o.camera.name = "side";  // turned 90 degrees about y: looks along -x
  const Scene side = load_scene((dir_ / "t.gltf").string(), o);
  expect_near(side.camera.at(0).eye, {5, 0, 0});
  expect_near(glm::normalize(side.camera.at(0).look_at - side.camera.at(0).eye), {-1, 0, 0});
  o.camera.name = "wide node";  // by its node's name
  EXPECT_NEAR(load_scene((dir_ / "t.gltf").string(), o).camera.at(0).eye.z, 5.f, 1e-6f);

  o.camera.name = "top";
  EXPECT_TRUE(
      contains(refusal(with_cameras(), o), "\"top\" is orthographic, which is not supported"));
  o.camera.name = "nope";
  EXPECT_TRUE(contains(refusal(with_cameras(), o), "\"wide\", \"top\", \"side\""));
}

TEST_F(GltfTest, AnimatedCameraGetsAKeyPerFrame) {
  Doc d;
  const int in = d.add_floats({0, 1}, "SCALAR", 1);
  const int out = d.add_floats({0, 0, 5, 0, 0, 9}, "VEC3", 3);
  d.nodes = R"([{"mesh": 0}, {"camera": 0}])";
  d.roots = "[0, 1]";
  d.rest = R"(, "cameras": [{"type": "perspective", "perspective": {"yfov": 0.8, "znear": 0.1}}])" +
           animation(1, "translation", in, out);
  const Scene s = load(d);
  ASSERT_EQ(s.camera.keys.size(), 25u);
  EXPECT_TRUE(s.animated());
  EXPECT_FALSE(s.objects[0].animated());
  expect_near(s.camera.at(0).eye, {0, 0, 5});
  expect_near(s.camera.at(12).eye, {0, 0, 7});
  expect_near(s.camera.at(24).eye, {0, 0, 9});
}

TEST_F(GltfTest, CameraOptionIsRefusedForSceneFilesWithOneCamera) {
  std::ofstream(dir_ / "s.json") << R"({"camera": {"eye": [0, 0, 3], "look_at": [0, 0, 0]},
    "materials": {"m": {"type": "plastic"}},
    "objects": [{"shape": "box", "size": [1, 1, 1], "material": "m"}]})";
  SceneLoadOptions o;
  o.camera.name = "x";
  EXPECT_THROW(load_scene((dir_ / "s.json").string(), o), SceneError);
}

TEST_F(GltfTest, JsonSceneIncludesAGltfFileWithATransform) {
  Doc d;
  d.nodes = R"([{"name": "tri", "mesh": 0, "translation": [1, 0, 0]}])";
  d.write(dir_, "t");
  std::ofstream(dir_ / "s.json") << R"({"camera": {"eye": [0, 0, 9], "look_at": [0, 0, 0]},
    "materials": {"lamp": {"type": "light", "emission": [1, 1, 1]}},
    "objects": [{"name": "model", "shape": "gltf", "file": "t.gltf",
                 "transform": {"translate": [0, 0, 5], "scale": 2}}]})";
  const Scene s = load_scene((dir_ / "s.json").string());
  ASSERT_EQ(s.objects.size(), 1u);
  EXPECT_EQ(s.objects[0].name, "model/tri");
  // The node's translation is baked into the vertices, the include's transform on top.
  const mat4 w = s.objects[0].track.at(0).matrix();
  const Mesh& m = s.objects[0].mesh;
  expect_near(vec3(w * vec4(m.positions[m.triangles[0].y], 1)), {4, 0, 5});
}

TEST_F(GltfTest, JsonIncludeComposesItsTransformWithTheFilesAnimation) {
  translated("LINEAR", {0, 0, 0, 2, 0, 0}).write(dir_, "t");
  // At 12 fps the file's 1 s animation is sampled at frames 0..12; the include turns it by 90
  // degrees about y and lifts it by 5: x = 1 at frame 6 becomes (0, 5, -1).
  std::ofstream(dir_ / "s.json") << R"({"animation": {"frames": 13, "fps": 12},
    "camera": {"eye": [0, 0, 9], "look_at": [0, 0, 0]},
    "materials": {"lamp": {"type": "light", "emission": [1, 1, 1]}},
    "objects": [{"name": "m", "shape": "gltf", "file": "t.gltf", "material": "lamp",
                 "transform": {"translate": [0, 5, 0], "rotate": [0, 1, 0, 90]}}]})";
  const Scene s = load_scene((dir_ / "s.json").string());
  ASSERT_EQ(s.objects.size(), 1u);
  ASSERT_TRUE(s.objects[0].animated());
  expect_near(vec3(s.objects[0].track.at(6).matrix() * vec4(0, 0, 0, 1)), {0, 5, -1});
  expect_near(vec3(s.objects[0].track.at(12).matrix() * vec4(0, 0, 0, 1)), {0, 5, -2});
  EXPECT_EQ(s.objects[0].mesh.material, std::vector<uint32_t>{0});  // the override
}

// Two includes of one file with a textured material and a point light: each brings its own
// copy of the texture (indices offset past the first's) and its light, placed by the include's
// transform and named after it.
TEST_F(GltfTest, JsonIncludesBringTheirTexturesAndLights) {
  Doc d = lights_doc(R"([{"type": "point", "name": "bulb"}, {"type": "point"}, {"type": "point"}])");
  d.add_floats({0, 0, 1, 0, 0, 1}, "VEC2", 2);  // accessor 2: uvs
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 2},
      "indices": 1, "material": 0}]}])";
  d.rest += R"(, "textures": [{"source": 0}], "images": [{"uri": "any.png"}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}])";
  d.write(dir_, "t");
  std::ofstream(dir_ / "any.png") << "x";
  std::ofstream(dir_ / "s.json") << R"({"camera": {"eye": [0, 0, 9], "look_at": [0, 0, 0]},
    "materials": {},
    "objects": [{"name": "a", "shape": "gltf", "file": "t.gltf"},
                {"name": "b", "shape": "gltf", "file": "t.gltf",
                 "transform": {"translate": [10, 0, 0]}}]})";
  SceneLoadOptions o;
  o.decode_image = [](const unsigned char*, size_t, DecodedImage* out, std::string*) {
    out->width = out->height = 1;
    out->rgba = {255, 128, 0, 255};
    return true;
  };
  const Scene s = load_scene((dir_ / "s.json").string(), o);
  ASSERT_EQ(s.textures.size(), 2u);
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.materials[s.objects[0].mesh.material[0]].colour_texture, 0);
  EXPECT_EQ(s.materials[s.objects[1].mesh.material[0]].colour_texture, 1);
  EXPECT_TRUE(s.objects[1].mesh.has_uvs());
  ASSERT_EQ(s.lights.size(), 6u);
  EXPECT_EQ(s.lights[0].name, "a/bulb");
  EXPECT_EQ(s.lights[3].name, "b/bulb");
  const FrameView v = s.frame_view(0);
  expect_near(v.lights[0].position, {1, 2, 3});
  expect_near(v.lights[3].position, {11, 2, 3});
  expect_near(v.lights[4].direction, {0, 1, 0});  // the spot node's rotation survives
}

// ---- refusals -----------------------------------------------------------------------------------

TEST_F(GltfTest, IndexOutOfRangeIsRefused) {
  Doc d;
  d.add_raw(std::vector<uint16_t>{0, 1, 3}, 5123, "SCALAR", 3);
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "indices": 2}]}])";
  EXPECT_TRUE(contains(refusal(d), "index 3 at position 2 is out of range (3 vertices)"));
}

TEST_F(GltfTest, AccessorPastItsBufferViewIsRefused) {
  Doc d;
  d.accessors[0] = R"({"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3"})";
  EXPECT_TRUE(contains(refusal(d), "reach past the end of buffer view 0"));
  d.accessors[0] =
      R"({"bufferView": 0, "byteOffset": 4, "componentType": 5126, "count": 3, "type": "VEC3"})";
  EXPECT_TRUE(contains(refusal(d), "reach past the end"));
}

TEST_F(GltfTest, GiganticCountsAreRefusedBeforeAllocating) {
  Doc d;
  d.accessors[0] =
      R"({"bufferView": 0, "componentType": 5126, "count": 4000000000000, "type": "VEC3"})";
  EXPECT_TRUE(contains(refusal(d), "is more than the limit"));
  Doc e;
  SceneLoadOptions o;
  o.max_triangles = 0;
  EXPECT_TRUE(contains(refusal(e, o), "limit"));
}

TEST_F(GltfTest, BufferViewPastItsBufferIsRefused) {
  Doc d;
  d.views[0] = R"({"buffer": 0, "byteOffset": 0, "byteLength": 4000})";
  EXPECT_TRUE(contains(refusal(d), "reaches past the end of its buffer"));
}

TEST_F(GltfTest, MissingBinIsRefused) {
  Doc d;
  const fs::path p = d.write(dir_, "t");
  fs::remove(dir_ / "t.bin");
  try {
    load_scene(p.string());
    ADD_FAILURE() << "loaded without its .bin";
  } catch (const SceneError& e) {
    EXPECT_TRUE(contains(e.what(), "t.bin")) << e.what();
  }
}

TEST_F(GltfTest, BuffersThatAreNotRegularFilesAreRefused) {
  // Without the loader's own file callbacks, /dev/zero would be read until memory ran out.
  for (const std::string& uri : std::vector<std::string>{"/dev/zero", dir_.string()}) {
    Doc d;
    std::string j = d.json(uri);
    std::ofstream(dir_ / "z.gltf") << j;
    EXPECT_THROW(load_scene((dir_ / "z.gltf").string()), SceneError) << uri;
  }
}

TEST_F(GltfTest, CyclesAndSharedChildrenAreRefused) {
  Doc d;
  d.nodes = R"([{"mesh": 0, "children": [1]}, {"children": [0]}])";
  EXPECT_TRUE(contains(refusal(d), "reached twice"));
  d.nodes = R"([{"children": [1, 1]}, {"mesh": 0}])";
  EXPECT_TRUE(contains(refusal(d), "reached twice"));
  d.nodes = R"([{"children": [7]}])";
  EXPECT_TRUE(contains(refusal(d), "refers to node 7, which does not exist"));
}

TEST_F(GltfTest, DeepHierarchiesDoNotExhaustTheStack) {
  Doc d;
  std::string nodes = "[";
  constexpr int kDepth = 20000;
  for (int i = 0; i < kDepth; ++i)
    nodes += (i ? ", " : "") + (i + 1 < kDepth ? R"({"children": [)" + std::to_string(i + 1) + "]}"
                                               : std::string(R"({"mesh": 0})"));
  d.nodes = nodes + "]";
  EXPECT_EQ(file_triangles(load(d)), 1u);
}

TEST_F(GltfTest, WrongAccessorTypesAreRefused) {
  Doc d;
  d.accessors[0] = R"({"bufferView": 0, "componentType": 5126, "count": 2, "type": "VEC4"})";
  EXPECT_TRUE(contains(refusal(d), "expected VEC3, got VEC4"));
  d = Doc();
  d.accessors[0] = R"({"bufferView": 0, "componentType": 5123, "count": 3, "type": "VEC3"})";
  EXPECT_TRUE(contains(refusal(d), "expected FLOAT components"));
  d = Doc();
  d.accessors[1] = R"({"bufferView": 1, "componentType": 5126, "count": 1, "type": "SCALAR"})";
  EXPECT_TRUE(
      contains(refusal(d), "indices must be UNSIGNED_BYTE, UNSIGNED_SHORT or UNSIGNED_INT"));
}

TEST_F(GltfTest, PropertiesOfTheWrongJsonTypeAreRefusedWithTheirPosition) {
  Doc d;
  d.nodes = R"([{"mesh": 0, "name": 42}])";
  const std::string e = refusal(d);
  EXPECT_TRUE(contains(e, "t.gltf:1:")) << e;
  EXPECT_TRUE(contains(e, "expected a string, got a number")) << e;
  d.nodes = R"([{"mesh": -1}])";
  EXPECT_TRUE(contains(refusal(d), "\"mesh\" must not be negative"));
}

TEST_F(GltfTest, NonFiniteValuesAreRefused) {
  Doc d;
  d.add_floats({0, 0, 0, INFINITY, 0, 0, 0, 1, 0}, "VEC3", 3);
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 2}}]}])";
  EXPECT_TRUE(contains(refusal(d), "element 1 is not a finite number"));
  d = Doc();
  d.nodes = R"([{"mesh": 0, "translation": [1e39, 0, 0]}])";  // finite double, not a float
  EXPECT_TRUE(contains(refusal(d), "translation must be finite"));
  d = translated("LINEAR", {0, 0, 0, NAN, 0, 0});
  EXPECT_TRUE(contains(refusal(d), "not a finite number"));
}

TEST_F(GltfTest, BadAnimationsAreRefused) {
  Doc d = translated("LINEAR", {0, 0, 0});  // one value for two keys
  EXPECT_TRUE(contains(refusal(d), "1 output values for 2 keys"));
  d = translated("CUBICSPLINE", {0, 0, 0, 2, 0, 0});
  EXPECT_TRUE(contains(refusal(d), "CUBICSPLINE needs 3 per key"));
  d = translated("SMOOTH", {0, 0, 0, 2, 0, 0});
  EXPECT_TRUE(contains(refusal(d), "unknown interpolation \"SMOOTH\""));
  d = Doc();
  const int in = d.add_floats({1, 0}, "SCALAR", 1);
  const int out = d.add_floats({0, 0, 0, 1, 0, 0}, "VEC3", 3);
  d.rest = animation(0, "scale", in, out);
  EXPECT_TRUE(contains(refusal(d), "must increase strictly"));
  d.rest = animation(9, "scale", in, out);
  EXPECT_TRUE(contains(refusal(d), "target node 9 does not exist"));
}

TEST_F(GltfTest, UnsupportedRequiredExtensionsAndNothingToRenderAreRefused) {
  Doc d;
  d.rest =
      R"(, "extensionsUsed": ["KHR_draco_mesh_compression"], "extensionsRequired": ["KHR_draco_mesh_compression"])";
  EXPECT_TRUE(contains(refusal(d), "requires the extension KHR_draco_mesh_compression"));
  d = Doc();
  d.meshes = R"([{"primitives": [{"attributes": {"POSITION": 0}, "mode": 0}]}])";
  EXPECT_TRUE(contains(refusal(d), "no triangles to render"));
}

TEST_F(GltfTest, NotAGlbIsRefused) {
  std::ofstream(dir_ / "x.glb") << "glTF but not really a binary file";
  EXPECT_THROW(load_scene((dir_ / "x.glb").string()), SceneError);
  std::ofstream(dir_ / "y.glb") << "";
  EXPECT_THROW(load_scene((dir_ / "y.glb").string()), SceneError);
}

// ---- the Khronos samples and malformed files of assimp-testmodels
// --------------------------------

TEST(GltfSamples, BoxTexturedIsTheSameBoxInEveryForm) {
  NEED_SAMPLES();
  std::vector<Scene> scenes;
  for (const char* f : test::kBoxTexturedForms)
    scenes.push_back(load_scene((kSamples / f).string()));
  for (const Scene& s : scenes) {
    EXPECT_EQ(file_triangles(s), 12u);
    ASSERT_EQ(file_objects(s), 1u);
    EXPECT_EQ(s.objects[0].mesh.positions, scenes[0].objects[0].mesh.positions);
    EXPECT_EQ(s.objects[0].mesh.normals, scenes[0].objects[0].mesh.normals);
    EXPECT_EQ(s.objects[0].mesh.triangles, scenes[0].objects[0].mesh.triangles);
  }
}

TEST(GltfSamples, SamplesLoadWithTheirTriangleCounts) {
  NEED_SAMPLES();
  // Counts from the files' index accessors (count / 3 over the scene's mesh nodes).
  EXPECT_EQ(file_triangles(load_scene((kSamples / "cameras/Cameras.gltf").string())), 2u);
  EXPECT_EQ(file_triangles(load_scene((kSamples / "simple_skin/simple_skin.gltf").string())), 8u);
  EXPECT_EQ(file_triangles(load_scene(
                (kSamples / "glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf")
                    .string())),
            12u);
  // 2CylinderEngine: 121496 triangles in its index accessors (counted with a Python script
  // from the GLB's JSON chunk), of which the loader drops the degenerate ones with a warning.
  std::vector<std::string> warnings;
  const Scene engine = load_scene(
      (kSamples / "2CylinderEngine-glTF-Binary/2CylinderEngine.glb").string(), {}, &warnings);
  size_t dropped = 0;
  std::set<std::string> meshes;
  for (const std::string& w : warnings)
    if (const size_t at = w.find(": dropped "); at != std::string::npos) {
      dropped += std::stoul(w.substr(at + 10));
      // Once per mesh, not once per instance (it used to say it 40 times).
      const size_t m = w.find(": mesh ");
      ASSERT_NE(m, std::string::npos) << w;
      EXPECT_TRUE(meshes.insert(w.substr(m, at - m)).second) << w;
    }
  EXPECT_EQ(file_triangles(engine) + dropped, 121496u);
  EXPECT_GT(meshes.size(), 0u);
  EXPECT_EQ(file_triangles(engine), 110336u);
}

TEST(GltfSamples, CamerasSampleUsesItsPerspectiveCameraAndRefusesTheOrthographicOne) {
  NEED_SAMPLES();
  const std::string path = (kSamples / "cameras/Cameras.gltf").string();
  const Scene s = load_scene(path);
  expect_near(s.camera.at(0).eye, {0.5f, 0.5f, 3.f});
  EXPECT_NEAR(s.camera.at(0).fov_deg, 0.7f * 180.f / kPi, 1e-4f);
  SceneLoadOptions o;
  o.camera.name = "camera1";
  EXPECT_THROW(load_scene(path, o), SceneError);
}

TEST(GltfSamples, SkinsAndMorphTargetsLoadAtRestWithAWarning) {
  NEED_SAMPLES();
  std::vector<std::string> warnings;
  load_scene((kSamples / "simple_skin/simple_skin.gltf").string(), {}, &warnings);
  load_scene(
      (kSamples / "glTF-Sample-Models/AnimatedMorphCube-glTF/AnimatedMorphCube.gltf").string(), {},
      &warnings);
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_TRUE(contains(all, "skins are not supported")) << all;
  EXPECT_TRUE(contains(all, "morph targets are not supported")) << all;
}

// A Draco-compressed file is refused for what it is, before the parser trips over its
// compressed accessors (tinygltf alone said "accessor[0] invalid bufferView").
TEST(GltfSamples, DracoCompressionIsRefusedByName) {
  NEED_SAMPLES();
  const std::string path = (kSamples / "draco/2CylinderEngine.gltf").string();
  try {
    load_scene(path);
    ADD_FAILURE() << "loaded " << path;
  } catch (const SceneError& e) {
    EXPECT_TRUE(contains(e.what(), "requires the extension KHR_draco_mesh_compression"))
        << e.what();
    EXPECT_TRUE(contains(e.what(), "without mesh compression")) << e.what();
  }
}

class GltfMalformed : public ::testing::TestWithParam<const char*> {};

TEST_P(GltfMalformed, IsRefusedNamingTheFile) {
  NEED_SAMPLES();
  const std::string path = (kSamples / GetParam()).string();
  ASSERT_TRUE(fs::exists(path)) << path;
  try {
    load_scene(path);
    ADD_FAILURE() << "loaded " << path;
  } catch (const SceneError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":", 0), 0u) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(AssimpTestModels, GltfMalformed, ::testing::ValuesIn(test::kMalformedGltf),
                         [](const auto& info) {
                           std::string n = info.param;
                           n = n.substr(n.find('/') + 1);
                           n = n.substr(0, n.find('.'));
                           for (char& c : n)
                             if (!isalnum(static_cast<unsigned char>(c))) c = '_';
                           return n + "_" + std::to_string(info.index);
                         });

}  // namespace
}  // namespace sel
