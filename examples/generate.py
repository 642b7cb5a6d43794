#!/usr/bin/env python3
"""Generates lumitex's bundled example scenes with analytic illuminance.

    python3 examples/generate.py            # writes examples/spot_room/ and examples/lit_panel/

Each scene is a glTF 2.0 file (scene.gltf + scene.bin + textures) whose vertices
carry _ILLUMINANCE_FRONT / _ILLUMINANCE_BACK in lux, computed here from point and
spot lights by the inverse-square and cosine laws (no shadows: nothing in these
scenes occludes a light), plus a constant standing in for indirect light.
lights.json beside each scene holds the same lights, so tests can compare baked
texels with the analytic value. Only the standard library is used.
"""
import json
import math
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


# --- small vector helpers -------------------------------------------------------
def sub(a, b): return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
def dot(a, b): return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
def norm(a):
    l = math.sqrt(dot(a, a))
    return [a[0] / l, a[1] / l, a[2] / l]


# --- lights -----------------------------------------------------------------------
def spot_factor(light, to_point):
    """Smoothstep in cos(angle) between the outer and inner cone (1 inside inner)."""
    if light["type"] != "spot":
        return 1.0
    c = dot(norm(light["direction"]), to_point)
    ci, co = math.cos(math.radians(light["inner_deg"])), math.cos(math.radians(light["outer_deg"]))
    if c >= ci:
        return 1.0
    if c <= co:
        return 0.0
    t = (c - co) / (ci - co)
    return t * t * (3 - 2 * t)


def illuminance(lights, ambient_lux, p, n):
    """Illuminance (lux, white light) at p on the side the unit normal n faces."""
    e = ambient_lux
    for L in lights:
        d = sub(L["position"], p)
        r2 = dot(d, d)
        l = norm(d)
        cos_incidence = dot(n, l)
        if cos_incidence <= 0:
            continue
        e += L["intensity_cd"] * spot_factor(L, [-l[0], -l[1], -l[2]]) * cos_incidence / r2
    return e


# --- geometry -----------------------------------------------------------------------
def grid(origin, du, dv, nu, nv, uv_scale=None):
    """A planar grid of nu x nv quads: origin + s*du + t*dv, s,t in [0,1].
    Counter-clockwise seen from the side cross(du, dv) points to."""
    pos, uv, idx = [], [], []
    for j in range(nv + 1):
        for i in range(nu + 1):
            s, t = i / nu, j / nv
            pos.append([origin[k] + s * du[k] + t * dv[k] for k in range(3)])
            if uv_scale:
                uv.append([s * uv_scale[0], t * uv_scale[1]])
    for j in range(nv):
        for i in range(nu):
            a = j * (nu + 1) + i
            b, c, d = a + 1, a + nu + 1, a + nu + 2
            idx += [a, b, d, a, d, c]
    n = norm([du[1] * dv[2] - du[2] * dv[1], du[2] * dv[0] - du[0] * dv[2], du[0] * dv[1] - du[1] * dv[0]])
    return {"pos": pos, "uv": uv, "idx": idx, "normal": n}


# --- images -------------------------------------------------------------------------
def write_png(path, w, h, pixel):
    raw = b"".join(b"\x00" + b"".join(bytes(pixel(x, y)) for x in range(w)) for y in range(h))
    def chunk(tag, data):
        c = struct.pack(">I", len(data)) + tag + data
        return c + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


