#!/usr/bin/env python3
"""Writes the bundled scenes (scenes/*.json). The JSON files are what the renderer reads and may be
edited by hand; this script holds the layout arithmetic (grids, stacking, light windings,
triangle budgets) and rewrites them all:

    python3 scenes/tools/make_meshes.py   # the small OBJ meshes, if changed
    python3 scenes/tools/make_scenes.py

It prints each scene's estimated triangle count (same tessellation as src/core/shapes.cpp) and
fails if an emitter quad faces the wrong way. Units: Cornell box millimetres, others metres.
"""
import math
import sys

sys.dont_write_bytecode = True  # keep scenes/tools free of __pycache__
from scenelib import *  # noqa: E402

PL = "plastic"


def plastic(c, s=0.0, r=0.0):
    return {"type": "plastic", "colour": c, "specularity": s, "roughness": r}


def metal(c, s=1.0, r=0.2):
    return {"type": "metal", "colour": c, "specularity": s, "roughness": r}


def light(e, two_sided=False):
    m = {"type": "light", "emission": e}
    if two_sided:
        m["two_sided"] = True
    return m


def ceiling_panel(name, mat, cx, cz, sx, sz, ceiling_y, housing_mat, objects, gap=0.001):
    """A ceiling light fitting: a shallow housing box under the ceiling and an emissive quad
    just below the housing, facing down (-y)."""
    hy = 0.04
    objects.append(box(name + "_housing", housing_mat, [sx + 0.08, hy, sz + 0.08],
                       [cx, ceiling_y - hy / 2, cz]))
    y = ceiling_y - hy - gap
    objects.append(quad(name, mat, rect_y(cx - sx / 2, cx + sx / 2, cz - sz / 2, cz + sz / 2, y, -1)))


def room_shell(objects, x0, x1, y0, y1, z0, z1, floor, ceiling, walls):
    """Floor, ceiling and four walls as quads whose fronts face the inside of the room.
    walls: materials for (x0, x1, z0, z1)."""
    objects.append(quad("floor", floor, rect_y(x0, x1, z0, z1, y0, +1)))
    objects.append(quad("ceiling", ceiling, rect_y(x0, x1, z0, z1, y1, -1)))
    objects.append(quad("wall_x0", walls[0], rect_x(x0, y0, y1, z0, z1, +1)))
    objects.append(quad("wall_x1", walls[1], rect_x(x1, y0, y1, z0, z1, -1)))
    objects.append(quad("wall_z0", walls[2], rect_z(z0, x0, x1, y0, y1, +1)))
    objects.append(quad("wall_z1", walls[3], rect_z(z1, x0, x1, y0, y1, -1)))


# ---------------------------------------------------------------------------------------------
def cornell():
    # Published Cornell box data (mm). All windings checked: walls face the interior, the
    # blocks' faces point outwards, the light faces down.
    O = []
    O.append(quad("floor", "white", [[552.8, 0, 0], [0, 0, 0], [0, 0, 559.2], [549.6, 0, 559.2]]))
    O.append(quad("ceiling", "white", [[556, 548.8, 0], [556, 548.8, 559.2], [0, 548.8, 559.2], [0, 548.8, 0]]))
    O.append(quad("back_wall", "white", [[549.6, 0, 559.2], [0, 0, 559.2], [0, 548.8, 559.2], [556, 548.8, 559.2]]))
    O.append(quad("right_wall_green", "green", [[0, 0, 559.2], [0, 0, 0], [0, 548.8, 0], [0, 548.8, 559.2]]))
    O.append(quad("left_wall_red", "red", [[552.8, 0, 0], [549.6, 0, 559.2], [556, 548.8, 559.2], [556, 548.8, 0]]))
    # Light: 0.1 mm below the ceiling plane (y = 548.7) to avoid coinciding with it.
    O.append(quad("light", "light", [[343, 548.7, 227], [343, 548.7, 332], [213, 548.7, 332], [213, 548.7, 227]]))
    # Blocks: top corners 0-3, bottom corners 4-7 (same x, z); faces are the published quads.
    short_top = [[130, 165, 65], [82, 165, 225], [240, 165, 272], [290, 165, 114]]
    tall_top = [[423, 330, 247], [265, 330, 296], [314, 330, 456], [472, 330, 406]]
    for name, top, faces in (
            ("short_block", short_top, [[0, 1, 2, 3], [7, 3, 2, 6], [4, 0, 3, 7], [5, 1, 0, 4], [6, 2, 1, 5]]),
            ("tall_block", tall_top, [[0, 1, 2, 3], [4, 0, 3, 7], [7, 3, 2, 6], [6, 2, 1, 5], [5, 1, 0, 4]])):
        verts = top + [[p[0], 0, p[2]] for p in top]
        centre = [sum(v[i] for v in verts) / 8 for i in range(3)]
        for f in faces:
            n = normal([verts[i] for i in f[:3]])
            assert dot(n, sub(verts[f[0]], centre)) > 0, (name, f)
        O.append({"name": name, "material": "white", "shape": "mesh", "vertices": verts, "faces": faces})
    write_scene("cornell.json", {
        "render": {"width": 512, "height": 512, "spp": 16, "max_depth": 8},
        "animation": {"frames": 1, "fps": 24},
        "background": [0, 0, 0],
        "camera": {"eye": [278, 273, -800], "look_at": [278, 273, 0], "up": [0, 1, 0], "fov": 39.3077},
        "materials": {
            "white": plastic([0.725, 0.71, 0.68]),
            "red": plastic([0.63, 0.065, 0.05]),
            "green": plastic([0.14, 0.45, 0.091]),
            "light": light([17, 12, 4]),
        },
        "objects": O})


