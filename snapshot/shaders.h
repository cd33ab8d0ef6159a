// GLSL of the snapshot's passes. The shading mirrors tracer/bsdf.h for direct light (the same
// plastic and metal lobes: kd / pi + ks D G2 / (4 cos_o cos_i), GGX with the height-correlated
// Smith term) with the lighting model of preview_lights.h; see snapshot/README.md.
#pragma once

namespace sel::shaders {

// Every pass's colour goes through finite_radiance: NaN to 0 and at most 1e30, so a preview of
// emitters near FLT_MAX (a 1e38 light over 1e12 of area) stays finite, even where the
// reflective pass adds its share to the deferred one.
inline const char* kHeader =
    "#version 450 core\nuniform vec3 eye;\n"
    "vec3 finite_radiance(vec3 c) {\n"
    "  bvec3 bad = isnan(c);\n"
    "  c = min(c, vec3(1.0e30));\n"
    "  return vec3(bad.x ? 0.0 : c.x, bad.y ? 0.0 : c.y, bad.z ? 0.0 : c.z);\n"
    "}\n";

// The pixel's ray as CameraBasis::direction builds it (GL's y is up, raster y down), and the
// point at linear view depth `depth` along it.
inline const char* kPixelRay = R"(
uniform vec3 cam_forward;
uniform vec3 cam_right;
uniform vec3 cam_up;
uniform vec2 cam_scale;  // tan(fov / 2) * aspect, tan(fov / 2)
uniform vec2 viewport;   // of the main image
vec3 pixel_ray(vec2 frag) {
  vec2 ndc = 2.0 * frag / viewport - 1.0;
  return cam_forward + ndc.x * cam_scale.x * cam_right + ndc.y * cam_scale.y * cam_up;
}
vec3 pixel_point(vec3 dir, float depth) { return eye + dir * (depth / dot(dir, cam_forward)); }
)";

// glTF alpha masks (Material::alpha_cutoff): every pass that decides what is there (G-buffer,
// visibility, shadow maps, environment and mirror) discards the fragments the tracer's filter
// refuses. MASKED programs are compiled and used only for meshes with a masked material, since
// a shader that can discard loses llvmpipe's early depth test. Level 0 of the colour texture,
// with its magnification filter, as Texture::sample_alpha filters it: a mip level's averaged
// alpha would grow or shrink the holes with distance, where the tracer's do not.
inline const char* kAlphaMask = R"(
#ifdef MASKED
uniform sampler2D alpha_map;  // the colour texture (white where there is none)
uniform float alpha_factor;   // the base colour factor's alpha
uniform float alpha_cutoff;   // < 0: this draw's material is opaque
// BLEND (Material::alpha_blend) as coverage: the cutoff is a 4x4 ordered dither's threshold,
// so alpha a keeps a of the pixels, which the saliency's coarse levels see as a mix.
uniform int alpha_dither;
const float kBayer[16] = float[16](0.0, 8.0, 2.0, 10.0, 12.0, 4.0, 14.0, 6.0,
                                   3.0, 11.0, 1.0, 9.0, 15.0, 7.0, 13.0, 5.0);
void alpha_test(vec2 uv) {
  float cut = alpha_cutoff;
  if (alpha_dither != 0) {
    ivec2 q = ivec2(gl_FragCoord.xy) & 3;
    cut = (kBayer[q.y * 4 + q.x] + 0.5) / 16.0;
  }
  if (alpha_factor * textureLod(alpha_map, uv, 0.0).a < cut) discard;
}
#endif
)";

