#include "core/scene_load.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/shapes.h"

namespace sel {
namespace {

namespace fs = std::filesystem;

const std::string kData = SELECTIVE_TEST_DATA;

std::string load_error(const std::string& path, const SceneLoadOptions& options = {}) {
  try {
    load_scene(path, options);
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error loading " << path;
  return {};
}

std::string parse_error(const std::string& text, const std::string& path = "inline.json",
                        const SceneLoadOptions& options = {}) {
  try {
    parse_scene_json(text, path, options);
  } catch (const SceneError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error parsing " << text;
  return {};
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }
bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const Object& object(const Scene& s, const std::string& name) {
  for (const Object& o : s.objects)
    if (o.name == name) return o;
  throw std::runtime_error("no object " + name);
}

const Material& material(const Scene& s, const std::string& name) {
  for (const Material& m : s.materials)
    if (m.name == name) return m;
  throw std::runtime_error("no material " + name);
}

void expect_near(const vec3& a, const vec3& b, float tol = 1e-5f) {
  EXPECT_LT(glm::length(a - b), tol) << "(" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x
                                     << ", " << b.y << ", " << b.z << ")";
}

Bounds object_bounds(const Object& o) {
  Bounds b;
  for (const vec3& p : o.mesh.positions) b.extend(p);
  return b;
}

// Every corner of the bounding box is in front of the camera and inside the image.
void expect_sees(const Camera& c, const RenderSettings& r, const Bounds& b) {
  const CameraBasis basis(c, r.width, r.height);
  for (int i = 0; i < 8; ++i) {
    const vec3 p(i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z);
    ASSERT_GT(basis.view_depth(p), 0.f);
    const vec2 px = basis.project(p);
    EXPECT_GE(px.x, 0.f);
    EXPECT_LE(px.x, float(r.width));
    EXPECT_GE(px.y, 0.f);
    EXPECT_LE(px.y, float(r.height));
  }
}

TEST(SceneLoad, EveryShapeMaterialAndAnimationFeature) {
  std::vector<std::string> warnings;
  const std::string path = kData + "/scenes/all_shapes.json";
  const Scene s = load_scene(path, {}, &warnings);
  EXPECT_EQ(s.name, "all_shapes");
  EXPECT_EQ(s.source_path, path);
  EXPECT_EQ(s.settings.width, 320);
  EXPECT_EQ(s.settings.height, 240);
  EXPECT_EQ(s.settings.spp, 4);
  EXPECT_EQ(s.settings.max_depth, 5);
  EXPECT_EQ(s.frame_count, 10);
  EXPECT_FLOAT_EQ(s.fps, 30.f);
  expect_near(s.background, vec3(0.1f, 0.2f, 0.3f));

  // Camera keys: the second key inherits look_at and up from the first.
  ASSERT_EQ(s.camera.keys.size(), 2u);
  EXPECT_EQ(s.camera.keys[1].frame, 9.f);
  expect_near(s.camera.keys[1].camera.eye, vec3(2, 1, -10));
  expect_near(s.camera.keys[1].camera.look_at, vec3(0, 1, 0));
  EXPECT_FLOAT_EQ(s.camera.keys[0].camera.fov_deg, 45.f);
  EXPECT_FLOAT_EQ(s.camera.keys[1].camera.fov_deg, 60.f);

  const Material& white = material(s, "white");
  EXPECT_EQ(white.type, MaterialType::Plastic);
  expect_near(white.colour, vec3(0.7f));
  EXPECT_FLOAT_EQ(white.specularity, 0.1f);
  EXPECT_FLOAT_EQ(white.roughness, 0.3f);
  const Material& gold = material(s, "gold");
  EXPECT_EQ(gold.type, MaterialType::Metal);
  expect_near(gold.colour, vec3(1.0f, 0.78f, 0.34f));  // spelled "color"
  EXPECT_EQ(material(s, "glass").type, MaterialType::Glass);
  EXPECT_FLOAT_EQ(material(s, "glass").ior, 1.45f);
  EXPECT_EQ(material(s, "chrome").type, MaterialType::Mirror);
  const Material& lamp = material(s, "lamp");
  EXPECT_EQ(lamp.type, MaterialType::Light);
  expect_near(lamp.emission, vec3(17, 12, 4));
  EXPECT_TRUE(lamp.two_sided);
  EXPECT_TRUE(material(s, "glow").emissive());
  EXPECT_EQ(material(s, "glow").type, MaterialType::Plastic);

  ASSERT_EQ(s.objects.size(), 8u);
  EXPECT_EQ(s.triangle_count(), 481u);
  EXPECT_EQ(object(s, "light").mesh.triangle_count(), 2u);
  EXPECT_EQ(s.materials[object(s, "light").mesh.material[0]].name, "lamp");

  // The pentagon's fan keeps 3 triangles; its second face repeats an index and is dropped.
  EXPECT_EQ(object(s, "pentagon").mesh.triangle_count(), 3u);
  ASSERT_EQ(warnings.size(), 1u) << warnings[0];
  EXPECT_EQ(warnings[0], path + ": object \"pentagon\": dropped 1 degenerate triangle");

  const Object& crate = object(s, "crate");
  ASSERT_EQ(crate.track.keys.size(), 2u);
  EXPECT_TRUE(crate.animated());
  // Key fields left out take the transform's values.
  expect_near(crate.track.keys[0].transform.translate, vec3(1, 0, 0));
  expect_near(crate.track.keys[0].transform.scale, vec3(2.f));
  expect_near(crate.track.keys[1].transform.translate, vec3(5, 0, 0));
  expect_near(crate.track.keys[1].transform.scale, vec3(2.f));
  // rotate [0, 2, 0, 90]: the axis is normalised; +x turns to -z.
  expect_near(vec3(crate.track.keys[1].transform.matrix() * vec4(1, 0, 0, 0)), vec3(0, 0, -2));
  EXPECT_NEAR(signed_volume(crate.mesh), 6.0, 1e-5);

  const Object& balls = object(s, "balls");
  EXPECT_EQ(balls.mesh.triangle_count(), 6u * 2 * 8 * 3);
  const Bounds bb = object_bounds(balls);
  expect_near(bb.lo, vec3(-0.5f, 0.5f, -0.5f));
  expect_near(bb.hi, vec3(2.0f, 1.5f, 4.5f), 1e-4f);
  EXPECT_FALSE(balls.animated());

  const Object& pipe = object(s, "pipe");
  EXPECT_EQ(pipe.mesh.triangle_count(), 24u);
  EXPECT_EQ(object(s, "can").mesh.triangle_count(), 128u);  // default 32 segments, caps

  // The OBJ cube keeps its MTL materials; the second instance overrides them all.
  const Object& cube = object(s, "cube");
  std::set<std::string> names;
  for (uint32_t m : cube.mesh.material) names.insert(s.materials[m].name);
  EXPECT_EQ(names, (std::set<std::string>{"red", "lamp", "glass", "chrome", "gold"}));
  expect_near(vec3(cube.track.keys[0].transform.matrix() * vec4(0, 1, 0, 1)), vec3(-3, 2, 0));
  for (uint32_t m : object(s, "white cube").mesh.material) EXPECT_EQ(s.materials[m].name, "white");
  // The same file loaded twice adds its materials once.
  EXPECT_EQ(std::count_if(s.materials.begin(), s.materials.end(),
                          [](const Material& m) { return m.name == "red"; }),
            1);
}

TEST(SceneLoad, BareObjMapsMtlMaterials) {
  std::vector<std::string> warnings;
  const std::string path = kData + "/obj/cube.obj";
  const Scene s = load_scene(path, {}, &warnings);
  EXPECT_TRUE(warnings.empty()) << warnings[0];
  EXPECT_EQ(s.name, "cube");
  ASSERT_EQ(s.objects.size(), 1u);
  const Mesh& m = s.objects[0].mesh;
  EXPECT_EQ(m.triangle_count(), 12u);
  EXPECT_NEAR(signed_volume(m), 1.0, 1e-6);

  // Red: Kd 0.8 0.1 0.1, Ks 0.2, Ns 98.
  const Material& red = material(s, "red");
  EXPECT_EQ(red.type, MaterialType::Plastic);
  EXPECT_FLOAT_EQ(red.specularity, 0.2f);
  expect_near(red.colour * (1.f - red.specularity), vec3(0.8f, 0.1f, 0.1f));  // diffuse part = Kd
  EXPECT_NEAR(red.roughness, std::sqrt(2.0 / 100.0), 1e-6);
  const Material& lamp = material(s, "lamp");
  EXPECT_EQ(lamp.type, MaterialType::Light);
  expect_near(lamp.emission, vec3(5, 4, 3));
  const Material& glass = material(s, "glass");
  EXPECT_EQ(glass.type, MaterialType::Glass);
  EXPECT_FLOAT_EQ(glass.ior, 1.33f);
  expect_near(glass.colour, vec3(0.9f, 0.9f, 1.f));
  const Material& chrome = material(s, "chrome");
  EXPECT_EQ(chrome.type, MaterialType::Mirror);
  expect_near(chrome.colour, vec3(0.9f));
  const Material& gold = material(s, "gold");
  EXPECT_EQ(gold.type, MaterialType::Metal);
  expect_near(gold.colour, vec3(1.f, 0.8f, 0.3f));
  EXPECT_FLOAT_EQ(gold.specularity, 1.f);
  EXPECT_FLOAT_EQ(gold.roughness, 1.f);  // Ns 0

  // Every corner has a vn, and the file's vn are the face normals: each corner's normal must
  // equal its triangle's geometric normal, so corners with different vn are distinct vertices.
  ASSERT_TRUE(m.has_normals());
  EXPECT_EQ(m.positions.size(), 24u);
  for (const glm::uvec3& t : m.triangles) {
    const vec3 g = glm::normalize(glm::cross(m.positions[t.y] - m.positions[t.x], m.positions[t.z] - m.positions[t.x]));
    for (int k = 0; k < 3; ++k) expect_near(m.normals[t[k]], g);
  }
  // The lamp face is the +y face.
  for (size_t i = 0; i < m.triangle_count(); ++i)
    if (s.materials[m.material[i]].name == "lamp") {
      EXPECT_EQ(m.normals[m.triangles[i].x], vec3(0, 1, 0));
    }
}

TEST(SceneLoad, BareObjFramesTheModel) {
  const Scene s = load_scene(kData + "/obj/cube.obj");
  ASSERT_EQ(s.camera.keys.size(), 1u);
  const Camera& c = s.camera.keys[0].camera;
  EXPECT_FLOAT_EQ(c.fov_deg, 40.f);
  expect_near(c.look_at, vec3(0.5f));
  EXPECT_GT(c.eye.z, 0.5f);  // from the +z side
  EXPECT_GT(c.eye.y, 0.5f);  // slightly above
  expect_sees(c, s.settings, s.bounds(0));
  EXPECT_EQ(s.background, vec3(0.f));  // the cube has a lamp face

  // Wide images are limited by the vertical fov, tall ones by the horizontal.
  SceneLoadOptions o;
  o.camera.fov_deg = 15.f;
  o.camera.look_at = vec3(0.5f, 0.f, 0.5f);
  const Scene narrow = load_scene(kData + "/obj/cube.obj", o);
  const Camera& n = narrow.camera.keys[0].camera;
  EXPECT_FLOAT_EQ(n.fov_deg, 15.f);
  expect_near(n.look_at, vec3(0.5f, 0.f, 0.5f));
  expect_sees(n, narrow.settings, narrow.bounds(0));

  o.camera.eye = vec3(3, 4, 5);
  const Scene placed = load_scene(kData + "/obj/cube.obj", o);
  expect_near(placed.camera.keys[0].camera.eye, vec3(3, 4, 5));
}

// The framing is for the image size asked for: a tall or a wide image still shows every corner.
TEST(SceneLoad, BareObjFramesForTheRequestedAspect) {
  for (auto [w, h] : {std::pair{32, 128}, std::pair{400, 50}}) {
    SceneLoadOptions o;
    o.width = w;
    o.height = h;
    const Scene s = load_scene(kData + "/obj/cube.obj", o);
    EXPECT_EQ(s.settings.width, w);
    EXPECT_EQ(s.settings.height, h);
    expect_sees(s.camera.keys[0].camera, s.settings, s.bounds(0));
  }
}

TEST(SceneLoad, BareObjWithoutEmittersOrMaterials) {
  std::vector<std::string> warnings;
  const std::string path = kData + "/obj/degenerate.obj";
  const Scene s = load_scene(path, {}, &warnings);
  EXPECT_EQ(s.background, vec3(0.2f));  // the studio look's sky
  ASSERT_EQ(s.objects.size(), 3u);      // the model and the studio look's two panels
  EXPECT_FALSE(s.objects[0].studio);
  const Mesh& m = s.objects[0].mesh;
  EXPECT_EQ(m.triangle_count(), 2u);
  ASSERT_EQ(warnings.size(), 2u);
  EXPECT_TRUE(contains(warnings[0], "no material; using grey plastic")) << warnings[0];
  EXPECT_EQ(warnings[1], path + ": object \"degenerate\": dropped 1 degenerate triangle");
  const Material& grey = s.materials[m.material[0]];
  EXPECT_EQ(grey.type, MaterialType::Plastic);
  EXPECT_EQ(grey.colour, vec3(0.5f));
  // One face has vn at every corner, the other none: the mesh has normals, and the face
  // without them shades flat.
  ASSERT_TRUE(m.has_normals());
  for (const glm::uvec3& t : m.triangles)
    for (int k = 0; k < 3; ++k) expect_near(m.normals[t[k]], vec3(0, 0, 1));
}

// The studio look, from the panels' own geometry: each faces the model, stays out of the
// first frame's view, and gives the model's centre the irradiance it is documented to (2.5 from
// the key, 0.8 from the fill), integrated here over the panel by a midpoint rule.
TEST(SceneLoad, StudioLookLightsAModelWithoutEmitters) {
  // A grey box 2 x 1 x 1, off the origin (the bundled cube.obj has an emissive face).
  const std::string box = (std::filesystem::temp_directory_path() /
                           ("studio_box_" + std::to_string(::getpid()) + ".obj"))
                              .string();
  {
    std::ofstream f(box);
    f << "v 3 1 1\nv 5 1 1\nv 5 2 1\nv 3 2 1\nv 3 1 2\nv 5 1 2\nv 5 2 2\nv 3 2 2\n"
         "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
         "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  }
  for (const std::string& file : {box, kData + "/obj/degenerate.obj"}) {
    SCOPED_TRACE(file);
    const Scene s = load_scene(file);
    std::vector<const Object*> panels;
    for (const Object& o : s.objects)
      if (o.studio) panels.push_back(&o);
    ASSERT_EQ(panels.size(), 2u);
    EXPECT_EQ(s.objects.back().name, "studio fill");
    EXPECT_EQ(s.emissive_triangle_count(), 4u);
    Bounds model;
    for (const Object& o : s.objects)
      if (!o.studio)
        for (const vec3& p : o.mesh.positions) model.extend(p);
    const vec3 c = model.centre();
    const CameraBasis cam(s.camera.at(0.f), s.settings.width, s.settings.height);
    const float expected[2] = {2.5f, 0.8f};
    for (size_t k = 0; k < 2; ++k) {
      const Mesh& m = panels[k]->mesh;
      const Material& mat = s.materials[m.material[0]];
      EXPECT_EQ(mat.type, MaterialType::Light);
      // Out of view: every corner behind the camera or outside the image.
      for (const vec3& q : m.positions) {
        const vec2 r = cam.project(q);
        EXPECT_TRUE(cam.view_depth(q) <= 0.f || r.x < 0.f || r.y < 0.f || r.x > float(cam.width) ||
                    r.y > float(cam.height))
            << panels[k]->name << " corner in view at " << r.x << ", " << r.y;
      }
      // Irradiance at c from the front of the quad (0, 1, 2, 3), midpoint rule on 200^2 cells.
      const vec3 p0 = m.positions[0], eu = m.positions[1] - p0, ev = m.positions[3] - p0;
      const vec3 n = glm::normalize(glm::cross(m.positions[1] - p0, m.positions[2] - p0));
      const vec3 to_c = c - (p0 + 0.5f * eu + 0.5f * ev);
      EXPECT_GT(glm::dot(n, to_c), 0.f) << "emits away from the model";
      const int cells = 200;
      const double cell_area = double(glm::length(glm::cross(eu, ev))) / (cells * cells);
      double e = 0;
      for (int i = 0; i < cells; ++i)
        for (int j = 0; j < cells; ++j) {
          const vec3 q = p0 + (float(i) + 0.5f) / cells * eu + (float(j) + 0.5f) / cells * ev;
          const glm::dvec3 d = glm::dvec3(c) - glm::dvec3(q);
          const double r2 = glm::dot(d, d);
          const double cos_l = glm::dot(glm::dvec3(n), d) / std::sqrt(r2);
          const double cos_r = cos_l;  // c faces the panel's centre: the receiver's normal is -d
          e += double(mat.emission.x) * cos_l * cos_r / r2 * cell_area;
        }
      EXPECT_NEAR(e, expected[k], 0.005 * expected[k]) << panels[k]->name;
    }
  }
  std::filesystem::remove(box);
}

TEST(SceneLoad, CameraOverridesReplaceEveryKey) {
  SceneLoadOptions o;
  o.camera.eye = vec3(0, 10, -10);
  o.camera.fov_deg = 30.f;
  const Scene s = load_scene(kData + "/scenes/all_shapes.json", o);
  ASSERT_EQ(s.camera.keys.size(), 2u);
  for (const CameraKey& k : s.camera.keys) {
    expect_near(k.camera.eye, vec3(0, 10, -10));
    EXPECT_FLOAT_EQ(k.camera.fov_deg, 30.f);
    expect_near(k.camera.look_at, vec3(0, 1, 0));
  }
  // Overrides are checked for the same problems as the file's camera.
  o.camera.up = vec3(0, -9, 10);  // along the view direction (0, 1, 0) - (0, 10, -10)
  const std::string path = kData + "/scenes/all_shapes.json";
  const std::string e = load_error(path, o);
  EXPECT_TRUE(starts_with(e, path + ": ")) << e;
  EXPECT_TRUE(contains(e, "parallel to the view direction")) << e;
  SceneLoadOptions bad_fov;
  bad_fov.camera.fov_deg = 0.f;
  EXPECT_TRUE(contains(load_error(path, bad_fov), "fov must be in (0, 180)"));
  // An override can repair a file camera that is broken on its own.
  SceneLoadOptions fix;
  fix.camera.eye = vec3(0, 0, -5);
  fix.camera.look_at = vec3(0, 0, 0);
  EXPECT_NO_THROW(load_scene(kData + "/malformed/eye_equals_look_at.json", fix));
}

TEST(SceneLoad, WarnsAboutAScenethatCannotBeLit) {
  const std::string text = R"({
    "camera": { "eye": [0, 0, -5], "look_at": [0, 0, 0] },
    "materials": { "m": { "type": "plastic" } },
    "objects": [ { "shape": "box", "size": [1, 1, 1], "material": "m" } ] })";
  std::vector<std::string> warnings;
  const Scene s = parse_scene_json(text, "dark.json", {}, &warnings);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(starts_with(warnings[0], "dark.json: no emitters")) << warnings[0];
  EXPECT_EQ(s.name, "dark");
  EXPECT_EQ(s.materials[0].colour, vec3(0.5f));  // documented default
  warnings.clear();
  const std::string lit = std::string(text).replace(text.find("\"camera\""), 0, "\"background\": [1, 1, 1],\n");
  parse_scene_json(lit, "lit.json", {}, &warnings);
  EXPECT_TRUE(warnings.empty());
}

TEST(SceneLoad, MissingFilesAreNamed) {
  const std::string e = load_error("no/such/scene.json");
  EXPECT_TRUE(starts_with(e, "no/such/scene.json: ")) << e;
  EXPECT_TRUE(starts_with(load_error("no/such/model.obj"), "no/such/model.obj: "));
  // Mesh paths resolve against the scene file's folder, and the message names the result.
  const std::string text = R"({ "camera": { "eye": [0, 0, -5], "look_at": [0, 0, 0] }, "materials": {},
    "objects": [ { "shape": "obj", "file": "meshes/gone.obj" } ] })";
  const std::string m = parse_error(text, "some/dir/s.json");
  EXPECT_TRUE(starts_with(m, "some/dir/s.json:2:44: mesh file not found: some/dir/meshes/gone.obj")) << m;
}

struct ObjCase {
  const char* file;
  int line;  // the OBJ line the message must point at
  const char* substring;
};

// Every broken OBJ (and, through it, MTL) in tests/data/obj: each message is "file:line: ..."
// on one line, with the MTL's own position when the problem is in the MTL.
TEST(SceneLoad, MalformedObjContentIsAnErrorNamingTheFileAndLine) {
  const ObjCase cases[] = {
      {"bad_index.obj", 4, "face refers to vertex 9, but the file has 3 vertices"},
      {"bad_index_quad.obj", 5, "face refers to vertex 7, but the file has 4 vertices"},
      {"bad_normal.obj", 5, "face refers to normal 4, but the file has 1 normals"},
      {"bad_texcoord.obj", 4, "face refers to texture coordinate 5, but the file has 0"},
      {"zero_index.obj", 4, "vertex index 0 (OBJ indices start at 1)"},
      {"short_face.obj", 4, "a face needs at least 3 vertices, got 2"},
      {"relative_before_first.obj", 4, "vertex index -4 reaches before the first vertex (3 so far)"},
      {"truncated_vertex.obj", 2, "v needs at least 3 numbers, got 2"},
      {"index_not_integer.obj", 4, "vertex index is not an integer: \"three\""},
      {"index_overflow.obj", 4, "vertex index is not an integer: \"99999999999999999999\""},
      {"float_overflow.obj", 2, "v value \"1e39\" is too large for a float"},
      {"non_utf8.obj", 4, "unknown statement \"\\xff\\xfe\""},
      {"corner_four_parts.obj", 4, "face corner \"1/1/1/1\" has more than three parts"},
      {"bad_mtl.obj", 1, "bad_colour.mtl:2: Kd must be finite"},
      {"bad_illum.obj", 1, "bad_illum.mtl:4: illum must be an integer from 0 to 10, got \"99\""},
      {"before_newmtl.obj", 1, "before_newmtl.mtl:1: Kd comes before any newmtl"},
  };
  for (const ObjCase& c : cases) {
    const std::string path = kData + "/obj/" + c.file;
    SCOPED_TRACE(path);
    const std::string e = load_error(path);
    EXPECT_TRUE(starts_with(e, path + ":" + std::to_string(c.line) + ": ")) << e;
    EXPECT_TRUE(contains(e, c.substring)) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line per message";
  }
}

struct MalformedCase {
  const char* name;
  int line;
  const char* substring;
};

// Every file in tests/data/malformed/ with the line its error must point at. The CLI tests rely
// on every file there being malformed, so the table and the folder must match exactly.
const MalformedCase kMalformed[] = {
    {"bad_obj_content", 8, "obj/bad_index.obj:4: face refers to vertex 9"},
    {"camera_keys_decreasing", 3, "camera key frame 2 must be greater than the previous key's 10"},
    {"comment", 2, "comments are not allowed"},
    {"control_char", 8, "control character"},
    {"deep_nesting", 7, "nesting deeper than 256"},
    {"degenerate_only", 7, "scene has no triangles (all 1 were degenerate)"},
    {"duplicate_key", 8, "duplicate key \"radius\""},
    {"empty_objects", 7, "scene has no objects"},
    {"eye_equals_look_at", 2, "camera eye equals look_at"},
    {"face_index_range", 9, "vertex index must be in 0..2, got 3"},
    {"float_overflow", 8, "too large"},
    {"fov_180", 2, "camera fov must be in (0, 180), got 180"},
    {"fractional_spp", 2, "expected an integer, got 2.5"},
    {"huge_number", 8, "not a finite number"},
    {"infinity_token", 2, "not a finite number: -Infinity"},
    {"ior_below_one", 6, "ior must be in (1, 100]"},
    {"lone_surrogate", 8, "surrogate"},
    {"missing_camera", 1, "missing required key \"camera\""},
    {"missing_mesh", 8, "mesh file not found: "},
    {"nan_token", 2, "not a finite number: NaN"},
    {"non_utf8", 4, "invalid UTF-8 in string"},
    {"negative_colour", 4, "colour components must be in [0, 1], got -0.1"},
    {"negative_emission", 5, "emission components must be >= 0, got -1"},
    {"non_increasing_keys", 10, "animation key frame 5 must be greater than the previous key's 5"},
    {"repeat_claims_gigabytes", 9, "object would have 12 x 1000000000 triangles, more than the scene's limit of 134217728"},
    {"repeat_zero_count", 9, "repeat count must be in 1..1000000, got 0"},
    {"sphere_claims_gigabytes", 8, "object would have 8589803520 x 1 triangles, more than the scene's limit"},
    {"sphere_segments_2", 8, "segments must be in 3..65536, got 2"},
    {"syntax_error", 9, "expected ',' or ']'"},
    {"too_many_pixels", 2, "exceeds the limit of 2^26 pixels"},
    {"trailing_garbage", 12, "after the end of the document"},
    {"truncated", 13, "got end of input"},  // the Cornell box cut after 700 bytes
    {"undefined_material", 8, "material \"whte\" is not defined"},
    {"unknown_key", 4, "unknown key \"colr\" in material \"white\"; allowed: type, colour, color,"},
    {"unknown_shape", 8, "unknown shape \"torus\""},
    {"unterminated_string", 3, "control character"},
    {"up_parallel", 2, "parallel to the view direction"},
    {"width_100000", 2, "render.width must be in 1..16384, got 100000"},
    {"wrong_type", 8, "expected a number, got a string"},
    {"wrong_vector_length", 2, "expected an array of 3 elements, got 2 elements"},
    {"zero_axis", 9, "rotation axis is zero"},
    {"zero_scale", 9, "scale must be non-zero"},
    {"zero_width", 2, "render.width must be in 1..16384, got 0"},
};

TEST(SceneLoad, MalformedScenesPointAtTheProblem) {
  for (const MalformedCase& c : kMalformed) {
    const std::string path = kData + "/malformed/" + c.name + ".json";
    SCOPED_TRACE(path);
    ASSERT_TRUE(fs::exists(path));
    const std::string e = load_error(path);
    EXPECT_TRUE(starts_with(e, path + ":" + std::to_string(c.line) + ":")) << e;
    EXPECT_TRUE(contains(e, c.substring)) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << "one line per message";
  }
}

TEST(SceneLoad, MalformedFolderMatchesTheTable) {
  std::set<std::string> table, folder;
  for (const MalformedCase& c : kMalformed) table.insert(std::string(c.name) + ".json");
  for (const auto& entry : fs::directory_iterator(kData + "/malformed"))
    folder.insert(entry.path().filename().string());
  EXPECT_EQ(table, folder);
  EXPECT_GE(table.size(), 15u);
}

TEST(SceneLoad, InlineShapesAndTransformsRejectBadValues) {
  const std::string head = R"({ "camera": { "eye": [0, 0, -5], "look_at": [0, 0, 0] },
"materials": { "m": { "type": "plastic" } },
"objects": [ )";
  const auto error = [&](const std::string& obj) { return parse_error(head + obj + " ] }"); };
  EXPECT_TRUE(contains(error(R"({ "shape": "box", "material": "m", "size": [1, 0, 1] })"), "box size components must be > 0"));
  EXPECT_TRUE(contains(error(R"({ "shape": "sphere", "material": "m", "radius": 0 })"), "radius must be > 0"));
  EXPECT_TRUE(contains(error(R"({ "shape": "sphere", "radius": 1 })"), "needs a \"material\""));
  EXPECT_TRUE(contains(error(R"({ "shape": "quad", "material": "m", "vertices": [[0,0,0]] })"), "expected an array of 4"));
  EXPECT_TRUE(contains(error(R"({ "shape": "mesh", "material": "m", "vertices": [], "faces": [] })"), "must not be empty"));
  EXPECT_TRUE(contains(error(R"({ "shape": "mesh", "material": "m", "vertices": [[0,0,0]], "faces": [[0, 0]] })"), "at least 3"));
  EXPECT_TRUE(contains(error(R"({ "shape": "box", "material": "m", "size": [1, 1, 1], "animation": [] })"), "at least one key"));
  EXPECT_TRUE(contains(error(R"({ "shape": "sphere", "material": "m", "radius": 1, "segments": 65536, "rings": 65536 })"), "more than the scene's limit"));
  EXPECT_TRUE(contains(error(R"({ "shape": "box", "material": "m", "size": [1, 1, 1], "repeat": { "count": [1000, 1000, 1000], "step": [1, 0, 0] } })"), "more than the scene's limit"));
  EXPECT_TRUE(contains(error(R"({ "shape": "box", "material": "m", "size": [1, 1, 1], "transform": { "scale": 0 } })"), "scale must be non-zero"));
  // 10^18 copies of a sphere: the triangle count overflows 64 bits unless the check divides.
  EXPECT_TRUE(contains(error(R"({ "shape": "sphere", "material": "m", "radius": 1, "segments": 128, "rings": 64, "repeat": { "count": [1000000, 1000000, 1000000], "step": [1, 0, 0] } })"), "more than the scene's limit"));
  // Few triangles but many vertices: indices must stay below 2^32.
  std::string many = R"({ "shape": "mesh", "material": "m", "faces": [[0, 1, 2]], "repeat": { "count": [100, 100, 100], "step": [1, 0, 0] }, "vertices": [[0,0,0], [1,0,0], [0,1,0])";
  for (int i = 0; i < 5000; ++i) many += ", [0,0,0]";
  EXPECT_TRUE(contains(error(many + "] }"), "2^32 vertices"));
  const std::string both = parse_error(R"({ "camera": { "eye": [0, 0, -5], "look_at": [0, 0, 0] },
"materials": { "m": { "type": "plastic", "colour": [1, 1, 1], "color": [1, 1, 1] } }, "objects": [] })");
  EXPECT_TRUE(contains(both, "not both")) << both;
}

