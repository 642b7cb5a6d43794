#!/usr/bin/python3
"""lumitex against Blender's own bake of the same atlases, and the vertex-colour
baseline: time, bytes and error in one table (docs/BENCHMARKS.md).

    /usr/bin/python3 scripts/bench/blender_peer.py [--runs 3] [--samples 1,16]
        [--work /tmp/lumitex-peer] [--scenes spot_room,lit_panel,blender_spot_room,boxes_100k,boxes_100k_50]
        [--out docs] [--lumitex build/lumitex] [--bench build/lumitex_bench]

For each scene:
  1. `lumitex export --formats gltf --gltf-separate --baseline vertex-color
     --lightmap-scene` once: the glTF (atlases as separate PNGs), the baseline
     and the lightmap scene Blender bakes from.
  2. lumitex timed: the same export without the extras, --runs times (median
     wall, process start to exit); its atlases must be byte-identical to step 1's
     (so what is timed is what is measured).
  3. Blender timed: scripts/blender/bake_peer.py (Cycles EMIT bake of
     L = color*(kd*E_seen + ktd*E_through)/pi + SelfLum on lumitex's atlas uv, at
     the atlas sizes, gutter as margin) for each --samples count, --runs times,
     then `lumitex tonemap --like` the export's report (the same per-texel
     mapping and dither): whole Blender process wall, the bake operator alone,
     and the tone mapping.
  4. `lumitex measure` on lumitex's folder (glTF and baseline) and on a copy of
     it whose atlases are Blender's: the same geometry, uv and error measure.
Bytes are the separate form (.gltf + .bin + atlas PNGs) for lumitex and Blender,
the .vertexcolor.glb for the baseline. The baseline's time is its share of the
export (read + statistics + its writer, from the report): it needs no bake.
Writes OUT/bench/blender_peer.json and OUT/images/blender_peer_<scene>.png
(a crop of both atlases and their difference, for the first --samples), prints a Markdown table.
Benchmarks, not tests: nothing here fails on a figure.
"""
import json
import math
import os
import shutil
import statistics
import subprocess
import sys
import time

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def arg(name, default):
    return sys.argv[sys.argv.index(name) + 1] if name in sys.argv else default


def run(cmd, **kw):
    t = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    dt = time.perf_counter() - t
    if r.returncode != 0:
        sys.exit("failed (%d): %s\n%s%s" % (r.returncode, " ".join(cmd), r.stdout[-3000:], r.stderr[-3000:]))
    return dt, r


def scene_input(name, work, lumitex_bench):
    """The scene's glTF; Blender and generated scenes are built once into work/."""
    if name in ("spot_room", "lit_panel"):
        return os.path.join(REPO, "examples", name, "scene.gltf"), os.path.join(REPO, "examples", name, "lights.json")
    if name.startswith("blender_"):
        scene = name[len("blender_"):]
        d = os.path.join(work, name)
        gltf = os.path.join(d, scene + ".gltf")
        if not os.path.exists(gltf):
            os.makedirs(d, exist_ok=True)
            print("building and exporting %s in Blender (64 samples)" % scene, flush=True)
            run(["blender", "-b", "--factory-startup", "-P", os.path.join(REPO, "examples", "blender", scene + ".py"),
                 "--", os.path.join(d, scene + ".blend")])
            run(["blender", "-b", os.path.join(d, scene + ".blend"), "-P",
                 os.path.join(REPO, "scripts", "blender", "export_scene.py"), "--", gltf, "--samples", "64",
                 "--max-edge", "0.15" if scene == "indirect_room" else "0.1"])
        return gltf, None
    if name in ("boxes_100k", "boxes_100k_50"):
        d = os.path.join(work, "boxes_100k")
        gltf = os.path.join(d, "scene.gltf")
        if not os.path.exists(gltf):
            run([lumitex_bench, "generate", "130", "8", "0", d])
        return gltf, None
    sys.exit("unknown scene '%s'" % name)


# Export options per scene: boxes_100k_50 is the generated scene at the
# benchmarks' fixed 50 texels per metre (3 atlases of 2048^2, as in the kernel
# and whole-export tables); boxes_100k leaves the density to lumitex.
EXTRA = {"boxes_100k_50": ["--texels-per-metre", "50", "--max-texels-per-metre", "50"]}