// The G-buffer pass's geometry, kept to what llvmpipe must interpolate per triangle (its cost
// in the 750k-triangle kitchen): depth, and only where they are needed the previous clip
// position (MOTION: something moves this frame), the mesh normal (NORMALS: the mesh has
// them) and the uv (TEXTURED: the mesh has uvs and a textured material); the fragment rebuilds
// its point from the depth. On a still Cornell frame the two
// unused varyings and their targets cost the pass 3 of its 6 ms. The reflective pass tests
// depth EQUAL against this pass, so both compute gl_Position alike: invariant.
inline const char* kGbufferVertex = R"(
layout(location = 0) in vec3 position;  // relative to the object's local origin
layout(location = 1) in vec3 normal;
layout(location = 2) in vec2 uv;
uniform mat3 normal_matrix;
uniform mat4 model_view;       // view * model, both made in double on the CPU
uniform mat4 model_view_proj;
uniform mat4 prev_clip_from_object;  // previous view_proj * previous model
out float view_depth;
#ifdef MOTION
out vec4 prev_clip;
#endif
#ifdef NORMALS
out vec3 world_normal;
#endif
#ifdef TEXTURED
out vec2 tex_uv;
#endif
#if defined(NORMALS) && defined(TEXTURED)
// Mesh::tangents (0 where the mesh has none, which leaves the normal map unused), to world
// space by the model's linear part.
layout(location = 3) in vec4 tangent;
uniform mat3 tangent_matrix;
out vec4 world_tangent;
#endif
invariant gl_Position;
void main() {
  gl_Position = model_view_proj * vec4(position, 1.0);
  view_depth = -(model_view * vec4(position, 1.0)).z;
#ifdef TEXTURED
  tex_uv = uv;
#endif
#if defined(NORMALS) && defined(TEXTURED)
  world_tangent = vec4(tangent_matrix * tangent.xyz, tangent.w);
#endif
#ifdef MOTION
  prev_clip = prev_clip_from_object * vec4(position, 1.0);
#endif
#ifdef NORMALS
  world_normal = normal_matrix * normal;
#endif
}
)";

// Geometry for the forward and reflective passes: world position and normal, and a clip plane
// for the mirrored pass.
inline const char* kSurfaceVertex = R"(
layout(location = 0) in vec3 position;  // relative to the object's local origin
layout(location = 1) in vec3 normal;
uniform mat4 model;
uniform mat3 normal_matrix;
uniform mat4 model_view_proj;
uniform vec4 clip_plane;  // world-space plane; points with dot(clip_plane, p) < 0 are clipped
out vec3 world_pos;
out vec3 world_normal;
#ifdef MASKED
layout(location = 2) in vec2 uv;
out vec2 tex_uv;
#endif
invariant gl_Position;
void main() {
#ifdef MASKED
  tex_uv = uv;
#endif
  vec4 world = model * vec4(position, 1.0);
  gl_Position = model_view_proj * vec4(position, 1.0);
  gl_ClipDistance[0] = dot(clip_plane, world);
  world_pos = world.xyz;
  world_normal = normal_matrix * normal;
}
)";

// Normals as the tracer takes them: the geometric normal's front from the winding, mesh normals
// flipped to agree with it, and shading on the side the viewer is on.
inline const char* kSurfaceNormals = R"(
uniform bool has_normals;
void surface_normals(vec3 p, vec3 interpolated, out vec3 ns, out bool front) {
  vec3 wo = normalize(eye - p);
  vec3 ng = normalize(cross(dFdx(p), dFdy(p)));
  if (dot(ng, wo) < 0.0) ng = -ng;
  front = gl_FrontFacing;
  vec3 n = ng;
  if (has_normals) {
    vec3 s = normalize(interpolated);
    if (dot(s, ng) < 0.0) s = -s;  // agreeing with the viewer-side geometric normal
    if (!any(isnan(s))) n = s;
  }
  ns = n;
}
)";

