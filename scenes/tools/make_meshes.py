#!/usr/bin/env python3
"""Writes the small meshes under scenes/meshes/: lathe solids and a beach ball.

Each lathe mesh is a closed solid: a 2D profile (r, y), from the centre of the outer base, out and up
the outside, over the rim and down the inside to the centre of the inner base, revolved about +y.
Faces are counter-clockwise seen from outside the solid; smooth normals are written per profile
vertex except across creases sharper than 40 degrees. Units are metres.

    python3 scenes/tools/make_meshes.py        (run from anywhere; overwrites the files)
"""
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
OUT = os.path.join(HERE, "..", "meshes")

# name: (segments, profile, material name, MTL body)
MESHES = {
    # Terracotta vase with a glossy glaze (test room). Height 0.36 m.
    "vase": (24, [(0, 0), (0.07, 0), (0.11, 0.06), (0.125, 0.14), (0.105, 0.23), (0.06, 0.30),
                  (0.055, 0.34), (0.07, 0.36), (0.06, 0.36), (0.045, 0.33), (0.048, 0.29),
                  (0.095, 0.22), (0.11, 0.14), (0.095, 0.07), (0.06, 0.015), (0, 0.015)],
             "glaze", "Kd 0.55 0.22 0.12\nKs 0.04 0.04 0.04\nNs 200\nillum 2\n"),
    # Ceramic fruit bowl (kitchen). Diameter 0.28 m.
    "bowl": (48, [(0, 0), (0.05, 0), (0.055, 0.012), (0.10, 0.035), (0.13, 0.07), (0.14, 0.095),
                  (0.132, 0.095), (0.122, 0.072), (0.095, 0.043), (0.05, 0.02), (0, 0.018)],
             "ceramic", "Kd 0.78 0.76 0.70\nKs 0.05 0.05 0.05\nNs 400\nillum 2\n"),
    # Drinking glass with a thick base (kitchen). Height 0.12 m. Refractive (illum 7).
    "tumbler": (48, [(0, 0), (0.03, 0), (0.034, 0.12), (0.031, 0.12), (0.0275, 0.012), (0, 0.012)],
                "glass", "Kd 0 0 0\nKs 1 1 1\nTf 0.97 0.99 0.98\nNi 1.5\nillum 7\n"),
}


def seg_normal(p, q, orient):
    # Outward 2D normal (nr, ny) of the profile segment p -> q.
    dr, dy = q[0] - p[0], q[1] - p[1]
    l = math.hypot(dr, dy)
    return (orient * dy / l, -orient * dr / l)