# ---------------------------------------------------------------------------------------------
def test_room():
    # Room 6 x 2.8 x 5 m: x in [-3, 3], z in [-2.5, 2.5]. 48 frames at 24 fps.
    O = []
    room_shell(O, -3, 3, 0, 2.8, -2.5, 2.5, "oak_floor", "ceiling_white",
               ["wall_paint", "wall_paint", "wall_paint", "accent_wall"])
    ceiling_panel("lamp_left", "lamp", 1.3, 0.3, 1.0, 0.5, 2.8, "housing", O)
    ceiling_panel("lamp_right", "lamp", -1.3, 0.3, 1.0, 0.5, 2.8, "housing", O)
    O.append(box("rug", "rug", [2.2, 0.01, 1.5], [-1.3, 0.005, 1.2]))
    # Table with cylinder legs on the rug.
    O.append(box("table_top", "walnut", [1.2, 0.04, 0.7], [-1.4, 0.73, 1.4]))
    for i, (dx, dz) in enumerate(((-0.54, -0.29), (0.54, -0.29), (-0.54, 0.29), (0.54, 0.29))):
        O.append(cylinder(f"table_leg{i}", "walnut", 0.025, 0.70, [-1.4 + dx, 0.01, 1.4 + dz], 12))
    O.append(cylinder("table_cup", "ceramic_blue", 0.04, 0.1, [-1.1, 0.75, 1.3], 16))
    O.append(box("table_book", "book_red", [0.22, 0.035, 0.16], [-1.7, 0.7675, 1.5]))
    # Mirror on the accent wall in a frame.
    O.append(box("mirror_frame", "walnut", [1.1, 0.8, 0.03], [1.4, 1.5, 2.485]))
    O.append(quad("mirror", "mirror", rect_z(2.469, 0.9, 1.9, 1.15, 1.85, -1)))
    # Low cabinet against the +x wall.
    O.append(box("cabinet", "cabinet_paint", [0.45, 0.7, 1.4], [2.775, 0.35, -0.6]))
    # Rolling beach ball (OBJ + MTL): rolls 3 m along -x; angle = distance / radius (rad),
    # keys every 8 frames so that no key-to-key rotation reaches 180 degrees.
    r, x_start, x_end = 0.25, 2.0, -0.6
    keys = []
    frames = [0, 8, 16, 24, 32, 40, 47]
    for f in frames:
        x = x_start + (x_end - x_start) * f / 47
        ang = math.degrees((x_start - x) / r)
        keys.append({"frame": f, "translate": [x, r, 0.0], "rotate": [0, 0, 1, ang]})
    O.append(obj("beach_ball", "meshes/beachball.obj", transform={"translate": [x_start, r, 0.0]},
                 animation=keys))
    # Box spinning once about its vertical axis (keys every 90 degrees).
    O.append(box("spinning_box", "box_orange", [0.4, 0.4, 0.4], [0, 0.2, 0],
                 transform={"translate": [-1.3, 0, -0.3]},
                 animation=[{"frame": f, "rotate": [0, 1, 0, 90 * i]} for i, f in enumerate((0, 12, 24, 36, 47))]))
    # Glass ball moving on an S-shaped path along the floor.
    gr = 0.15
    path = [(0, 1.5, 1.9), (12, 2.0, 1.3), (24, 1.4, 0.8), (36, 0.6, 1.1), (47, 0.1, 1.7)]
    O.append(sphere("glass_ball", "glass", gr, [0, 0, 0], 24, 12,
                    transform={"translate": [path[0][1], gr, path[0][2]]},
                    animation=[{"frame": f, "translate": [x, gr, z]} for f, x, z in path]))
    # Stool near the cabinet.
    O.append(cylinder("stool_seat", "walnut", 0.18, 0.04, [2.1, 0.45, 0.6], 24))
    O.append(cylinder("stool_post", "steel", 0.025, 0.45, [2.1, 0, 0.6], 12))
    O.append(cylinder("stool_foot", "steel", 0.15, 0.02, [2.1, 0, 0.6], 24))
    cam = {"keys": [
        {"frame": 0, "eye": [1.6, 1.5, -2.2], "look_at": [0.2, 0.75, 1.0], "up": [0, 1, 0], "fov": 55},
        {"frame": 47, "eye": [-0.4, 1.5, -2.2], "look_at": [-0.6, 0.75, 1.0], "up": [0, 1, 0], "fov": 55}]}
    write_scene("test_room.json", {
        "render": {"width": 640, "height": 480, "spp": 16, "max_depth": 8},
        "animation": {"frames": 48, "fps": 24},
        "background": [0, 0, 0],
        "camera": cam,
        "materials": {
            "oak_floor": plastic([0.42, 0.28, 0.16], 0.05, 0.3),
            "ceiling_white": plastic([0.78, 0.78, 0.76]),
            "wall_paint": plastic([0.7, 0.67, 0.6]),
            "accent_wall": plastic([0.36, 0.46, 0.55]),
            "housing": plastic([0.8, 0.8, 0.8]),
            "rug": plastic([0.5, 0.12, 0.09]),
            "walnut": plastic([0.3, 0.17, 0.09], 0.08, 0.25),
            "ceramic_blue": plastic([0.15, 0.3, 0.6], 0.1, 0.05),
            "book_red": plastic([0.5, 0.08, 0.06]),
            "cabinet_paint": plastic([0.75, 0.73, 0.68], 0.05, 0.3),
            "box_orange": plastic([0.8, 0.4, 0.08], 0.05, 0.2),
            "steel": metal([0.75, 0.75, 0.75], 1.0, 0.25),
            "mirror": {"type": "mirror", "colour": [0.85, 0.85, 0.85]},
            "glass": {"type": "glass", "colour": [1, 1, 1], "ior": 1.5},
            "lamp": light([15, 14.2, 12.8]),
        },
        "objects": O})


