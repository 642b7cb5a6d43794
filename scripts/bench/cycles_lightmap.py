#!/usr/bin/python3
"""lumitex against what a Blender user does instead: Cycles baking the global
illumination straight into lightmap textures, on lumitex's own atlas layout.
Time, bytes, spot and image error against one path-traced reference, in one
table (docs/BENCHMARKS.md).

    /usr/bin/python3 scripts/bench/cycles_lightmap.py [--scenes spot_room,indirect_room,furnished_room]
        [--samples 128] [--lightmap-samples 4,16,64,256] [--work /tmp/lumitex-lightmap]
        [--out docs] [--lumitex build/lumitex] [--reference-exr PATTERN]

For each examples/blender scene:
  1. lumitex, timed: scripts/blender/export_scene.py at its defaults (--samples
     bake samples a point) and `lumitex export --formats gltf --gltf-separate`
     (whole processes, start to exit).
  2. The layout: the same export with --lightmap-scene (not timed); its atlases
     must be byte-identical to step 1's.
  3. Cycles, timed, for each --lightmap-samples count: scripts/blender/gi_lightmap.py
     (a COMBINED bake of the scene's own objects and lights, materials as lumitex
     models them, into float images on the layout's atlas uv) and `lumitex
     tonemap --like` step 1's report for each atlas (the same per-texel mapping);
     the atlases replace lumitex's in a copy of step 1's glTF. Cycles gets
     lumitex's layout for free: a user would also have to unwrap the scene.
  4. scripts/blender/render.py renders the reference (--samples; or reuses
     --reference-exr, a path where {scene} stands for the scene's name, e.g. the
     2048-sample references of scripts/bench/blender_e2e.py) and every glTF
     from the scene's camera; tests/blender/check_renders.py's figures compare
     them (spot error, image error over 5 x 5 and 11 x 11 pixels, 8-bit levels).
Bytes: .gltf + .bin + atlas PNGs (the same geometry for all).
Writes OUT/bench/cycles_lightmap.json and OUT/images/cycles_lightmap_<scene>.png
(reference | lumitex | Cycles at lumitex's time | Cycles at the fewest samples
that reach lumitex's 11 x 11 image error), prints Markdown tables.
Benchmarks, not tests: nothing here fails on a figure.
"""
import glob
import json
import os
import shutil
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(REPO, "tests", "blender"))
import check_renders  # noqa: E402


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def run(cmd, env=None):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (r.returncode, " ".join(cmd), r.stdout[-3000:], r.stderr[-3000:]))
    return dt, r


def folder_bytes(d, stem):
    names = [stem + ".gltf", stem + ".bin"] + [os.path.basename(p) for p in glob.glob(os.path.join(d, stem + "_atlas_*.png"))]
    return sum(os.path.getsize(os.path.join(d, n)) for n in names)


def atlases(d, stem):
    return sorted(glob.glob(os.path.join(d, stem + "_atlas_*.png")))