// The G-buffer's targets, integer so that every code is exact:
//   0 (RG32UI): the face code, face * 2 + front, with the face numbered across the scene
//     (objects in order, each one's triangles as its index buffer has them; the CPU finds the
//     object id from it), or kBackgroundCode; and the linear view depth's bits.
//   1 (RG32F, MOTION only): screen motion in raster pixels, x right, y down. A frame where
//     nothing moves has none: its motion is zero without being drawn.
//   2 (R32UI, NORMALS only): the interpolated mesh normal, octahedral in two snorm16 halves
//     (kNoNormal where it has no direction). The deferred pass reads it only for faces of
//     meshes with normals, so the other meshes leave it unwritten.
//   3 (RGBA32UI, TEXTURED only): the textures' linear colours at the pixel, the colour map's
//     (multiplying the material's colour) and the emission map's, as six halves (x: r g,
//     y: b and emission r, z: emission g b). Sampled here, where the uv's derivatives pick the
//     mip level; read by the deferred pass only for faces whose material has a texture.
// The deferred pass makes the normals for the quarter of the pixels it shades: a geometric
// normal from dFdx/dFdy here cost 3 ms of a 900x900 Cornell frame.
inline const char* kGbufferCodes = R"(
const uint kBackgroundCode = 0xffffffffu;
const uint kNoNormal = 0x80008000u;  // -32768 twice: packSnorm2x16 never makes it
vec2 sign_not_zero(vec2 v) { return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0); }
uint encode_normal(vec3 n) {
  float l1 = abs(n.x) + abs(n.y) + abs(n.z);
  if (!(l1 > 0.0) || isinf(l1)) return kNoNormal;
  vec2 p = n.xy / l1;
  if (n.z < 0.0) p = (1.0 - abs(p.yx)) * sign_not_zero(p);
  return packSnorm2x16(p);
}
vec3 decode_normal(uint e) {
  vec2 p = unpackSnorm2x16(e);
  vec3 n = vec3(p, 1.0 - abs(p.x) - abs(p.y));
  if (n.z < 0.0) n.xy = (1.0 - abs(n.yx)) * sign_not_zero(n.xy);
  return normalize(n);
}
)";

inline const char* kGbufferFragment = R"(
in float view_depth;
uniform uint face_base;  // the draw's first face: gl_PrimitiveID restarts with every draw
layout(location = 0) out uvec2 out_surface;
#ifdef MOTION
in vec4 prev_clip;
layout(location = 1) out vec2 out_motion;
#endif
#ifdef NORMALS
in vec3 world_normal;
layout(location = 2) out uint out_normal;
#endif
#ifdef TEXTURED
in vec2 tex_uv;
uniform sampler2D colour_map;    // a white texel where the material has none
uniform sampler2D emission_map;
uniform sampler2D metal_rough_map;
uniform bool has_metal_rough;
layout(location = 3) out uvec4 out_texture;
#endif
#if defined(NORMALS) && defined(TEXTURED)
in vec4 world_tangent;
uniform sampler2D normal_map;
uniform float normal_scale;  // 0: the material has no normal map
uniform float tangent_hand;  // -1 where the model matrix mirrors
#endif
void main() {
  uint face = face_base + uint(gl_PrimitiveID);
  out_surface = uvec2(face * 2u + (gl_FrontFacing ? 1u : 0u), floatBitsToUint(view_depth));
#ifdef MOTION
  vec2 prev = (prev_clip.xy / prev_clip.w * 0.5 + 0.5) * viewport;
  vec2 m = gl_FragCoord.xy - prev;  // window space, y up
  out_motion = vec2(m.x, -m.y);     // raster space, y down
#endif
#if defined(NORMALS) && defined(TEXTURED)
  // A normal map (Material::normal_texture) bends the normal as the tracer's mapped_normal
  // does: the texel's tangent-space normal, x and y times the scale, in the frame (T, w N x T,
  // N); tangent_hand flips w where the model matrix mirrors.
  vec3 nn = world_normal;
  if (normal_scale != 0.0) {
    vec3 n = normalize(world_normal);
    vec3 t = world_tangent.xyz - n * dot(n, world_tangent.xyz);
    if (dot(t, t) > 1e-20) {
      t = normalize(t);
      vec3 b = (world_tangent.w < 0.0 ? -tangent_hand : tangent_hand) * cross(n, t);
      vec3 c = texture(normal_map, tex_uv).xyz * 2.0 - 1.0;
      vec3 m = c.x * normal_scale * t + c.y * normal_scale * b + c.z * n;
      if (dot(m, m) > 1e-20) nn = m;
    }
  }
  out_normal = encode_normal(nn);
#elif defined(NORMALS)
  out_normal = encode_normal(world_normal);
#endif
#ifdef TEXTURED
  vec3 c = texture(colour_map, tex_uv).rgb, e = texture(emission_map, tex_uv).rgb;
  // Metallic, roughness; only materials with the map pay its fetch.
  vec2 mr = has_metal_rough ? texture(metal_rough_map, tex_uv).bg : vec2(1.0);
  out_texture = uvec4(packHalf2x16(c.rg), packHalf2x16(vec2(c.b, e.r)), packHalf2x16(e.gb),
                      packHalf2x16(mr));
#endif
#ifdef MASKED  // last: the texture reads above need their neighbours' uvs for derivatives
  alpha_test(tex_uv);
#endif
}
)";

