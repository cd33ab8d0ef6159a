#!/usr/bin/env python3
"""Writes scenes/courtyard.glb: the bundled glTF 2.0 scene (no downloaded assets).

An open courtyard, 12 m square, that exercises what a user's own glTF file brings and the JSON
scenes do not: base-colour textures (stone tiles, bricks, planks, a striped ball) with repeat and
mirrored-repeat samplers, an emissive texture (a lit sign), the three KHR_lights_punctual kinds
(a low sun, a warm bulb, a spot on the crate), metal and plastic from metallic-roughness, a node
hierarchy, a spinning crate (rotation channel, LINEAR) and a camera dolly (translation
CUBICSPLINE, rotation LINEAR) over 48 frames at 24 fps. A second, static camera ("overview") is
there for --camera.

Pure Python (struct, zlib, json): the PNGs and the GLB container are written here. The output
is deterministic, and tests check that re-running this script reproduces the bundled file
byte for byte.

    python3 scenes/tools/make_gltf_scene.py            # writes scenes/courtyard.glb
    python3 scenes/tools/make_gltf_scene.py OUT.glb
"""

import json
import math
import os
import struct
import sys
import zlib

# ---- PNG -----------------------------------------------------------------------------------


def png_bytes(width, height, pixel):
    """An 8-bit RGB PNG of pixel(x, y) -> (r, g, b) in 0..255 (sRGB codes)."""
    raw = bytearray()
    for y in range(height):
        raw.append(0)  # filter: none
        for x in range(width):
            raw.extend(bytes(pixel(x, y)))

    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))

    ihdr = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr) +
            chunk(b"IDAT", zlib.compress(bytes(raw), 9)) + chunk(b"IEND", b""))


def hash01(x, y, seed):
    """A repeatable pseudo-random number in [0, 1) per integer cell."""
    h = (x * 374761393 + y * 668265263 + seed * 2147483647) & 0xFFFFFFFF
    h = ((h ^ (h >> 13)) * 1274126177) & 0xFFFFFFFF
    return ((h ^ (h >> 16)) & 0xFFFF) / 65536.0


def clamp8(v):
    return max(0, min(255, int(round(v))))


def stone_tiles(x, y):
    """128 px = one 1 m tile: four 50 cm stones with grout, each its own shade."""
    s, g = 64, 3
    cx, cy = x // s, y // s
    if x % s < g or y % s < g:
        return (96, 92, 86)
    t = 0.85 + 0.3 * hash01(cx, cy, 1) + 0.08 * (hash01(x, y, 2) - 0.5)
    return (clamp8(180 * t), clamp8(168 * t), clamp8(146 * t))


