// glTF textures through the real image decoder (OpenImageIO): the Khronos BoxTextured sample in
// its three forms, and small hand-made files for samplers, uv sets and broken images. The texels
// are checked against OpenImageIO's own read_rgb of the same PNG, a separate decoding path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "core/image_io.h"
#include "core/scene_load.h"
#include "gltf_samples.h"

namespace sel {
namespace {

namespace fs = std::filesystem;

SceneLoadOptions with_decoder() {
  SceneLoadOptions o;
  o.decode_image = decode_image;
  return o;
}

bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

TEST(GltfTextures, BoxTexturedHasTheSameTextureInEveryForm) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  const ImageRGB png =
      read_rgb((test::kGltfSamples / "BoxTextured-glTF/CesiumLogoFlat.png").string());
  std::vector<uint8_t> first;
  for (const char* form : test::kBoxTexturedForms) {
    const Scene s = load_scene((test::kGltfSamples / form).string(), with_decoder());
    ASSERT_EQ(s.textures.size(), 1u) << form;
    const Texture& t = s.textures[0];
    ASSERT_EQ(t.width, png.width) << form;
    ASSERT_EQ(t.height, png.height) << form;
    if (first.empty()) first = t.rgba;
    EXPECT_EQ(t.rgba, first) << form;
    double worst = 0;
    for (int y = 0; y < t.height; ++y)
      for (int x = 0; x < t.width; ++x)
        worst = std::max(worst, double(glm::length(t.texel(x, y) - png.at(x, y))));
    EXPECT_LT(worst, 1e-5) << form;
    ASSERT_FALSE(s.objects.empty());  // the box first, then the studio look's panels
    const Mesh& m = s.objects[0].mesh;
    ASSERT_TRUE(m.has_uvs()) << form;
    EXPECT_EQ(m.uvs.size(), m.positions.size());
    EXPECT_EQ(s.materials[m.material[0]].colour_texture, 0);
  }
}

// The centre of an object's vertices (the sample's markers are small quads).
vec3 centre_of(const Scene& s, const std::string& name) {
  for (const Object& o : s.objects)
    if (o.name == name) {
      vec3 sum(0.f);
      for (const vec3& p : o.mesh.positions) sum += p;
      return sum / float(o.mesh.positions.size());
    }
  ADD_FAILURE() << "no object " << name;
  return vec3(0.f);
}

// The point of object `name` whose (transformed) uv is `uv`, found in uv space per triangle.
std::optional<vec3> point_at_uv(const Scene& s, const std::string& name, vec2 uv) {
  for (const Object& o : s.objects) {
    if (o.name != name) continue;
    const Mesh& m = o.mesh;
    for (const glm::uvec3& t : m.triangles) {
      const vec2 a = m.uvs[t.x], b = m.uvs[t.y], c = m.uvs[t.z];
      const float det = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
      const float u = ((uv.x - a.x) * (c.y - a.y) - (c.x - a.x) * (uv.y - a.y)) / det;
      const float v = ((b.x - a.x) * (uv.y - a.y) - (uv.x - a.x) * (b.y - a.y)) / det;
      if (u < -1e-4f || v < -1e-4f || u + v > 1.0001f) continue;
      return (1.f - u - v) * m.positions[t.x] + u * m.positions[t.y] + v * m.positions[t.z];
    }
  }
  return std::nullopt;
}

// KHR_texture_transform against the intent of Khronos' TextureTransformTest: on each of its
// rotated and scaled quads, the arrow's tip (the dark texel of Arrow.png farthest along the
// arrow, found from the image) must land on the quad next to the marker the file places as
// "Correct", not by the "Error" (rotated the wrong way) or "Not Supported" (not applied) ones.
TEST(GltfTextures, TextureTransformPutsTheArrowsAtTheCorrectMarkers) {
  SELECTIVE_NEED_GLTF_SAMPLES();
  const fs::path dir = test::kGltfSamples / "textureTransform";
  std::vector<std::string> warnings;
  const Scene s = load_scene((dir / "TextureTransformTest.gltf").string(), with_decoder(), &warnings);
  for (const std::string& w : warnings)
    EXPECT_EQ(w.find("KHR_texture_transform"), std::string::npos) << w;  // not ignored any more
  const ImageRGB arrow = read_rgb((dir / "Arrow.png").string());
  // The arrow in the image points to the lower right: its tip is the dark texel with the
  // largest x + y.
  vec2 tip(0.f);
  float best = -1.f;
  for (int y = 0; y < arrow.height; ++y)
    for (int x = 0; x < arrow.width; ++x)
      if (luminance(arrow.at(x, y)) < 0.05f && float(x + y) > best) {
        best = float(x + y);
        tip = vec2((float(x) + 0.5f) / float(arrow.width), (float(y) + 0.5f) / float(arrow.height));
      }
  ASSERT_GT(best, 0.f);
  for (const char* quad : {"Rotation", "Scale", "All"}) {
    const std::optional<vec3> p = point_at_uv(s, quad, tip);
    ASSERT_TRUE(p) << quad << ": the tip is not on the quad";
    const float correct = glm::length(*p - centre_of(s, std::string(quad) + " - Correct"));
    std::printf("%s: tip %.3f from Correct", quad, double(correct));
    // The marker sits a little beyond the tip, where the arrow points (measured 0.08 to 0.13 of
    // the unit quads); the spec listing's transposed rotation puts "All"'s tip 0.5 away.
    EXPECT_LT(correct, 0.2f) << quad;
    for (const char* other : {" - Error", " - Not Supported"}) {
      bool has = false;
      for (const Object& o : s.objects) has |= o.name == std::string(quad) + other;
      if (has) {
        const float d = glm::length(*p - centre_of(s, std::string(quad) + other));
        std::printf(", %.3f from%s", double(d), other);
        EXPECT_LT(correct, d) << quad << other;
      }
    }
    std::printf("\n");
  }
}

// A unit quad in the z = 0 plane with uvs (0,0) (1,0) (1,1) (0,1), written as .gltf + .bin.
class HandMade : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("selective-gltf-tex-" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "-" +
            std::to_string(getpid()));
    fs::create_directories(dir_);
    const float pos[] = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};
    const float uv[] = {0, 0, 1, 0, 1, 1, 0, 1};
    const uint16_t idx[] = {0, 1, 2, 0, 2, 3};
    std::ofstream bin(dir_ / "q.bin", std::ios::binary);
    bin.write(reinterpret_cast<const char*>(pos), sizeof pos);
    bin.write(reinterpret_cast<const char*>(uv), sizeof uv);
    bin.write(reinterpret_cast<const char*>(idx), sizeof idx);
    ImageRGB img(2, 1);
    img.at(0, 0) = vec3(1.f, 0.f, 0.f);
    img.at(1, 0) = vec3(0.f, 0.f, 1.f);
    write_png((dir_ / "red-blue.png").string(), img);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  // `material` is the one material's JSON; `rest` more top-level members; `uvs` whether the
  // primitive has TEXCOORD_0.
  fs::path write(const std::string& material, const std::string& rest, bool uvs = true) {
    const std::string attributes =
        uvs ? R"({"POSITION": 0, "TEXCOORD_0": 1})" : R"({"POSITION": 0})";
    const std::string j = R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}],
      "nodes": [{"mesh": 0}],
      "meshes": [{"primitives": [{"attributes": )" +
                          attributes +
                          R"(, "indices": 2, "material": 0}]}],
      "materials": [)" + material +
                          R"(],
      "buffers": [{"uri": "q.bin", "byteLength": 92}],
      "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48},
                      {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                      {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
      "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                     "min": [0, 0, 0], "max": [1, 1, 0]},
                    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}])" +
                          rest + "}";
    const fs::path p = dir_ / "q.gltf";
    std::ofstream(p) << j;
    return p;
  }

  std::string refusal(const fs::path& p) {
    try {
      load_scene(p.string(), with_decoder());
    } catch (const SceneError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(p.string(), 0), 0u) << e.what();
      return e.what();
    }
    ADD_FAILURE() << "loaded " << p;
    return {};
  }

  fs::path dir_;
};