def folder_bytes(d, names):
    return sum(os.path.getsize(os.path.join(d, n)) for n in names)


def measure(lumitex, scene, folder, lights, json_path):
    cmd = [lumitex, "measure", scene, folder, "--json", json_path]
    if lights:
        cmd += ["--lights", lights]
    run(cmd)
    with open(json_path) as f:
        return json.load(f)


def errors(m, output):
    o = m["outputs"].get(output)
    if o:
            a, s = o["all"], o["spot"]
            return {"mean": a["mean"], "p99": a["p99"], "max": a["max"], "de_mean": a["ciede2000_mean"],
                    "spot_mean": s["mean"], "spot_p99": s["p99"], "spot_de_mean": s["ciede2000_mean"]}
    sys.exit("measure gave no '%s' output" % output)


def sampled_texels(lightmap_glb, atlas, size):
    """Texels of atlas `atlas` within 1.5 texels of a triangle of the lightmap
    scene: what a viewer's bilinear filter can read (lumitex also fills the rest
    of each chart's rectangle, for mip-maps; no viewer samples that)."""
    import numpy as np
    data = open(lightmap_glb, "rb").read()
    jlen = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20:20 + jlen])
    binary = data[20 + jlen + 8:]
    mask = np.zeros((size, size), dtype=bool)
    for mesh in doc["meshes"]:
        for p in mesh["primitives"]:
            if p["extras"]["lumitex"]["atlas"] != atlas:
                continue
            a = doc["accessors"][p["attributes"]["TEXCOORD_1"]]
            v = doc["bufferViews"][a["bufferView"]]
            uv = np.frombuffer(binary, "<f4", a["count"] * 2, v.get("byteOffset", 0)).reshape(-1, 3, 2) * size
            for tri in uv:
                x0, y0 = np.maximum(np.floor(tri.min(axis=0) - 1.5).astype(int), 0)
                x1, y1 = np.minimum(np.ceil(tri.max(axis=0) + 1.5).astype(int), size)
                if x1 <= x0 or y1 <= y0:
                    continue
                ys, xs = np.mgrid[y0:y1, x0:x1]
                px, py = xs + 0.5, ys + 0.5
                area = (tri[1, 0] - tri[0, 0]) * (tri[2, 1] - tri[0, 1]) - (tri[1, 1] - tri[0, 1]) * (tri[2, 0] - tri[0, 0])
                inside = np.ones(px.shape, dtype=bool)
                for k in range(3):
                    ax, ay = tri[k]
                    bx, by = tri[(k + 1) % 3]
                    ln = math.hypot(bx - ax, by - ay)
                    if ln == 0:
                        continue
                    dist = ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) / ln * (1 if area >= 0 else -1)
                    inside &= dist >= -1.5
                mask[y0:y1, x0:x1] |= inside
    return mask