// The G-buffer's background, drawn last over the pixels no object covered (depth EQUAL to the
// cleared far value) instead of clearing the targets first: on llvmpipe a clear of a 900x900
// RGBA32F target costs ~2 ms, a full-screen pass that early depth testing rejects almost
// everywhere well under 1 ms.
inline const char* kBackgroundFragment = R"(
layout(location = 0) out uvec2 out_surface;
layout(location = 1) out vec2 out_motion;
void main() {
  out_surface = uvec2(kBackgroundCode, 0x7f800000u);  // depth +inf
  out_motion = vec2(0.0);
}
)";

// The visibility pass: the object id alone (with kGbufferVertex, so that it covers the pixels
// the G-buffer does).
inline const char* kIdFragment = R"(
uniform uint object_id;
layout(location = 0) out uvec2 out_surface;
#ifdef MASKED
in vec2 tex_uv;
#endif
void main() {
  out_surface = uvec2(object_id, 0u);
#ifdef MASKED
  alpha_test(tex_uv);
#endif
}
)";

inline const char* kDepthVertex = R"(
layout(location = 0) in vec3 position;
uniform mat4 model_view_proj;
#ifdef MASKED
layout(location = 2) in vec2 uv;
out vec2 tex_uv;
#endif
void main() {
  gl_Position = model_view_proj * vec4(position, 1.0);
#ifdef MASKED
  tex_uv = uv;
#endif
}
)";

// Shadow maps of masked meshes (the others have no fragment shader at all).
inline const char* kDepthMaskedFragment = R"(
in vec2 tex_uv;
void main() { alpha_test(tex_uv); }
)";