# --- glTF writer ----------------------------------------------------------------------
class Gltf:
    def __init__(self):
        self.doc = {"asset": {"version": "2.0", "generator": "lumitex examples/generate.py"},
                    "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "materials": [],
                    "accessors": [], "bufferViews": [], "buffers": [], "extensionsUsed": []}
        self.bin = bytearray()

    def _view(self, data, target):
        while len(self.bin) % 4:
            self.bin.append(0)
        self.doc["bufferViews"].append({"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data), "target": target})
        self.bin += data
        return len(self.doc["bufferViews"]) - 1

    def accessor(self, rows, kind):
        if kind == "SCALAR":
            data = struct.pack("<%dI" % len(rows), *rows)
            acc = {"componentType": 5125, "type": "SCALAR", "count": len(rows)}
            acc["bufferView"] = self._view(data, 34963)
        else:
            ncomp = len(rows[0])
            flat = [float(v) for r in rows for v in r]
            data = struct.pack("<%df" % len(flat), *flat)
            acc = {"componentType": 5126, "type": "VEC%d" % ncomp, "count": len(rows),
                   "bufferView": self._view(data, 34962)}
            if kind == "POSITION":
                acc["min"] = [min(r[k] for r in rows) for k in range(3)]
                acc["max"] = [max(r[k] for r in rows) for k in range(3)]
        self.doc["accessors"].append(acc)
        return len(self.doc["accessors"]) - 1

    def material(self, m):
        self.doc["materials"].append(m)
        return len(self.doc["materials"]) - 1

    def mesh(self, name, g, material, front, back=None):
        attrs = {"POSITION": self.accessor(g["pos"], "POSITION"),
                 "_ILLUMINANCE_FRONT": self.accessor([[e, e, e] for e in front], "VEC3")}
        if back is not None:
            attrs["_ILLUMINANCE_BACK"] = self.accessor([[e, e, e] for e in back], "VEC3")
        if g["uv"]:
            attrs["TEXCOORD_0"] = self.accessor(g["uv"], "VEC2")
        prim = {"attributes": attrs, "indices": self.accessor(g["idx"], "SCALAR"), "material": material, "mode": 4}
        self.doc["meshes"].append({"name": name, "primitives": [prim]})
        self.doc["nodes"].append({"name": name, "mesh": len(self.doc["meshes"]) - 1})
        self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)

    def camera(self, name, eye, target, yfov_deg=60):
        f = norm(sub(target, eye))           # the camera looks down its -z
        up = [0, 1, 0]
        r = norm([f[1] * up[2] - f[2] * up[1], f[2] * up[0] - f[0] * up[2], f[0] * up[1] - f[1] * up[0]])
        u = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]]
        m = [r[0], r[1], r[2], 0, u[0], u[1], u[2], 0, -f[0], -f[1], -f[2], 0, eye[0], eye[1], eye[2], 1]
        self.doc.setdefault("cameras", []).append(
            {"name": name, "type": "perspective", "perspective": {"yfov": math.radians(yfov_deg), "znear": 0.05, "aspectRatio": 4 / 3}})
        self.doc["nodes"].append({"name": name, "camera": len(self.doc["cameras"]) - 1, "matrix": m})
        self.doc["scenes"][0]["nodes"].append(len(self.doc["nodes"]) - 1)

    def save(self, folder, texture_files=()):
        os.makedirs(folder, exist_ok=True)
        self.doc["buffers"] = [{"uri": "scene.bin", "byteLength": len(self.bin)}]
        if not self.doc["extensionsUsed"]:
            del self.doc["extensionsUsed"]
        with open(os.path.join(folder, "scene.bin"), "wb") as f:
            f.write(self.bin)
        with open(os.path.join(folder, "scene.gltf"), "w") as f:
            json.dump(self.doc, f, indent=1)
            f.write("\n")


def lit(g, lights, ambient, side=1.0):
    n = g["normal"] if side > 0 else [-c for c in g["normal"]]
    return [round(illuminance(lights, ambient, p, n), 4) for p in g["pos"]]


