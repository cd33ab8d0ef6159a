#include "core/obj_reader.h"

#include <algorithm>
#include <charconv>
#include <fstream>
#include <limits>
#include <cmath>
#include <map>
#include <optional>
#include <set>
#include <sstream>

#include "core/scene_load.h"

namespace sel {

namespace {

namespace fs = std::filesystem;

[[noreturn]] void fail(const fs::path& file, size_t line, const std::string& message) {
  throw SceneError(file.string() + ":" + std::to_string(line) + ": " + message);
}

// The whole file, refused when it is larger than kMaxObjFileBytes or has a line longer than
// kMaxObjLineBytes: read in blocks and checked as it comes, so a huge file without newlines (not
// an OBJ) fails at its first megabyte instead of after being read whole.
std::string read_all(const fs::path& file, size_t max_line) {
  std::error_code ec;
  const uintmax_t size = fs::file_size(file, ec);
  if (!ec && size > kMaxObjFileBytes)
    throw SceneError(file.string() + ": is " + std::to_string(size) + " bytes, more than the " +
                     std::to_string(kMaxObjFileBytes >> 30) + " GiB an OBJ or MTL file may be");
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError(file.string() + ": cannot open file");
  std::string text;
  if (!ec) text.reserve(size_t(size));
  std::vector<char> block(size_t(1) << 20);
  size_t line = 1, line_start = 0;
  for (;;) {
    in.read(block.data(), std::streamsize(block.size()));
    const size_t got = size_t(in.gcount());
    if (got == 0) break;
    const size_t from = text.size();
    text.append(block.data(), got);
    const auto too_long = [&] {
      fail(file, line,
           "a line longer than " + std::to_string(max_line) +
               " bytes (an OBJ or MTL file has one statement a line; is this one?)");
    };
    for (size_t i = from; i < text.size(); ++i)
      if (text[i] == '\n') {
        if (i - line_start > max_line) too_long();
        ++line;
        line_start = i + 1;
      }
    if (text.size() - line_start > max_line) too_long();  // the line still being read
    if (text.size() > kMaxObjFileBytes)  // grew while being read
      throw SceneError(file.string() + ": more than the " +
                       std::to_string(kMaxObjFileBytes >> 30) + " GiB an OBJ or MTL file may be");
  }
  if (in.bad()) throw SceneError(file.string() + ": cannot read file");
  return text;
}

bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

// Splits a line (comment already cut) into whitespace-separated tokens.
struct Tokens {
  std::string_view rest;
  bool next(std::string_view& token) {
    while (!rest.empty() && is_space(rest.front())) rest.remove_prefix(1);
    if (rest.empty()) return false;
    size_t n = 0;
    while (n < rest.size() && !is_space(rest[n])) ++n;
    token = rest.substr(0, n);
    rest.remove_prefix(n);
    return true;
  }
};

// The statements of an OBJ or MTL text: one a line, a comment ('#' to the end) cut, blank lines
// skipped, the keyword split from its arguments.
struct Statements {
  std::string_view rest;
  size_t line = 0;  // of the statement next() returned
  bool next(std::string_view& key, Tokens& args) {
    while (!rest.empty()) {
      const size_t eol = rest.find('\n');
      std::string_view text = rest.substr(0, eol);
      rest.remove_prefix(eol == std::string_view::npos ? rest.size() : eol + 1);
      ++line;
      args = Tokens{text.substr(0, text.find('#'))};
      if (args.next(key)) return true;
    }
    return false;
  }
};

enum class Num { ok, invalid, overflow };

// A decimal number as OBJ and MTL writers produce it ("1", "-0.5", "+2e3", "nan", "inf").
// Values beyond a float's range are refused; values too small for one become 0.
Num parse_float(std::string_view t, float& out) {
  if (t.size() > 1 && t[0] == '+') t.remove_prefix(1);
  double d = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), d);
  if (ptr != t.data() + t.size() || t.empty()) return Num::invalid;
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports underflow the same way; tell them apart by the exponent's sign.
    const size_t e = t.find_first_of("eE");
    if (e != std::string_view::npos && e + 1 < t.size() && t[e + 1] == '-') {
      out = 0.f;
      return Num::ok;
    }
    return Num::overflow;
  }
  if (ec != std::errc()) return Num::invalid;
  if (std::isfinite(d) && std::abs(d) > double(std::numeric_limits<float>::max()))
    return Num::overflow;
  out = float(d);
  return Num::ok;
}

float read_float(const fs::path& file, size_t line, std::string_view t, const char* what) {
  float v = 0.f;
  switch (parse_float(t, v)) {
    case Num::ok: return v;
    case Num::overflow: fail(file, line, std::string(what) + " " + printable(t) + " is too large for a float");
    case Num::invalid: break;
  }
  fail(file, line, std::string(what) + " is not a number: " + printable(t));
}