// Materials, and the direct light with shadows, the ambient term and emission.
// llvmpipe runs both sides of a branch when its pixels disagree, so glass and mirrors, which
// few pixels have, are shaded in a pass of their own (kReflection) rather than in this code.
inline const char* kLighting = R"(
const float PI = 3.14159265358979;
struct MaterialGpu {
  vec4 kd_type;         // type: 0 plastic, 1 metal, 2 glass, 3 mirror, 4 light
  vec4 ks_alpha;
  vec4 kt_ior;
  vec4 emission_sides;  // w: 1 if two-sided
};
// Emitters: position (the shadow apex) and range, normal and area, radiance and 1 if two-sided,
// params x: 0 sphere, 1 panel. Point and spot: position and range, axis and cos_outer,
// intensity and cos_inner, params x: 2. Directional: direction and its shadow's normal offset
// (world units) in normal_area, irradiance in radiance_sides, params x: 3. params y: the shadow
// layer (cube index, or sun map layer for directional), z: the cube map's near plane.
struct LightGpu {
  vec4 position_range;
  vec4 normal_area;
  vec4 radiance_sides;
  vec4 params;
};
// Four RGBA32F texels per material, a texture buffer (see snapshot.cpp's material_buffer).
uniform samplerBuffer material_texels;
MaterialGpu material_at(uint i) {
  int t = int(i) * 4;
  return MaterialGpu(texelFetch(material_texels, t), texelFetch(material_texels, t + 1),
                     texelFetch(material_texels, t + 2), texelFetch(material_texels, t + 3));
}
uniform samplerBuffer light_texels;  // four texels per light, as LightGpu
LightGpu light_at(int i) {
  int t = i * 4;
  return LightGpu(texelFetch(light_texels, t), texelFetch(light_texels, t + 1),
                  texelFetch(light_texels, t + 2), texelFetch(light_texels, t + 3));
}
uniform int light_count;
uniform vec3 ambient;
uniform float min_alpha;
uniform samplerCubeArrayShadow shadow_maps;
uniform float shadow_texel;  // a texel's size at unit distance along the face axis: 2 / res
// The lights come sorted by kind: [0, emitter_end) emitters, [emitter_end, point_end) point
// and spot lights (POINT_LIGHTS), [point_end, light_count) directional ones (SUN_LIGHTS).
// Each kind has its loop, and a kind absent from the frame is compiled out: llvmpipe runs both
// sides of a branch, so one loop with a branch per kind cost Cornell's shading 30 % and the
// corridor's 50 % more, with emitters alone.
uniform int emitter_end;
uniform int point_end;
#ifdef SUN_LIGHTS
// Directional lights' orthographic maps, one layer each, and the matrices from world space to
// their (s, t, reversed depth) in [0, 1] (snapshot.cpp's sun_map).
uniform sampler2DArrayShadow sun_maps;
uniform mat4 sun_from_world[64];  // SnapshotOptions::kMaxLights
#endif

// One bilinear comparison tap (2x2 texels, filtered by the sampler): four taps a texel apart
// cost 8 ms more of a 900x900 Cornell frame.
float shadow(LightGpu l, vec3 p, vec3 n) {
  vec3 d = p - l.position_range.xyz;
  float m = max(abs(d.x), max(abs(d.y), abs(d.z)));
  d += n * (1.5 * shadow_texel * m);  // normal offset against acne on slopes
  m = max(abs(d.x), max(abs(d.y), abs(d.z)));
  // Reversed Z: stored depth near / z; the receiver counts as lit up to 0.2 % behind it.
  return texture(shadow_maps, vec4(d, l.params.y), l.params.z / (m * 0.998));
}

#ifdef SUN_LIGHTS
// Outside the map is its border, far (0): lit.
float sun_shadow(LightGpu l, vec3 p, vec3 n) {
  int k = int(l.params.y);
  vec4 s = sun_from_world[k] * vec4(p + n * l.normal_area.w, 1.0);
  return texture(sun_maps, vec4(s.xy, float(k), s.z + 0.002));
}
#endif

// scene.h's spot_falloff (Blender's): cos times a smoothstep between the outer cone and
// cos_full; 1 for lights without a cone (cos_outer < -1).
float spot_falloff(float c, float cos_full, float cos_outer) {
  float span = cos_full - cos_outer;
  float t = span > 1e-6 ? (c - cos_outer) / span : (c >= cos_outer ? 1.0 : 0.0);
  t = clamp(t, 0.0, 1.0);
  return cos_outer < -1.5 ? 1.0 : t * t * (3.0 - 2.0 * t) * c;
}

// tracer/bsdf.h's smooth_lobes: f * cos_i of the diffuse and GGX lobes.
vec3 lobes(vec3 kd, vec3 ks, float alpha, vec3 n, vec3 wo, vec3 wi) {
  float woz = dot(n, wo), wiz = dot(n, wi);
  if (woz <= 0.0 || wiz <= 0.0) return vec3(0.0);
  vec3 h = wo + wi;
  float hz = dot(h, n) / length(h);
  float a2 = alpha * alpha;
  float dd = hz * hz * (a2 - 1.0) + 1.0;
  float D = a2 / (PI * dd * dd);
  float lo = 0.5 * (-1.0 + sqrt(1.0 + a2 * max(1.0 - woz * woz, 0.0) / (woz * woz)));
  float li = 0.5 * (-1.0 + sqrt(1.0 + a2 * max(1.0 - wiz * wiz, 0.0) / (wiz * wiz)));
  return kd * (wiz / PI) + ks * (D / (1.0 + lo + li) * 0.25 / woz);
}

