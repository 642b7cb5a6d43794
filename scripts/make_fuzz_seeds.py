#!/usr/bin/env python3
"""Packs the bundled examples into self-contained .glb files (buffers and images
inside) for the fuzzers' seed corpus: tests/fuzz/seeds/. Standard library only.

    python3 scripts/make_fuzz_seeds.py
"""
import json
import os
import struct

TOP = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def pack(folder, out):
    doc = json.load(open(os.path.join(folder, "scene.gltf")))
    bin_data = bytearray(open(os.path.join(folder, doc["buffers"][0]["uri"]), "rb").read())
    for im in doc.get("images", []):
        data = open(os.path.join(folder, im.pop("uri")), "rb").read()
        while len(bin_data) % 4:
            bin_data.append(0)
        doc["bufferViews"].append({"buffer": 0, "byteOffset": len(bin_data), "byteLength": len(data)})
        bin_data += data
        im["bufferView"] = len(doc["bufferViews"]) - 1
        im["mimeType"] = "image/png"
    while len(bin_data) % 4:
        bin_data.append(0)
    doc["buffers"] = [{"byteLength": len(bin_data)}]
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * ((4 - len(text) % 4) % 4)
    total = 12 + 8 + len(text) + 8 + len(bin_data)
    with open(out, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(bin_data), 0x004E4942) + bin_data)


if __name__ == "__main__":
    seeds = os.path.join(TOP, "tests", "fuzz", "seeds")
    os.makedirs(seeds, exist_ok=True)
    for ex in ("spot_room", "lit_panel"):
        pack(os.path.join(TOP, "examples", ex), os.path.join(seeds, ex + ".glb"))
    print("wrote", seeds)