// The triangle limit is the scene's, not each object's: many objects under it cannot add up to
// more, and a bare OBJ is held to it while it is read.
TEST(SceneLoad, TriangleLimitCoversTheWholeScene) {
  SceneLoadOptions o;
  o.max_triangles = 20000;
  const std::string head = R"({ "camera": { "eye": [0, 0, -5], "look_at": [0, 0, 0] },
"materials": { "m": { "type": "plastic" } },
"objects": [ )";
  const std::string sphere = R"({ "shape": "sphere", "material": "m", "radius": 1, "segments": 64, "rings": 64 })";
  // 8064 triangles each: two fit, the third does not.
  EXPECT_NO_THROW(parse_scene_json(head + sphere + ", " + sphere + " ] }", "s.json", o));
  try {
    parse_scene_json(head + sphere + ", " + sphere + ",\n" + sphere + " ] }", "s.json", o);
    ADD_FAILURE() << "no error";
  } catch (const SceneError& e) {
    EXPECT_TRUE(starts_with(e.what(), "s.json:4:1: ")) << e.what();
    EXPECT_TRUE(contains(e.what(), "more than the scene's limit of 20000")) << e.what();
  }
  o.max_triangles = 11;  // the cube has 12
  const std::string e = load_error(kData + "/obj/cube.obj", o);
  EXPECT_TRUE(contains(e, "cube.obj:27: more than 11 triangles")) << e;
}

// Not an assertion (timings on a shared machine are noise), but the number is worth seeing.
TEST(SceneLoad, LargeGeneratedSceneLoadsQuickly) {
  std::string objects;
  const int kSpheres = 46;
  for (int i = 0; i < kSpheres; ++i)
    objects += std::string(i ? ",\n" : "") + R"({ "shape": "sphere", "material": "m", "radius": 0.4, "segments": 128, "rings": 64, "centre": [)" +
               std::to_string(i % 8) + ", " + std::to_string(i / 8) + ", 0] }";
  const std::string text = R"({ "camera": { "eye": [4, 3, -20], "look_at": [4, 3, 0] },
    "background": [1, 1, 1], "materials": { "m": { "type": "plastic" } }, "objects": [)" + objects + "] }";
  const auto t0 = std::chrono::steady_clock::now();
  const Scene s = parse_scene_json(text, "big.json");
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(s.triangle_count(), size_t(kSpheres) * 2 * 128 * 63);
  std::printf("[ timing   ] %zu triangles loaded in %.1f ms\n", s.triangle_count(), ms);
}

}  // namespace
}  // namespace sel