const char* kTextured = R"({"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}})";

TEST_F(HandMade, SamplerWrapModesFilterAndUvsAreRead) {
  const fs::path p = write(kTextured, R"(, "textures": [{"source": 0, "sampler": 0}],
      "images": [{"uri": "red-blue.png"}],
      "samplers": [{"wrapS": 33071, "wrapT": 33648, "magFilter": 9728}])");
  const Scene s = load_scene(p.string(), with_decoder());
  ASSERT_EQ(s.textures.size(), 1u);
  const Texture& t = s.textures[0];
  EXPECT_EQ(t.wrap_u, TextureWrap::kClamp);
  EXPECT_EQ(t.wrap_v, TextureWrap::kMirror);
  EXPECT_TRUE(t.nearest);
  EXPECT_EQ(t.width, 2);
  EXPECT_EQ(t.height, 1);
  EXPECT_NEAR(glm::length(t.texel(0, 0) - vec3(1.f, 0.f, 0.f)), 0.f, 1e-6f);
  EXPECT_NEAR(glm::length(t.texel(1, 0) - vec3(0.f, 0.f, 1.f)), 0.f, 1e-6f);
  const Mesh& m = s.objects[0].mesh;
  ASSERT_EQ(m.uvs.size(), 4u);
  EXPECT_EQ(m.uvs[2], vec2(1.f, 1.f));
  EXPECT_EQ(s.materials[0].colour_texture, 0);
  EXPECT_EQ(s.materials[0].emission_texture, -1);
}