def crop_figure(lt_png, peer_png, lightmap_glb, out_png):
    """lumitex's atlas 0, Blender's, and |difference| x8 where a viewer can
    sample, cropped to where they differ most (a 256-texel window)."""
    try:
        import numpy as np
        from PIL import Image
    except ImportError:
        return None
    a = np.asarray(Image.open(lt_png).convert("RGB"), dtype=np.int16)
    b = np.asarray(Image.open(peer_png).convert("RGB"), dtype=np.int16)
    d = np.abs(a - b).max(axis=2) * sampled_texels(lightmap_glb, 0, a.shape[0])
    w = min(256, a.shape[0], a.shape[1])
    # The window with the largest summed difference, on a coarse grid.
    best, at = -1, (0, 0)
    step = max(1, w // 4)
    for y in range(0, a.shape[0] - w + 1, step):
        for x in range(0, a.shape[1] - w + 1, step):
            s = int(d[y:y + w, x:x + w].sum())
            if s > best:
                best, at = s, (y, x)
    y, x = at
    diff = np.clip(d[y:y + w, x:x + w] * 8, 0, 255).astype(np.uint8)
    panel = np.concatenate([a[y:y + w, x:x + w].astype(np.uint8), np.full((w, 4, 3), 255, np.uint8),
                            b[y:y + w, x:x + w].astype(np.uint8), np.full((w, 4, 3), 255, np.uint8),
                            np.stack([diff] * 3, axis=2)], axis=1)
    img = Image.fromarray(panel).resize((panel.shape[1] * 2, panel.shape[0] * 2), Image.NEAREST)
    img.save(out_png)
    return {"window": [int(x), int(y), w], "max_difference_levels": int(d.max()),
            "texels_differing_by_more_than_4": int((d > 4).sum())}


def main():
    runs = int(arg("--runs", "3"))
    samples_list = [int(s) for s in arg("--samples", "1,16").split(",")]
    work = os.path.abspath(arg("--work", "/tmp/lumitex-peer"))
    out_docs = os.path.abspath(arg("--out", os.path.join(REPO, "docs")))
    lumitex = os.path.abspath(arg("--lumitex", os.path.join(REPO, "build", "lumitex")))
    bench = os.path.abspath(arg("--bench", os.path.join(REPO, "build", "lumitex_bench")))
    scenes = arg("--scenes", "spot_room,lit_panel,blender_spot_room,boxes_100k,boxes_100k_50").split(",")
    bake_peer = os.path.join(REPO, "scripts", "blender", "bake_peer.py")
    os.makedirs(work, exist_ok=True)
    results = []
    for name in scenes:
        scene, lights = scene_input(name, work, bench)
        d = os.path.join(work, "run_" + name)
        shutil.rmtree(d, ignore_errors=True)
        os.makedirs(d)
        lt = os.path.join(d, "lumitex")
        print("== %s: lumitex export with the lightmap scene" % name, flush=True)
        extra = EXTRA.get(name, [])
        run([lumitex, "export", scene, "-o", lt, "--formats", "gltf", "--gltf-separate", "--baseline", "vertex-color",
             "--lightmap-scene", "--quiet"] + extra)
        stem = os.path.splitext(os.path.basename(scene))[0]
        report_path = os.path.join(lt, stem + ".report.json")
        with open(report_path) as f:
            report = json.load(f)
        atlases = [im["file"] for im in report["atlases"]["images"]]
        geometry = [stem + ".gltf", stem + ".bin"]
        timings = dict(report["timings_s"])

        # lumitex timed, same outputs as measured.
        lt_times, lt_work = [], []
        for i in range(runs):
            t_dir = os.path.join(d, "timed")
            shutil.rmtree(t_dir, ignore_errors=True)
            dt, _ = run([lumitex, "export", scene, "-o", t_dir, "--formats", "gltf", "--gltf-separate", "--quiet"] + extra)
            lt_times.append(dt)
            with open(os.path.join(t_dir, stem + ".report.json")) as f:
                lt_work.append(dict(json.load(f)["timings_s"])["total_wall"])
            for a in atlases:
                if open(os.path.join(t_dir, a), "rb").read() != open(os.path.join(lt, a), "rb").read():
                    sys.exit("%s: %s differs between runs (the output must be deterministic)" % (name, a))
        m_lt = measure(lumitex, scene, lt, lights, os.path.join(d, "measure_lumitex.json"))
        row = {"scene": name, "options": extra, "triangles": report["input_triangles"], "atlases": len(atlases),
               "atlas_sizes": [im["size"] for im in report["atlases"]["images"]], "texels": report["texels"],
               "lumitex": {"wall_s": lt_times, "median_s": statistics.median(lt_times),
                           "work_median_s": statistics.median(lt_work),
                           "bytes": folder_bytes(lt, geometry + atlases), "errors": errors(m_lt, "gltf"),
                           "report_timings_s": timings},
               "baseline": {"time_s": timings.get("read", 0) + timings.get("statistics", 0)
                            + timings.get("write_baseline_concurrent", 0),
                            "bytes": os.path.getsize(os.path.join(lt, stem + ".vertexcolor.glb")),
                            "errors": errors(m_lt, "vertex_color_baseline")},
               "blender": []}
        print("   lumitex %.3f s median, mean %.2f levels" % (row["lumitex"]["median_s"], row["lumitex"]["errors"]["mean"]),
              flush=True)

        # Blender's bake of the same atlases.
        for samples in samples_list:
            walls, ops, tms = [], [], []
            peer_raw = os.path.join(d, "blender_raw_%d" % samples)
            for i in range(runs):
                shutil.rmtree(peer_raw, ignore_errors=True)
                dt, _ = run(["blender", "-b", "--factory-startup", "-P", bake_peer, "--",
                             os.path.join(lt, stem + ".lightmap.glb"), peer_raw, "--samples", str(samples)])
                with open(os.path.join(peer_raw, "bake_peer.json")) as f:
                    info = json.load(f)
                walls.append(dt)
                ops.append(info["timings_s"]["bake_operator"])
            peer = os.path.join(d, "blender_%d" % samples)
            shutil.rmtree(peer, ignore_errors=True)
            os.makedirs(peer)
            for n in geometry + [stem + ".report.json"]:
                shutil.copy(os.path.join(lt, n), peer)
            for k, a in enumerate(atlases):
                for i in range(runs):  # the tone mapping, timed like the rest
                    dt, _ = run([lumitex, "tonemap", os.path.join(peer_raw, info["atlases"][k]), "--like", report_path,
                                 "-o", os.path.join(peer, a)])
                    if len(tms) <= i:
                        tms.append(0.0)
                    tms[i] += dt
            m_peer = measure(lumitex, scene, peer, lights, os.path.join(d, "measure_blender_%d.json" % samples))
            entry = {"samples": samples, "wall_s": walls, "median_s": statistics.median(walls),
                     "bake_operator_s": statistics.median(ops), "tonemap_s": statistics.median(tms),
                     "total_median_s": statistics.median(walls) + statistics.median(tms),
                     "bytes": folder_bytes(peer, geometry + atlases), "errors": errors(m_peer, "gltf"),
                     "blender_timings_s": info["timings_s"]}
            if samples == samples_list[0]:  # one picture a scene
                fig = os.path.join(out_docs, "images", "blender_peer_%s.png" % name)
                os.makedirs(os.path.dirname(fig), exist_ok=True)
                entry["figure"] = crop_figure(os.path.join(lt, atlases[0]), os.path.join(peer, atlases[0]),
                                              os.path.join(lt, stem + ".lightmap.glb"), fig)
            row["blender"].append(entry)
            print("   Blender %d sample(s): %.2f s (bake operator %.2f s) + tonemap %.2f s, mean %.2f levels"
                  % (samples, entry["median_s"], entry["bake_operator_s"], entry["tonemap_s"], entry["errors"]["mean"]),
                  flush=True)
        results.append(row)

    os.makedirs(os.path.join(out_docs, "bench"), exist_ok=True)
    with open(os.path.join(out_docs, "bench", "blender_peer.json"), "w") as f:
        json.dump({"runs": runs, "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d"), "results": results}, f, indent=1)
    print("\n| scene | method | process s | work s | + tone mapping s | bytes | mean | p99 | max | spot mean | spot p99 | dE mean |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        def line(label, t, w, m, b, e):
            print("| %s | %s | %s | %s | %s | %d | %.2f | %.2f | %.2f | %.2f | %.2f | %.2f |"
                  % (r["scene"], label, t, w, m, b, e["mean"], e["p99"], e["max"], e["spot_mean"], e["spot_p99"], e["de_mean"]))
        lt = r["lumitex"]
        line("lumitex", "%.2f" % lt["median_s"], "%.2f" % lt["work_median_s"], "(included)", lt["bytes"], lt["errors"])
        for b in r["blender"]:
            line("Blender bake, %d sample%s" % (b["samples"], "s" if b["samples"] > 1 else ""), "%.2f" % b["median_s"],
                 "%.2f" % b["bake_operator_s"], "%.2f" % b["tonemap_s"], b["bytes"], b["errors"])
        line("vertex-colour baseline", "-", "%.2f" % r["baseline"]["time_s"], "(included)", r["baseline"]["bytes"],
             r["baseline"]["errors"])


if __name__ == "__main__":
    main()