// The numbers after a statement's keyword, between `lo` and `hi` of them.
std::vector<float> read_floats(const fs::path& file, size_t line, Tokens& tok, size_t lo, size_t hi,
                               std::string_view keyword) {
  std::vector<float> v;
  for (std::string_view t; tok.next(t);) {
    if (v.size() == hi)
      fail(file, line, std::string(keyword) + " takes at most " + std::to_string(hi) + " numbers");
    v.push_back(read_float(file, line, t, (std::string(keyword) + " value").c_str()));
  }
  if (v.size() < lo)
    fail(file, line,
         std::string(keyword) + " needs " + (lo == hi ? "" : "at least ") + std::to_string(lo) +
             (lo == 1 ? " number" : " numbers") + ", got " + std::to_string(v.size()));
  return v;
}

// ---- MTL ---------------------------------------------------------------------------------------

bool starts_with(std::string_view s, std::string_view p) { return s.substr(0, p.size()) == p; }

const std::set<std::string_view> kIgnoredMtl = {
    "Ka",   "bump", "disp", "decal", "refl", "norm", "sharpness", "Pr",    "Pm",  "Ps",
    "Pc",   "Pcr",  "aniso", "anisor", "Km",  "Tw",  "Tr_",       "halo",  "Kt"};

void read_mtl(const fs::path& file, std::vector<MtlMaterial>& out,
              std::map<std::string, size_t, std::less<>>& by_name,
              std::vector<std::string>* warnings, size_t max_line) {
  const std::string text = read_all(file, max_line);
  std::set<std::string, std::less<>> warned;
  MtlMaterial* m = nullptr;
  std::vector<MtlMaterial> local;
  std::vector<size_t> local_lines;
  const auto warn = [&](size_t line, const std::string& msg) {
    if (warnings) warnings->push_back(file.string() + ":" + std::to_string(line) + ": " + msg);
  };
  const auto colour = [&](size_t line, Tokens tok, std::string_view key) {
    std::string_view first;
    Tokens peek = tok;
    if (peek.next(first) && (first == "spectral" || first == "xyz")) {
      warn(line, std::string(key) + " " + std::string(first) + " is not supported; ignored");
      return std::optional<vec3>();
    }
    const std::vector<float> v = read_floats(file, line, tok, 1, 3, key);
    if (v.size() == 2) fail(file, line, std::string(key) + " needs 1 or 3 numbers, got 2");
    for (float x : v)
      if (!std::isfinite(x)) fail(file, line, std::string(key) + " must be finite");
    return std::optional<vec3>(v.size() == 1 ? vec3(v[0]) : vec3(v[0], v[1], v[2]));
  };
  const auto scalar = [&](size_t line, Tokens tok, std::string_view key) {
    const float x = read_floats(file, line, tok, 1, 1, key)[0];
    if (!std::isfinite(x)) fail(file, line, std::string(key) + " must be finite");
    return x;
  };
  Statements statements{text};
  std::string_view key;
  Tokens tok;
  while (statements.next(key, tok)) {
    const size_t line_no = statements.line;
    if (key == "newmtl") {
      const std::string_view name = trim(tok.rest);
      if (name.empty()) fail(file, line_no, "newmtl needs a material name");
      local.push_back(MtlMaterial{});
      local_lines.push_back(line_no);
      m = &local.back();
      m->name = std::string(name);
      continue;
    }
    if (starts_with(key, "map_") || kIgnoredMtl.count(key)) continue;
    const bool known = key == "Kd" || key == "Ks" || key == "Ke" || key == "Tf" || key == "Ns" ||
                       key == "Ni" || key == "d" || key == "Tr" || key == "illum";
    if (!known) {
      if (warned.insert(std::string(key)).second)
        warn(line_no, "unknown statement " + printable(key) + " ignored");
      continue;
    }
    if (!m) fail(file, line_no, std::string(key) + " comes before any newmtl");
    if (key == "Kd" || key == "Ks" || key == "Ke" || key == "Tf") {
      if (const std::optional<vec3> c = colour(line_no, tok, key))
        (key == "Kd" ? m->kd : key == "Ks" ? m->ks : key == "Ke" ? m->ke : m->tf) = *c;
    } else if (key == "Ns") {
      m->ns = scalar(line_no, tok, key);
    } else if (key == "Ni") {
      m->ni = scalar(line_no, tok, key);
    } else if (key == "d" || key == "Tr") {
      Tokens t = tok;
      std::string_view first;
      if (t.next(first) && first == "-halo") tok = t;
      const float x = scalar(line_no, tok, key);
      m->d = key == "d" ? x : 1.f - x;
    } else {  // illum
      std::string_view t;
      int v = -1;
      if (!tok.next(t)) fail(file, line_no, "illum needs a number");
      const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
      if (ec != std::errc() || ptr != t.data() + t.size() || v < 0 || v > 10)
        fail(file, line_no, "illum must be an integer from 0 to 10, got " + printable(t));
      if (tok.next(t)) fail(file, line_no, "illum takes one number");
      m->illum = v;
    }
  }
  for (size_t i = 0; i < local.size(); ++i) {
    MtlMaterial& mat = local[i];
    if (by_name.count(mat.name)) {
      warn(local_lines[i], "material " + printable(mat.name) + " is defined again; the first definition is used");
      continue;
    }
    by_name.emplace(mat.name, out.size());
    out.push_back(std::move(mat));
  }
}