TEST_F(HandMade, DefaultSamplerRepeatsAndBlends) {
  const fs::path p = write(kTextured, R"(, "textures": [{"source": 0}],
      "images": [{"uri": "red-blue.png"}])");
  const Scene s = load_scene(p.string(), with_decoder());
  const Texture& t = s.textures.at(0);
  EXPECT_EQ(t.wrap_u, TextureWrap::kRepeat);
  EXPECT_EQ(t.wrap_v, TextureWrap::kRepeat);
  EXPECT_FALSE(t.nearest);
}

TEST_F(HandMade, EmissiveTexturesNeedAnEmissiveFactor) {
  const fs::path lit =
      write(R"({"emissiveFactor": [1, 1, 1], "emissiveTexture": {"index": 0}})",
            R"(, "textures": [{"source": 0}], "images": [{"uri": "red-blue.png"}])");
  const Scene s = load_scene(lit.string(), with_decoder());
  EXPECT_EQ(s.materials[0].emission_texture, 0);
  EXPECT_TRUE(s.objects[0].mesh.has_uvs());
  // Emission is factor times texture: a black factor leaves nothing to texture.
  const fs::path dark =
      write(R"({"emissiveTexture": {"index": 0}})",
            R"(, "textures": [{"source": 0}], "images": [{"uri": "red-blue.png"}])");
  const Scene d = load_scene(dark.string(), with_decoder());
  EXPECT_EQ(d.materials[0].emission_texture, -1);
}

TEST_F(HandMade, AMissingOrBrokenImageIsRefusedByName) {
  const std::string missing = refusal(
      write(kTextured, R"(, "textures": [{"source": 0}], "images": [{"uri": "gone.png"}])"));
  EXPECT_TRUE(contains(missing, "image 0 \"gone.png\": no image data")) << missing;
  EXPECT_TRUE(contains(missing, "missing or unreadable")) << missing;
  std::ofstream(dir_ / "text.png") << "this is not a picture";
  const std::string broken = refusal(
      write(kTextured, R"(, "textures": [{"source": 0}], "images": [{"uri": "text.png"}])"));
  EXPECT_TRUE(contains(broken, "image 0 \"text.png\": not a PNG or JPEG image")) << broken;
  // A PNG cut short decodes to an error, not a crash.
  std::string bytes;
  {
    std::ifstream in(dir_ / "red-blue.png", std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  std::ofstream(dir_ / "cut.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  const std::string cut =
      refusal(write(kTextured, R"(, "textures": [{"source": 0}], "images": [{"uri": "cut.png"}])"));
  EXPECT_TRUE(contains(cut, "image 0 \"cut.png\": cannot decode")) << cut;
}

TEST_F(HandMade, OcclusionMapsAreNotReadAndOtherMapsMustExist) {
  // An occlusion map is not used (the tracer finds its own occlusion): its missing file costs
  // a warning only.
  {
    const fs::path p = write(R"({"occlusionTexture": {"index": 0}})",
                             R"(, "textures": [{"source": 0}], "images": [{"uri": "gone.png"}])");
    std::vector<std::string> warnings;
    const Scene s = load_scene(p.string(), with_decoder(), &warnings);
    EXPECT_TRUE(s.textures.empty());
    std::string all;
    for (const auto& w : warnings) all += w + "\n";
    EXPECT_TRUE(contains(all, "occlusion textures are not used")) << all;
  }
  // A normal map is rendered: a missing file is refused, naming it.
  for (const char* m : {R"({"normalTexture": {"index": 0}})",
                        R"({"pbrMetallicRoughness": {"metallicRoughnessTexture": {"index": 0}}})"}) {
    const fs::path p =
        write(m, R"(, "textures": [{"source": 0}], "images": [{"uri": "gone.png"}])");
    try {
      load_scene(p.string(), with_decoder());
      ADD_FAILURE() << m << " loaded";
    } catch (const SceneError& e) {
      EXPECT_TRUE(contains(e.what(), "gone.png")) << e.what();
    }
  }
}

TEST_F(HandMade, ATexturedPrimitiveWithoutUvsUsesTheMeanAndSaysSo) {
  const fs::path p =
      write(kTextured, R"(, "textures": [{"source": 0}], "images": [{"uri": "red-blue.png"}])",
            /*uvs=*/false);
  std::vector<std::string> warnings;
  const Scene s = load_scene(p.string(), with_decoder(), &warnings);
  EXPECT_FALSE(s.objects[0].mesh.has_uvs());
  std::string all;
  for (const auto& w : warnings) all += w + "\n";
  EXPECT_TRUE(contains(all, "has no TEXCOORD_0: the texture's mean colour is used")) << all;
}

TEST(DecodeImage, RefusesWhatIsNotAnImage) {
  DecodedImage d;
  std::string err;
  const unsigned char junk[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  EXPECT_FALSE(decode_image(junk, sizeof junk, &d, &err));
  EXPECT_EQ(err, "not a PNG or JPEG image");
  EXPECT_FALSE(decode_image(junk, 0, &d, &err));
}

}  // namespace
}  // namespace sel