// (1 - (d / range)^4)^2 of x = (d / range)^2 (preview_lights.h, "Range").
float range_fade(float x) { return (1.0 - x * x) * (1.0 - x * x); }

vec3 direct(vec3 p, vec3 n, vec3 wo, vec3 kd, vec3 ks, float alpha) {
  vec3 sum = vec3(0.0);
  for (int i = 0; i < emitter_end; ++i) {  // L A cos_l cos / (d^2 + A / pi)
    LightGpu l = light_at(i);
    vec3 d = l.position_range.xyz - p;
    float d2 = dot(d, d);
    float r2 = l.position_range.w * l.position_range.w;
    if (d2 >= r2) continue;
    vec3 wi = d * inversesqrt(d2);
    if (dot(n, wi) <= 0.0) continue;
    float cos_l = l.params.x > 0.5 ? dot(l.normal_area.xyz, -wi) : 0.25;
    if (l.radiance_sides.w > 0.5) cos_l = abs(cos_l);
    if (cos_l <= 0.0) continue;
    float fade = range_fade(d2 / r2);
    vec3 e = l.radiance_sides.rgb * (l.normal_area.w * cos_l * fade / (d2 + l.normal_area.w / PI));
    float v = shadow(l, p, n);
    if (v <= 0.0) continue;
    sum += lobes(kd, ks, alpha, n, wo, wi) * e * v;
  }
#ifdef POINT_LIGHTS
  for (int i = emitter_end; i < point_end; ++i) {  // I falloff cos / d^2
    LightGpu l = light_at(i);
    vec3 d = l.position_range.xyz - p;
    float d2 = dot(d, d);
    float r2 = l.position_range.w * l.position_range.w;
    if (d2 >= r2) continue;
    vec3 wi = d * inversesqrt(d2);
    if (dot(n, wi) <= 0.0) continue;
    float g = spot_falloff(dot(l.normal_area.xyz, -wi), l.radiance_sides.w, l.normal_area.w);
    if (g <= 0.0) continue;
    float fade = range_fade(d2 / r2);
    float v = shadow(l, p, n);
    if (v <= 0.0) continue;
    sum += lobes(kd, ks, alpha, n, wo, wi) * l.radiance_sides.rgb * (g * fade / d2 * v);
  }
#endif
#ifdef SUN_LIGHTS
  for (int i = point_end; i < light_count; ++i) {  // E cos, no distance
    LightGpu l = light_at(i);
    vec3 wi = -l.normal_area.xyz;
    if (dot(n, wi) <= 0.0) continue;
    float v = sun_shadow(l, p, n);
    if (v <= 0.0) continue;
    sum += lobes(kd, ks, alpha, n, wo, wi) * l.radiance_sides.rgb * v;
  }
#endif
  return sum;
}

// Emission, and for plastic and metal the direct light and the ambient term. `tex` and
// `tex_emission` are the textures' colours (white where there are none): the colour map scales
// plastic's kd and metal's ks (plastic's specular stays white), as reflectances() says.
// mr: the metallic-roughness map's blue and green at the pixel (1, 1 without one), which a
// glTF blend's entry (type 5, gpu_blend_material: base colour, then specularity, metallic and
// perceptual roughness) turns into kd and ks as the tracer's blend_at does for its opaque part.
vec3 shade_opaque(vec3 p, vec3 n, bool front, uint material, vec3 wo, vec3 tex,
                  vec3 tex_emission, vec2 mr) {
  MaterialGpu m = material_at(material);
  vec3 c = vec3(0.0);
  if (front || m.emission_sides.w > 0.5) c += m.emission_sides.rgb * tex_emission;
  if (m.kd_type.w > 4.5) {
    vec3 base = clamp(m.kd_type.rgb * tex, 0.0, 1.0);
    float s = m.ks_alpha.x;
    float metal = clamp(m.ks_alpha.y * mr.x, 0.0, 1.0);
    float r = clamp(m.ks_alpha.z * mr.y, 0.0, 1.0);
    vec3 kd = base * (1.0 - s) * (1.0 - metal);
    vec3 ks = vec3(s * (1.0 - metal)) + base * metal;
    c += direct(p, n, wo, kd, ks, max(r * r, min_alpha));
    c += (kd + ks) * ambient;
  } else if (m.kd_type.w < 1.5) {
    vec3 kd = m.kd_type.rgb * tex;
    vec3 ks = m.kd_type.w > 0.5 ? m.ks_alpha.rgb * tex : m.ks_alpha.rgb;
    c += direct(p, n, wo, kd, ks, max(m.ks_alpha.w, min_alpha));
    c += (kd + ks) * ambient;
  }
  return c;
}
)";