# ---------------------------------------------------------------------------------------------
def corridor():
    # Corridor 3 m wide, 3 m high, 40 m long: x in [-1.5, 1.5], z in [0, 40]. Looking down +z,
    # +x is on the left of the image. 120 frames at 24 fps: a 8.4 m walk (1.7 m/s) with a
    # slight turn left then right.
    W, H, L = 1.5, 3.0, 40.0
    O = []
    room_shell(O, -W, W, 0, H, 0, L, "grout", "ceiling_white", ["wall_paint", "wall_paint", "end_wall", "end_wall"])
    # Floor tiles, 0.48 m on a 0.5 m grid, chequered in two stone colours (two repeats each).
    for name, mat, (cx, cz) in (("tiles_a0", "tile_light", (-1.25, 0.25)), ("tiles_a1", "tile_light", (-0.75, 0.75)),
                                ("tiles_b0", "tile_dark", (-0.75, 0.25)), ("tiles_b1", "tile_dark", (-1.25, 0.75))):
        O.append(box(name, mat, [0.48, 0.01, 0.48], [cx, 0.005, cz], repeat=rep([3, 1, 40], [1.0, 0, 1.0])))
    # Skirting boards.
    for side in (-1, 1):
        O.append(box_span(f"skirting_{'l' if side > 0 else 'r'}", "dark_wood",
                          [side * W - (0.02 if side > 0 else 0), 0, 0], [side * W + (0 if side > 0 else 0.02), 0.12, L]))
    # 32 ceiling panels, one every 1.25 m, each its own emitter; housings as one repeated box.
    O.append(box("light_housings", "housing", [0.58, 0.04, 0.98], [0, H - 0.02, 0.625],
                 repeat=rep([1, 1, 32], [0, 0, 1.25])))
    for i in range(32):
        cz = 0.625 + 1.25 * i
        O.append(quad(f"panel{i:02d}", "panel", rect_y(-0.25, 0.25, cz - 0.45, cz + 0.45, H - 0.041, -1)))
    # Engaged pillars every 2.5 m on both walls (96 segments, floor to ceiling).
    for side, tag in ((1, "l"), (-1, "r")):
        O.append(cylinder(f"pillars_{tag}", "stone", 0.14, H, [side * (W - 0.08), 0, 1.25], 96, caps=False,
                          repeat=rep([1, 1, 16], [0, 0, 2.5])))
        # Pipe along the ceiling corner with brackets every 2.5 m.
        O.append(cylinder(f"pipe_{tag}", "copper", 0.05, L, [0, 0, 0], 64,
                          transform={"translate": [side * 1.2, 2.8, 0], "rotate": [1, 0, 0, 90]}))
        O.append(box(f"pipe_brackets_{tag}", "steel", [0.04, 0.15, 0.04], [side * 1.2, 2.925, 1.25],
                     repeat=rep([1, 1, 16], [0, 0, 2.5])))
    # Doors between pillars: left wall (+x) at z = 2.5 + 5k, right wall (-x) at z = 5 + 5k.
    for side, tag, z0, n in ((1, "l", 2.5, 8), (-1, "r", 5.0, 7)):
        R = rep([1, 1, n], [0, 0, 5.0])
        x = side * W
        O.append(box(f"doors_{tag}", "door_wood", [0.04, 2.05, 0.9], [x - side * 0.02, 1.025, z0], repeat=R))
        O.append(box(f"door_jambs_a_{tag}", "frame_paint", [0.06, 2.13, 0.08], [x - side * 0.03, 1.065, z0 - 0.49], repeat=R))
        O.append(box(f"door_jambs_b_{tag}", "frame_paint", [0.06, 2.13, 0.08], [x - side * 0.03, 1.065, z0 + 0.49], repeat=R))
        O.append(box(f"door_lintels_{tag}", "frame_paint", [0.06, 0.08, 1.06], [x - side * 0.03, 2.09, z0], repeat=R))
        O.append(sphere(f"door_knobs_{tag}", "brass", 0.03, [x - side * 0.07, 1.0, z0 + 0.33], 16, 8, repeat=R))
        O.append(cylinder(f"door_knob_stems_{tag}", "brass", 0.008, 0.05, [0, 0, 0], 8, repeat=R,
                          transform={"translate": [x - side * 0.04, 1.0, z0 + 0.33], "rotate": [0, 0, 1, side * 90]}))
    # End wall double door.
    O.append(box("end_door", "door_wood", [1.6, 2.2, 0.04], [0, 1.1, L - 0.02]))
    O.append(box("end_door_frame_top", "frame_paint", [1.76, 0.08, 0.06], [0, 2.24, L - 0.03]))
    for s_ in (-1, 1):
        O.append(box(f"end_door_frame_{s_ + 1}", "frame_paint", [0.08, 2.28, 0.06], [s_ * 0.84, 1.14, L - 0.03]))
    # Decoration in the bays without a door: plinths with polished stone spheres or vases.
    bays = [(1, z) for z in (5.0, 10.0, 15.0, 20.0, 25.0, 30.0, 35.0)] + \
           [(-1, z) for z in (2.5, 7.5, 12.5, 17.5, 22.5, 27.5, 32.5, 37.5)]
    for k, (side, z) in enumerate(sorted(bays, key=lambda b: b[1])):
        x = side * (W - 0.35)
        O.append(box(f"plinth{k:02d}", "plinth_white", [0.4, 0.9, 0.4], [x, 0.45, z]))
        if k % 2 == 0:
            r = 0.16
            O.append(sphere(f"globe{k:02d}", ["marble", "malachite", "lapis"][k // 2 % 3], r, [x, 0.9 + r, z], 128, 62))
        else:
            O.append(obj(f"vase{k:02d}", "meshes/vase.obj", transform={"translate": [x, 0.9, z], "scale": 1.2,
                                                                       "rotate": [0, 1, 0, 37 * k]}))
        # A framed picture above each plinth.
        O.append(box(f"picture_frame{k:02d}", "dark_wood", [0.03, 0.7, 0.9], [side * (W - 0.015), 1.85, z]))
        O.append(quad(f"picture{k:02d}", ["canvas_blue", "canvas_ochre", "canvas_green"][k % 3],
                      rect_x(side * (W - 0.031), 1.55, 2.15, z - 0.38, z + 0.38, -side)))
    cam = {"keys": [
        {"frame": 0, "eye": [0.0, 1.65, 1.0], "look_at": [0.1, 1.5, 8.0], "up": [0, 1, 0], "fov": 60},
        {"frame": 40, "eye": [0.15, 1.66, 3.8], "look_at": [0.6, 1.5, 10.7], "up": [0, 1, 0], "fov": 60},
        {"frame": 80, "eye": [-0.1, 1.64, 6.6], "look_at": [-0.5, 1.5, 13.5], "up": [0, 1, 0], "fov": 60},
        {"frame": 119, "eye": [0.0, 1.65, 9.4], "look_at": [0.1, 1.5, 16.4], "up": [0, 1, 0], "fov": 60}]}
    write_scene("corridor.json", {
        "render": {"width": 640, "height": 480, "spp": 16, "max_depth": 8},
        "animation": {"frames": 120, "fps": 24},
        "background": [0, 0, 0],
        "camera": cam,
        "materials": {
            "grout": plastic([0.12, 0.12, 0.11]),
            "tile_light": plastic([0.62, 0.58, 0.52], 0.06, 0.15),
            "tile_dark": plastic([0.25, 0.22, 0.2], 0.06, 0.15),
            "ceiling_white": plastic([0.78, 0.78, 0.76]),
            "wall_paint": plastic([0.66, 0.6, 0.5]),
            "end_wall": plastic([0.45, 0.5, 0.55]),
            "dark_wood": plastic([0.16, 0.09, 0.05], 0.08, 0.3),
            "door_wood": plastic([0.38, 0.22, 0.11], 0.08, 0.35),
            "frame_paint": plastic([0.75, 0.74, 0.7], 0.05, 0.3),
            "housing": plastic([0.8, 0.8, 0.8]),
            "stone": plastic([0.6, 0.57, 0.52]),
            "copper": metal([0.95, 0.64, 0.54], 1.0, 0.3),
            "steel": metal([0.7, 0.7, 0.7], 1.0, 0.3),
            "brass": metal([0.9, 0.75, 0.4], 1.0, 0.15),
            "plinth_white": plastic([0.72, 0.72, 0.7]),
            "marble": plastic([0.8, 0.78, 0.74], 0.1, 0.05),
            "malachite": plastic([0.05, 0.35, 0.22], 0.1, 0.05),
            "lapis": plastic([0.08, 0.14, 0.5], 0.1, 0.05),
            "canvas_blue": plastic([0.2, 0.3, 0.55]),
            "canvas_ochre": plastic([0.7, 0.5, 0.2]),
            "canvas_green": plastic([0.25, 0.45, 0.25]),
            "panel": light([7, 6.8, 6.3]),
        },
        "objects": O})


# ---------------------------------------------------------------------------------------------
def tables():
    # Library reading room 12 x 3.2 x 10 m: x in [0, 12], z in [0, 10]. Nine tables with six
    # slatted chairs each, parquet, bookcases full of books on three walls, coffered ceiling
    # beams, six ceiling panels. Lightly animated: a slow 3 s camera pan (72 frames).
    X, H, Z = 12.0, 3.2, 10.0
    O = []
    room_shell(O, 0, X, 0, H, 0, Z, "grout", "ceiling_white", ["wall_paint"] * 4)
    # Parquet: PW x PL boards with 3 mm joints, alternate columns in two tones and staggered by
    # half a board.
    PW, PL = 0.07, 0.4
    nx, nz = int(X / PW / 2), int(Z / PL)
    O.append(box("parquet_a", "oak_a", [PW - 0.003, 0.01, PL - 0.003], [PW / 2, 0.005, PL / 2],
                 repeat=rep([nx, 1, nz], [2 * PW, 0, PL])))
    O.append(box("parquet_b", "oak_b", [PW - 0.003, 0.01, PL - 0.003], [1.5 * PW, 0.005, PL],
                 repeat=rep([nx, 1, nz - 1], [2 * PW, 0, PL])))
    # Ceiling: beams along x and z, and six light panels between them.
    for i, z in enumerate((1.2, 4.7, 8.2)):
        O.append(box(f"beam_x{i}", "beam_wood", [X, 0.25, 0.2], [X / 2, H - 0.125, z]))
    for i, x in enumerate((1.2, 4.4, 7.6, 10.8)):
        O.append(box(f"beam_z{i}", "beam_wood", [0.2, 0.25, Z], [x, H - 0.125, Z / 2]))
    k = 0
    for z in (3.0, 6.45):
        for x in (2.8, 6.0, 9.2):
            ceiling_panel(f"panel{k}", "panel", x, z, 1.2, 0.6, H, "housing", O)
            k += 1
    # Tables: 3 x 3 grid, 1.8 x 0.9 m, top at 0.77 m.
    TX, TZ = [2.8, 6.0, 9.2], [2.4, 4.7, 7.0]
    G = rep([3, 1, 3], [TX[1] - TX[0], 0, TZ[1] - TZ[0]])
    tx, tz = TX[0], TZ[0]
    O.append(box("table_tops", "table_wood", [1.8, 0.04, 0.9], [tx, 0.75, tz], repeat=G))
    for i, (dx, dz) in enumerate(((-0.8, -0.35), (0.8, -0.35), (-0.8, 0.35), (0.8, 0.35))):
        O.append(box(f"table_legs{i}", "table_wood", [0.06, 0.73, 0.06], [tx + dx, 0.365, tz + dz], repeat=G))
    for i, dz in enumerate((-0.36, 0.36)):
        O.append(box(f"table_aprons_long{i}", "table_wood", [1.54, 0.08, 0.02], [tx, 0.69, tz + dz], repeat=G))
    for i, dx in enumerate((-0.81, 0.81)):
        O.append(box(f"table_aprons_short{i}", "table_wood", [0.02, 0.08, 0.64], [tx + dx, 0.69, tz], repeat=G))
    # Things on the tables: two books lying flat, an open book, a cup.
    O.append(box("table_books_a", "book_green", [0.17, 0.03, 0.24], [tx - 0.5, 0.785, tz - 0.15], repeat=G))
    O.append(box("table_books_b", "book_red", [0.16, 0.025, 0.23], [tx - 0.49, 0.8125, tz - 0.16], repeat=G))
    O.append(box("table_open_books", "paper", [0.34, 0.012, 0.24], [tx + 0.3, 0.776, tz + 0.2], repeat=G))
    O.append(cylinder("table_cups", "ceramic", 0.04, 0.095, [tx + 0.6, 0.77, tz - 0.2], 32, repeat=G))
    # Chairs: six per table (three per long side), facing the table. Each is 12 boxes: seat,
    # two front legs, two back posts (the back legs run up into the back), five back slats, a top
    # rail and two side stretchers. A chair part is one object
    # repeated over the table grid.
    for side in (-1, 1):  # -1: south of the table (back towards -z), +1: north
        for j, dx in enumerate((-0.6, 0.0, 0.6)):
            cx, cz = tx + dx, tz + side * 0.68
            t = f"{'s' if side < 0 else 'n'}{j}"
            back = cz + side * 0.19  # z of the back posts
            O.append(box(f"chair_seats_{t}", "chair_wood", [0.44, 0.03, 0.42], [cx, 0.45, cz], repeat=G))
            for i, (lx, lz) in enumerate(((-0.19, -0.18), (0.19, -0.18), (-0.19, 0.18), (0.19, 0.18))):
                if lz * side > 0:  # back legs become the posts
                    O.append(box(f"chair_posts{i}_{t}", "chair_wood", [0.035, 0.9, 0.035], [cx + lx, 0.45, back], repeat=G))
                else:
                    O.append(box(f"chair_legs{i}_{t}", "chair_wood", [0.035, 0.435, 0.035], [cx + lx, 0.2175, cz + lz], repeat=G))
            for i in range(5):
                O.append(box(f"chair_slats{i}_{t}", "chair_wood", [0.035, 0.3, 0.015],
                             [cx - 0.14 + 0.07 * i, 0.62, back], repeat=G))
            O.append(box(f"chair_rails_{t}", "chair_wood", [0.4, 0.06, 0.025], [cx, 0.82, back], repeat=G))
            for i, lx in enumerate((-0.19, 0.19)):
                O.append(box(f"chair_stretchers{i}_{t}", "chair_wood", [0.02, 0.025, 0.34], [cx + lx, 0.16, cz], repeat=G))
    # Bookcases: on the x = 0 and x = 12 walls (z 1 .. 9, 8 bays of 1 m) and the z = 10 wall
    # (x 1 .. 11, 10 bays), 0.35 m deep, 2.8 m high, 7 shelves of books.
    shelf_y = [0.08 + 0.38 * i for i in range(8)]  # boards; books stand on the lower seven
    book_kinds = [  # (thickness along the shelf, height, depth, material)
        (0.028, 0.26, 0.22, "book_red"), (0.034, 0.30, 0.24, "book_green"),
        (0.024, 0.23, 0.2, "book_navy"), (0.03, 0.28, 0.23, "book_tan"), (0.026, 0.25, 0.21, "book_black")]
    period = sum(b[0] for b in book_kinds) + 0.003 * len(book_kinds)

    def bookcase(tag, along, start, bays, wall, inward):
        # along: "z" or "x"; positions measured from the wall plane `wall` towards `inward` (+1/-1).
        def P(a, d, y):  # (along, depth from the wall, y) -> world
            w = wall + inward * d
            return [w, y, a] if along == "z" else [a, y, w]

        def S(sa, sd, sy):
            return [sd, sy, sa] if along == "z" else [sa, sy, sd]
        end = start + bays
        O.append(box(f"case_back_{tag}", "case_wood", S(bays, 0.02, 2.8), P(start + bays / 2, 0.01, 1.4)))
        for i, y in enumerate(shelf_y):
            O.append(box(f"case_shelf{i}_{tag}", "case_wood", S(bays, 0.33, 0.025), P(start + bays / 2, 0.185, y)))
        O.append(box(f"case_uprights_{tag}", "case_wood", S(0.025, 0.35, 2.8), P(start, 0.175, 1.4),
                     repeat=rep([1, 1, bays + 1] if along == "z" else [bays + 1, 1, 1],
                                S(1.0, 0, 0) if along == "z" else [1.0, 0, 0])))
        n = int((1.0 - 0.025 - 0.02) / period)
        for b in range(bays):
            a = start + b + 0.0125 + 0.01
            order = book_kinds[b % 5:] + book_kinds[:b % 5]
            for (th, ht, dp, mat) in order:
                step = S(period, 0, 0.38)
                cnt = [1, 7, n] if along == "z" else [n, 7, 1]
                O.append(box(f"books_{tag}{b}_{mat[5:]}", mat, S(th, dp, ht),
                             P(a + th / 2, 0.02 + dp / 2, shelf_y[0] + 0.0125 + ht / 2),
                             repeat=rep(cnt, step)))
                a += th + 0.003
    bookcase("w", "z", 1.0, 8, 0.0, +1)
    bookcase("e", "z", 1.0, 8, X, -1)
    bookcase("n", "x", 1.0, 10, Z, -1)
    cam = {"keys": [
        {"frame": 0, "eye": [6.6, 1.75, 0.35], "look_at": [5.8, 0.9, 6.0], "up": [0, 1, 0], "fov": 62},
        {"frame": 71, "eye": [5.4, 1.7, 0.5], "look_at": [6.4, 0.9, 6.0], "up": [0, 1, 0], "fov": 62}]}
    write_scene("tables.json", {
        "render": {"width": 640, "height": 480, "spp": 16, "max_depth": 8},
        "animation": {"frames": 72, "fps": 24},
        "background": [0, 0, 0],
        "camera": cam,
        "materials": {
            "grout": plastic([0.1, 0.07, 0.05]),
            "oak_a": plastic([0.45, 0.3, 0.17], 0.06, 0.25),
            "oak_b": plastic([0.38, 0.24, 0.13], 0.06, 0.25),
            "ceiling_white": plastic([0.78, 0.77, 0.74]),
            "wall_paint": plastic([0.62, 0.57, 0.47]),
            "beam_wood": plastic([0.32, 0.2, 0.11]),
            "housing": plastic([0.8, 0.8, 0.8]),
            "table_wood": plastic([0.33, 0.19, 0.1], 0.1, 0.2),
            "chair_wood": plastic([0.42, 0.27, 0.14], 0.06, 0.3),
            "case_wood": plastic([0.25, 0.15, 0.08], 0.05, 0.35),
            "paper": plastic([0.8, 0.78, 0.72]),
            "ceramic": plastic([0.8, 0.8, 0.78], 0.1, 0.05),
            "book_red": plastic([0.45, 0.07, 0.05]),
            "book_green": plastic([0.08, 0.3, 0.14]),
            "book_navy": plastic([0.06, 0.09, 0.3]),
            "book_tan": plastic([0.6, 0.45, 0.28]),
            "book_black": plastic([0.06, 0.06, 0.06], 0.1, 0.3),
            "panel": light([20, 19, 17.2]),
        },
        "objects": O})


# ---------------------------------------------------------------------------------------------
def drop_fruit(placed, profile, scale, x, z, r, y_top=0.6):
    """Lowers a sphere of radius r at (x, z) (bowl-local) until it touches the bowl's inner
    surface (`profile`: (radius, y) polyline, scaled) or a fruit already placed; returns y."""
    prof = [(a * scale, b * scale) for a, b in profile]
    rho = math.hypot(x, z)

    def seg_dist(px, py, a, b):
        dx, dy = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((px - a[0]) * dx + (py - a[1]) * dy) / (dx * dx + dy * dy)))
        return math.hypot(px - a[0] - t * dx, py - a[1] - t * dy)
    y = y_top
    while y > 0:
        if any(seg_dist(rho, y, prof[i], prof[i + 1]) < r for i in range(len(prof) - 1)):
            break
        if any(math.dist((x, y, z), c) < r + rc for c, rc in placed):
            break
        y -= 0.0005
    y += 0.0005
    placed.append(((x, y, z), r))
    return y


def fruit_bowl(tag, O, at, seg, rings, turn=0.0):
    """A ceramic bowl (meshes/bowl.obj, 1.1x) at `at` (its base on a surface) holding nine
    fruits: one in the middle, a ring of five, three on top. Apples carry a stem."""
    import make_meshes
    profile = make_meshes.MESHES["bowl"][1]
    inner = profile[6:]  # rim inner edge down to the inner centre
    scale = 1.1
    O.append(obj(f"bowl_{tag}", "meshes/bowl.obj", transform={"translate": at, "scale": scale}))
    placed = []
    spots = [(0.0, 0.0)] + [(0.085, turn + 72 * i) for i in range(5)] + [(0.045, turn + 30 + 120 * i) for i in range(3)]
    kinds = ["orange", "apple_red", "lemon", "apple_green", "orange", "apple_red", "apple_green", "orange", "lemon"]
    for i, ((rad, ang), kind) in enumerate(zip(spots, kinds)):
        x, z = rad * math.cos(math.radians(ang)), rad * math.sin(math.radians(ang))
        r = {"orange": 0.04, "apple_red": 0.038, "apple_green": 0.037, "lemon": 0.03}[kind]
        y = drop_fruit(placed, inner, scale, x, z, r)
        c = [at[0] + x, at[1] + y, at[2] + z]
        name = f"{kind}_{tag}{i}"
        if kind == "lemon":  # elongated 1.3x along a horizontal axis
            O.append(sphere(name, kind, r, [0, 0, 0], seg, rings,
                            transform={"translate": c, "rotate": [0, 1, 0, 40 * i + turn], "scale": [1.3, 1, 1]}))
        else:
            O.append(sphere(name, kind, r, c, seg, rings))
        if kind.startswith("apple"):
            O.append(cylinder(name + "_stem", "stem", 0.0025, 0.018, [c[0], c[1] + r - 0.004, c[2]], 6))


def kitchen():
    # Kitchen 4.5 x 2.7 x 4 m: x in [0, 4.5], z in [0, 4]. Looking towards +z, +x is on the left.
    # An L of base and wall cabinets along the back (z = 4) and left (x = 4.5) walls, a window
    # over the sink, a table with a fruit bowl, four ceiling panels. Daylight is the background
    # radiance seen through the window's glass pane. Still (1 frame).
    X, H, Z = 4.5, 2.7, 4.0
    O = []
    O.append(quad("floor", "grout", rect_y(0, X, 0, Z, 0, +1)))
    O.append(quad("ceiling", "ceiling_white", rect_y(0, X, 0, Z, H, -1)))
    O.append(quad("wall_x0", "wall_paint", rect_x(0, 0, H, 0, Z, +1)))
    O.append(quad("wall_x1", "wall_paint", rect_x(X, 0, H, 0, Z, -1)))
    O.append(quad("wall_z0", "wall_paint", rect_z(0, 0, X, 0, H, +1)))
    # Back wall with a window opening x 1.8 .. 3.0, y 1.0 .. 2.15; walls are 0.2 m thick there.
    WX0, WX1, WY0, WY1 = 1.8, 3.0, 1.0, 2.15
    O.append(quad("wall_z1_a", "wall_paint", rect_z(Z, 0, WX0, 0, H, -1)))
    O.append(quad("wall_z1_b", "wall_paint", rect_z(Z, WX1, X, 0, H, -1)))
    O.append(quad("wall_z1_below", "wall_paint", rect_z(Z, WX0, WX1, 0, WY0, -1)))
    O.append(quad("wall_z1_above", "wall_paint", rect_z(Z, WX0, WX1, WY1, H, -1)))
    O.append(box_span("window_reveal_head", "wall_paint", [WX0, WY1, Z + 0.001], [WX1, WY1 + 0.2, Z + 0.2]))
    O.append(box_span("window_reveal_l", "wall_paint", [WX0 - 0.2, WY0, Z + 0.001], [WX0, WY1, Z + 0.2]))
    O.append(box_span("window_reveal_r", "wall_paint", [WX1, WY0, Z + 0.001], [WX1 + 0.2, WY1, Z + 0.2]))
    O.append(box_span("window_sill", "sill_stone", [WX0 - 0.03, WY0 - 0.03, Z - 0.04], [WX1 + 0.03, WY0, Z + 0.2]))
    fz0, fz1 = Z + 0.08, Z + 0.13  # window frame depth
    O.append(box_span("window_frame_bottom", "frame_white", [WX0, WY0, fz0], [WX1, WY0 + 0.06, fz1]))
    O.append(box_span("window_frame_top", "frame_white", [WX0, WY1 - 0.06, fz0], [WX1, WY1, fz1]))
    O.append(box_span("window_frame_l", "frame_white", [WX0, WY0, fz0], [WX0 + 0.06, WY1, fz1]))
    O.append(box_span("window_frame_r", "frame_white", [WX1 - 0.06, WY0, fz0], [WX1, WY1, fz1]))
    O.append(box_span("window_mullion", "frame_white", [2.38, WY0, fz0], [2.42, WY1, fz1]))
    O.append(box_span("window_transom", "frame_white", [WX0, 1.78, fz0], [WX1, 1.82, fz1]))
    O.append(box_span("window_glass", "window_glass", [WX0 + 0.06, WY0 + 0.06, Z + 0.103], [WX1 - 0.06, WY1 - 0.06, Z + 0.107]))
    # Floor tiles, 0.4 m chequer.
    for name, mat, (cx, cz), n in (("floor_tiles_a0", "tile_cream", (0.2, 0.2), [6, 1, 5]),
                                   ("floor_tiles_a1", "tile_cream", (0.6, 0.6), [6, 1, 5]),
                                   ("floor_tiles_b0", "tile_black", (0.6, 0.2), [6, 1, 5]),
                                   ("floor_tiles_b1", "tile_black", (0.2, 0.6), [6, 1, 5])):
        nx = min(n[0], int((X - (cx - 0.2)) / 0.8 + 0.001))
        O.append(box(name, mat, [0.395, 0.008, 0.395], [cx, 0.004, cz], repeat=rep([nx, 1, n[2]], [0.8, 0, 0.8])))
    # Base cabinets: back run x 0.8 .. 4.5 (z 3.4 .. 4), left run z 1.4 .. 3.4 (x 3.9 .. 4.5).
    O.append(box_span("plinth_back", "plinth", [0.8, 0.008, 3.46], [X, 0.1, Z]))
    O.append(box_span("plinth_left", "plinth", [3.96, 0.008, 1.4], [X, 0.1, 3.46]))
    O.append(box_span("base_back", "cabinet", [0.8, 0.1, 3.42], [X, 0.86, Z]))
    O.append(box_span("base_left", "cabinet", [3.92, 0.1, 1.4], [X, 0.86, 3.42]))
    O.append(box_span("worktop_back", "worktop", [0.78, 0.86, 3.38], [X, 0.9, Z]))
    O.append(box_span("worktop_left", "worktop", [3.88, 0.86, 1.38], [X, 0.9, 3.38]))
    # Doors 0.596 m wide on a 0.6 m pitch (the slot x 3.2 .. 3.8 is the oven), bar handles.
    for name, x0, n in (("a", 0.8, 4), ("b", 3.8, 1)):
        R = rep([n, 1, 1], [0.6, 0, 0])
        O.append(box(f"base_doors_{name}", "cabinet_door", [0.596, 0.7, 0.02], [x0 + 0.3, 0.49, 3.41], repeat=R))
        O.append(cylinder(f"base_handles_{name}", "steel", 0.008, 0.16, [0, 0, 0], 32, repeat=rep([1, n, 1], [0, 0.6, 0]),
                          transform={"translate": [x0 + 0.22, 0.78, 3.375], "rotate": [0, 0, 1, -90]}))
    R = rep([1, 1, 3], [0, 0, 0.6])
    O.append(box("left_doors", "cabinet_door", [0.02, 0.7, 0.596], [3.91, 0.49, 1.7], repeat=R))
    O.append(cylinder("left_handles", "steel", 0.008, 0.16, [0, 0, 0], 32, repeat=rep([1, 1, 3], [0, 0, -0.6]),
                      transform={"translate": [3.875, 0.78, 1.62], "rotate": [1, 0, 0, 90]}))
    # Oven under the hob.
    O.append(box_span("oven_front", "oven_glass", [3.202, 0.12, 3.39], [3.798, 0.7, 3.41]))
    O.append(box_span("oven_panel", "steel", [3.202, 0.71, 3.39], [3.798, 0.84, 3.41]))
    O.append(cylinder("oven_handle", "steel", 0.01, 0.5, [0, 0, 0], 32,
                      transform={"translate": [3.25, 0.66, 3.365], "rotate": [0, 0, 1, -90]}))
    O.append(cylinder("oven_knobs", "oven_glass", 0.015, 0.02, [0, 0, 0], 24, repeat=rep([1, 4, 1], [0, -0.12, 0]),
                      transform={"translate": [3.32, 0.775, 3.39], "rotate": [1, 0, 0, -90]}))
    # Wall cabinets: back wall either side of the window, left wall above the left run.
    for name, x0, x1 in (("back_a", 0.8, 1.7), ("back_b", 3.1, X)):
        O.append(box_span(f"wall_cab_{name}", "cabinet", [x0, 1.5, 3.65], [x1, 2.2, Z]))
        n = int(round((x1 - x0) / 0.45))
        w = (x1 - x0) / n
        O.append(box(f"wall_cab_doors_{name}", "cabinet_door", [w - 0.004, 0.696, 0.02], [x0 + w / 2, 1.85, 3.64],
                     repeat=rep([n, 1, 1], [w, 0, 0])))
        O.append(cylinder(f"wall_cab_handles_{name}", "steel", 0.008, 0.12, [x0 + w - 0.05, 1.55, 3.615], 32,
                          repeat=rep([n, 1, 1], [w, 0, 0])))
    O.append(box_span("wall_cab_left", "cabinet", [4.15, 1.5, 1.4], [X, 2.2, 3.65]))
    O.append(box("wall_cab_doors_left", "cabinet_door", [0.02, 0.696, 0.446], [4.14, 1.85, 1.625], repeat=rep([1, 1, 5], [0, 0, 0.45])))
    O.append(cylinder("wall_cab_handles_left", "steel", 0.008, 0.12, [4.115, 1.55, 1.82], 32, repeat=rep([1, 1, 5], [0, 0, 0.45])))
    # Tiled splashback (0.096 m tiles, 4 mm grey joints) on the back and left walls.
    O.append(quad("grout_back_a", "grout_grey", rect_z(Z - 0.001, 0.8, WX0, 0.9, 1.5, -1)))
    O.append(quad("grout_back_b", "grout_grey", rect_z(Z - 0.001, WX1, X, 0.9, 1.5, -1)))
    O.append(quad("grout_back_c", "grout_grey", rect_z(Z - 0.001, WX0, WX1, 0.9, 1.0, -1)))
    O.append(quad("grout_left", "grout_grey", rect_x(X - 0.001, 0.9, 1.5, 1.4, Z, -1)))
    for name, x0, nx, ny in (("a", 0.8, 10, 6), ("b", WX1, 15, 6), ("c", WX0, 12, 1)):
        O.append(box(f"tiles_back_{name}", "tile_glaze", [0.096, 0.096, 0.008], [x0 + 0.05, 0.95, Z - 0.005],
                     repeat=rep([nx, ny, 1], [0.1, 0.1, 0])))
    O.append(box("tiles_left", "tile_glaze", [0.008, 0.096, 0.096], [X - 0.005, 0.95, 1.45], repeat=rep([1, 6, 26], [0, 0.1, 0.1])))
    # Fridge in the right-hand corner.
    O.append(box_span("fridge", "fridge_white", [0.03, 0.0, 3.3], [0.77, 1.85, 3.98]))
    O.append(box_span("fridge_gap", "plinth", [0.031, 1.12, 3.29], [0.769, 1.13, 3.3]))
    O.append(cylinder("fridge_handles", "steel", 0.012, 0.35, [0.7, 1.25, 3.27], 32))
    O.append(cylinder("fridge_handle_low", "steel", 0.012, 0.3, [0.7, 0.75, 3.27], 32))
    # Sink (steel plate) and tap under the window; hob with two pots; kettle; bottles; plates.
    O.append(box_span("sink_plate", "steel", [2.05, 0.9, 3.5], [2.75, 0.905, 3.95]))
    O.append(box_span("sink_basin", "basin_dark", [2.12, 0.905, 3.56], [2.68, 0.906, 3.88]))
    O.append(cylinder("tap_base", "chrome", 0.025, 0.04, [2.4, 0.905, 3.92], 48))
    O.append(cylinder("tap_riser", "chrome", 0.012, 0.26, [2.4, 0.945, 3.92], 48))
    O.append(cylinder("tap_spout", "chrome", 0.011, 0.2, [0, 0, 0], 48,
                      transform={"translate": [2.4, 1.19, 3.93], "rotate": [1, 0, 0, -90]}))
    O.append(box_span("hob", "oven_glass", [3.22, 0.9, 3.45], [3.78, 0.906, 3.95]))
    hob = 0.906
    O.append(cylinder("pot", "stainless", 0.11, 0.13, [3.37, hob, 3.6], 256))
    O.append(cylinder("pot_lid", "stainless", 0.113, 0.008, [3.37, hob + 0.13, 3.6], 256))
    O.append(sphere("pot_lid_knob", "oven_glass", 0.016, [3.37, hob + 0.146, 3.6], 32, 16))
    for sx in (-1, 1):
        O.append(box(f"pot_handle{sx + 1}", "stainless", [0.04, 0.015, 0.05], [3.37 + sx * 0.125, hob + 0.11, 3.6]))
    O.append(cylinder("saucepan", "copper", 0.085, 0.09, [3.64, hob, 3.82], 256))
    O.append(box("saucepan_handle", "copper", [0.2, 0.014, 0.026], [3.64 + 0.085 + 0.095, hob + 0.08, 3.82]))
    k = [1.25, 0.9, 3.7]  # kettle on the back worktop
    O.append(cylinder("kettle_base", "plinth", 0.085, 0.02, k, 96))
    O.append(sphere("kettle_body", "stainless", 0.1, [0, 0, 0], 128, 64,
                    transform={"translate": [k[0], k[1] + 0.09, k[2]], "scale": [1, 0.8, 1]}))
    O.append(cylinder("kettle_lid", "stainless", 0.045, 0.012, [k[0], k[1] + 0.164, k[2]], 96))
    O.append(sphere("kettle_knob", "plinth", 0.015, [k[0], k[1] + 0.186, k[2]], 32, 16))
    O.append(cylinder("kettle_spout", "stainless", 0.014, 0.13, [0, 0, 0], 64,
                      transform={"translate": [k[0] - 0.075, k[1] + 0.075, k[2]], "rotate": [0, 0, 1, 50]}))
    O.append(box_span("kettle_handle_bar", "plinth", [k[0] + 0.13, k[1] + 0.06, k[2] - 0.012], [k[0] + 0.15, k[1] + 0.17, k[2] + 0.012]))
    O.append(box_span("kettle_handle_lo", "plinth", [k[0] + 0.08, k[1] + 0.06, k[2] - 0.012], [k[0] + 0.15, k[1] + 0.08, k[2] + 0.012]))
    O.append(box_span("kettle_handle_hi", "plinth", [k[0] + 0.06, k[1] + 0.15, k[2] - 0.012], [k[0] + 0.15, k[1] + 0.17, k[2] + 0.012]))
    for i, (x, z) in enumerate(((3.0, 3.85), (3.08, 3.88))):
        O.append(cylinder(f"bottle{i}", "bottle_glass", 0.032, 0.2, [x, 0.9, z], 64))
        O.append(cylinder(f"bottle_neck{i}", "bottle_glass", 0.012, 0.07, [x, 1.1, z], 32))
        O.append(cylinder(f"bottle_cork{i}", "cork", 0.011, 0.02, [x, 1.17, z], 16))
    O.append(cylinder("plates", "plate_ceramic", 0.125, 0.012, [4.2, 0.9, 3.1], 96, repeat=rep([1, 6, 1], [0, 0.013, 0])))
    O.append(box_span("chopping_board", "board_wood", [4.0, 0.9, 2.3], [4.35, 0.92, 2.75]))
    O.append(obj("glass_counter", "meshes/tumbler.obj", transform={"translate": [2.85, 0.905, 3.62]}))
    # Table with a fruit bowl, a glass; two chairs.
    tx, tz, ty = 1.9, 1.9, 0.75
    O.append(box("table_top", "table_oak", [1.2, 0.04, 0.8], [tx, ty - 0.02, tz]))
    for i, (dx, dz) in enumerate(((-0.54, -0.34), (0.54, -0.34), (-0.54, 0.34), (0.54, 0.34))):
        O.append(box(f"table_leg{i}", "table_oak", [0.05, ty - 0.04, 0.05], [tx + dx, (ty - 0.04) / 2, tz + dz]))
    for i, (cx, cz, sd) in enumerate(((tx - 0.3, tz + 0.62, 1), (tx + 0.35, tz - 0.62, -1))):
        O.append(box(f"chair{i}_seat", "table_oak", [0.42, 0.03, 0.42], [cx, 0.45, cz]))
        for j, (lx, lz) in enumerate(((-0.18, -0.18), (0.18, -0.18), (-0.18, 0.18), (0.18, 0.18))):
            tall = lz * sd > 0
            h = 0.92 if tall else 0.435
            O.append(box(f"chair{i}_leg{j}", "table_oak", [0.035, h, 0.035], [cx + lx, h / 2, cz + lz]))
        O.append(box(f"chair{i}_back", "table_oak", [0.4, 0.22, 0.02], [cx, 0.76, cz + sd * 0.18]))
    O.append(obj("glass_table", "meshes/tumbler.obj", transform={"translate": [tx - 0.35, ty, tz - 0.15]}))
    SEG, RINGS = FRUIT
    fruit_bowl("table", O, [tx + 0.1, ty, tz + 0.05], SEG, RINGS, turn=10)
    fruit_bowl("counter", O, [4.18, 0.9, 1.85], SEG, RINGS, turn=47)
    # Ceiling panels.
    for i, (x, z) in enumerate(((1.4, 1.4), (3.1, 1.4), (1.4, 2.9), (3.1, 2.9))):
        ceiling_panel(f"panel{i}", "panel", x, z, 0.6, 0.6, H, "housing", O)
    write_scene("kitchen.json", {
        "render": {"width": 640, "height": 480, "spp": 16, "max_depth": 8},
        "animation": {"frames": 1, "fps": 24},
        "background": [1.0, 1.1, 1.3],
        "camera": {"eye": [1.15, 1.62, 0.3], "look_at": [2.65, 1.02, 3.5], "up": [0, 1, 0], "fov": 64},
        "materials": {
            "grout": plastic([0.2, 0.2, 0.19]),
            "ceiling_white": plastic([0.78, 0.78, 0.76]),
            "wall_paint": plastic([0.72, 0.69, 0.62]),
            "sill_stone": plastic([0.6, 0.58, 0.55], 0.1, 0.1),
            "frame_white": plastic([0.78, 0.78, 0.76], 0.05, 0.3),
            "window_glass": {"type": "glass", "colour": [0.96, 0.98, 0.97], "ior": 1.5},
            "tile_cream": plastic([0.7, 0.66, 0.58], 0.08, 0.1),
            "tile_black": plastic([0.07, 0.07, 0.07], 0.08, 0.1),
            "plinth": plastic([0.08, 0.08, 0.08]),
            "cabinet": plastic([0.28, 0.4, 0.32], 0.05, 0.3),
            "cabinet_door": plastic([0.3, 0.43, 0.34], 0.08, 0.2),
            "worktop": plastic([0.12, 0.12, 0.12], 0.15, 0.08),
            "steel": metal([0.72, 0.72, 0.72], 1.0, 0.3),
            "stainless": metal([0.78, 0.77, 0.75], 1.0, 0.12),
            "chrome": {"type": "mirror", "colour": [0.8, 0.8, 0.8]},
            "copper": metal([0.95, 0.64, 0.54], 1.0, 0.2),
            "oven_glass": plastic([0.03, 0.03, 0.03], 0.3, 0.05),
            "grout_grey": plastic([0.35, 0.35, 0.34]),
            "tile_glaze": plastic([0.78, 0.78, 0.75], 0.15, 0.05),
            "fridge_white": plastic([0.78, 0.78, 0.77], 0.1, 0.15),
            "basin_dark": metal([0.5, 0.5, 0.5], 1.0, 0.4),
            "bottle_glass": {"type": "glass", "colour": [0.55, 0.75, 0.45], "ior": 1.5},
            "cork": plastic([0.5, 0.36, 0.22]),
            "plate_ceramic": plastic([0.8, 0.8, 0.78], 0.1, 0.05),
            "board_wood": plastic([0.55, 0.38, 0.2]),
            "table_oak": plastic([0.45, 0.3, 0.16], 0.08, 0.25),
            "orange": plastic([0.8, 0.3, 0.03], 0.06, 0.3),
            "apple_red": plastic([0.55, 0.05, 0.04], 0.1, 0.15),
            "apple_green": plastic([0.35, 0.6, 0.12], 0.1, 0.15),
            "lemon": plastic([0.8, 0.68, 0.1], 0.06, 0.3),
            "stem": plastic([0.25, 0.15, 0.06]),
            "housing": plastic([0.8, 0.8, 0.8]),
            "panel": light([10, 9.6, 8.8]),
        },
        "objects": O})


FRUIT = (200, 100)  # kitchen fruit tessellation: most of its ~750k triangles

if __name__ == "__main__":
    only = sys.argv[1:]
    for f in (cornell, test_room, corridor, tables, kitchen):
        if not only or f.__name__ in only:
            f()
