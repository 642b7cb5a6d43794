#!/usr/bin/python3
"""A scene whose charts hold no texel centre, for the bakes that use Cycles'
image bake on lumitex's layout (bake_peer.py, gi_lightmap.py):

    subtexel_scene.py write DIR
        DIR/scene.gltf: a 2 x 2 m floor lit by a gradient (an ordinary chart),
        a 1 x 1 m board under constant light and sixteen tiles of 1-10 cm, each
        under its own, nearly constant light: at the density the test asks for
        (--texels-per-metre 20) lumitex collapses the smaller ones to one texel,
        their triangles a fraction of a texel around its corner.
    subtexel_scene.py check LIGHTMAP.glb LUMITEX_ATLAS.png BAKED_ATLAS.png
        Reads, for every triangle whose atlas uv spans less than a texel, the
        texel its centroid lies in from both atlases (one atlas: the scene is
        small); fails (exit 1) when they differ by more than 4 levels in any
        channel. An image bake that leaves such charts to its margin (black, or
        a neighbour's value) differs by tens of levels there.
"""
import json
import os
import struct
import sys


def write(folder):
    os.makedirs(folder, exist_ok=True)
    pos, lux, idx, prims = [], [], [], []

    def quad(corners, values, material):
        base = len(pos)
        start = len(idx)
        pos.extend(corners)
        lux.extend(values)
        idx.extend([base, base + 1, base + 2, base, base + 2, base + 3])
        prims.append((start, material))

    quad([[-1, 0, 1], [1, 0, 1], [1, 0, -1], [-1, 0, -1]],
         [[40, 40, 40], [400, 400, 400], [400, 400, 400], [40, 40, 40]], 0)          # the floor, y up
    quad([[-0.5, 0.5, -1.5], [0.5, 0.5, -1.5], [0.5, 1.5, -1.5], [-0.5, 1.5, -1.5]],
         [[150, 150, 150]] * 4, 1)                                                     # the board, z up
    for k in range(16):
        x, e, w = -0.9 + 0.11 * k, 30.0 + 60.0 * k, (0.01, 0.02, 0.03, 0.1)[k % 4]
        quad([[x, 0.3, 1.2], [x + w, 0.3, 1.2], [x + w, 0.3 + w, 1.2], [x, 0.3 + w, 1.2]],
             [[e, e, e], [1.02 * e] * 3, [1.02 * e] * 3, [e, e, e]], 2)  # tiles, z up
    blob = b"".join(struct.pack("<3f", *p) for p in pos)
    blob += b"".join(struct.pack("<3f", *v) for v in lux)
    idx_off = len(blob)
    blob += b"".join(struct.pack("<I", i) for i in idx)
    n = len(pos)
    lo = [min(p[j] for p in pos) for j in range(3)]
    hi = [max(p[j] for p in pos) for j in range(3)]
    accessors = [
        {"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3", "min": lo, "max": hi},
        {"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"},
    ]
    primitives = []
    for start, material in prims:
        accessors.append({"bufferView": 2, "byteOffset": 4 * start, "componentType": 5125, "count": 6,
                          "type": "SCALAR"})
        primitives.append({"attributes": {"POSITION": 0, "_ILLUMINANCE_FRONT": 1},
                           "indices": len(accessors) - 1, "material": material, "mode": 4})
    colour = lambda c: {"pbrMetallicRoughness": {"baseColorFactor": c + [1], "metallicFactor": 0.0}}
    doc = {
        "asset": {"version": "2.0", "generator": "lumitex tests/blender/subtexel_scene.py"},
        "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"name": "scene", "mesh": 0}],
        "meshes": [{"name": "scene", "primitives": primitives}],
        "materials": [dict(colour([0.7, 0.7, 0.7]), name="floor"), dict(colour([0.8, 0.6, 0.4]), name="board"),
                      dict(colour([0.9, 0.9, 0.9]), name="tiles")],
        "accessors": accessors,
        "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 12 * n},
                        {"buffer": 0, "byteOffset": 12 * n, "byteLength": 12 * n},
                        {"buffer": 0, "byteOffset": idx_off, "byteLength": 4 * len(idx)}],
        "buffers": [{"uri": "scene.bin", "byteLength": len(blob)}],
    }
    with open(os.path.join(folder, "scene.bin"), "wb") as f:
        f.write(blob)
    with open(os.path.join(folder, "scene.gltf"), "w") as f:
        json.dump(doc, f, indent=1)


def check(lightmap, lumitex_png, baked_png):
    import numpy as np
    from PIL import Image
    data = open(lightmap, "rb").read()
    jlen = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + jlen])
    binary = data[20 + jlen + 8:]

    def accessor(i):
        a = doc["accessors"][i]
        v = doc["bufferViews"][a["bufferView"]]
        n = {"VEC2": 2, "VEC3": 3}[a["type"]]
        return np.frombuffer(binary, dtype="<f4", count=a["count"] * n,
                             offset=v.get("byteOffset", 0) + a.get("byteOffset", 0)).reshape(-1, n)
    ours = np.asarray(Image.open(lumitex_png).convert("RGB"), dtype=np.float64)
    theirs = np.asarray(Image.open(baked_png).convert("RGB"), dtype=np.float64)
    size = ours.shape[0]
    small, worst = 0, 0.0
    for mesh in doc["meshes"]:
        for p in mesh["primitives"]:
            uv = accessor(p["attributes"]["TEXCOORD_1"]).reshape(-1, 3, 2) * size   # glTF: v runs down the image
            extent = (uv.max(axis=1) - uv.min(axis=1)).max(axis=1)
            for t in np.nonzero(extent < 1.0)[0]:
                x, y = np.clip(np.floor(uv[t].mean(axis=0)).astype(int), 0, size - 1)
                worst = max(worst, float(np.abs(ours[y, x] - theirs[y, x]).max()))
                small += 1
    print("%d triangles smaller than a texel; largest difference %.0f levels" % (small, worst))
    if small < 10:
        print("FAIL: the scene has only %d triangles smaller than a texel; it tests nothing" % small)
        return 1
    if worst > 4.0:
        print("FAIL: the bake's texels under charts smaller than a texel differ from lumitex's by %.0f levels" % worst)
        return 1
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "write":
        write(sys.argv[2])
    elif len(sys.argv) == 5 and sys.argv[1] == "check":
        sys.exit(check(*sys.argv[2:]))
    else:
        sys.exit(__doc__)