// ---- OBJ ---------------------------------------------------------------------------------------

const std::set<std::string_view> kIgnoredObj = {
    "o",    "g",   "s",     "l",        "p",        "vp",  "cstype",     "deg",
    "bmat", "step", "curv", "curv2",    "surf",     "parm", "trim",      "hole",
    "scrv", "sp",  "end",   "con",      "mg",       "bevel", "c_interp", "d_interp",
    "lod",  "usemap", "maplib", "shadow_obj", "trace_obj", "ctech", "stech", "vw"};

struct IndexUse {
  int64_t max = 0;  // largest 1-based index a face used
  size_t line = 0;  // where it was first used
};

}  // namespace

std::string printable(std::string_view s, size_t max) {
  std::string out = "\"";
  static const char* hex = "0123456789abcdef";
  for (size_t i = 0; i < s.size(); ++i) {
    if (out.size() >= max + 1) {
      out += "...";
      break;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') {
      out += char(c);
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out + "\"";
}

namespace {

// A face as read: its corners in a shared list, its material (an index into the usemtl names,
// or -1) and its line.
struct Polygon {
  uint32_t first, count;
  int32_t material;
  size_t line;
};

// Faces as triangles: quads split along the shorter diagonal (as tinyobjloader splits them, so
// meshes triangulate as they did), larger polygons fanned from their first corner.
void triangulate(const std::vector<Polygon>& polygons, const std::vector<ObjCorner>& corners,
                 const std::vector<int32_t>& resolved, ObjData* out) {
  for (const Polygon& p : polygons) {
    const ObjCorner* c = &corners[p.first];
    const int32_t mat = p.material < 0 ? -1 : resolved[size_t(p.material)];
    const auto tri = [&](int a, int b, int d) { out->triangles.push_back({{c[a], c[b], c[d]}, mat}); };
    if (p.count == 4) {
      const vec3 d02 = out->positions[c[2].v] - out->positions[c[0].v];
      const vec3 d13 = out->positions[c[3].v] - out->positions[c[1].v];
      if (glm::dot(d02, d02) < glm::dot(d13, d13)) {
        tri(0, 1, 2);
        tri(0, 2, 3);
      } else {
        tri(0, 1, 3);
        tri(1, 2, 3);
      }
    } else {
      for (uint32_t k = 1; k + 1 < p.count; ++k) tri(0, int(k), int(k + 1));
    }
  }
}

}  // namespace

ObjData read_obj_file(const fs::path& file, size_t max_triangles,
                      std::vector<std::string>* warnings, size_t max_line) {
  const std::string text = read_all(file, max_line);
  ObjData out;
  std::map<std::string, size_t, std::less<>> by_name;
  std::set<fs::path> libraries;
  std::vector<std::string> used_names;  // usemtl names, resolved once every library is read
  std::vector<size_t> used_lines;
  size_t texcoords = 0;
  IndexUse use_v, use_t, use_n;

  std::vector<ObjCorner> corners;
  std::vector<Polygon> polygons;
  size_t triangles = 0;
  int32_t current = -1;

  // Resolves a face index against the count so far; positive forward references are checked
  // against the final count once the file is read.
  const auto index = [&](size_t line, std::string_view t, size_t count, IndexUse& use,
                         const char* what) -> uint32_t {
    int64_t i = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), i);
    if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
      fail(file, line, std::string(what) + " index is not an integer: " + printable(t));
    if (i == 0) fail(file, line, std::string(what) + " index 0 (OBJ indices start at 1)");
    if (i < 0) {
      if (-i > int64_t(count))
        fail(file, line,
             std::string(what) + " index " + std::to_string(i) + " reaches before the first " +
                 what + " (" + std::to_string(count) + " so far)");
      return uint32_t(int64_t(count) + i);
    }
    if (i >= int64_t(ObjData::kNone)) fail(file, line, std::string(what) + " index too large");
    if (i > use.max) use = {i, line};
    return uint32_t(i - 1);
  };

  Statements statements{text};
  std::string_view key;
  Tokens tok;
  while (statements.next(key, tok)) {
    const size_t line_no = statements.line;
    if (key == "v") {
      const std::vector<float> c = read_floats(file, line_no, tok, 3, 7, "v");
      if (out.positions.size() + 1 >= ObjData::kNone) fail(file, line_no, "too many vertices");
      out.positions.emplace_back(c[0], c[1], c[2]);
    } else if (key == "vn") {
      const std::vector<float> c = read_floats(file, line_no, tok, 3, 3, "vn");
      if (out.normals.size() + 1 >= ObjData::kNone) fail(file, line_no, "too many normals");
      out.normals.emplace_back(c[0], c[1], c[2]);
    } else if (key == "vt") {
      read_floats(file, line_no, tok, 1, 3, "vt");
      ++texcoords;
    } else if (key == "f") {
      const uint32_t first = uint32_t(corners.size());
      for (std::string_view t; tok.next(t);) {
        const size_t s1 = t.find('/');
        const size_t s2 = s1 == std::string_view::npos ? s1 : t.find('/', s1 + 1);
        if (s2 != std::string_view::npos && t.find('/', s2 + 1) != std::string_view::npos)
          fail(file, line_no, "face corner " + printable(t) + " has more than three parts");
        ObjCorner c{};
        c.v = index(line_no, t.substr(0, s1), out.positions.size(), use_v, "vertex");
        c.n = ObjData::kNone;
        if (s1 != std::string_view::npos) {
          const std::string_view vt = t.substr(s1 + 1, s2 == std::string_view::npos ? s2 : s2 - s1 - 1);
          if (!vt.empty()) index(line_no, vt, texcoords, use_t, "texture coordinate");
          if (s2 != std::string_view::npos)
            c.n = index(line_no, t.substr(s2 + 1), out.normals.size(), use_n, "normal");
        }
        corners.push_back(c);
      }
      const uint32_t count = uint32_t(corners.size() - first);
      if (count < 3)
        fail(file, line_no, "a face needs at least 3 vertices, got " + std::to_string(count));
      triangles += count - 2;
      if (triangles > max_triangles)
        fail(file, line_no, "more than " + std::to_string(max_triangles) + " triangles");
      polygons.push_back({first, count, current, line_no});
    } else if (key == "usemtl") {
      const std::string_view name = trim(tok.rest);
      if (name.empty()) fail(file, line_no, "usemtl needs a material name");
      const auto it = std::find(used_names.begin(), used_names.end(), name);
      current = int32_t(it - used_names.begin());
      if (it == used_names.end()) {
        used_names.emplace_back(name);
        used_lines.push_back(line_no);
      }
    } else if (key == "mtllib") {
      for (std::string_view t; tok.next(t);) {
        const fs::path lib = (file.parent_path() / fs::path(std::string(t))).lexically_normal();
        if (!libraries.insert(lib).second) continue;
        std::error_code ec;
        if (!fs::is_regular_file(lib, ec)) {
          if (warnings)
            warnings->push_back(file.string() + ":" + std::to_string(line_no) +
                                ": material library not found: " + lib.string());
          continue;
        }
        try {
          read_mtl(lib, out.materials, by_name, warnings, max_line);
        } catch (const SceneError& e) {
          fail(file, line_no, e.what());
        }
      }
    } else if (!kIgnoredObj.count(key)) {
      fail(file, line_no, "unknown statement " + printable(key));
    }
  }

  const auto check = [&](const IndexUse& use, size_t count, const char* what, const char* plural) {
    if (use.max > int64_t(count))
      fail(file, use.line,
           std::string("face refers to ") + what + " " + std::to_string(use.max) +
               ", but the file has " + std::to_string(count) + " " + plural);
  };
  check(use_v, out.positions.size(), "vertex", "vertices");
  check(use_t, texcoords, "texture coordinate", "texture coordinates");
  check(use_n, out.normals.size(), "normal", "normals");

  std::vector<int32_t> resolved(used_names.size(), -1);
  for (size_t i = 0; i < used_names.size(); ++i) {
    const auto it = by_name.find(used_names[i]);
    if (it != by_name.end())
      resolved[i] = int32_t(it->second);
    else if (warnings)
      warnings->push_back(file.string() + ":" + std::to_string(used_lines[i]) + ": material " +
                          printable(used_names[i]) + " is not defined in any material library");
  }

  out.triangles.reserve(triangles);
  triangulate(polygons, corners, resolved, &out);
  return out;
}

}  // namespace sel