def write(name, segments, prof, mat, mtl):
    # Orientation: the first segment runs along the base (outwards), whose normal must be -y.
    orient = 1.0
    if seg_normal(prof[0], prof[1], 1.0)[1] > 0:
        orient = -1.0
    nseg = len(prof) - 1
    sn = [seg_normal(prof[i], prof[i + 1], orient) for i in range(nseg)]
    # Normal index for (profile vertex i, as used by segment s): smooth unless a crease.
    prof_normals = []  # list of 2D normals
    idx = {}  # (i, s) -> index into prof_normals
    for i in range(len(prof)):
        adj = [s for s in (i - 1, i) if 0 <= s < nseg]
        if len(adj) == 2:
            a, b = sn[adj[0]], sn[adj[1]]
            if a[0] * b[0] + a[1] * b[1] > math.cos(math.radians(40)):
                m = (a[0] + b[0], a[1] + b[1])
                l = math.hypot(*m)
                prof_normals.append((m[0] / l, m[1] / l))
                idx[(i, adj[0])] = idx[(i, adj[1])] = len(prof_normals) - 1
                continue
        for s in adj:
            prof_normals.append(sn[s])
            idx[(i, s)] = len(prof_normals) - 1
    # Ring positions: a profile vertex on the axis is one vertex, otherwise `segments`.
    lines = [f"# {name}: lathe mesh written by scenes/tools/make_meshes.py", f"mtllib {name}.mtl",
             f"o {name}", f"usemtl {mat}"]
    vbase = []
    nv = 0
    for (r, y) in prof:
        vbase.append(nv + 1)
        if r == 0:
            lines.append(f"v 0 {y:.4f} 0")
            nv += 1
        else:
            for j in range(segments):
                t = 2 * math.pi * j / segments
                lines.append(f"v {r * math.cos(t):.4f} {y:.4f} {-r * math.sin(t):.4f}")
                nv += 1
    for (nr, ny) in prof_normals:
        for j in range(segments):
            t = 2 * math.pi * j / segments
            lines.append(f"vn {nr * math.cos(t):.4f} {ny:.4f} {-nr * math.sin(t):.4f}")

    def V(i, j):
        return vbase[i] if prof[i][0] == 0 else vbase[i] + j % segments

    def N(i, s, j):
        return idx[(i, s)] * segments + j % segments + 1

    ntri = 0
    for s in range(nseg):
        i, k = s, s + 1
        for j in range(segments):
            # Counter-clockwise seen from outside for orient = +1 with angle increasing about +y
            # (x = r cos t, z = -r sin t): (i, j), (i, j+1), (k, j+1), (k, j).
            quad = [(i, j), (i, j + 1), (k, j + 1), (k, j)]
            if orient < 0:
                quad.reverse()
            pts, seen = [], set()
            for (a, b) in quad:
                v = V(a, b)
                if v in seen:
                    continue
                seen.add(v)
                pts.append(f"{v}//{N(a, s, b)}")
            if len(pts) >= 3:
                lines.append("f " + " ".join(pts))
                ntri += len(pts) - 2
    with open(os.path.join(OUT, name + ".obj"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(OUT, name + ".mtl"), "w") as f:
        f.write(f"# {name}: written by scenes/tools/make_meshes.py\nnewmtl {mat}\n{mtl}")
    return ntri


def write_ball(name="beachball", radius=0.25, segments=24, rings=12, gores=6):
    """UV sphere centred on the origin (so a rotation spins it in place) whose `gores` slices
    alternate colours, with white polar caps: its spin is visible when it rolls."""
    colours = ["red", "white", "blue", "yellow", "white", "green"]
    kd = {"red": "0.70 0.07 0.05", "white": "0.78 0.77 0.74", "blue": "0.06 0.18 0.62",
          "yellow": "0.80 0.58 0.05", "green": "0.10 0.50 0.12"}
    lines = [f"# {name}: written by scenes/tools/make_meshes.py", f"mtllib {name}.mtl", f"o {name}"]
    verts = [(0.0, 1.0, 0.0)]
    for i in range(1, rings):
        th = math.pi * i / rings
        for j in range(segments):
            ph = 2 * math.pi * j / segments
            verts.append((math.sin(th) * math.cos(ph), math.cos(th), -math.sin(th) * math.sin(ph)))
    verts.append((0.0, -1.0, 0.0))
    for v in verts:
        lines.append("v " + " ".join(f"{radius * c:.4f}" for c in v))
    for v in verts:
        lines.append("vn " + " ".join(f"{c:.4f}" for c in v))
    south = len(verts)

    def ring(i, j):
        return 2 + (i - 1) * segments + j % segments

    def face(*ids):
        return "f " + " ".join(f"{k}//{k}" for k in ids)

    per = segments // gores
    ntri = 0
    for g in range(gores):
        lines.append(f"usemtl {colours[g % len(colours)]}")
        for j in range(g * per, (g + 1) * per):
            for i in range(2, rings - 1):  # counter-clockwise seen from outside
                lines.append(face(ring(i - 1, j), ring(i, j), ring(i, j + 1), ring(i - 1, j + 1)))
                ntri += 2
    lines.append("usemtl white")
    for j in range(segments):
        lines.append(face(1, ring(1, j), ring(1, j + 1)))
        lines.append(face(ring(rings - 1, j), south, ring(rings - 1, j + 1)))
        ntri += 2
    with open(os.path.join(OUT, name + ".obj"), "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(os.path.join(OUT, name + ".mtl"), "w") as f:
        f.write(f"# {name}: written by scenes/tools/make_meshes.py\n")
        for c in dict.fromkeys(colours):
            f.write(f"newmtl {c}\nKd {kd[c]}\nKs 0.06 0.06 0.06\nNs 300\nillum 2\n")
    return ntri


if __name__ == "__main__":
    os.makedirs(OUT, exist_ok=True)
    for name, (segments, prof, mat, mtl) in MESHES.items():
        n = write(name, segments, prof, mat, mtl)
        size = os.path.getsize(os.path.join(OUT, name + ".obj"))
        print(f"{name}: {n} triangles, {size} bytes")
    n = write_ball()
    print(f"beachball: {n} triangles, {os.path.getsize(os.path.join(OUT, 'beachball.obj'))} bytes")