def sheet(paths, labels, out):
    from PIL import Image, ImageDraw
    images = [Image.open(p).convert("RGB") for p in paths]
    w, h = images[0].size
    band = 18
    img = Image.new("RGB", (w * len(images) + 4 * (len(images) - 1), h + band), (40, 40, 40))
    draw = ImageDraw.Draw(img)
    for i, (im, label) in enumerate(zip(images, labels)):
        x = i * (w + 4)
        img.paste(im, (x, band))
        draw.text((x + 4, 3), label, fill=(235, 235, 235))
    img = img.resize((img.width // 2, img.height // 2), Image.LANCZOS)
    img.save(out)


def bench_scene(name, work, opts):
    lumitex, samples = opts["lumitex"], opts["samples"]
    d = os.path.join(work, name)
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    blend = os.path.join(d, name + ".blend")
    gltf = os.path.join(d, name + ".gltf")
    print("== %s: building the scene" % name, flush=True)
    run(["blender", "-b", "--factory-startup", "-P", os.path.join(REPO, "examples", "blender", name + ".py"), "--", blend])

    print("== %s: lumitex (export_scene.py --samples %d, lumitex export)" % (name, samples), flush=True)
    t_bake, _ = run(["blender", "-b", blend, "-P", os.path.join(REPO, "scripts", "blender", "export_scene.py"), "--",
                     gltf, "--samples", str(samples)])
    lt = os.path.join(d, "lumitex")
    t_export, _ = run([lumitex, "export", gltf, "-o", lt, "--formats", "gltf", "--gltf-separate", "--quiet"])
    layout = os.path.join(d, "layout")
    run([lumitex, "export", gltf, "-o", layout, "--formats", "gltf", "--gltf-separate", "--lightmap-scene", "--quiet"])
    for a, b in zip(atlases(lt, name), atlases(layout, name)):
        if open(a, "rb").read() != open(b, "rb").read():
            sys.exit("%s: --lightmap-scene changed the atlases (%s)" % (name, b))
    report = os.path.join(lt, name + ".report.json")
    with open(report) as f:
        rep = json.load(f)
    texels = sum(im["size"] ** 2 for im in rep["atlases"]["images"])
    rows = [{"method": "lumitex", "samples": samples, "seconds": t_bake + t_export,
             "seconds_parts": {"export_scene": t_bake, "lumitex_export": t_export},
             "bytes": folder_bytes(lt, name), "gltf": os.path.join(lt, name + ".gltf")}]

    for n in opts["lightmap_samples"]:
        label = "cycles_%d" % n
        print("== %s: Cycles lightmap bake, %d samples a texel" % (name, n), flush=True)
        raw = os.path.join(d, label + "_raw")
        t_cycles, _ = run(["blender", "-b", blend, "-P", os.path.join(REPO, "scripts", "blender", "gi_lightmap.py"), "--",
                           os.path.join(layout, name + ".lightmap.glb"), raw, "--samples", str(n)])
        out = os.path.join(d, label)
        os.makedirs(out)
        for ext in (".gltf", ".bin", ".report.json"):
            shutil.copy(os.path.join(lt, name + ext), out)
        t_tone = 0.0
        for a in range(len(rep["atlases"]["images"])):
            dt, _ = run([lumitex, "tonemap", os.path.join(raw, "atlas_%02d.pfm" % a), "--like", report,
                         "-o", os.path.join(out, "%s_atlas_%02d.png" % (name, a))])
            t_tone += dt
        with open(os.path.join(raw, "gi_lightmap.json")) as f:
            info = json.load(f)
        rows.append({"method": "cycles lightmap", "samples": n, "seconds": t_cycles + t_tone,
                     "seconds_parts": {"blender": t_cycles, "bake_operator": info["timings_s"]["bake_operator"],
                                       "tonemap": t_tone},
                     "bytes": folder_bytes(out, name), "gltf": os.path.join(out, name + ".gltf"), "label": label})
    rows[0]["label"] = "lumitex"

    print("== %s: rendering the reference (%d samples) and %d glTF files" % (name, samples, len(rows)), flush=True)
    renders = os.path.join(d, "renders")
    cmd = ["blender", "-b", blend, "-P", os.path.join(REPO, "scripts", "blender", "render.py"), "--", lt, renders,
           "--lumitex", lumitex, "--samples", str(samples)]
    for r in rows:
        cmd += ["--gltf", "%s=%s" % (r["label"], r["gltf"])]
    if opts["reference_exr"]:
        cmd += ["--reference-exr", opts["reference_exr"].replace("{scene}", name)]
    run(cmd, env=opts["env"])
    ref = check_renders.load(os.path.join(renders, "reference.png"))
    spot = check_renders.spot_region(ref)
    for r in rows:
        r["figures"] = check_renders.compare(ref, check_renders.load(os.path.join(renders, r["label"] + ".png")), spot)
        r["png"] = os.path.join(renders, r["label"] + ".png")
    return {"scene": name, "texels": texels, "atlases": len(rep["atlases"]["images"]),
            "spot_pixels": int(spot.sum()), "reference": os.path.join(renders, "reference.png"), "rows": rows}


def table(res):
    lines = ["| %s | samples | seconds | bytes | spot error | image error 5x5 | 11x11 |" % res["scene"],
             "|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        f = r["figures"]
        lines.append("| %s | %d | %.1f | %s | %.2f | %.2f | %.2f |" % (
            r["method"], r["samples"], r["seconds"], format(r["bytes"], ",").replace(",", " "),
            f["spot_mean_abs_error"], f["image_mean_abs_error"], f["image_mean_abs_error_11x11"]))
    return "\n".join(lines)


def picture(res, out_png):
    lt = res["rows"][0]
    cycles = res["rows"][1:]
    if not cycles:
        return
    # Cycles at about lumitex's time, and at the fewest samples reaching lumitex's 11 x 11 error.
    same_time = min(cycles, key=lambda r: abs(r["seconds"] - lt["seconds"]))
    target = lt["figures"]["image_mean_abs_error_11x11"]
    good = [r for r in cycles if r["figures"]["image_mean_abs_error_11x11"] <= target] or [cycles[-1]]
    same_error = min(good, key=lambda r: r["samples"])
    paths = [res["reference"], lt["png"], same_time["png"], same_error["png"]]
    labels = ["reference (path-traced)", "lumitex %.0f s" % lt["seconds"],
              "Cycles lightmap %d spp, %.0f s" % (same_time["samples"], same_time["seconds"]),
              "Cycles lightmap %d spp, %.0f s" % (same_error["samples"], same_error["seconds"])]
    sheet(paths, labels, out_png)


def main():
    opts = {"lumitex": os.path.abspath(arg("--lumitex", os.path.join(REPO, "build", "lumitex"))),
            "samples": int(arg("--samples", "128")), "reference_exr": arg("--reference-exr", None)}
    lightmap_samples = [int(s) for s in arg("--lightmap-samples", "4,16,64,256").split(",")]
    work = os.path.abspath(arg("--work", "/tmp/lumitex-lightmap"))
    out_docs = os.path.abspath(arg("--out", os.path.join(REPO, "docs")))
    scenes = arg("--scenes", "spot_room,indirect_room,furnished_room").split(",")
    draco = os.path.join(os.path.dirname(opts["lumitex"]), "libextern_draco.so")
    if not os.path.isfile(draco):
        sys.exit("no %s beside the lumitex binary (build target extern_draco)" % draco)
    env = dict(os.environ, BLENDER_EXTERN_DRACO_LIBRARY_PATH=draco)
    opts["env"] = env
    opts["lightmap_samples"] = lightmap_samples
    os.makedirs(work, exist_ok=True)
    results = []
    for name in scenes:
        res = bench_scene(name, work, opts)
        results.append(res)
        os.makedirs(os.path.join(out_docs, "images"), exist_ok=True)
        picture(res, os.path.join(out_docs, "images", "cycles_lightmap_%s.png" % name))
        print(table(res), flush=True)
    cpu = "unknown CPU"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    os.makedirs(os.path.join(out_docs, "bench"), exist_ok=True)
    with open(os.path.join(out_docs, "bench", "cycles_lightmap.json"), "w") as f:
        json.dump({"cpu": cpu, "cores": os.cpu_count(), "samples": opts["samples"],
                   "reference_exr": opts["reference_exr"],
                   "lightmap_samples": lightmap_samples, "results": results}, f, indent=1)
    print("\n".join(table(r) + "\n" for r in results))


if __name__ == "__main__":
    main()