// Glass and mirrors from the environment cube map, or the planar mirror's image.
inline const char* kReflection = R"(
uniform samplerCube environment;
uniform bool has_environment;

float fresnel(float cos_i, float eta) {
  float sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
  if (sin2_t >= 1.0) return 1.0;
  float cos_t = sqrt(1.0 - sin2_t);
  float rp = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
  float rs = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
  return 0.5 * (rp * rp + rs * rs);
}

vec3 env(vec3 dir) { return has_environment ? texture(environment, dir).rgb : ambient; }

// n on the viewer's side; `mirror` is the planar mirror's image at this pixel when there is one.
// Emission is shade_opaque's.
vec3 shade_reflective(vec3 n, bool front, uint material, vec3 wo, bool has_mirror, vec3 mirror) {
  MaterialGpu m = material_at(material);
  int type = int(m.kd_type.w);
  vec3 c = vec3(0.0);
  if (type == 3) {
    c += m.ks_alpha.rgb * (has_mirror ? mirror : env(reflect(-wo, n)));
  } else if (type == 2) {
    float eta = front ? m.kt_ior.w : 1.0 / m.kt_ior.w;
    float f = fresnel(dot(n, wo), eta);
    vec3 t = refract(-wo, n, 1.0 / eta);
    c += f * env(reflect(-wo, n));
    if (f < 1.0) c += (1.0 - f) * m.kt_ior.rgb * env(t);
  }
  return c;
}
)";

inline const char* kForwardFragment = R"(
in vec3 world_pos;
in vec3 world_normal;
#ifdef MASKED
in vec2 tex_uv;
#endif
uniform uint material;
layout(location = 0) out vec4 out_colour;
void main() {
  vec3 ns;
  bool front;
  surface_normals(world_pos, world_normal, ns, front);
  vec3 wo = normalize(eye - world_pos);
  out_colour = vec4(finite_radiance(shade_opaque(world_pos, ns, front, material, wo, vec3(1.0),
                                                 vec3(1.0), vec2(1.0)) +
                                    shade_reflective(ns, front, material, wo, false, vec3(0.0))),
                    1.0);
#ifdef MASKED  // last: surface_normals' derivatives need every fragment of the quad
  alpha_test(tex_uv);
#endif
}
)";

// Glass and mirror pixels, drawn over the deferred pass's result (added) with depth EQUAL.
inline const char* kReflectiveFragment = R"(
in vec3 world_pos;
in vec3 world_normal;
uniform uint material;
uniform uint object_id;
uniform uint mirror_object;  // object id + 1 of the planar mirror drawn this frame, or 0
uniform sampler2D mirror_image;
layout(location = 0) out vec4 out_colour;
void main() {
  vec3 ns;
  bool front;
  surface_normals(world_pos, world_normal, ns, front);
  bool has_mirror = object_id == mirror_object;
  vec3 mirror = has_mirror ? texelFetch(mirror_image, ivec2(gl_FragCoord.xy), 0).rgb : vec3(0.0);
  out_colour = vec4(finite_radiance(shade_reflective(ns, front, material,
                                                     normalize(eye - world_pos), has_mirror,
                                                     mirror)),
                    0.0);
}
)";