def bricks(x, y):
    """256 x 128 px = 2 m x 1 m of running-bond brick: 16 rows, each half a brick offset."""
    bh, bw, m = 16, 64, 2
    row = y // bh
    xo = x + (bw // 2 if row % 2 else 0)
    col = xo // bw
    if y % bh < m or xo % bw < m:
        return (200, 196, 188)
    t = 0.8 + 0.35 * hash01(col % 4, row, 3) + 0.06 * (hash01(x, y, 4) - 0.5)
    return (clamp8(150 * t), clamp8(70 * t), clamp8(48 * t))


def planks(x, y):
    """128 px square: five planks with grain lines, for the crate's faces."""
    pw = 128 // 5 + 1
    p = x // pw
    if x % pw < 2:
        return (60, 40, 22)
    grain = 0.5 + 0.5 * math.sin((y + 7 * p) * 0.35 + 3.0 * math.sin(x * 0.09 + p))
    t = 0.75 + 0.25 * hash01(p, 0, 5) + 0.12 * grain
    return (clamp8(176 * t), clamp8(122 * t), clamp8(70 * t))


def stripes(x, y):
    """64 x 32 px: six coloured gores around the ball (u) and a white cap band (v)."""
    colours = [(220, 40, 40), (250, 250, 245), (40, 90, 220),
               (250, 250, 245), (250, 200, 30), (250, 250, 245)]
    if y < 3 or y >= 29:
        return (250, 250, 245)
    return colours[(x * 6) // 64]


def sign(x, y):
    """128 x 64 px emission map: a bright border and three bars on black."""
    if x < 6 or x >= 122 or y < 6 or y >= 58:
        return (255, 230, 170)
    for i, (r, g, b) in enumerate([(255, 80, 40), (80, 255, 120), (60, 140, 255)]):
        if 16 <= y < 48 and 20 + 32 * i <= x < 44 + 32 * i:
            return (r, g, b)
    return (0, 0, 0)


# ---- geometry ------------------------------------------------------------------------------


def quad(w, h, u_repeat, v_repeat):
    """A w x h quad in the z = 0 plane facing +z, centred on the origin, uv tiled."""
    p = [(-w / 2, -h / 2, 0), (w / 2, -h / 2, 0), (w / 2, h / 2, 0), (-w / 2, h / 2, 0)]
    n = [(0, 0, 1)] * 4
    # uv (0,0) is the image's top-left: the quad's top edge gets v = 0.
    uv = [(0, v_repeat), (u_repeat, v_repeat), (u_repeat, 0), (0, 0)]
    return p, n, uv, [0, 1, 2, 0, 2, 3]


def box(sx, sy, sz):
    """A box centred on the origin, 24 vertices so each face has the whole texture."""
    p, n, uv, idx = [], [], [], []
    hx, hy, hz = sx / 2, sy / 2, sz / 2
    faces = [((1, 0, 0), (0, 0, -1), (0, 1, 0)), ((-1, 0, 0), (0, 0, 1), (0, 1, 0)),
             ((0, 1, 0), (1, 0, 0), (0, 0, -1)), ((0, -1, 0), (1, 0, 0), (0, 0, 1)),
             ((0, 0, 1), (1, 0, 0), (0, 1, 0)), ((0, 0, -1), (-1, 0, 0), (0, 1, 0))]
    for normal, right, up in faces:
        base = len(p)
        for a, b in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
            p.append(tuple(normal[i] * (hx, hy, hz)[i] + a * right[i] * (hx, hy, hz)[i] +
                           b * up[i] * (hx, hy, hz)[i] for i in range(3)))
            n.append(normal)
            uv.append(((a + 1) / 2, (1 - b) / 2))
        idx += [base, base + 1, base + 2, base, base + 2, base + 3]
    return p, n, uv, idx


def sphere(radius, segments, rings):
    """A uv sphere; u around (from +x towards -z), v from the north pole down."""
    p, n, uv, idx = [], [], [], []
    for r in range(rings + 1):
        theta = math.pi * r / rings
        for s in range(segments + 1):
            phi = 2 * math.pi * s / segments
            d = (math.sin(theta) * math.cos(phi), math.cos(theta), -math.sin(theta) * math.sin(phi))
            p.append(tuple(radius * c for c in d))
            n.append(d)
            uv.append((s / segments, r / rings))
    for r in range(rings):
        for s in range(segments):
            a = r * (segments + 1) + s
            b = a + segments + 1
            if r > 0:
                idx += [a, b, a + 1]
            if r < rings - 1:
                idx += [a + 1, b, b + 1]
    return p, n, uv, idx


# ---- orientation ---------------------------------------------------------------------------


def normalize(v):
    length = math.sqrt(sum(c * c for c in v))
    return tuple(c / length for c in v)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def quat_from_axes(x, y, z):
    """The unit quaternion (x, y, z, w) of the rotation whose columns are the axes x, y, z."""
    m00, m01, m02 = x[0], y[0], z[0]
    m10, m11, m12 = x[1], y[1], z[1]
    m20, m21, m22 = x[2], y[2], z[2]
    tr = m00 + m11 + m22
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        q = ((m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s, 0.25 * s)
    elif m00 > m11 and m00 > m22:
        s = math.sqrt(1.0 + m00 - m11 - m22) * 2
        q = (0.25 * s, (m01 + m10) / s, (m02 + m20) / s, (m21 - m12) / s)
    elif m11 > m22:
        s = math.sqrt(1.0 + m11 - m00 - m22) * 2
        q = ((m01 + m10) / s, 0.25 * s, (m12 + m21) / s, (m02 - m20) / s)
    else:
        s = math.sqrt(1.0 + m22 - m00 - m11) * 2
        q = ((m02 + m20) / s, (m12 + m21) / s, 0.25 * s, (m10 - m01) / s)
    return normalize(q)


def look_rotation(eye, target):
    """The rotation that makes a glTF camera or light at `eye` look along -z at `target`."""
    forward = normalize(tuple(t - e for t, e in zip(target, eye)))
    z = tuple(-c for c in forward)
    x = normalize(cross((0, 1, 0), z))
    y = cross(z, x)
    return quat_from_axes(x, y, z)


def axis_angle(axis, degrees):
    h = math.radians(degrees) / 2
    a = normalize(axis)
    return (a[0] * math.sin(h), a[1] * math.sin(h), a[2] * math.sin(h), math.cos(h))


# ---- glTF writer ---------------------------------------------------------------------------


class Gltf:
    def __init__(self):
        self.bin = bytearray()
        self.doc = {
            "asset": {"version": "2.0", "generator": "selective scenes/tools/make_gltf_scene.py"},
            "extensionsUsed": ["KHR_lights_punctual", "KHR_materials_emissive_strength"],
            "scene": 0, "scenes": [{"name": "courtyard", "nodes": []}], "nodes": [],
            "meshes": [], "materials": [], "textures": [], "images": [], "samplers": [],
            "accessors": [], "bufferViews": [], "buffers": [], "cameras": [], "animations": [],
            "extensions": {"KHR_lights_punctual": {"lights": []}},
        }

    def view(self, data, target=None):
        while len(self.bin) % 4:
            self.bin.append(0)
        v = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        if target:
            v["target"] = target
        self.bin.extend(data)
        self.doc["bufferViews"].append(v)
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, values, kind, target=None, minmax=False):
        comps = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}[kind]
        flat = [float(c) for v in values for c in (v if comps > 1 else [v])]
        a = {"bufferView": self.view(struct.pack("<%df" % len(flat), *flat), target),
             "componentType": 5126, "count": len(values), "type": kind}
        if minmax:
            a["min"] = [min(v[i] for v in values) for i in range(comps)]
            a["max"] = [max(v[i] for v in values) for i in range(comps)]
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def indices(self, idx):
        a = {"bufferView": self.view(struct.pack("<%dH" % len(idx), *idx), 34963),
             "componentType": 5123, "count": len(idx), "type": "SCALAR"}
        self.doc["accessors"].append(a)
        return len(self.doc["accessors"]) - 1

    def mesh(self, name, geometry, material):
        p, n, uv, idx = geometry
        prim = {"attributes": {"POSITION": self.accessor(p, "VEC3", 34962, True),
                               "NORMAL": self.accessor(n, "VEC3", 34962),
                               "TEXCOORD_0": self.accessor(uv, "VEC2", 34962)},
                "indices": self.indices(idx), "material": material}
        self.doc["meshes"].append({"name": name, "primitives": [prim]})
        return len(self.doc["meshes"]) - 1

    def texture(self, name, png, wrap=10497):
        self.doc["images"].append({"name": name, "mimeType": "image/png",
                                   "bufferView": self.view(png)})
        self.doc["samplers"].append({"magFilter": 9729, "minFilter": 9987, "wrapS": wrap,
                                     "wrapT": wrap})
        self.doc["textures"].append({"source": len(self.doc["images"]) - 1,
                                     "sampler": len(self.doc["samplers"]) - 1})
        return len(self.doc["textures"]) - 1

    def material(self, name, colour=(1, 1, 1), texture=None, metallic=0.0, roughness=0.8,
                 emissive=None, emissive_texture=None, strength=1.0):
        pbr = {"baseColorFactor": list(colour) + [1.0], "metallicFactor": metallic,
               "roughnessFactor": roughness}
        if texture is not None:
            pbr["baseColorTexture"] = {"index": texture}
        m = {"name": name, "pbrMetallicRoughness": pbr}
        if emissive is not None:
            m["emissiveFactor"] = list(emissive)
            if emissive_texture is not None:
                m["emissiveTexture"] = {"index": emissive_texture}
            if strength != 1.0:
                m["extensions"] = {"KHR_materials_emissive_strength":
                                   {"emissiveStrength": strength}}
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def node(self, name, parent=None, **fields):
        n = {"name": name}
        n.update({k: (list(v) if isinstance(v, tuple) else v) for k, v in fields.items()})
        self.doc["nodes"].append(n)
        i = len(self.doc["nodes"]) - 1
        if parent is None:
            self.doc["scenes"][0]["nodes"].append(i)
        else:
            self.doc["nodes"][parent].setdefault("children", []).append(i)
        return i

    def light(self, name, parent, light, **fields):
        lights = self.doc["extensions"]["KHR_lights_punctual"]["lights"]
        lights.append(dict(light, name=name))
        return self.node(name, parent, extensions={"KHR_lights_punctual":
                                                   {"light": len(lights) - 1}}, **fields)

    def glb(self):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.doc["buffers"] = [{"byteLength": len(self.bin)}]
        doc = {k: v for k, v in self.doc.items() if v != []}
        text = json.dumps(doc, separators=(",", ":"), sort_keys=True).encode()
        text += b" " * ((4 - len(text) % 4) % 4)
        total = 12 + 8 + len(text) + 8 + len(self.bin)
        return (b"glTF" + struct.pack("<II", 2, total) + struct.pack("<I", len(text)) + b"JSON" +
                text + struct.pack("<I", len(self.bin)) + b"BIN\x00" + bytes(self.bin))


# ---- the scene -----------------------------------------------------------------------------


def build():
    g = Gltf()
    t_stone = g.texture("stone tiles", png_bytes(128, 128, stone_tiles))
    t_brick = g.texture("bricks", png_bytes(256, 128, bricks))
    t_plank = g.texture("planks", png_bytes(128, 128, planks), wrap=33648)  # mirrored repeat
    t_stripe = g.texture("ball stripes", png_bytes(64, 32, stripes))
    t_sign = g.texture("sign", png_bytes(128, 64, sign), wrap=33071)  # clamp to edge

    m_stone = g.material("stone", texture=t_stone, roughness=0.9)
    m_brick = g.material("brick", texture=t_brick, roughness=0.95)
    m_plank = g.material("planks", texture=t_plank, roughness=0.7)
    m_ball = g.material("ball", texture=t_stripe, roughness=0.35)
    m_steel = g.material("steel", colour=(0.92, 0.9, 0.88), metallic=1.0, roughness=0.3)
    m_plinth = g.material("plinth", colour=(0.75, 0.74, 0.72), roughness=0.6)
    m_sign = g.material("sign", colour=(0.05, 0.05, 0.05), emissive=(1, 1, 1),
                        emissive_texture=t_sign, strength=4.0)

    root = g.node("courtyard")
    g.node("floor", root, mesh=g.mesh("floor", quad(12, 12, 12, 12), m_stone),
           rotation=axis_angle((1, 0, 0), -90))
    walls = g.mesh("wall", quad(12, 4, 6, 4), m_brick)
    g.node("back wall", root, mesh=walls, translation=(0, 2, -6))
    g.node("left wall", root, mesh=walls, translation=(-6, 2, 0),
           rotation=axis_angle((0, 1, 0), 90))
    g.node("sign", root, mesh=g.mesh("sign", quad(2.4, 1.2, 1, 1), m_sign),
           translation=(1.5, 2.4, -5.98))
    plinth = g.node("plinth", root, mesh=g.mesh("plinth", box(1.4, 0.6, 1.4), m_plinth),
                    translation=(0, 0.3, -1))
    # The crate sits on the plinth (a child node) and turns half a revolution in 2 s.
    crate = g.node("crate", plinth, mesh=g.mesh("crate", box(0.8, 0.8, 0.8), m_plank),
                   translation=(0, 0.7, 0))
    g.node("steel ball", root, mesh=g.mesh("steel ball", sphere(0.5, 48, 24), m_steel),
           translation=(-2.2, 0.5, 0.2))
    g.node("striped ball", root, mesh=g.mesh("striped ball", sphere(0.35, 32, 16), m_ball),
           translation=(2.0, 0.35, 0.8), rotation=axis_angle((1, 0, 1), 30))

    # Lights. Units as the file format says: lux for the sun, candela for the others, which
    # Selective divides by 683 lm/W into its W/m^2 and W/sr, as Blender's importer does (README,
    # "Your own scenes"): 2.2 W/m^2, 6 and 40 W/sr.
    LM_PER_W = 683.0
    sun_dir_from = (6.0, 7.0, 5.0)  # the sun stands up and to the front right
    g.light("sun", root, {"type": "directional", "color": [1.0, 0.93, 0.82],
                          "intensity": 2.2 * LM_PER_W},
            rotation=look_rotation(sun_dir_from, (0, 0, 0)))
    g.light("bulb", root, {"type": "point", "color": [1.0, 0.75, 0.45],
                           "intensity": 6.0 * LM_PER_W},
            translation=(-4.5, 2.6, -4.5))
    spot_at = (1.8, 3.6, 1.2)
    g.light("spot", root, {"type": "spot", "color": [1.0, 1.0, 1.0], "intensity": 40.0 * LM_PER_W,
                           "spot": {"innerConeAngle": 0.18, "outerConeAngle": 0.3}},
            translation=spot_at, rotation=look_rotation(spot_at, (0, 1.1, -1)))

    # Cameras: the first (the default) dollies in and round; "overview" stands still.
    g.doc["cameras"] = [
        {"name": "dolly", "type": "perspective",
         "perspective": {"yfov": math.radians(50), "aspectRatio": 1.0, "znear": 0.1}},
        {"name": "overview", "type": "perspective",
         "perspective": {"yfov": math.radians(60), "aspectRatio": 1.5, "znear": 0.1}},
    ]
    target = (0, 1.0, -1)
    eyes = [(3.5, 1.9, 6.5), (1.0, 1.7, 5.6), (-1.8, 1.6, 5.2)]
    cam = g.node("dolly camera", None, camera=0, translation=eyes[0],
                 rotation=look_rotation(eyes[0], target))
    over_eye = (5.5, 5.0, 7.5)
    g.node("overview camera", None, camera=1, translation=over_eye,
           rotation=look_rotation(over_eye, (0, 0.5, -1)))

    times = g.accessor([0.0, 1.0, 2.0], "SCALAR", minmax=False)
    g.doc["accessors"][times]["min"] = [0.0]
    g.doc["accessors"][times]["max"] = [2.0]
    # CUBICSPLINE: (in-tangent, value, out-tangent) per key; zero end tangents ease in and out,
    # the middle key's tangent is the secant, so the dolly does not stop there.
    mid_tangent = tuple((eyes[2][i] - eyes[0][i]) / 2.0 for i in range(3))
    zero = (0.0, 0.0, 0.0)
    cam_t = g.accessor([zero, eyes[0], zero, mid_tangent, eyes[1], mid_tangent,
                        zero, eyes[2], zero], "VEC3")
    cam_r = g.accessor([look_rotation(e, target) for e in eyes], "VEC4")
    crate_r = g.accessor([axis_angle((0, 1, 0), a) for a in (0, 90, 180)], "VEC4")
    g.doc["animations"] = [{
        "name": "dolly and crate",
        "samplers": [{"input": times, "output": cam_t, "interpolation": "CUBICSPLINE"},
                     {"input": times, "output": cam_r, "interpolation": "LINEAR"},
                     {"input": times, "output": crate_r, "interpolation": "LINEAR"}],
        "channels": [{"sampler": 0, "target": {"node": cam, "path": "translation"}},
                     {"sampler": 1, "target": {"node": cam, "path": "rotation"}},
                     {"sampler": 2, "target": {"node": crate, "path": "rotation"}}],
    }]
    return g.glb()


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "courtyard.glb")
    data = build()
    tmp = out + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, out)
    print("%s: %d bytes" % (os.path.normpath(out), len(data)))


if __name__ == "__main__":
    main()
