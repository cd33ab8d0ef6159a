// Wavefront OBJ and MTL reading, written for this project in place of tinyobjloader: every
// problem is a SceneError "file:line: message", statements are checked rather than skipped, and
// nothing in a file can make the reader allocate more than the file's own size implies (the
// fuzz target in tests/fuzz runs it under AddressSanitizer and UBSan).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/math.h"

namespace sel {

// One MTL material as written; the defaults are the values a statement that is absent stands
// for (Ns 1 and Ni 1 as tinyobjloader, whose defaults the scene format documents).
struct MtlMaterial {
  std::string name;
  vec3 kd{0.f}, ks{0.f}, ke{0.f}, tf{0.f};
  float ns = 1.f;
  float ni = 1.f;
  float d = 1.f;
  int illum = 0;
};

struct ObjCorner {
  uint32_t v;  // index into positions
  uint32_t n;  // index into normals, or kNone
};

struct ObjTriangle {
  ObjCorner c[3];
  int32_t material;  // index into materials, or -1 (no usemtl, or a name no MTL defines)
};

struct ObjData {
  static constexpr uint32_t kNone = 0xffffffffu;
  std::vector<vec3> positions;  // may hold non-finite values; the caller drops their triangles
  std::vector<vec3> normals;
  std::vector<ObjTriangle> triangles;
  std::vector<MtlMaterial> materials;
};

// What an OBJ or MTL file may be: at most 2 GiB (a 2 GiB OBJ is tens of millions of triangles,
// more than most machines have the memory to render), and no line longer than 1 MiB (a polygon of 100,000
// corners), so that a large file that is not an OBJ, with no newlines, is refused at its first
// megabyte rather than read whole. Both refusals are a SceneError naming the file.
inline constexpr uint64_t kMaxObjFileBytes = uint64_t(2) << 30;
inline constexpr size_t kMaxObjLineBytes = size_t(1) << 20;

// Reads `file` and the MTL files it names (relative to its folder). Triangles stay as they are,
// quads are split along their shorter diagonal, larger polygons are fanned from their first
// corner (convex polygons assumed). `max_triangles` bounds the result. Warnings (a material
// library that cannot be opened, an undefined material, ignored MTL statements) are appended as
// full "file:line: ..." lines. `max_line` (bytes) is lowered by tests only.
ObjData read_obj_file(const std::filesystem::path& file, size_t max_triangles,
                      std::vector<std::string>* warnings, size_t max_line = kMaxObjLineBytes);

// A file's bytes, safe to quote in a one-line message: printable ASCII kept, anything else as
// \xNN, cut to `max` characters.
std::string printable(std::string_view s, size_t max = 40);

}  // namespace sel