inline const char* kFullscreenVertex = R"(
void main() {
  vec2 p = vec2(float((gl_VertexID & 1) * 4 - 1), float((gl_VertexID & 2) * 2 - 1));
  gl_Position = vec4(p, 0.0, 1.0);
}
)";

// Shading one pixel from the G-buffer (the geometry was drawn once, in the first pass). The
// normals as kSurfaceNormals makes them, the geometric one from the face's world-space normal.
inline const char* kDeferredShade = R"(
// Per face in the G-buffer's numbering (a texture buffer): the world-space geometric normal
// (unit length) and material * 4, + 2 if the G-buffer holds its textures' colours, + 1 if its
// mesh has normals.
uniform samplerBuffer faces;
uniform usampler2D surface;  // face code, depth bits
uniform usampler2D normals;  // encoded mesh normal (meshes with normals only)
#ifdef TEXTURED
uniform usampler2D texture_colours;  // kGbufferCodes' target 3 (textured faces only)
#endif
uniform vec3 background;
vec4 shade_pixel(ivec2 px) {
  uvec2 b = texelFetch(surface, px, 0).xy;
  uint code = b.x;
  if (code == kBackgroundCode) return vec4(finite_radiance(background), 0.0);
  vec3 dir = pixel_ray(vec2(px) + 0.5);
  vec3 p = pixel_point(dir, uintBitsToFloat(b.y));
  vec3 wo = normalize(-dir);
  vec4 f = texelFetch(faces, int(code >> 1));
  uint face_code = uint(f.w);
  vec3 n = dot(f.xyz, wo) < 0.0 ? -f.xyz : f.xyz;
  if ((face_code & 1u) == 1u) {
    uint e = texelFetch(normals, px, 0).x;
    if (e != kNoNormal) {
      vec3 sn = decode_normal(e);
      if (dot(sn, n) < 0.0) sn = -sn;  // agreeing with the viewer-side geometric normal
      n = sn;
    }
  }
  vec3 tex = vec3(1.0), tex_emission = vec3(1.0);
  vec2 mr = vec2(1.0);
#ifdef TEXTURED  // a frame without textures compiles the fetch out (llvmpipe runs both sides)
  if ((face_code & 2u) != 0u) {
    uvec4 t = texelFetch(texture_colours, px, 0);
    vec2 by = unpackHalf2x16(t.y);
    tex = vec3(unpackHalf2x16(t.x), by.x);
    tex_emission = vec3(by.y, unpackHalf2x16(t.z));
    mr = unpackHalf2x16(t.w);
  }
#endif
  return vec4(finite_radiance(shade_opaque(p, n, (code & 1u) == 1u, face_code >> 2, wo, tex,
                                           tex_emission, mr)),
              1.0);
}
)";

// Full screen: every pixel (step 1), or one in four, the even ones, into a half-size target
// (step 2) that the CPU fills in from (snapshot.cpp).
inline const char* kDeferredFragment = R"(
uniform int step;
layout(location = 0) out vec4 out_colour;
void main() {
  out_colour = shade_pixel(min(ivec2(gl_FragCoord.xy) * step, ivec2(viewport) - 1));
}
)";

// The pixels the fill found no shaded neighbour for, as points: point k lands on texel
// (k mod width, k / width) of a small target and shades the pixel its attribute names.
inline const char* kFixupVertex = R"(
layout(location = 0) in ivec2 pixel;
uniform int target_width;
uniform vec2 target_size;
flat out ivec2 px;
void main() {
  vec2 t = vec2(gl_VertexID % target_width, gl_VertexID / target_width) + 0.5;
  gl_Position = vec4(2.0 * t / target_size - 1.0, 0.0, 1.0);
  px = pixel;
}
)";

inline const char* kFixupFragment = R"(
flat in ivec2 px;
layout(location = 0) out vec4 out_colour;
void main() { out_colour = shade_pixel(px); }
)";

}  // namespace sel::shaders
