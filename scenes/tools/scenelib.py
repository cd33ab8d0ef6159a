"""Helpers shared by make_scenes.py: objects as dicts, triangle estimates (same tessellation as
src/core/shapes.cpp), light-winding checks and a compact, readable JSON writer."""
import json
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
SCENES = os.path.normpath(os.path.join(HERE, ".."))


def sub(a, b): return [a[i] - b[i] for i in range(3)]
def add(a, b): return [a[i] + b[i] for i in range(3)]
def dot(a, b): return sum(a[i] * b[i] for i in range(3))
def cross(a, b): return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def unit(a):
    l = math.sqrt(dot(a, a))
    return [x / l for x in a]


def normal(q):
    """Front normal of a polygon as the loader sees its first triangle: cross(b - a, c - a)."""
    return unit(cross(sub(q[1], q[0]), sub(q[2], q[0])))


def rect(p0, u, v, facing):
    """Quad with corner p0 and edges u, v, wound so that its front faces `facing`."""
    q = [p0, add(p0, u), add(add(p0, u), v), add(p0, v)]
    if dot(normal(q), facing) < 0:
        q.reverse()
    return q


def rect_y(x0, x1, z0, z1, y, facing_y):
    return rect([x0, y, z0], [x1 - x0, 0, 0], [0, 0, z1 - z0], [0, facing_y, 0])


def rect_x(x, y0, y1, z0, z1, facing_x):
    return rect([x, y0, z0], [0, y1 - y0, 0], [0, 0, z1 - z0], [facing_x, 0, 0])


def rect_z(z, x0, x1, y0, y1, facing_z):
    return rect([x0, y0, z], [x1 - x0, 0, 0], [0, y1 - y0, 0], [0, 0, facing_z])


def quad(name, mat, verts, **kw):
    return dict(name=name, material=mat, shape="quad", vertices=verts, **kw)


def box(name, mat, size, centre, **kw):
    return dict(name=name, material=mat, shape="box", size=size, centre=centre, **kw)


def box_span(name, mat, lo, hi, **kw):
    """Axis-aligned box from its min and max corners."""
    return box(name, mat, [hi[i] - lo[i] for i in range(3)], [(hi[i] + lo[i]) / 2 for i in range(3)], **kw)


def sphere(name, mat, r, centre, segments, rings, **kw):
    return dict(name=name, material=mat, shape="sphere", centre=centre, radius=r,
                segments=segments, rings=rings, **kw)


def cylinder(name, mat, r, h, base, segments, caps=True, **kw):
    o = dict(name=name, material=mat, shape="cylinder", radius=r, height=h, base=base, segments=segments)
    if not caps:
        o["caps"] = False
    o.update(kw)
    return o


def obj(name, file, **kw):
    return dict(name=name, shape="obj", file=file, **kw)


def rep(count, step):
    return {"count": count, "step": step}


def obj_triangles(path):
    n = 0
    for line in open(path):
        if line.startswith("f "):
            n += len(line.split()) - 3
    return n


def triangles(o, scene_dir):
    s = o["shape"]
    if s == "quad":
        n = 2
    elif s == "box":
        n = 12
    elif s == "mesh":
        n = sum(len(f) - 2 for f in o["faces"])
    elif s == "sphere":
        n = 2 * o.get("segments", 32) * (o.get("rings", 16) - 1)
    elif s == "cylinder":
        n = (4 if o.get("caps", True) else 2) * o.get("segments", 32)
    elif s == "obj":
        n = obj_triangles(os.path.join(scene_dir, o["file"]))
    if "repeat" in o:
        c = o["repeat"]["count"]
        n *= c[0] * c[1] * c[2]
    return n


# ---- JSON writer: one material / object / key per line --------------------------------------

def num(x):
    if isinstance(x, bool):
        return "true" if x else "false"
    if isinstance(x, int):
        return str(x)
    x = round(float(x), 5)
    if x == 0:
        return "0"
    if x.is_integer():
        return str(int(x))
    return repr(x)


def inline(v):
    if isinstance(v, dict):
        return "{ " + ", ".join(f'"{k}": {inline(x)}' for k, x in v.items()) + " }"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(inline(x) for x in v) + "]"
    if isinstance(v, str):
        return json.dumps(v)
    return num(v)


def dump_object(o):
    anim = o.get("animation")
    body = {k: v for k, v in o.items() if k != "animation"}
    s = inline(body)
    if anim:
        keys = ",\n        ".join(inline(k) for k in anim)
        s = s[:-2] + f',\n      "animation": [\n        {keys} ] }}'
    return s


def write_scene(filename, scene, lights_facing=None):
    """Writes scenes/<filename>; prints the estimated triangle count and checks emitter windings:
    lights_facing maps object name -> the direction its front must face."""
    out = ["{"]
    for k in ("render", "animation", "background"):
        if k in scene:
            out.append(f'  "{k}": {inline(scene[k])},')
    cam = scene["camera"]
    if "keys" in cam:
        keys = ",\n    ".join(inline(k) for k in cam["keys"])
        out.append(f'  "camera": {{ "keys": [\n    {keys} ] }},')
    else:
        out.append(f'  "camera": {inline(cam)},')
    mats = ",\n".join(f'    "{k}": {inline(v)}' for k, v in scene["materials"].items())
    out.append('  "materials": {\n' + mats + "\n  },")
    objs = ",\n".join("    " + dump_object(o) for o in scene["objects"])
    out.append('  "objects": [\n' + objs + "\n  ]")
    out.append("}")
    text = "\n".join(out) + "\n"
    json.loads(text)  # well-formed
    names = [o["name"] for o in scene["objects"]]
    assert len(names) == len(set(names)), "duplicate object names"
    with open(os.path.join(SCENES, filename), "w") as f:
        f.write(text)
    ntri = sum(triangles(o, SCENES) for o in scene["objects"])
    mats = scene["materials"]
    emitters = [o for o in scene["objects"] if o.get("material") in mats and
                (mats[o["material"]]["type"] == "light" or "emission" in mats[o["material"]])]
    for o in emitters:
        if o["shape"] == "quad":
            want = (lights_facing or {}).get(o["name"], [0, -1, 0])
            n = normal(o["vertices"])
            assert dot(n, want) > 0.99, f"{o['name']}: light faces {n}, not {want}"
    print(f"{filename}: ~{ntri} triangles, {len(scene['objects'])} objects, {len(emitters)} emitters, "
          f"{len(text)} bytes")
    return ntri