def spot_room():
    folder = os.path.join(HERE, "spot_room")
    os.makedirs(folder, exist_ok=True)
    # A tiled floor texture: 128 x 128 texels per metre tile, 8 x 8 squares.
    light, dark = (205, 180, 140), (110, 90, 70)
    write_png(os.path.join(folder, "floor_tiles.png"), 128, 128,
              lambda x, y: light if ((x // 16) + (y // 16)) % 2 == 0 else dark)
    lights = [
        # A narrow spotlight over the floor: its spot is far brighter than any display.
        {"type": "spot", "position": [0.5, 2.45, 0.3], "direction": [0, -1, 0], "intensity_cd": 30000.0,
         "inner_deg": 12.0, "outer_deg": 22.0},
        # A dim lamp for the rest of the room.
        {"type": "point", "position": [-1.2, 2.2, -1.0], "intensity_cd": 120.0},
    ]
    ambient = 12.0  # lux everywhere: stands in for indirect light
    g = Gltf()
    floor_mat = g.material({"name": "floor_tiles", "pbrMetallicRoughness": {
        "baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {"index": 0}, "metallicFactor": 0.0, "roughnessFactor": 1.0}})
    g.doc["textures"] = [{"source": 0, "sampler": 0}]
    g.doc["images"] = [{"uri": "floor_tiles.png"}]
    g.doc["samplers"] = [{"wrapS": 10497, "wrapT": 10497}]
    wall_mat = g.material({"name": "wall_paint", "pbrMetallicRoughness": {
        "baseColorFactor": [0.72, 0.70, 0.66, 1], "metallicFactor": 0.0}})
    ceil_mat = g.material({"name": "ceiling", "pbrMetallicRoughness": {
        "baseColorFactor": [0.85, 0.85, 0.85, 1], "metallicFactor": 0.0}})
    W, H = 4.0, 2.5
    floor = grid([-2, 0, 2], [W, 0, 0], [0, 0, -W], 40, 40, uv_scale=(4, 4))   # normal +y
    g.mesh("floor", floor, floor_mat, lit(floor, lights, ambient))
    ceiling = grid([-2, H, -2], [W, 0, 0], [0, 0, W], 20, 20)                    # normal -y
    g.mesh("ceiling", ceiling, ceil_mat, lit(ceiling, lights, ambient))
    walls = {
        "wall_north": grid([-2, 0, -2], [W, 0, 0], [0, H, 0], 20, 12),          # normal +z
        "wall_south": grid([2, 0, 2], [-W, 0, 0], [0, H, 0], 20, 12),           # normal -z
        "wall_west": grid([-2, 0, 2], [0, 0, -W], [0, H, 0], 20, 12),           # normal +x
        "wall_east": grid([2, 0, -2], [0, 0, W], [0, H, 0], 20, 12),            # normal -x
    }
    for name, w in walls.items():
        g.mesh(name, w, wall_mat, lit(w, lights, ambient))
    g.camera("view", [1.7, 1.6, 1.8], [0.2, 0.2, 0.0])
    g.save(folder)
    with open(os.path.join(folder, "lights.json"), "w") as f:
        json.dump({"ambient_lux": ambient, "lights": lights,
                   "note": "spot falloff: smoothstep in cos(angle) from outer to inner cone"}, f, indent=1)
        f.write("\n")


def lit_panel():
    folder = os.path.join(HERE, "lit_panel")
    os.makedirs(folder, exist_ok=True)
    # A translucent panel with a printed stripe pattern.
    write_png(os.path.join(folder, "panel_print.png"), 64, 64,
              lambda x, y: (235, 225, 200) if (x // 8) % 2 == 0 else (190, 120, 80))
    lights = [
        {"type": "point", "position": [0.0, 0.8, -0.6], "intensity_cd": 250.0},   # behind the panel
        {"type": "point", "position": [0.6, 1.6, 2.0], "intensity_cd": 15.0},     # a dim one in front
    ]
    ambient = 2.0
    g = Gltf()
    g.doc["extensionsUsed"] = ["KHR_materials_diffuse_transmission"]
    panel_mat = g.material({"name": "translucent_panel", "doubleSided": True, "pbrMetallicRoughness": {
        "baseColorFactor": [1, 1, 1, 1], "baseColorTexture": {"index": 0}, "metallicFactor": 0.0},
        "extensions": {"KHR_materials_diffuse_transmission": {"diffuseTransmissionFactor": 0.45}}})
    g.doc["textures"] = [{"source": 0, "sampler": 0}]
    g.doc["images"] = [{"uri": "panel_print.png"}]
    g.doc["samplers"] = [{"wrapS": 33071, "wrapT": 33071}]
    floor_mat = g.material({"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0.0}})
    floor = grid([-1.5, 0, 1.5], [3, 0, 0], [0, 0, -3], 30, 30)
    g.mesh("floor", floor, floor_mat, lit(floor, lights, ambient))
    panel = grid([-0.5, 0.3, 0.0], [1, 0, 0], [0, 1, 0], 20, 20, uv_scale=(1, 1))  # front normal +z
    # glTF's v runs down the image: flip so the print is upright.
    panel["uv"] = [[u, 1 - v] for u, v in panel["uv"]]
    g.mesh("panel", panel, panel_mat, lit(panel, lights, ambient, +1), lit(panel, lights, ambient, -1))
    g.camera("view", [0.9, 1.0, 2.3], [0.0, 0.75, 0.0], 50)
    g.save(folder)
    with open(os.path.join(folder, "lights.json"), "w") as f:
        json.dump({"ambient_lux": ambient, "lights": lights}, f, indent=1)
        f.write("\n")


def sphere(centre, radius, segments, rings):
    """A UV sphere, counter-clockwise seen from outside; per-vertex normals."""
    pos, nrm, idx = [], [], []
    for r in range(rings + 1):
        th = math.pi * r / rings
        for k in range(segments):
            a = 2 * math.pi * k / segments
            n = [math.sin(th) * math.cos(a), math.cos(th), math.sin(th) * math.sin(a)]
            nrm.append(n)
            pos.append([centre[i] + radius * n[i] for i in range(3)])
    for r in range(rings):
        for k in range(segments):
            a = r * segments + k
            b = r * segments + (k + 1) % segments
            c, d = a + segments, b + segments
            if r > 0:
                idx += [a, b, d]
            if r < rings - 1:
                idx += [a, d, c]
    return {"pos": pos, "uv": [], "idx": idx, "normals": nrm}


def curved_spot():
    """A 0.6 m sphere on a floor under a spot whose rim crosses the sphere: the
    curved case for the simplification stage (docs/ENGINE.md)."""
    folder = os.path.join(HERE, "curved_spot")
    os.makedirs(folder, exist_ok=True)
    lights = [{"type": "spot", "position": [0.8, 2.6, 0.4], "direction": [-0.35, -1.0, -0.2],
               "intensity_cd": 3000.0, "inner_deg": 14.0, "outer_deg": 22.0}]
    ambient = 15.0
    g = Gltf()
    floor_mat = g.material({"name": "floor", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.6, 0.6, 1], "metallicFactor": 0.0}})
    ball_mat = g.material({"name": "ball", "pbrMetallicRoughness": {"baseColorFactor": [0.8, 0.45, 0.3, 1], "metallicFactor": 0.0}})
    floor = grid([-2, 0, 2], [4, 0, 0], [0, 0, -4], 20, 20)
    g.mesh("floor", floor, floor_mat, lit(floor, lights, ambient))
    ball = sphere([0.0, 0.6, 0.0], 0.6, 48, 24)
    g.mesh("ball", ball, ball_mat, [round(illuminance(lights, ambient, p, n), 4) for p, n in zip(ball["pos"], ball["normals"])])
    g.camera("view", [2.2, 1.8, 2.6], [0.0, 0.5, 0.0], 50)
    g.save(folder)
    with open(os.path.join(folder, "lights.json"), "w") as f:
        json.dump({"ambient_lux": ambient, "lights": lights}, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    spot_room()
    lit_panel()
    curved_spot()
    print("wrote", ", ".join(os.path.join(HERE, n) for n in ("spot_room", "lit_panel", "curved_spot")))
